"""The skyhook on the five accelerometers against the passive sweep, on the whole ride grid.

Cases: ISO 8608 classes B and C at 60, 80 and 100 km/h (correlated left/right tracks), a
symmetric 40 mm bump and a one-sided 40 mm pothole at 60 km/h. Settings: six constant passive
currents from 0.3 to 1.6 A, the skyhook with the tuned defaults of SkyhookController.xml, and the
same with every gain at zero. Printed per case: each run's figures (a_w ISO 2631 Wk, RMS heave
velocity, roll and pitch rate from the plant's truth, RMS dynamic tyre load), then the ratios of
each setting to the sweep (motion to the best passive value of each quantity, a_w and tyre load to
the softest setting) and whether the targets hold (motion <= 1, a_w <= 1.03, tyre load <= 1.05).
Written to --out: ride_study.csv (the figures), ride_targets.csv (the ratios), ride_tradeoff.png.

With --observer-fmus FOLDER (holding ModalVelocityObserver.fmu, from vsensor package), also the
same skyhook on the modal virtual sensor (mode external, the observer on the four strokes and the
four currents), a rough class C road in a steady 3 m/s2 turn at 80 km/h as a further case, each
figure of the virtual skyhook against the accelerometer skyhook (ride_virtual_agreement.csv: within
5 %?), and the modal velocities true / accelerometer-based / virtual (ride_modal_velocities.png);
in mode external the skyhook runs with its calibration (cosim.vehicle.EXTERNAL_SKYHOOK), over which
--set-virtual sets parameters of that setting alone. --seed N drives the road cases and the turn on
other road profiles than the ones the controllers were tuned on.

    python benchmarks/ride_study.py [--out runs/ride_study] [--duration 15] [--set c_heave=20000 ...]
                                    [--observer-fmus FOLDER] [--set-virtual NAME=VALUE ...] [--seed N]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import pandas as pd

from vsensor.cosim import ride_study as rs
from vsensor.cosim.build import build_fmu
from vsensor.cosim.vehicle import Observers, SkyhookMode

MODELS = ("VehiclePlant", "Driver", "EspController", "SkyhookController")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/ride_study"))
    parser.add_argument("--duration", type=float, default=15.0, help="length of each road run [s]")
    parser.add_argument("--seed", type=int, help="road seed of the ISO 8608 cases and the rough turn (default: "
                        "those the controllers were tuned on, 3 and 5): other seeds are roads they were not "
                        "tuned on")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a SkyhookController parameter of the tuned setting (repeatable)")
    parser.add_argument("--set-virtual", action="append", default=[], metavar="NAME=VALUE",
                        help="a SkyhookController parameter of the skyhook on the modal virtual sensor only "
                        "(repeatable; over the calibration of mode external, cosim.vehicle.EXTERNAL_SKYHOOK)")
    parser.add_argument("--observer-fmus", type=Path, help="folder with ModalVelocityObserver.fmu: add the "
                        "skyhook on the modal virtual sensor")
    args = parser.parse_args()

    def parse(items: list[str], flag: str) -> dict[str, float | bool]:
        out: dict[str, float | bool] = {}
        for item in items:
            name, sep, value = item.partition("=")
            if not sep:
                parser.error(f"{flag} {item!r}: expected NAME=VALUE")
            if value.lower() in ("true", "false"):       # a Boolean parameter (external_highpass)
                out[name] = value.lower() == "true"
                continue
            try:
                out[name] = float(value)
            except ValueError:
                parser.error(f"{flag} {item!r}: VALUE must be a number, true or false")
        return out
    params = parse(args.set, "--set")
    virtual = {**params, **parse(args.set_virtual, "--set-virtual")}
    settings = [rs.Setting("skyhook", skyhook=params),
                rs.Setting("zero gains", skyhook={**params, "c_heave": 0.0, "c_roll": 0.0, "c_pitch": 0.0})]
    road_seed = {} if args.seed is None else {"seed": args.seed}
    cases = rs.standard_cases(args.duration, **road_seed)
    observers = None
    if args.observer_fmus:
        observers = Observers.from_dir(args.observer_fmus)
        settings.append(rs.Setting("virtual skyhook", SkyhookMode.EXTERNAL, virtual, Observers(modal=observers.modal)))
        cases.append(rs.rough_turn_case(duration=args.duration, **road_seed))
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(tmp) / "fmus"
        for name in MODELS:
            build_fmu(name, fmus)
        df = rs.study_grid(cases, fmus, Path(tmp) / "work", settings)
        if observers is not None:
            shown = [c for c in cases if c.name.startswith(("B 80", "C 100"))] + [cases[-1]]
            velocities = {c.name: rs.modal_velocities(c, fmus, Path(tmp) / "modal" / str(k),
                                                      Observers(modal=observers.modal), params)
                          for k, c in enumerate(shown)}
    checks = pd.concat([rs.targets(df, s.name).assign(setting=s.name) for s in settings], ignore_index=True)
    args.out.mkdir(parents=True, exist_ok=True)
    df.to_csv(args.out / "ride_study.csv", index=False)
    checks.to_csv(args.out / "ride_targets.csv", index=False)
    rs.tradeoff_plot(df, args.out / "ride_tradeoff.png",
                     title="Comfort against body motion: passive sweep and the modal skyhook (accelerometers)")
    units = df.attrs["units"]
    shown = df.rename(columns={c: f"{c} [{u}]" for c, u in units.items() if u})
    with pd.option_context("display.width", 220, "display.float_format", "{:.4g}".format):
        for case, part in shown.groupby("case", sort=False):
            print(f"\n== {case}\n{part.drop(columns='case').to_string(index=False)}")
        print(f"\n== ratios to the passive sweep\n{checks.to_string(index=False)}")
    for s in settings:
        mine = checks[checks["setting"] == s.name]
        print(f"{s.name}: targets met on {int(mine['passed'].sum())} of {len(mine)} cases")
    print(f"written: {args.out}/ride_study.csv, ride_targets.csv, ride_tradeoff.png")
    if observers is not None:
        agree = rs.agreement(df, "virtual skyhook", "skyhook")
        agree.to_csv(args.out / "ride_virtual_agreement.csv", index=False)
        rs.modal_velocity_plot(velocities, args.out / "ride_modal_velocities.png",
                               "Modal velocities: true, from the five accelerometers, from the modal virtual sensor "
                               "(skyhook on the accelerometers)")
        with pd.option_context("display.width", 220, "display.float_format", "{:.4g}".format):
            print(f"\n== virtual skyhook over the accelerometer skyhook\n{agree.to_string(index=False)}")
        print(f"virtual skyhook within 5 % of the accelerometer skyhook on {int(agree['within'].sum())} of "
              f"{len(agree)} cases; written: ride_virtual_agreement.csv, ride_modal_velocities.png")


if __name__ == "__main__":
    main()
