"""What the modal virtual sensor could reach at best: the body's modal velocities from the plant's own
forces, on the modal experiments of the default campaign.

Every modal experiment of the default design (``vsensor collect``'s, the same train / validation /
test split) is run again with the plant's ideal sensors (no noise, bias or quantisation) and its
true suspension and tyre forces recorded. Each body velocity (heave, roll, pitch) is then fitted by
least squares, on the training and validation experiments, to each per-corner force term and its
leaky integrals of time constants ``TAUS`` (the bank ``ModalBandDVS`` uses: a linear map of it is
a sum of first-order filters of the forces), for two sets of terms:

- ``suspension``: the true stroke and the true damper force of each corner, so every spring,
  anti-roll-bar and damper force (everything four ideal stroke sensors and the four valve currents
  could tell: the upper bound of the virtual sensor's inputs);
- ``suspension + tyre forces``: also each tyre's longitudinal and lateral force, which act on the
  body through the suspension's geometry (anti-dive / anti-squat and roll-centre jacking, the roll
  moment of the lateral forces about the roll axis) and which no stroke or current measures.

Each experiment is weighted by the inverse energy of its target (the bumps count as much as the
long roads) and an output that hardly moves in an experiment is left out of it, as ``ModalBandDVS``
fits. Printed: the mean fit [%] of each output on the held-out
test experiments, scored as ``vsensor evaluate`` scores modal fits (both signals high-passed at
0.2 Hz, zero-phase), per feature set, and per test experiment (CSV in --out).

    python benchmarks/modal_ceiling.py [--out runs/modal_ceiling]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import signal
from tqdm import tqdm

from vsensor.cosim.build import build_fmu
from vsensor.cosim.master import simulate
from vsensor.cosim.vehicle import PLANT, vehicle_system
from vsensor.identify import collect
from vsensor.identify.design import ExperimentSpec, default_design
from vsensor.identify.modal import QUIET, TAUS
from vsensor.identify.scores import highpass, score

MODELS = ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector")
CORNERS = ("fl", "fr", "rl", "rr")
OUTPUTS = ("heave_velocity", "roll_rate", "pitch_rate")
SETTLE = 0.5
"""Seconds at the start of each experiment left out of the fit (the integrals start at rest)."""
TYRES = ("stroke", "damper_force", "longitudinal_force", "lateral_force")
SETS = {   # label: (terms, whether each experiment's vehicle mass is known)
    "suspension": (("stroke", "damper_force"), False),
    "suspension + tyre forces": (TYRES, False),
    "suspension + tyre forces, mass known": (TYRES, True),
}


def run(spec: ExperimentSpec, fmus: Path, work: Path, defaults: dict[str, float]) -> tuple[pd.DataFrame, float]:
    """One experiment of the design with the plant's ideal sensors: every plant output per sample, and
    the sample time."""
    scenario = spec.scenario()
    setup = collect.experiment_setup(spec, defaults, fmus, scenario.metadata)
    setup = dataclasses.replace(setup, plant={**setup.plant, "ideal_sensors": True})
    df = simulate(vehicle_system(scenario, fmus, work / spec.name, setup), progress=False)
    plant = df[[c for c in df.columns if c.startswith(f"{PLANT}.")]]
    return plant.rename(columns=lambda c: c[len(PLANT) + 1:]), setup.step_size


def columns(df: pd.DataFrame, terms: tuple[str, ...], h: float) -> np.ndarray:
    """Each corner's ``terms`` and their leaky integrals, high-passed as the fit is scored."""
    cols = []
    for c in CORNERS:
        for t in terms:
            v = df[f"{t}_{c}"].to_numpy(float)
            cols += [v] + [signal.lfilter([h], [1.0, -float(np.exp(-h / tau))], v) for tau in TAUS]
    x = np.column_stack(cols)
    return highpass(x.T, h).T


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/modal_ceiling"))
    args = parser.parse_args()
    design = [e for e in default_design() if "modal" in e.sensors]
    runs: dict[str, pd.DataFrame] = {}
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(tmp) / "fmus"
        for name in MODELS:
            build_fmu(name, fmus)
        defaults = collect.plant_defaults(fmus)
        for spec in tqdm(design, desc="modal experiments, ideal sensors", unit="exp"):
            runs[spec.name], h = run(spec, fmus, Path(tmp) / "work", defaults)
    fitted = [e for e in design if e.split in ("train", "validation")]
    test = [e for e in design if e.split == "test"]
    k0 = int(round(SETTLE / h))
    rows = []
    mass = {e.name: e.variant.plant_parameters(defaults).get("mass", defaults["mass"]) / defaults["mass"]
            for e in design}
    for label, (terms, known) in SETS.items():
        x = {e.name: columns(runs[e.name], terms, h) for e in design}
        # with the mass known, the fit is of the momentum (m / m0) z, the estimate divided by m / m0
        gain = {e.name: mass[e.name] if known else 1.0 for e in design}
        for out in OUTPUTS:
            z = {e.name: highpass(runs[e.name][out].to_numpy(float), h) * gain[e.name] for e in design}
            # ModalBandDVS's weights: each experiment by the inverse of its target's energy (rows by
            # 1 / (RMS sqrt(n))), an output that hardly moves in it (below QUIET times the median RMS) left out
            rms = {e.name: float(np.sqrt(np.mean(z[e.name][k0:] ** 2))) for e in fitted}
            floor = QUIET * float(np.median(list(rms.values())))
            A, b = [], []
            for e in fitted:
                if rms[e.name] < floor or rms[e.name] == 0.0:
                    continue
                w = 1.0 / (rms[e.name] * np.sqrt(len(z[e.name]) - k0))
                A.append(x[e.name][k0:] * w)
                b.append(z[e.name][k0:] * w)
            A_all = np.vstack(A)
            scale = A_all.std(axis=0)
            scale[scale == 0] = 1.0     # columns of very different units: least squares on standardised ones
            coef, *_ = np.linalg.lstsq(A_all / scale, np.concatenate(b), rcond=None)
            coef /= scale
            for e in test:
                est = x[e.name] @ coef / gain[e.name]
                s = score(est, runs[e.name][out].to_numpy(float), h, modal=True)
                rows.append({"features": label, "output": out, "experiment": e.name, "fit": s.fit})
    table = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "modal_ceiling.csv", index=False)
    wide = table.pivot_table(index=["features", "experiment"], columns="output", values="fit", sort=False)
    mean = table.groupby(["features", "output"], sort=False)["fit"].mean().unstack()[list(OUTPUTS)]
    with pd.option_context("display.width", 200, "display.max_columns", None, "display.float_format", "{:.1f}".format):
        print(f"fit [%] per held-out test experiment (nan: the output hardly moves)\n{wide[list(OUTPUTS)]}")
        print(f"\nmean fit [%] on the {len(test)} held-out test experiments, fitted on {len(fitted)}\n{mean}")
    print(f"written: {args.out}/modal_ceiling.csv")


if __name__ == "__main__":
    main()
