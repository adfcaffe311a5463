"""The `vsensor` command line: build the FMUs, run closed-loop scenarios,
export a scenario's system to SSP, and the demo.  Built FMUs are reused while
their sources are unchanged."""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from vsensor import __version__
from vsensor.cosim.build import BUILD_NAMES, FMU_NAMES, BuildError, BuildResult, build_or_reuse
from vsensor.cosim.enums import FaultType, SkyhookMode, YawRateSource, cli_choices

# the choices come from the FMUs' Enumeration types (modelDescription/*.xml)
YAW_SOURCES = cli_choices(YawRateSource)
SKYHOOK_MODES = cli_choices(SkyhookMode)
FAULT_TYPES = cli_choices(FaultType)


class UsageError(ValueError):
    """A bad option or file; the message names it."""


def _folder(option: str, path: str) -> Path:
    """An output folder given on the command line (created later); refuse a file in its place."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"{option} {p} is a file, not a folder")
    return p


def _build(out: Path, names: list[str] | None = None, cc: str | None = None,
           rebuild: bool = False) -> list[BuildResult]:
    """Build the FMUs into out, reusing those whose sources are unchanged; say which were which."""
    if rebuild:
        for name in names or BUILD_NAMES:
            (out / f"{name}.fmu.build.json").unlink(missing_ok=True)
    done = build_or_reuse(out, names, cc)
    reused = [r.name for r, again in done if again]
    built = [r.name for r, again in done if not again]
    if built:
        print(f"built {', '.join(built)} into {out}")
    if reused:
        print(f"reused {', '.join(reused)} in {out} (sources unchanged)")
    return [r for r, _ in done]


def _cmd_build(args: argparse.Namespace) -> int:
    names = args.fmu or None
    for name in names or []:
        if name not in BUILD_NAMES:
            raise UsageError(f"--fmu {name!r} is not one of {', '.join(BUILD_NAMES)}")
    for r in _build(_folder("--out", args.out), names, cc=args.cc, rebuild=args.rebuild):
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
    from vsensor.cosim.vehicle import Fault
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
        return Fault(target, FAULT_TYPES[kind], nums[0], nums[1], nums[2])
    except ValueError as exc:
        raise UsageError(f"--fault {text!r}: {exc}") from None


def _observers(args: argparse.Namespace, fmus: Path | None = None):  # -> Observers
    """The observer FMUs of --observer-fmus, or (without it) those vsensor build made beside the
    loop's FMUs in ``fmus`` (None: not known yet, decided after the build)."""
    from vsensor.cosim.vehicle import Observers
    folder = getattr(args, "observer_fmus", None)
    if args.virtual_sensors != "observer":
        if folder:
            raise UsageError("--observer-fmus applies to --virtual-sensors observer only")
        return Observers()
    if not folder and fmus is None:
        return None
    try:
        return Observers.from_dir(folder or fmus)
    except ValueError as exc:
        raise UsageError(f"--observer-fmus: {exc}" if folder else f"{exc}; give --observer-fmus FOLDER") from None


def _setup(args: argparse.Namespace, fmus: Path | None = None):  # -> VehicleSetup
    """The loop of the options; with --virtual-sensors observer and no --observer-fmus, the observers
    beside the loop's FMUs in ``fmus`` (before the build, None: checked without them)."""
    from vsensor.cosim.vehicle import VehicleSetup
    overrides: dict[str, dict] = {"plant": {}, "driver": {}, "esp": {}, "skyhook": {}}
    for item in args.set or []:
        key, eq, value = item.partition("=")
        inst, dot, var = key.partition(".")
        if not eq or not dot or inst not in overrides or not var:
            raise UsageError(f"--set {item!r}: expected INSTANCE.VARIABLE=VALUE with INSTANCE one of "
                             f"{', '.join(overrides)}")
        overrides[inst][var] = _parse_value(value)
    return VehicleSetup(esp_enabled=args.esp == "on", yaw_rate_source=YAW_SOURCES[args.yaw_source],
                        skyhook_mode=SKYHOOK_MODES[args.skyhook], step_size=args.step,
                        faults=tuple(_parse_fault(f) for f in args.fault or []),
                        **_virtual(args, fmus), **overrides)


def _virtual(args: argparse.Namespace, fmus: Path | None) -> dict:
    observers = _observers(args, fmus)
    if observers is None:                     # known after the build: check the rest now
        return {"virtual_sensors": "none"}
    return {"virtual_sensors": args.virtual_sensors, "observers": observers}


#: Numeric options, checked in the user's terms: attribute -> (option, rule, test).
_RANGES: dict[str, tuple[str, str, Callable[[float], bool]]] = {
    "speed": ("--speed", "in (0, 250] km/h", lambda v: 0 < v <= 250),
    "amplitude": ("--amplitude", "> 0 (a multiple of A)", lambda v: v > 0),
    "A": ("--A", "in (0, 300) deg", lambda v: 0 < v < 300),
    "duration": ("--duration", "> 0 s", lambda v: v > 0),
    "friction": ("--friction", "in (0, 1.5]", lambda v: 0 < v <= 1.5),
    "step": ("--step", "> 0 s", lambda v: v > 0),
    "seed": ("--seed", ">= 0", lambda v: v >= 0),
}


def _check_ranges(args: argparse.Namespace) -> None:
    for attr, (option, rule, ok) in _RANGES.items():
        value = getattr(args, attr, None)
        if value is not None and not ok(value):          # NaN fails every rule
            raise UsageError(f"{option} must be {rule} (got {value:g})")


def _options(args: argparse.Namespace):  # -> RunOptions
    from vsensor.cosim.scenarios.catalog import RunOptions
    _check_ranges(args)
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
    _build(out / "fmus")
    return out / "fmus"


def _cmd_run(args: argparse.Namespace) -> int:
    from vsensor.cosim.scenarios.catalog import entry
    from vsensor.cosim.run_scenario import run_scenario
    entry(args.scenario)              # an unknown name is refused before anything is built
    out = _folder("--out", args.out)
    options, _ = _options(args), _setup(args)          # refused before anything is built
    fmus = _fmus(args, out)
    result = run_scenario(args.scenario, options, _setup(args, fmus), fmus, out, fmt=args.format,
                          plots=not args.no_plots)
    for line in headline(args.scenario, result.metrics["result"]):
        print(line)
    for role, path in result.files.items():
        print(f"{role:<8} {path}")
    return 0


#: The figures `vsensor run` prints first, by scenario (others: every scalar of the result).
HEADLINES = {
    "sine-with-dwell": ("ratio_1000", "ratio_1750", "lateral_displacement", "spin", "max_heading_change"),
    "lane-change": ("hit", "max_violation", "completed", "hits"),
}


def _figure(value: object, unit: str) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, (int, float)):
        if unit == "rad":
            return f"{value:.4g} rad ({math.degrees(value):.1f} deg)"
        return f"{value:.4g}{' ' + unit if unit not in ('', '1') else ''}"
    if isinstance(value, dict):
        return ", ".join(f"{k} {_figure(v, unit)}" for k, v in value.items())
    return str(value)


def headline(scenario: str, result: dict) -> list[str]:
    """The verdict (where the scenario has one), then its headline figures with units."""
    from vsensor.cosim.metrics.views import verdict as scenario_verdict
    verdict = scenario_verdict(result)
    failing = [k for k, v in result.items() if k.endswith("_ok") and v is False]
    failing += ["spin"] if result.get("spin") else []
    why = f" ({', '.join(failing)})" if failing and verdict is False else ""
    lines = [f"{scenario}: " + ("no pass/fail criterion" if verdict is None else
                                "PASSED" if verdict else "FAILED" + why)]
    units = result.get("units", {})
    keys = HEADLINES.get(scenario) or [k for k, v in result.items() if k not in ("units", "passed")
                                       and isinstance(v, (bool, int, float, dict))]
    for key in keys:
        if key in result:
            lines.append(f"  {key:<24} {_figure(result[key], units.get(key, ''))}")
    return lines


def _cmd_export_ssp(args: argparse.Namespace) -> int:
    from vsensor.cosim.scenarios.catalog import entry
    from vsensor.cosim.run_scenario import export_system
    from vsensor.cosim.ssp import save_ssp
    entry(args.scenario)              # an unknown name is refused before anything is built
    target = Path(args.out)
    if target.is_dir():
        raise UsageError(f"--out {target} is a folder, not a .ssp file")
    if target.suffix != ".ssp":
        raise UsageError(f"--out {target}: the file name must end in .ssp")
    with tempfile.TemporaryDirectory(prefix="vsensor-export-") as tmp:   # the .ssp carries everything
        work = Path(tmp)
        options, _ = _options(args), _setup(args)
        fmus = _fmus(args, work)
        system = export_system(args.scenario, options, _setup(args, fmus), fmus, work / "tables")
        print(save_ssp(system, target))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from vsensor.demo import run_demo
    run_demo(_folder("--out", args.out), quick=args.quick)
    return 0


def _scenario_options(p: argparse.ArgumentParser) -> None:
    from vsensor.cosim.scenarios.catalog import CATALOG
    p.add_argument("scenario", metavar="SCENARIO", help="one of: " + ", ".join(CATALOG))
    p.add_argument("--speed", type=float, help="speed in km/h, in (0, 250] (default: the scenario's)")
    p.add_argument("--amplitude", type=float, default=6.5,
                   help="sine with dwell: steering amplitude as a multiple of A (default: %(default)s)")
    p.add_argument("--A", type=float, help="characteristic amplitude A in deg (default: found by "
                   "slowly increasing steer on the same setup)")
    p.add_argument("--direction", type=int, choices=(-1, 1), default=1,
                   help="steer first to the left (1) or to the right (-1); one of %(choices)s (default: %(default)s)")
    p.add_argument("--road-class", default="C", metavar="CLASS",
                   help="ISO 8608 road class for ride, one of A, B, C, D, E, F, G, H (default: %(default)s)")
    p.add_argument("--duration", type=float, help="run length in s, > 0, for straight, circle and ride "
                   "(default: the scenario's)")
    p.add_argument("--seed", type=int, default=0, help="random road seed, >= 0 (default: %(default)s)")
    p.add_argument("--friction", type=float, default=1.0,
                   help="road friction coefficient, in (0, 1.5] (default: %(default)s)")
    p.add_argument("--esp", choices=("on", "off"), default="on",
                   help="the ESP controller acting on the brakes: %(choices)s (default: %(default)s)")
    p.add_argument("--yaw-source", choices=tuple(YAW_SOURCES), default="sensor",
                   help="the ESP's yaw rate: the physical sensor, the virtual sensor, or auto (the sensor "
                        "until its monitor latches limp-home, then the virtual one); one of %(choices)s "
                        "(default: %(default)s)")
    p.add_argument("--skyhook", choices=tuple(SKYHOOK_MODES), default="passive",
                   help="dampers: passive, skyhook on its five accelerometers, or skyhook on external modal "
                        "velocities; one of %(choices)s (default: %(default)s)")
    p.add_argument("--virtual-sensors", choices=("none", "observer", "truth"), default="none",
                   help="what feeds esp.yaw_rate_virtual and the skyhook's external modal velocities: "
                        "nothing, the identified observer FMUs of --observer-fmus on the plant's sensors, "
                        "or the plant's truth (an ideal reference, not a sensor); --yaw-source virtual/auto "
                        "and --skyhook external need one; one of %(choices)s (default: %(default)s)")
    p.add_argument("--observer-fmus", metavar="FOLDER",
                   help="with --virtual-sensors observer: folder with YawRateObserver.fmu and/or "
                        "ModalVelocityObserver.fmu (vsensor package; default: those vsensor build makes "
                        "from the shipped default specs, beside the loop's FMUs)")
    p.add_argument("--step", type=float, default=0.005,
                   help="communication step in s, > 0 (default: %(default)s)")
    p.add_argument("--fault", action="append", metavar="TARGET:TYPE[:START[:DURATION[:MAGNITUDE]]]",
                   help=f"insert a FaultInjector before TARGET (e.g. esp.yaw_rate_sensor); TYPE one of "
                        f"{', '.join(FAULT_TYPES)}; repeatable")
    p.add_argument("--set", action="append", metavar="INSTANCE.VARIABLE=VALUE",
                   help="a start value / parameter of plant, driver, esp or skyhook; repeatable")
    p.add_argument("--fmus", metavar="FOLDER",
                   help="folder with the built FMUs (default: build them into OUT/fmus, reusing those "
                        "whose sources are unchanged)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vsensor", description=__doc__)
    p.add_argument("--version", action="version", version=f"vsensor {__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    b = sub.add_parser("build", help="build the FMUs (FMI 2.0 co-simulation, binary + sources)")
    b.add_argument("--out", required=True, metavar="FOLDER", help="folder the .fmu files are written to")
    b.add_argument("--fmu", action="append", metavar="NAME",
                   help=f"build only this FMU (repeatable; one of {', '.join(BUILD_NAMES)})")
    b.add_argument("--cc", help="C compiler (default: $CC or cc)")
    b.add_argument("--rebuild", action="store_true",
                   help="build even the FMUs whose sources are unchanged since they were built")
    b.set_defaults(func=_cmd_build)
    r = sub.add_parser("run", help="run a scenario in the closed vehicle loop")
    _scenario_options(r)
    r.add_argument("--out", required=True, metavar="FOLDER",
                   help="output folder: results, units.json, metrics.json, the plot (and error.txt on failure)")
    r.add_argument("--format", choices=("parquet", "csv"), default="parquet",
                   help="results table format, one of %(choices)s (default: %(default)s)")
    r.add_argument("--no-plots", action="store_true", help="write no plot")
    r.set_defaults(func=_cmd_run)
    e = sub.add_parser("export-ssp", help="export a scenario's system as an SSP 1.0 archive")
    _scenario_options(e)
    e.add_argument("--out", required=True, metavar="FILE.ssp", help="the .ssp file to write")
    e.set_defaults(func=_cmd_export_ssp)
    d = sub.add_parser("demo", help="the main job on the built-in defaults")
    d.add_argument("--out", default="out", metavar="FOLDER", help="output folder (default: %(default)s)")
    d.add_argument("--quick", action="store_true", help="identify from the short campaign (a subset of the "
                   "experiments) instead of the full one")
    d.set_defaults(func=_cmd_demo)
    from vsensor.identify_cli import add_commands
    add_commands(sub)
    from vsensor.loop_cli import add_commands as add_loop_commands
    add_loop_commands(sub)
    from vsensor.campaign_cli import add_commands as add_campaign
    add_campaign(sub)
    sub.help = "one of: " + ", ".join(sub.choices)
    return p


def main(argv: list[str] | None = None) -> int:
    from vsensor.cosim.master import FMUError
    from vsensor.cosim.run_scenario import RunError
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
