"""The skyhook on the five accelerometers against the passive sweep, on the whole ride grid.

Cases: ISO 8608 classes B and C at 60, 80 and 100 km/h (correlated left/right tracks), a
symmetric 40 mm bump and a one-sided 40 mm pothole at 60 km/h. Settings: six constant passive
currents from 0.3 to 1.6 A, the skyhook with the tuned defaults of SkyhookController.xml, and the
same with every gain at zero. Printed per case: each run's figures (a_w ISO 2631 Wk, RMS heave
velocity, roll and pitch rate from the plant's truth, RMS dynamic tyre load), then the ratios of
each setting to the sweep (motion to the best passive value of each quantity, a_w and tyre load to
the softest setting) and whether the targets hold (motion <= 1, a_w <= 1.03, tyre load <= 1.05).
Written to --out: ride_study.csv (the figures), ride_targets.csv (the ratios), ride_tradeoff.png.

    python benchmarks/ride_study.py [--out runs/ride_study] [--duration 15] [--set c_heave=20000 ...]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import pandas as pd

from vsensor.cosim import ride_study as rs
from vsensor.cosim.build import build_fmu

MODELS = ("VehiclePlant", "Driver", "EspController", "SkyhookController")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/ride_study"))
    parser.add_argument("--duration", type=float, default=15.0, help="length of each road run [s]")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a SkyhookController parameter of the tuned setting (repeatable)")
    args = parser.parse_args()
    params = {}
    for item in args.set:
        name, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--set {item!r}: expected NAME=VALUE")
        params[name] = float(value)
    settings = [rs.Setting("skyhook", skyhook=params),
                rs.Setting("zero gains", skyhook={**params, "c_heave": 0.0, "c_roll": 0.0, "c_pitch": 0.0})]
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(tmp) / "fmus"
        for name in MODELS:
            build_fmu(name, fmus)
        df = rs.study_grid(rs.standard_cases(args.duration), fmus, Path(tmp) / "work", settings)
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


if __name__ == "__main__":
    main()
