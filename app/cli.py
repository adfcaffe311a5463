"""The `vsensor` command line: build the FMUs, run closed-loop scenarios,
export a scenario's system to SSP, and the demo."""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from vsensor.cosim.build import FMU_NAMES, BuildError, build_all

YAW_SOURCES = {"sensor": 0, "virtual": 1, "auto": 2}
SKYHOOK_MODES = {"passive": 0, "accelerometers": 1, "external": 2}
FAULT_TYPES = ("none", "stuck-value", "stuck-last", "offset", "drift", "gain", "noise", "dropout",
               "delay", "nan")


class UsageError(ValueError):
    """A bad option or file; the message names it."""


def _cmd_build(args: argparse.Namespace) -> int:
    names = args.fmu or None
    for name in names or []:
        if name not in FMU_NAMES:
            raise UsageError(f"--fmu {name!r} is not one of {', '.join(FMU_NAMES)}")
    for r in build_all(Path(args.out), names, cc=args.cc):
        print(f"{r.name:<20} {r.guid}  {r.path}")
    return 0


def _parse_value(text: str) -> float | int | bool | str:
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def _parse_fault(text: str):  # -> Fault
    from vsensor.cosim.vehicle import Fault, FaultType
    parts = text.split(":")
    if len(parts) < 2 or len(parts) > 5:
        raise UsageError(f"--fault {text!r}: expected TARGET:TYPE[:START[:DURATION[:MAGNITUDE]]], "
                         f"e.g. esp.yaw_rate_sensor:stuck-value:3:0:0.5")
    target, kind = parts[0], parts[1]
    if kind not in FAULT_TYPES:
        raise UsageError(f"--fault {text!r}: type {kind!r} is not one of {', '.join(FAULT_TYPES)}")
    try:
        nums = [float(p) for p in parts[2:]]
    except ValueError:
        raise UsageError(f"--fault {text!r}: START, DURATION and MAGNITUDE must be numbers") from None
    nums += [0.0] * (3 - len(nums))
    try:
        return Fault(target, FaultType(FAULT_TYPES.index(kind)), nums[0], nums[1], nums[2])
    except ValueError as exc:
        raise UsageError(f"--fault {text!r}: {exc}") from None


def _setup(args: argparse.Namespace):  # -> VehicleSetup
    from vsensor.cosim.vehicle import SkyhookMode, VehicleSetup, YawRateSource
    overrides: dict[str, dict] = {"plant": {}, "driver": {}, "esp": {}, "skyhook": {}}
    for item in args.set or []:
        key, eq, value = item.partition("=")
        inst, dot, var = key.partition(".")
        if not eq or not dot or inst not in overrides or not var:
            raise UsageError(f"--set {item!r}: expected INSTANCE.VARIABLE=VALUE with INSTANCE one of "
                             f"{', '.join(overrides)}")
        overrides[inst][var] = _parse_value(value)
    if not args.step > 0:
        raise UsageError(f"--step {args.step}: must be > 0")
    return VehicleSetup(esp_enabled=args.esp == "on", yaw_rate_source=YawRateSource(YAW_SOURCES[args.yaw_source]),
                        skyhook_mode=SkyhookMode(SKYHOOK_MODES[args.skyhook]), step_size=args.step,
                        faults=tuple(_parse_fault(f) for f in args.fault or []),
                        virtual_sensors=args.virtual_sensors, **overrides)


def _options(args: argparse.Namespace):  # -> RunOptions
    from vsensor.cosim.catalog import RunOptions
    try:
        return RunOptions(speed_kmh=args.speed, amplitude=args.amplitude, A_deg=args.A,
                          direction=args.direction, road_class=args.road_class.upper(),
                          duration=args.duration, seed=args.seed, friction=args.friction)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _fmus(args: argparse.Namespace, out: Path) -> Path:
    if args.fmus:
        d = Path(args.fmus)
        missing = [n for n in FMU_NAMES if not (d / f"{n}.fmu").is_file()]
        if missing:
            raise UsageError(f"--fmus {d}: missing {', '.join(m + '.fmu' for m in missing)}")
        return d
    build_all(out / "fmus")
    return out / "fmus"


def _cmd_run(args: argparse.Namespace) -> int:
    from vsensor.cosim.catalog import entry
    from vsensor.cosim.run import run_scenario
    entry(args.scenario)              # an unknown name is refused before anything is built
    out = Path(args.out)
    setup, options = _setup(args), _options(args)
    result = run_scenario(args.scenario, options, setup, _fmus(args, out), out, fmt=args.format,
                          plots=not args.no_plots)
    for role, path in result.files.items():
        print(f"{role:<8} {path}")
    return 0


def _cmd_export_ssp(args: argparse.Namespace) -> int:
    from vsensor.cosim.catalog import entry
    from vsensor.cosim.run import export_system
    from vsensor.cosim.ssp import save_ssp
    entry(args.scenario)              # an unknown name is refused before anything is built
    target = Path(args.out)
    if target.suffix != ".ssp":
        raise UsageError(f"--out {target}: the file name must end in .ssp")
    with tempfile.TemporaryDirectory(prefix="vsensor-export-") as tmp:   # the .ssp carries everything
        work = Path(tmp)
        system = export_system(args.scenario, _options(args), _setup(args), _fmus(args, work), work / "tables")
        print(save_ssp(system, target))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from vsensor.demo import run_demo
    run_demo(Path(args.out))
    return 0


def _scenario_options(p: argparse.ArgumentParser) -> None:
    from vsensor.cosim.catalog import CATALOG
    p.add_argument("scenario", help="one of: " + ", ".join(CATALOG))
    p.add_argument("--speed", type=float, help="speed in km/h (default: the scenario's)")
    p.add_argument("--amplitude", type=float, default=6.5, help="sine with dwell: amplitude as a multiple of A")
    p.add_argument("--A", type=float, help="characteristic amplitude A in deg (default: found by "
                   "slowly increasing steer on the same setup)")
    p.add_argument("--direction", type=int, choices=(-1, 1), default=1, help="+1 left first, -1 right")
    p.add_argument("--road-class", default="C", help="ISO 8608 road class A..H (ride)")
    p.add_argument("--duration", type=float, help="run length in s where the scenario has one")
    p.add_argument("--seed", type=int, default=0, help="random road seed")
    p.add_argument("--friction", type=float, default=1.0, help="road friction coefficient")
    p.add_argument("--esp", choices=("on", "off"), default="on")
    p.add_argument("--yaw-source", choices=tuple(YAW_SOURCES), default="sensor")
    p.add_argument("--skyhook", choices=tuple(SKYHOOK_MODES), default="passive")
    p.add_argument("--virtual-sensors", choices=("none", "truth"), default="none",
                   help="what feeds esp.yaw_rate_virtual and the skyhook's external modal velocities: "
                        "nothing, or the plant's truth (an ideal virtual sensor); --yaw-source virtual/auto "
                        "and --skyhook external need one")
    p.add_argument("--step", type=float, default=0.005, help="communication step in s")
    p.add_argument("--fault", action="append", metavar="TARGET:TYPE[:START[:DURATION[:MAGNITUDE]]]",
                   help=f"insert a FaultInjector before TARGET (e.g. esp.yaw_rate_sensor); TYPE one of "
                        f"{', '.join(FAULT_TYPES)}; repeatable")
    p.add_argument("--set", action="append", metavar="INSTANCE.VARIABLE=VALUE",
                   help="a start value / parameter of plant, driver, esp or skyhook; repeatable")
    p.add_argument("--fmus", help="folder with the built FMUs (default: build them into OUT)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vsensor", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build the FMUs (FMI 2.0 co-simulation, binary + sources)")
    b.add_argument("--out", required=True, help="folder the .fmu files are written to")
    b.add_argument("--fmu", action="append", metavar="NAME",
                   help=f"build only this FMU (repeatable; one of {', '.join(FMU_NAMES)})")
    b.add_argument("--cc", help="C compiler (default: $CC or cc)")
    b.set_defaults(func=_cmd_build)
    r = sub.add_parser("run", help="run a scenario in the closed vehicle loop")
    _scenario_options(r)
    r.add_argument("--out", required=True, help="output folder: results, metrics.json, plots")
    r.add_argument("--format", choices=("parquet", "csv"), default="parquet")
    r.add_argument("--no-plots", action="store_true")
    r.set_defaults(func=_cmd_run)
    e = sub.add_parser("export-ssp", help="export a scenario's system as an SSP 1.0 archive")
    _scenario_options(e)
    e.add_argument("--out", required=True, help="the .ssp file to write")
    e.set_defaults(func=_cmd_export_ssp)
    d = sub.add_parser("demo", help="the main job on the built-in defaults")
    d.add_argument("--out", default="out", help="output folder (default: out)")
    d.set_defaults(func=_cmd_demo)
    from vsensor.identify_cli import add_commands
    add_commands(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    from vsensor.cosim.master import FMUError
    from vsensor.cosim.run import RunError
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (BuildError, FMUError, RunError, OSError) as exc:      # the run failed
        print(f"vsensor {args.command}: {exc}", file=sys.stderr)
        return 1
    except ValueError as exc:                            # bad options, files or specifications
        print(f"vsensor {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
