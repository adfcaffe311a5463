"""The `vsensor` command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vsensor.cosim.build import FMU_NAMES, BuildError, build_all
from vsensor.cosim.model_description import ModelDescriptionError


def _cmd_build(args: argparse.Namespace) -> int:
    names = args.fmu or None
    for name in names or []:
        if name not in FMU_NAMES:
            raise SystemExit(f"vsensor build: unknown FMU {name!r}; known: {', '.join(FMU_NAMES)}")
    for r in build_all(Path(args.out), names, cc=args.cc):
        print(f"{r.name:<20} {r.guid}  {r.path}")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from vsensor.demo import run_demo
    run_demo(Path(args.out))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vsensor", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build the FMUs (FMI 2.0 co-simulation, binary + sources)")
    b.add_argument("--out", required=True, help="folder the .fmu files are written to")
    b.add_argument("--fmu", action="append", metavar="NAME",
                   help=f"build only this FMU (repeatable; one of {', '.join(FMU_NAMES)})")
    b.add_argument("--cc", help="C compiler (default: $CC or cc)")
    b.set_defaults(func=_cmd_build)
    d = sub.add_parser("demo", help="the main job on the built-in defaults")
    d.add_argument("--out", default="out", help="output folder (default: out)")
    d.set_defaults(func=_cmd_demo)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (BuildError, ModelDescriptionError) as exc:
        print(f"vsensor {args.command}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
