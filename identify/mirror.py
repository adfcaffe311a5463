"""The car's left-right symmetry as training data: each training experiment of a yaw-rate sensor
driven again in the mirror (every left turn a right turn), so that the fitted observer reads a
right turn as it reads the mirrored left one.

A car is left-right symmetric up to its build tolerances: mirrored, a left turn at the limit is a
right turn at the limit. An observer fitted on a finite campaign need not be: each of its
experiments turns one way first, and the coefficients that read the wheel speeds of the left and
the right side are fitted apart, so near the limit (where few experiments go) it can read a turn
to one side well and the mirrored one badly. Mirroring a training experiment negates the signals
that are odd under the mirror (steering, lateral acceleration, yaw rate, sideslip, roll) and swaps
the left and right wheels' signals (wheel speeds and the other per-corner columns); the rest
(speeds, longitudinal and vertical motion) is even and stays. A column the mirror is not defined
for (the three body accelerometers fl, fr, rl have no rear-right partner) is left out of the
mirrored experiment. The experiment's per-wheel parameters (the wheel radii of its build
tolerances) swap sides with it, so the campaign's variation is kept and not averaged away.

A sensor's own offset is not part of the car's symmetry: an odd signal is mirrored about its
``centres`` value (x' = 2 c - x), so that the mirrored experiment carries the same offset as the
measured one. ``identify`` centres the lateral accelerometer on its reading at rest
(:func:`standstill_means`), where it reads 0 on a level road, so its bias stays a bias instead of
flipping sign; the steering wheel has no such reading (at rest it is where the driver left it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from .dataset import Dataset, Experiment, standstill_mask
from .signals import MODAL, SensorKind

SUFFIX = "~mirrored"
"""Appended to a mirrored experiment's name."""
#: columns odd under the left-right mirror: negated
ODD = frozenset({
    "steering_wheel_angle_sensor", "ay_sensor", "ay_front_sensor", "ay_rear_sensor", "yaw_rate_sensor",
    "sideslip_sensor", "vy", "yaw_rate", "sideslip", "ay", "roll", "roll_rate", "road_wheel_angle",
    "roll_rate_reference"})
#: columns even under it: kept
EVEN = frozenset({"time", "vx", "ax", "pitch", "pitch_rate", "heave", "heave_velocity", "esp_active", "abs_active",
                  "heave_velocity_reference", "pitch_rate_reference"})
#: per-corner column stems whose left and right columns swap
CORNER_STEMS = ("wheel_speed", "wheel_angular_velocity", "normal_force", "slip_ratio", "stroke", "damper_current",
                "suspension_stroke")
SWAP = {"fl": "fr", "fr": "fl", "rl": "rr", "rr": "rl"}
#: columns the mirror is not defined for, left out of a mirrored experiment: the body accelerometers
#: (three of four corners: rl has no rear-right partner, and fl, fr alone do not make the body's
#: motion) and the two front wheel accelerometers that go with them (no yaw-rate sensor reads them)
LEFT_OUT = frozenset({"body_accel_fl", "body_accel_fr", "body_accel_rl", "wheel_accel_fl", "wheel_accel_fr"})


def mirror_column(name: str) -> tuple[str, float] | None:
    """(source column, sign) that mirrored column ``name`` is made of, or None when the mirror is not
    defined for it."""
    if name in ODD:
        return name, -1.0
    if name in EVEN:
        return name, 1.0
    if name in LEFT_OUT:
        return None
    other = _other_side(name)
    if name.rpartition("_")[0] in CORNER_STEMS and other != name:
        return other, 1.0
    return None


def _other_side(name: str) -> str:
    """A per-corner name on the other side (``rolling_radius_fl`` -> ``rolling_radius_fr``); any other
    name as it is."""
    stem, _, corner = name.rpartition("_")
    return f"{stem}_{SWAP[corner]}" if stem and corner in SWAP else name


def mirrored(experiment: Experiment, centres: Mapping[str, float] | None = None) -> Experiment:
    """``experiment`` driven in the mirror (see the module docstring), odd columns about their
    ``centres`` (default 0); its name ends in ``SUFFIX``."""
    df = experiment.data
    centres = centres or {}
    cols: dict[str, np.ndarray] = {}
    for name in df.columns:
        m = mirror_column(name)
        if m is not None and m[0] in df.columns:
            x = df[m[0]].to_numpy(float)
            cols[name] = 2.0 * centres.get(name, 0.0) - x if m[1] < 0 else x
    out = pd.DataFrame(cols, index=df.index)
    units = {c: experiment.units[c] for c in out.columns}
    parameters = {_other_side(k): v for k, v in experiment.parameters.items()}
    return Experiment(experiment.name + SUFFIX, out, experiment.split, experiment.sample_time, units,
                      {**experiment.scenario, "mirrored": True}, parameters, experiment.seed,
                      experiment.tags + ("mirrored",))


def standstill_means(dataset: Dataset, columns: Sequence[str], standstill: float) -> dict[str, float]:
    """The mean of each of ``columns`` over the training samples where the car stands still (every
    wheel speed below ``standstill`` [rad/s]): a sensor's offset; 0 where no sample stands still."""
    sums = dict.fromkeys(columns, 0.0)
    counts = dict.fromkeys(columns, 0)
    for e in dataset.split("train"):
        still = standstill_mask(e, standstill)
        if still is None:
            continue
        for c in columns:
            if c in e.data.columns and still.any():
                sums[c] += float(e.data[c].to_numpy(float)[still].sum())
                counts[c] += int(still.sum())
    return {c: sums[c] / counts[c] if counts[c] else 0.0 for c in columns}


def with_mirrored_training(dataset: Dataset, kind: SensorKind, centres: Mapping[str, float] | None = None) -> Dataset:
    """``dataset`` with each training experiment's mirror (odd columns about ``centres``) added to the
    training split (yaw-rate sensors; the modal sensor ties its left and right coefficients instead,
    see :mod:`.modal`). Validation experiments stay as they were measured."""
    if kind.name == MODAL.name:
        return dataset
    extra = tuple(mirrored(e, centres) for e in dataset.split("train"))
    return Dataset(tuple(dataset) + extra)
