"""The identification commands of `vsensor`: collect data, identify a virtual sensor, score it."""

from __future__ import annotations

import argparse
from pathlib import Path



def _cmd_collect(args: argparse.Namespace) -> int:
    from vsensor.identify.collect import collect
    from vsensor.identify.design import default_design
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a folder")
    from vsensor.cli import _fmus
    result = collect(out, _fmus(args, out), default_design(quick=args.quick), progress=True)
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
    c.add_argument("--fmus", help="folder with the built FMUs (default: OUT/fmus, built there or reused "
                   "while their sources are unchanged)")
    c.set_defaults(func=_cmd_collect)
    add_identify_commands(sub)


def _load_data(path: str):
    from vsensor.identify.dataset import load_dataset
    return load_dataset(Path(path))


def _cmd_identify(args: argparse.Namespace) -> int:
    from vsensor.identify import alternatives
    from vsensor.identify.select import candidate_table, identify_structures
    from vsensor.identify.signals import kind
    name = args.sensor + ("-no-ay" if args.no_ay else "")
    if args.no_ay and args.sensor != "yaw-rate":
        raise ValueError("--no-ay applies to the yaw-rate sensor only")
    out = Path(args.out)
    if out.is_dir():
        raise ValueError(f"--out {out} is a folder, not a spec file")
    spec, others = identify_structures(kind(name), _load_data(args.data), progress=True,
                                       structures=not args.no_structures)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(spec.to_json())
    table = candidate_table(spec)
    print(table.to_string(index=False))
    print(f"selected {spec.selection.get('selected')} -> {out}")
    if args.no_structures:
        alternatives.clear(out)      # those of an earlier identification of OUT are no longer its own
    else:                            # (write replaces them)
        alternatives.write(out, {k: v.to_json() for k, v in others.items()})
        print(f"the best of each other structure ({', '.join(sorted(others))}) -> "
              f"{alternatives.structures_dir(out)}/")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from vsensor.identify.evaluate import comparison, to_markdown, write_tables
    from vsensor.identify.report import evaluate_specs
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a folder")
    paths = [Path(s) for s in args.spec]
    others: list[Path] = []
    if args.structures:
        from vsensor.identify.alternatives import structure_specs
        others = [p for s in paths for p in structure_specs(s)]
        if not others:
            raise ValueError("--structures: no spec of another structure identified with "
                             + ", ".join(str(p) for p in paths) + " (vsensor identify writes them into SPEC's "
                             "<stem>.structures folder)")
    table, files = evaluate_specs(paths, _load_data(args.data), out, two_step=args.two_step,
                                  plots=not args.no_plots, alternatives=others)
    print(to_markdown(comparison(table, "truth")))
    for name, path in files.items():
        print(f"  {name}: {path}")
    return 0


def _cmd_package(args: argparse.Namespace) -> int:
    from vsensor.cosim.observer_fmu import package
    from vsensor.identify.spec import ObserverSpec
    spec = ObserverSpec.load(args.spec)
    out = package(spec, Path(args.out))
    print(f"{spec.model_name} ({spec.sensor}, {spec.structure.get('type')}, inputs "
          f"{', '.join(p.name for p in spec.inputs)}) -> {out}")
    return 0


def add_identify_commands(sub: argparse._SubParsersAction) -> None:
    i = sub.add_parser("identify", help="identify a virtual sensor directly from a dataset into an observer spec")
    i.add_argument("sensor", choices=("yaw-rate", "modal"), help="yaw-rate (steering + wheel speeds [+ ay]) or "
                   "modal (strokes + damper currents -> heave, roll and pitch velocity)")
    i.add_argument("--data", required=True, help="dataset folder (vsensor collect, or your own; see the README)")
    i.add_argument("--out", required=True, help="the spec file to write (JSON)")
    i.add_argument("--no-ay", action="store_true", help="yaw rate without the lateral acceleration (y = [])")
    i.add_argument("--no-structures", action="store_true", help="do not write the best spec of each other "
                   "structure type (linear, lpv, recursive, statespace, nsm) into OUT's <stem>.structures folder")
    i.set_defaults(func=_cmd_identify)
    e = sub.add_parser("evaluate", help="score observer specs on the dataset's test experiments")
    e.add_argument("spec", nargs="+", help="one or more spec files (of the same sensor)")
    e.add_argument("--data", required=True, help="dataset folder; its test split is scored")
    e.add_argument("--out", required=True, help="folder for the tables (CSV, Markdown) and plots")
    e.add_argument("--two-step", action="store_true", help="also fit and score the two-step baselines "
                   "(model + Kalman filter, identified and with the plant's exact parameters)")
    e.add_argument("--no-plots", action="store_true", help="write the tables only")
    e.add_argument("--structures", action="store_true", help="also score the best spec of each other structure "
                   "type that vsensor identify wrote beside each SPEC (<stem>.structures/), in the tables only")
    e.set_defaults(func=_cmd_evaluate)
    p = sub.add_parser("package", help="package an observer spec as an FMI 2.0 co-simulation FMU")
    p.add_argument("spec", help="the spec file (vsensor identify)")
    p.add_argument("--out", required=True, help="the FMU to write, e.g. YawRateObserver.fmu")
    p.set_defaults(func=_cmd_package)
