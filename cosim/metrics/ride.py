"""Ride metrics from a log: RMS roll and pitch rates, dynamic tyre load, ISO 2631 a_w of body accelerations.

Log columns (INTERFACES.md names): ``time`` [s], ``roll_rate``, ``pitch_rate`` [rad/s],
``normal_force_fl|fr|rl|rr`` [N], ``body_accel_fl|fr|rl`` [m/s^2]. Every metric skips the first
``settle`` seconds (the road fade-in and start transients).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np
import pandas as pd

from ._signals import Signals, rms, signals
from .iso2631 import weighted_rms

CORNERS = ("fl", "fr", "rl", "rr")
BODY_ACCELS = ("body_accel_fl", "body_accel_fr", "body_accel_rl")


def _after(log: pd.DataFrame, columns: Sequence[str], settle: float) -> tuple[Signals, np.ndarray]:
    """The columns on a uniform grid and the mask of samples from ``settle`` [s] on."""
    sig = signals(log, columns)
    keep = sig.time >= sig.time[0] + settle
    if keep.sum() < 3:
        raise ValueError(f"settle: {settle} s leaves fewer than 3 samples")
    return sig, keep


def rms_rates(log: pd.DataFrame, settle: float = 0.0,
              columns: Sequence[str] = ("roll_rate", "pitch_rate")) -> dict[str, float]:
    """RMS [rad/s] of each rate column (roll and pitch rate by default) after ``settle`` [s]."""
    sig, keep = _after(log, columns, settle)
    return {c: rms(sig[c][keep]) for c in columns}


@dataclass(frozen=True)
class TyreLoad:
    """Dynamic tyre load: RMS of the normal force about its static value, per corner and mean.

    Attributes:
        static: static (or mean) normal force per corner [N].
        dynamic: RMS deviation from ``static`` per corner [N].
        relative: dynamic / static per corner [-].
        mean_dynamic: mean of ``dynamic`` over the corners [N].
    """

    static: dict[str, float]
    dynamic: dict[str, float]
    relative: dict[str, float]
    mean_dynamic: float

    UNITS: ClassVar[Mapping[str, str]] = MappingProxyType(
        {"static": "N", "dynamic": "N", "relative": "1", "mean_dynamic": "N"}
    )


def dynamic_tyre_load(log: pd.DataFrame, static: Mapping[str, float] | None = None,
                      settle: float = 0.0) -> TyreLoad:
    """Dynamic tyre load of ``normal_force_<corner>`` [N]; ``static`` per corner, else each signal's mean."""
    columns = [f"normal_force_{c}" for c in CORNERS]
    sig, keep = _after(log, columns, settle)
    forces = {c: sig[f"normal_force_{c}"][keep] for c in CORNERS}
    base = {c: float(static[c]) if static is not None else float(np.mean(f)) for c, f in forces.items()}
    dynamic = {c: rms(f - base[c]) for c, f in forces.items()}
    return TyreLoad(base, dynamic, {c: dynamic[c] / base[c] for c in CORNERS}, float(np.mean(list(dynamic.values()))))


def comfort(log: pd.DataFrame, columns: Sequence[str] = BODY_ACCELS, settle: float = 0.0) -> dict[str, float]:
    """ISO 2631-1 a_w [m/s^2] (Wk-weighted RMS) of each vertical acceleration column after ``settle`` [s].

    The whole record is filtered (so the filter has settled) and the RMS taken after ``settle``.
    """
    sig = signals(log, columns)
    return {c: weighted_rms(sig[c], sig.fs, settle=settle) for c in columns}


@dataclass(frozen=True)
class RideSummary:
    """Ride metrics of one run: a_w per body accelerometer [m/s^2], RMS roll/pitch rates [rad/s], tyre load."""

    a_w: dict[str, float]
    rates: dict[str, float]
    tyre_load: TyreLoad


def ride_summary(log: pd.DataFrame, settle: float = 1.0, static: Mapping[str, float] | None = None) -> RideSummary:
    """All ride metrics of a log with the INTERFACES.md column names (see the module docstring)."""
    return RideSummary(comfort(log, settle=settle), rms_rates(log, settle=settle),
                       dynamic_tyre_load(log, static, settle=settle))
