"""Error figures of an estimate against a reference, as the seed paper reports them.

All functions take 1-D arrays sampled at ``sample_time`` [s]; angles and rates stay in SI (the
tables convert to deg/s for display).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

MODAL_HIGHPASS = 0.2
"""Modal fits are computed with both signals high-passed at this corner [Hz] (zero-phase,
2nd-order Butterworth): the band a skyhook uses."""
STRAIGHT_STEER = np.deg2rad(2.0)
"""Steering-wheel angle [rad] below which (held for ``STRAIGHT_HOLD`` s) the car drives straight."""
STRAIGHT_HOLD = 1.0
PEAK_PROMINENCE = 0.5
"""Peaks of |z| counted in the peak error: prominence at least this fraction of max |z|."""
MAX_LAG = 20


def rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(e))))


def fit_percent(estimate: np.ndarray, reference: np.ndarray) -> float:
    """100 (1 - ||z - zhat|| / ||z - mean z||)."""
    den = np.linalg.norm(reference - np.mean(reference))
    return float(100.0 * (1.0 - np.linalg.norm(reference - estimate) / den)) if den > 0 else float("nan")


def highpass(x: np.ndarray, sample_time: float, corner: float = MODAL_HIGHPASS) -> np.ndarray:
    sos = signal.butter(2, corner, btype="highpass", fs=1.0 / sample_time, output="sos")
    return signal.sosfiltfilt(sos, x)


def straight_mask(steering: np.ndarray, sample_time: float, limit: float = STRAIGHT_STEER,
                  hold: float = STRAIGHT_HOLD) -> np.ndarray:
    """Samples where |steering| has stayed below ``limit`` for at least ``hold`` seconds."""
    small = np.abs(steering) < limit
    n = int(round(hold / sample_time))
    idx = np.arange(small.size)
    last_break = np.maximum.accumulate(np.where(small, -1, idx))   # index of the last large sample
    return idx - last_break >= n


def peak_errors(estimate: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """|zhat - z| / |z| at each prominent peak of |z| (fractions)."""
    a = np.abs(reference)
    top = float(np.max(a)) if a.size else 0.0
    if top <= 0:
        return np.zeros(0)
    peaks, _ = signal.find_peaks(a, prominence=PEAK_PROMINENCE * top)
    if peaks.size == 0:
        peaks = np.array([int(np.argmax(a))])
    return np.abs(estimate[peaks] - reference[peaks]) / a[peaks]


def delay_samples(estimate: np.ndarray, reference: np.ndarray, max_lag: int = MAX_LAG) -> float:
    """The lag [samples] that best aligns the estimate with the reference (cross-correlation of the
    detrended signals, refined by a parabola); positive when the estimate is late."""
    x = estimate - np.mean(estimate)
    y = reference - np.mean(reference)
    n = x.size
    if n <= 2 * max_lag + 2 or not np.any(y):
        return float("nan")
    lags = np.arange(-max_lag, max_lag + 1)
    c = np.array([np.dot(x[max(k, 0):n + min(k, 0)], y[max(-k, 0):n - max(k, 0)]) for k in lags])
    i = int(np.argmax(c))
    if 0 < i < lags.size - 1:
        d = c[i - 1] - 2 * c[i] + c[i + 1]
        off = 0.5 * (c[i - 1] - c[i + 1]) / d if d != 0 else 0.0
        return float(lags[i] + off)
    return float(lags[i])


@dataclass(frozen=True)
class Scores:
    """The figures of one estimate against one reference."""

    rms: float
    max: float
    mean_straight: float        # |mean error| over straight driving (nan when none)
    peak_error: float           # largest relative error at the peaks of |z| (fraction; nan unless impulsive)
    delay: float                # samples
    fit: float                  # percent

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


def score(estimate: np.ndarray, reference: np.ndarray, sample_time: float, *, steering: np.ndarray | None = None,
          impulsive: bool = False, modal: bool = False, settle: float = 0.5, min_spread: float = 0.0) -> Scores:
    """Every figure of ``estimate`` against ``reference``; the first ``settle`` seconds are skipped
    (the estimators start at rest). Modal signals are high-passed before the fit. The fit is not
    defined (nan), nor the delay, when the reference's standard deviation is below ``min_spread``
    (straight driving: nothing to align)."""
    k = int(round(settle / sample_time))
    est, ref = np.asarray(estimate, float), np.asarray(reference, float)
    if modal:
        est, ref = highpass(est, sample_time), highpass(ref, sample_time)
    e = (est - ref)[k:]
    straight = float("nan")
    if steering is not None:
        mask = straight_mask(np.asarray(steering, float), sample_time)[k:]
        if mask.sum() > 0:
            straight = float(abs(np.mean(e[mask])))
    peak = float(np.max(peak_errors(est[k:], ref[k:]))) if impulsive else float("nan")
    spread = bool(np.std(ref[k:]) >= min_spread)
    return Scores(rms=rms(e), max=float(np.max(np.abs(e))), mean_straight=straight, peak_error=peak,
                  delay=delay_samples(est[k:], ref[k:]) if spread else float("nan"),
                  fit=fit_percent(est[k:], ref[k:]) if spread else float("nan"))
