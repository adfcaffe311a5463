"""`vsensor campaign SPEC.toml --out DIR`: a fault-injection / robustness campaign of the closed
vehicle loop on Dask distributed (a LocalCluster by default, --scheduler for an existing one)."""

from __future__ import annotations

import argparse
from pathlib import Path


def _cmd_campaign(args: argparse.Namespace) -> int:
    from vsensor.cli import UsageError, _fmus, _folder
    from vsensor.cosim.campaign import load_spec, run_campaign, summarise_campaign
    from vsensor.cosim.campaign.spec import example_spec_path
    spec_path = example_spec_path() if args.spec == "example" else Path(args.spec)
    if not spec_path.is_file():
        raise UsageError(f"campaign spec {spec_path} does not exist")
    spec = load_spec(spec_path)
    if args.timeout is not None:
        if not args.timeout > 0:
            raise UsageError(f"--timeout must be > 0 s (got {args.timeout:g})")
        import dataclasses
        spec = dataclasses.replace(spec, timeout=args.timeout)
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be >= 1 (got {args.workers})")
    out = _folder("--out", args.out)
    fmus = _fmus(args, out)
    done = run_campaign(spec, out, fmus, scheduler=args.scheduler, workers=args.workers, resume=args.resume,
                        retry_failed=args.retry_failed, progress=True)
    summary = summarise_campaign(out)
    print(f"campaign {spec.name}: {done.total} runs ({done.skipped} finished before, {done.ran} run now, "
          f"{done.failed} of them failed) in {done.wall_s:.1f} s")
    print(summary.headline())
    for role, path in {**summary.files, **summary.plots}.items():
        print(f"{role:<22} {path}")
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    c = sub.add_parser("campaign", help="run a fault-injection / robustness campaign (Dask distributed)")
    c.add_argument("spec", metavar="SPEC.toml", help="the campaign spec (TOML), or 'example' for the one that "
                   "ships with vsensor (cosim/campaign/examples/limp_home.toml)")
    c.add_argument("--out", required=True, metavar="FOLDER",
                   help="output folder: design, one Parquet file per finished run (row and traces), index.json, "
                        "results, summaries and plots")
    c.add_argument("--resume", action="store_true",
                   help="go on with the campaign in --out: the runs finished there are not run again")
    c.add_argument("--retry-failed", action="store_true", help="with --resume: run the failed runs again")
    c.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="an existing Dask distributed scheduler (default: a LocalCluster of worker processes)")
    c.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the local cluster, >= 1 (default: one per core)")
    c.add_argument("--timeout", type=float, metavar="SECONDS",
                   help="wall-clock seconds a run may take (default: the spec's timeout)")
    c.add_argument("--fmus", metavar="FOLDER",
                   help="folder with the built FMUs (default: build them into OUT/fmus, reusing those whose "
                        "sources are unchanged)")
    c.set_defaults(func=_cmd_campaign)
