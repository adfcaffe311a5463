"""The identification commands of `vsensor`: collect data, identify a virtual sensor, score it."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from vsensor.cosim.build import build_all


def _fmu_dir(args: argparse.Namespace, tmp: str) -> Path:
    if getattr(args, "fmus", None):
        d = Path(args.fmus)
        if not (d / "VehiclePlant.fmu").is_file():
            raise ValueError(f"--fmus {d}: no VehiclePlant.fmu there (build them with `vsensor build --out {d}`)")
        return d
    build_all(Path(tmp))
    return Path(tmp)


def _cmd_collect(args: argparse.Namespace) -> int:
    from vsensor.identify.collect import collect
    from vsensor.identify.design import default_design
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a folder")
    with tempfile.TemporaryDirectory(prefix="vsensor-fmus-") as tmp:
        result = collect(out, _fmu_dir(args, tmp), default_design(quick=args.quick), progress=True)
    summary = result.dataset.summary()
    counts = summary.groupby("split")["duration"].agg(["count", "sum"])
    print(f"dataset {out}: {len(result.dataset)} experiments ({len(result.ran)} run, {len(result.reused)} reused)")
    for split, row in counts.iterrows():
        print(f"  {split:<10} {int(row['count']):4d} experiments, {row['sum']:8.1f} s")
    for name, why in result.failed:
        print(f"  failed: {name}: {why}")
    return 1 if result.failed else 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add collect (and, with the identify modules, identify and evaluate) to the `vsensor` parser."""
    c = sub.add_parser("collect", help="run the identification campaign on VehiclePlant into a dataset folder")
    c.add_argument("--out", required=True, help="dataset folder (Parquet + JSON per experiment); a rerun "
                   "reuses the experiments that are up to date")
    c.add_argument("--quick", action="store_true", help="a small subset of the design (tests, demos)")
    c.add_argument("--fmus", help="folder with the built FMUs (default: build them in a temporary folder)")
    c.set_defaults(func=_cmd_collect)
