"""What the modal virtual sensor could reach at best: the body's modal velocities from the plant's
own forces, on the modal experiments of an identification design.

Every modal experiment of the design (``vsensor collect``'s by default, the same train / validation /
test split) is run again with the plant's ideal sensors (no noise, bias or quantisation) and its true
suspension and tyre forces recorded. Each body velocity (heave, roll, pitch) is then fitted by least
squares, on the training and validation experiments, to each per-corner force term and its leaky
integrals of time constants :data:`.modal.TAUS` (the bank ``ModalBandDVS`` uses: a linear map of it is
a sum of first-order filters of the forces), for each set of terms of :data:`SETS`:

- ``suspension``: the true stroke and the true damper force of each corner, so every spring,
  anti-roll-bar and damper force (everything four ideal stroke sensors and the four valve currents
  could tell: the upper bound of the virtual sensor's inputs);
- ``suspension + tyre forces``: also each tyre's longitudinal and lateral force, which act on the
  body through the suspension's geometry (anti-dive / anti-squat and roll-centre jacking, the roll
  moment of the lateral forces about the roll axis) and which no stroke or current measures;
- ``suspension + tyre forces, mass known``: the same fitted to the momentum (m / m0) z and divided by
  each experiment's m / m0 (the payload known).

Each experiment is weighted by the inverse energy of its target (the bumps count as much as the long
roads) and an output that hardly moves in an experiment is left out of it, as ``ModalBandDVS`` fits.
The fits on the held-out test experiments are scored as ``vsensor evaluate`` scores modal fits (both
signals high-passed at 0.2 Hz, zero-phase).

Beside them, as a reference and no estimate (:data:`REFERENCE`): the true velocities themselves
through the SkyhookController's causal first-order 0.2 Hz high-pass, the band of its own
accelerometer estimate, scored the same way. The zero-phase score counts that filter's phase lead
as an error, so an estimate delivered in that band cannot be expected to score above it.
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import signal
from tqdm import tqdm

from vsensor.cosim.master import simulate
from vsensor.cosim.vehicle import PLANT, vehicle_system

from . import collect
from .design import ExperimentSpec, default_design
from .modal import CORNERS, QUIET, TAUS
from .output_filter import SKYHOOK_CUTOFF, OutputFilter
from .scores import highpass, score

OUTPUTS = ("heave_velocity", "roll_rate", "pitch_rate")
SETTLE = 0.5
"""Seconds at the start of each experiment left out of the fit (the integrals start at rest)."""
TYRES = ("stroke", "damper_force", "longitudinal_force", "lateral_force")
REFERENCE = "reference: the truth through the skyhook's causal 0.2 Hz high-pass"
"""The label of the reference row (the true velocities in the band of the skyhook's own estimate)."""
SETS: dict[str, tuple[tuple[str, ...], bool]] = {   # label: (terms, whether each experiment's mass is known)
    "suspension": (("stroke", "damper_force"), False),
    "suspension + tyre forces": (TYRES, False),
    "suspension + tyre forces, mass known": (TYRES, True),
}


def ideal_run(spec: ExperimentSpec, fmus: Path, work: Path, defaults: dict[str, float]) -> tuple[pd.DataFrame, float]:
    """One experiment of the design with the plant's ideal sensors: every plant output per sample, and
    the sample time."""
    scenario = spec.scenario()
    setup = collect.experiment_setup(spec, defaults, fmus, scenario.metadata)
    setup = dataclasses.replace(setup, plant={**setup.plant, "ideal_sensors": True})
    df = simulate(vehicle_system(scenario, fmus, work / spec.name, setup), progress=False)
    plant = df[[c for c in df.columns if c.startswith(f"{PLANT}.")]]
    return plant.rename(columns=lambda c: c[len(PLANT) + 1:]), setup.step_size


def columns(df: pd.DataFrame, terms: Sequence[str], h: float) -> np.ndarray:
    """Each corner's ``terms`` and their leaky integrals, high-passed as the fit is scored."""
    cols = []
    for c in CORNERS:
        for t in terms:
            v = df[f"{t}_{c}"].to_numpy(float)
            cols += [v] + [signal.lfilter([h], [1.0, -float(np.exp(-h / tau))], v) for tau in TAUS]
    return highpass(np.column_stack(cols).T, h).T


def modal_ceiling(fmu_dir: str | Path, design: Sequence[ExperimentSpec] | None = None,
                  progress: bool = True) -> pd.DataFrame:
    """The fit [%] of each output on each held-out test experiment, per set of terms (:data:`SETS`)
    and for the reference (:data:`REFERENCE`): columns ``features``, ``output``, ``experiment``, ``fit``; the design's modal experiments
    (the default design's when None), run with the FMUs in ``fmu_dir``."""
    fmus = Path(fmu_dir)
    modal = [e for e in (default_design() if design is None else design) if "modal" in e.sensors]
    fitted = [e for e in modal if e.split in ("train", "validation")]
    test = [e for e in modal if e.split == "test"]
    if not fitted or not test:
        raise ValueError("modal ceiling: the design needs modal training or validation experiments and test ones")
    defaults = collect.plant_defaults(fmus)
    runs: dict[str, pd.DataFrame] = {}
    h = 0.0
    with tempfile.TemporaryDirectory(prefix="vsensor-ceiling-") as tmp:
        for spec in tqdm(modal, desc="modal ceiling, ideal sensors", unit="exp", disable=not progress):
            runs[spec.name], h = ideal_run(spec, fmus, Path(tmp), defaults)
    k0 = int(round(SETTLE / h))
    mass = {e.name: e.variant.plant_parameters(defaults).get("mass", defaults["mass"]) / defaults["mass"]
            for e in modal}
    rows = []
    banks: dict[tuple[str, ...], dict[str, np.ndarray]] = {}    # sets that share their terms share their columns
    for label, (terms, known) in SETS.items():
        if terms not in banks:
            banks[terms] = {e.name: columns(runs[e.name], terms, h) for e in modal}
        x = banks[terms]
        gain = {e.name: mass[e.name] if known else 1.0 for e in modal}
        for out in OUTPUTS:
            z = {e.name: highpass(runs[e.name][out].to_numpy(float), h) * gain[e.name] for e in modal}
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
            coef = np.linalg.lstsq(A_all / scale, np.concatenate(b), rcond=None)[0] / scale
            for e in test:
                est = x[e.name] @ coef / gain[e.name]
                fit = score(est, runs[e.name][out].to_numpy(float), h, modal=True).fit
                rows.append({"features": label, "output": out, "experiment": e.name, "fit": fit})
    band = OutputFilter(cutoff=SKYHOOK_CUTOFF)
    for e in test:
        for out in OUTPUTS:
            z = runs[e.name][out].to_numpy(float)
            fit = score(band.apply(z, h), z, h, modal=True).fit
            rows.append({"features": REFERENCE, "output": out, "experiment": e.name, "fit": fit})
    table = pd.DataFrame(rows)
    table.attrs["units"] = {"fit": "%"}
    return table


def mean_fits(table: pd.DataFrame) -> pd.DataFrame:
    """The mean fit [%] over the test experiments: one row per set of terms and the reference row
    (:data:`REFERENCE`), one column per output."""
    return table.groupby(["features", "output"], sort=False)["fit"].mean().unstack()[list(OUTPUTS)]
