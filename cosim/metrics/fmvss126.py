"""FMVSS 126 / UN R140: the characteristic steering amplitude A and the sine-with-dwell evaluation.

Data processing as in the standard (and GB/T 30677): yaw rate and lateral acceleration low-passed at
6 Hz by a 12-pole phaseless Butterworth (6th order, forward and backward); beginning of steer (BOS) =
the steering angle first reaches 5 deg; completion of steer (COS) = back to zero after the dwell; the
ratios use the first yaw-rate peak after the steering changes sign, and the yaw rates at COS + 1.000 s
and COS + 1.750 s (interpolated); lateral displacement = double integral of ay from zero at BOS,
read at BOS + 1.07 s. Pass: ratio at 1.000 s <= 35 %, at 1.750 s <= 20 %, displacement >= 1.83 m
for amplitudes >= 5 A. Signals are log columns: ``time`` [s], ``steering_wheel_angle`` [rad],
``yaw_rate`` [rad/s], ``ay`` [m/s^2], optionally ``yaw`` [rad] and ``sideslip`` [rad].
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np
import pandas as pd
from scipy import integrate, signal

from ..units import DEG
from ._signals import G, crossing, fit_line, lowpass_phaseless, signals

FILTER_CUTOFF = 6.0
"""Cut-off of the yaw-rate and ay filter [Hz]."""
BOS_ANGLE = 5.0 * DEG
"""Steering angle that marks the beginning of steer [rad]."""
RATIO_1000_LIMIT = 0.35
RATIO_1750_LIMIT = 0.20
DISPLACEMENT_TIME = 1.07
"""Lateral displacement is read this long after BOS [s]."""
DISPLACEMENT_LIMIT = 1.83
"""Minimum lateral displacement [m] for amplitudes >= 5 A."""
A_FIT_RANGE = (0.1 * G, 0.375 * G)
"""Lateral accelerations [m/s^2] over which steering angle vs ay is regressed to find A (check)."""


# ---- A from slowly increasing steer ----------------------------------------------------------------

def angle_at_03g(log: pd.DataFrame, fit_range: tuple[float, float] = A_FIT_RANGE) -> float:
    """Steering angle [rad, magnitude] at 0.3 g of one slowly-increasing-steer run.

    Linear regression of |steering_wheel_angle| on |ay| (ay filtered at 6 Hz) over ``fit_range``
    [m/s^2], evaluated at 0.3 g.
    """
    sig = signals(log, ("steering_wheel_angle", "ay"))
    ay = lowpass_phaseless(sig["ay"], sig.fs, FILTER_CUTOFF)
    direction = np.sign(np.sum(sig["steering_wheel_angle"]))
    fit = fit_line(direction * ay, direction * sig["steering_wheel_angle"], *fit_range)
    return fit(0.3 * G)


@dataclass(frozen=True)
class CharacteristicAmplitude:
    """A [rad]: mean of the per-run angles at 0.3 g, rounded to 0.1 deg; runs [rad] unrounded."""

    A: float
    runs: tuple[float, ...]

    UNITS: ClassVar[Mapping[str, str]] = MappingProxyType({"A": "rad", "runs": "rad"})


def characteristic_amplitude(logs: Sequence[pd.DataFrame],
                             fit_range: tuple[float, float] = A_FIT_RANGE) -> CharacteristicAmplitude:
    """A from slowly-increasing-steer logs (FMVSS 126: three runs each way)."""
    if not logs:
        raise ValueError("characteristic_amplitude: needs at least one log")
    runs = tuple(angle_at_03g(log, fit_range) for log in logs)
    return CharacteristicAmplitude(float(np.round(np.mean(runs) / DEG, 1) * DEG), runs)


# ---- sine with dwell ------------------------------------------------------------------------------

@dataclass(frozen=True)
class SpinLimits:
    """A run counts as a spin when the heading changes by more than ``heading`` [rad] from BOS, or the
    sideslip magnitude exceeds ``sideslip`` [rad] (when the log has ``sideslip``)."""

    heading: float = 90.0 * DEG
    sideslip: float = 20.0 * DEG


@dataclass(frozen=True)
class SineWithDwellResult:
    """Evaluation of one sine-with-dwell run (field units in ``UNITS``).

    Yaw rates are signed (ISO 8855); the ratios are yaw rate / first peak after the steering reverses,
    so a yaw rate that has changed sign gives a negative ratio. ``lateral_displacement`` is positive
    towards the initial steer. ``displacement_ok`` is None when the amplitude is below 5 A or unknown.
    """

    direction: int
    bos: float
    cos: float
    peak_time: float
    peak_yaw_rate: float
    yaw_rate_1000: float
    yaw_rate_1750: float
    ratio_1000: float
    ratio_1750: float
    lateral_displacement: float
    amplitude: float | None
    A: float | None
    max_heading_change: float
    max_sideslip: float | None
    spin: bool
    yaw_1000_ok: bool
    yaw_1750_ok: bool
    displacement_ok: bool | None

    UNITS: ClassVar[Mapping[str, str]] = MappingProxyType({
        "direction": "1", "bos": "s", "cos": "s", "peak_time": "s", "peak_yaw_rate": "rad/s",
        "yaw_rate_1000": "rad/s", "yaw_rate_1750": "rad/s", "ratio_1000": "1", "ratio_1750": "1",
        "lateral_displacement": "m", "amplitude": "rad", "A": "rad", "max_heading_change": "rad",
        "max_sideslip": "rad",
    })

    @property
    def passed(self) -> bool:
        """All applicable FMVSS 126 criteria met and no spin."""
        return self.yaw_1000_ok and self.yaw_1750_ok and self.displacement_ok is not False and not self.spin

    def to_dict(self) -> dict[str, object]:
        """Field values by name, plus ``passed``."""
        return {**asdict(self), "passed": self.passed}


def _bos_cos(t: np.ndarray, steer: np.ndarray, direction: int) -> tuple[float, float, float]:
    """BOS, steering reversal (first sign change) and COS [s] of a sine-with-dwell steering trace."""
    d = direction * steer
    bos = crossing(t, d, BOS_ANGLE)
    if not np.isfinite(bos):
        raise ValueError("sine with dwell: the steering angle never reaches 5 deg")
    reversal = crossing(t, -d, 0.0, after=bos)
    if not np.isfinite(reversal):
        raise ValueError("sine with dwell: the steering never changes sign after BOS")
    trough = int(np.argmin(d))
    cos = crossing(t, d, 0.0, after=t[trough])
    if not np.isfinite(cos):
        raise ValueError("sine with dwell: the steering never returns to zero after the dwell")
    return bos, reversal, cos


def _first_peak(t: np.ndarray, r: np.ndarray, after: float) -> int:
    """Index of the first local maximum of r after ``after`` (the global one when there is none)."""
    start = int(np.searchsorted(t, after))
    tail = r[start:]
    peaks, _ = signal.find_peaks(tail, prominence=0.05 * max(float(np.max(np.abs(tail))), 1e-12))
    return start + int(peaks[0] if peaks.size else np.argmax(tail))


def _displacement(t: np.ndarray, ay: np.ndarray, start: float, at: float) -> float:
    """Double integral of ay [m/s^2] from zero at ``start`` [s], read at ``at`` [s] [m]."""
    keep = t > start
    tt = np.concatenate(([start], t[keep]))
    aa = np.concatenate(([np.interp(start, t, ay)], ay[keep]))
    vy = integrate.cumulative_trapezoid(aa, tt, initial=0.0)
    y = integrate.cumulative_trapezoid(vy, tt, initial=0.0)
    return float(np.interp(at, tt, y))


def sine_with_dwell_result(log: pd.DataFrame, amplitude: float | None = None, A: float | None = None,
                           direction: int | None = None, spin_limits: SpinLimits = SpinLimits(),
                           **_: object) -> SineWithDwellResult:
    """Evaluate one sine-with-dwell run (see the module docstring).

    Args:
        log: time [s], steering_wheel_angle [rad], yaw_rate [rad/s], ay [m/s^2]; yaw [rad] and
            sideslip [rad] are used for the spin check when present.
        amplitude, A: the run's steering amplitude and the characteristic amplitude [rad]; the
            displacement criterion applies when amplitude >= 5 A.
        direction: +1 left first, -1 right first; from the steering trace when None.
        spin_limits: what counts as a spin.
        _: other scenario metadata, ignored (so ``**scenario.metadata`` can be passed).
    """
    optional = [c for c in ("yaw", "sideslip") if c in log.columns]
    sig = signals(log, ("steering_wheel_angle", "yaw_rate", "ay", *optional))
    t, steer = sig.time, sig["steering_wheel_angle"]
    if direction is None:
        direction = 1 if steer[int(np.argmax(np.abs(steer) >= BOS_ANGLE))] > 0 else -1
    direction = int(direction)
    r = lowpass_phaseless(sig["yaw_rate"], sig.fs, FILTER_CUTOFF)
    ay = lowpass_phaseless(sig["ay"], sig.fs, FILTER_CUTOFF)
    bos, reversal, cos = _bos_cos(t, steer, direction)

    peak = _first_peak(t, -direction * r, reversal)
    r_peak = float(r[peak])
    r_1000, r_1750 = (float(np.interp(cos + dt, t, r)) for dt in (1.0, 1.75))
    ratio_1000, ratio_1750 = r_1000 / r_peak, r_1750 / r_peak
    displacement = direction * _displacement(t, ay, bos, bos + DISPLACEMENT_TIME)

    after = t >= bos
    if "yaw" in sig.values:
        heading = np.unwrap(sig["yaw"])
    else:
        heading = integrate.cumulative_trapezoid(r, t, initial=0.0)
    heading_change = float(np.max(np.abs(heading[after] - np.interp(bos, t, heading))))
    sideslip = float(np.max(np.abs(sig["sideslip"][after]))) if "sideslip" in sig.values else None
    spin = heading_change > spin_limits.heading or (sideslip is not None and sideslip > spin_limits.sideslip)

    large = amplitude is not None and A is not None and amplitude >= 5.0 * A * (1.0 - 1e-9)
    return SineWithDwellResult(
        direction=direction, bos=bos, cos=cos, peak_time=float(t[peak]), peak_yaw_rate=r_peak,
        yaw_rate_1000=r_1000, yaw_rate_1750=r_1750, ratio_1000=ratio_1000, ratio_1750=ratio_1750,
        lateral_displacement=displacement, amplitude=amplitude, A=A, max_heading_change=heading_change,
        max_sideslip=sideslip, spin=bool(spin), yaw_1000_ok=ratio_1000 <= RATIO_1000_LIMIT,
        yaw_1750_ok=ratio_1750 <= RATIO_1750_LIMIT,
        displacement_ok=(displacement >= DISPLACEMENT_LIMIT) if large else None,
    )


def series_passed(results: Sequence[SineWithDwellResult]) -> bool:
    """A sine-with-dwell series passes when every run passes."""
    return all(r.passed for r in results)
