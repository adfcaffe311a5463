"""Signal helpers shared by the metrics: columns from a log, crossings, filters, fits, RMS."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import signal

from ..units import G


@dataclass(frozen=True, eq=False)
class Signals:
    """Columns of a log on a uniform time grid: time [s], sample rate fs [Hz], arrays by column."""

    time: np.ndarray
    fs: float
    values: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]


def signals(log: pd.DataFrame, columns: Sequence[str], time: str = "time") -> Signals:
    """Take ``columns`` of ``log`` on a uniform time grid (resampled linearly when it is not uniform).

    Raises:
        KeyError: a column is missing (the message lists what the log has).
        ValueError: time not strictly increasing, fewer than 3 samples, or non-finite values.
    """
    missing = [c for c in (time, *columns) if c not in log.columns]
    if missing:
        raise KeyError(f"log lacks column(s) {missing}; it has {list(log.columns)}")
    t = log[time].to_numpy(dtype=float)
    if t.size < 3:
        raise ValueError(f"log: needs at least 3 samples, has {t.size}")
    dt = np.diff(t)
    if (dt <= 0).any() or not np.isfinite(t).all():
        raise ValueError(f"log.{time}: must be finite and strictly increasing")
    data = {c: log[c].to_numpy(dtype=float) for c in columns}
    for c, x in data.items():
        if not np.isfinite(x).all():
            raise ValueError(f"log.{c}: has non-finite values at {np.flatnonzero(~np.isfinite(x))[:5].tolist()}")
    step = float(np.median(dt))
    if np.ptp(dt) > 1e-6 * step:
        grid = t[0] + step * np.arange(int(np.floor((t[-1] - t[0]) / step + 1e-9)) + 1)
        data = {c: np.interp(grid, t, x) for c, x in data.items()}
        t = grid
    return Signals(t, 1.0 / step, data)


def crossing(t: np.ndarray, x: np.ndarray, level: float, after: float = -np.inf) -> float:
    """First time [s] at or after ``after`` where x reaches ``level`` from below (linear), nan if never.

    If x is already at or above ``level`` at the first sample at or after ``after``, that sample's time.
    """
    start = int(np.searchsorted(t, after))
    hits = np.flatnonzero(x[start:] >= level)
    if hits.size == 0:
        return float("nan")
    i = start + int(hits[0])
    if i == start:
        return float(t[i])
    return float(t[i - 1] + (level - x[i - 1]) * (t[i] - t[i - 1]) / (x[i] - x[i - 1]))


def lowpass_phaseless(x: np.ndarray, fs: float, cutoff: float, order: int = 6) -> np.ndarray:
    """Butterworth low-pass of ``order`` run forward and backward (zero phase, 2 x order poles).

    Args:
        x: samples; fs: sample rate [Hz]; cutoff: -3 dB frequency of one pass [Hz].
    """
    sos = signal.butter(order, cutoff, fs=fs, output="sos")
    return signal.sosfiltfilt(sos, x)


def rms(x: np.ndarray) -> float:
    """Root mean square of x (same unit as x)."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))


@dataclass(frozen=True)
class LineFit:
    """x = intercept + slope * y fitted on samples with y in [low, high]; n samples used."""

    intercept: float
    slope: float
    low: float
    high: float
    n: int

    def __call__(self, y: float) -> float:
        return self.intercept + self.slope * y


def fit_line(y: np.ndarray, x: np.ndarray, low: float, high: float) -> LineFit:
    """Least-squares line x(y) over the samples with low <= y <= high (e.g. steering vs ay)."""
    used = (y >= low) & (y <= high)
    if used.sum() < 2:
        raise ValueError(f"fit_line: fewer than 2 samples with {low} <= y <= {high}")
    slope, intercept = np.polyfit(y[used], x[used], 1)
    return LineFit(float(intercept), float(slope), low, high, int(used.sum()))
