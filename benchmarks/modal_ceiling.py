"""What the modal virtual sensor could reach at best: the body's modal velocities fitted to the plant's
own forces, on the modal experiments of the default campaign (``vsensor.identify.ceiling``).

The campaign's modal experiments are run again with the plant's ideal sensors; each body velocity is
fitted by least squares, on the training and validation experiments, to the bank of integrals
``ModalBandDVS`` uses, of the true suspension forces (the ideal strokes and the true damper forces:
what four stroke sensors and four currents could tell at best), then with the tyres' longitudinal
and lateral forces too, then with each experiment's vehicle mass known; and, as a reference, the
true velocities through the skyhook's causal 0.2 Hz high-pass. Printed: the fit [%] of each
output on each held-out test experiment and their means, scored as ``vsensor evaluate`` scores
(both signals high-passed at 0.2 Hz, zero-phase); CSV in --out.

    python benchmarks/modal_ceiling.py [--out runs/modal_ceiling]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import pandas as pd

from vsensor.cosim.build import build_fmu
from vsensor.identify.ceiling import OUTPUTS, mean_fits, modal_ceiling

MODELS = ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/modal_ceiling"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(tmp) / "fmus"
        for name in MODELS:
            build_fmu(name, fmus)
        table = modal_ceiling(fmus)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "modal_ceiling.csv", index=False)
    wide = table.pivot_table(index=["features", "experiment"], columns="output", values="fit", sort=False)
    n_test = table["experiment"].nunique()
    with pd.option_context("display.width", 200, "display.max_columns", None, "display.float_format", "{:.1f}".format):
        print(f"fit [%] per held-out test experiment (nan: the output hardly moves)\n{wide[list(OUTPUTS)]}")
        print(f"\nmean fit [%] on the {n_test} held-out test experiments\n{mean_fits(table)}")
    print(f"written: {args.out}/modal_ceiling.csv")


if __name__ == "__main__":
    main()
