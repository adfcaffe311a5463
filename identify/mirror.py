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
mirrored experiment. The build tolerances of the experiment (wheel radii, payload offset) mirror
with it, so the campaign's variation is kept and not averaged away.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .dataset import Dataset, Experiment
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


def mirror_column(name: str) -> tuple[str, float] | None:
    """(source column, sign) that mirrored column ``name`` is made of, or None when the mirror is not
    defined for it."""
    if name in ODD:
        return name, -1.0
    if name in EVEN:
        return name, 1.0
    stem, _, corner = name.rpartition("_")
    if stem in CORNER_STEMS and corner in SWAP:
        return f"{stem}_{SWAP[corner]}", 1.0
    return None


def mirrored(experiment: Experiment) -> Experiment:
    """``experiment`` driven in the mirror (see the module docstring); its name ends in ``SUFFIX``."""
    df = experiment.data
    cols: dict[str, np.ndarray] = {}
    for name in df.columns:
        m = mirror_column(name)
        if m is not None and m[0] in df.columns:
            cols[name] = df[m[0]].to_numpy(float) * m[1]
    out = pd.DataFrame(cols, index=df.index)
    units = {c: experiment.units[c] for c in out.columns}
    return Experiment(experiment.name + SUFFIX, out, experiment.split, experiment.sample_time, units,
                      {**experiment.scenario, "mirrored": True}, experiment.parameters, experiment.seed,
                      experiment.tags + ("mirrored",))


def with_mirrored_training(dataset: Dataset, kind: SensorKind) -> Dataset:
    """``dataset`` with each training experiment's mirror added to the training split (yaw-rate
    sensors; the modal sensor ties its left and right coefficients instead, see :mod:`.modal`).
    Validation experiments stay as they were measured."""
    if kind.name == MODAL.name:
        return dataset
    extra = tuple(mirrored(e) for e in dataset.split("train"))
    return Dataset(tuple(dataset) + extra)
