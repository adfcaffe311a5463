"""The closed-loop studies on the identified virtual sensors: `vsensor esp-compare` (the ESP on the
virtual yaw rate against the ESP on the sensor) and `vsensor limp-home` (the fault-injection
campaign)."""

from __future__ import annotations

import argparse
from pathlib import Path


def _observers(folder: str | Path, option: str):  # -> Observers
    from vsensor.cosim.vehicle import Observers
    obs = Observers.from_dir(folder)
    if obs.yaw_rate is None:
        raise ValueError(f"{option} {folder}: no YawRateObserver.fmu there (vsensor package SPEC --out ...)")
    return obs


def _A(args: argparse.Namespace, fmus: Path, out: Path) -> float:
    """A [rad]: --A, or found by slowly increasing steer with the sensor-based ESP."""
    from vsensor.cosim.run_scenario import characteristic_amplitude
    from vsensor.cosim.scenarios.catalog import RunOptions
    from vsensor.cosim.units import DEG
    from vsensor.cosim.vehicle import VehicleSetup
    if args.A is not None:
        if not 0 < args.A < 300:
            raise ValueError(f"--A must be in (0, 300) deg (got {args.A:g})")
        return args.A * DEG
    return characteristic_amplitude(VehicleSetup(), RunOptions(), fmus, out / "work" / "sis")


def _prepare(args: argparse.Namespace) -> tuple[Path, Path]:
    from vsensor.cli import _fmus, _folder
    out = _folder("--out", args.out)
    out.mkdir(parents=True, exist_ok=True)
    return out, _fmus(args, out)


def _print(files: dict[str, Path]) -> None:
    for role, path in files.items():
        print(f"{role:<24} {path}")


def _no_ay_default(fmus: Path) -> Path:
    """A folder with the YawRateObserver of the shipped no-ay spec, packaged beside the loop's FMUs
    (reused while the spec and the observer engine are unchanged)."""
    from vsensor.cosim.observer_fmu import package_or_reuse
    from vsensor.identify import default_specs
    folder = fmus / "no_ay"
    package_or_reuse(default_specs.path("yaw-rate-no-ay"), folder / "YawRateObserver.fmu")
    return folder


def _cmd_esp_compare(args: argparse.Namespace) -> int:
    from vsensor.cli import UsageError
    from vsensor.cosim.virtual_esp import read_table, run_comparison, sine_with_dwell_agreement
    if not 0.0 < args.friction <= 1.5:
        raise UsageError(f"--friction must be in (0, 1.5] (got {args.friction:g})")
    out, fmus = _prepare(args)
    obs = _observers(args.observer_fmus or fmus, "--observer-fmus")
    files = run_comparison(out, fmus, obs, _A(args, fmus, out), friction=args.friction)
    agree = sine_with_dwell_agreement(read_table(files["swd"]))
    print(f"sine with dwell: sensor passes {int(agree['passed_sensor'].sum())}/{len(agree)}, virtual "
          f"{int(agree['passed_virtual'].sum())}/{len(agree)}; largest ratio difference "
          f"{agree[['d_ratio_1000_points', 'd_ratio_1750_points']].abs().to_numpy().max():.2f} points; "
          f"peak ratio {agree['peak_ratio'].min():.3f} to {agree['peak_ratio'].max():.3f}; "
          f"{int(agree['agrees'].sum())}/{len(agree)} within the bounds")
    _print(files)
    return 0


def _cmd_limp_home(args: argparse.Namespace) -> int:
    from vsensor.cli import UsageError
    from vsensor.cosim.limp_home import Campaign, limp_home, quick_campaign
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be >= 1 (got {args.workers})")
    if args.workers is not None and args.scheduler:
        raise UsageError("--workers (a new local cluster) and --scheduler (an existing one) exclude each other")
    out, fmus = _prepare(args)
    observers = {"ay": _observers(args.observer_fmus or fmus, "--observer-fmus"),
                 "no-ay": _observers(args.observer_fmus_no_ay or _no_ay_default(fmus), "--observer-fmus-no-ay")}
    A = _A(args, fmus, out)
    _print(limp_home(out, fmus, observers, A, quick_campaign(A) if args.quick else Campaign(),
                     workers=args.workers, scheduler=args.scheduler))
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--out", required=True, metavar="FOLDER", help="folder for the tables (CSV) and plots")
    common.add_argument("--observer-fmus", metavar="FOLDER",
                        help="folder with YawRateObserver.fmu (with its ay input; vsensor package; default: "
                        "the one vsensor build makes from the shipped default spec, beside the loop's FMUs)")
    common.add_argument("--A", type=float, help="characteristic amplitude A in deg (default: found by slowly "
                        "increasing steer)")
    common.add_argument("--fmus", metavar="FOLDER", help="folder with the loop's FMUs (default: built into "
                        "OUT/fmus, reusing those whose sources are unchanged)")
    e = sub.add_parser("esp-compare", parents=[common], help="the ESP on the virtual yaw rate against the ESP on "
                       "the sensor: the sine-with-dwell series, step and reversal steer, lane change, split-mu")
    e.add_argument("--friction", type=float, default=1.0, help="road friction of the sine-with-dwell series "
                   "(default 1; the other manoeuvres keep their own)")
    e.set_defaults(func=_cmd_esp_compare)
    h = sub.add_parser("limp-home", parents=[common], help="the limp-home campaign: yaw-rate sensor faults "
                       "before and during the manoeuvres, the ESP in auto mode; false alarms on fault-free driving")
    h.add_argument("--observer-fmus-no-ay", metavar="FOLDER",
                   help="folder with the YawRateObserver.fmu identified without ay (ay failed too; default: "
                   "the shipped no-ay spec, packaged into FMUS/no_ay/)")
    h.add_argument("--quick", action="store_true", help="mu 1 only, straight and sine with dwell, a short "
                   "fault-free set")
    h.add_argument("--workers", type=int, metavar="N", help="run the campaign on Dask distributed, on a "
                   "LocalCluster of N worker processes (default: every run here, one after another)")
    h.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run the campaign on an existing Dask "
                   "distributed cluster (its workers get the FMUs; no shared folder needed)")
    h.set_defaults(func=_cmd_limp_home)
