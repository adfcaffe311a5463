"""ISO 2631-1 frequency weighting Wk (vertical whole-body vibration) and the weighted RMS a_w.

Wk is the product of four analog filters (p = j omega, omega_i = 2 pi f_i):
high-pass 1 / (1 + sqrt2 w1/p + (w1/p)^2), low-pass 1 / (1 + sqrt2 p/w2 + (p/w2)^2),
acceleration-velocity transition (1 + p/w3) / (1 + p/(Q4 w4) + (p/w4)^2) and upward step
(1 + p/(Q5 w5) + (p/w5)^2) / (1 + p/(Q6 w6) + (p/w6)^2) (w5/w6)^2, with f1 = 0.4, f2 = 100,
f3 = f4 = 12.5, Q4 = 0.63, f5 = 2.37, Q5 = 0.91, f6 = 3.35, Q6 = 0.91 (Hz). |Wk| is 0.418 at 0.5 Hz,
1.054 at 6.3 Hz, 0.405 at 31.5 Hz (a table with 1.054 at 3.15 Hz is shifted and wrong).

Discretisation: each of the four sections by the bilinear transform, pre-warped at its own
characteristic frequency (clipped below Nyquist). The bilinear warp still bends the response near
Nyquist, so :func:`weighted` runs the filter at a rate of at least ``MIN_FILTER_RATE`` by polyphase
resampling up and back down.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

F1, F2, F3, F4, F5, F6 = 0.4, 100.0, 12.5, 12.5, 2.37, 3.35
Q4, Q5, Q6 = 0.63, 0.91, 0.91
MIN_FILTER_RATE = 1000.0
"""Lowest rate [Hz] at which :func:`weighted` runs the discrete filter."""


def _sections() -> list[tuple[np.ndarray, np.ndarray, float]]:
    """The four analog sections as (b, a) polynomials in s and their pre-warp frequency [Hz]."""
    w1, w2, w3, w4, w5, w6 = (2.0 * np.pi * f for f in (F1, F2, F3, F4, F5, F6))
    r2 = np.sqrt(2.0)
    return [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, r2 * w1, w1**2]), F1),
        (np.array([w2**2]), np.array([1.0, r2 * w2, w2**2]), F2),
        (np.array([w4**2 / w3, w4**2]), np.array([1.0, w4 / Q4, w4**2]), F4),
        (np.array([1.0, w5 / Q5, w5**2]), np.array([1.0, w6 / Q6, w6**2]), np.sqrt(F5 * F6)),
    ]


def wk_analog() -> tuple[np.ndarray, np.ndarray]:
    """Wk as one analog transfer function: (b, a) polynomial coefficients in s [rad/s]."""
    b, a = np.array([1.0]), np.array([1.0])
    for bs, as_, _ in _sections():
        b, a = np.polymul(b, bs), np.polymul(a, as_)
    return b, a


def wk_magnitude(f: np.ndarray | float) -> np.ndarray:
    """|Wk| [-] of the analog weighting at frequencies f [Hz]."""
    b, a = wk_analog()
    _, h = signal.freqs(b, a, worN=2.0 * np.pi * np.atleast_1d(np.asarray(f, dtype=float)))
    return np.abs(h)


def wk_sos(fs: float) -> np.ndarray:
    """Wk discretised at ``fs`` [Hz] as second-order sections (bilinear, pre-warped per section)."""
    sos = []
    for b, a, f_warp in _sections():
        w = 2.0 * np.pi * min(f_warp, 0.45 * fs)
        fs_warped = w / (2.0 * np.tan(w / (2.0 * fs)))
        bz, az = signal.bilinear(b, a, fs=fs_warped)
        sos.append(np.concatenate((np.pad(bz, (3 - bz.size, 0)), np.pad(az, (3 - az.size, 0)))))
    return np.array(sos)


def weighted(a: np.ndarray, fs: float) -> np.ndarray:
    """Wk-weighted acceleration [m/s^2] of the acceleration samples ``a`` [m/s^2] taken at ``fs`` [Hz].

    The mean is removed first (Wk has no DC gain) so the high-pass starts without a step.
    Below ``MIN_FILTER_RATE`` the filter runs on an integer-upsampled copy.
    """
    x = np.asarray(a, dtype=float)
    x = x - x.mean()
    factor = int(np.ceil(MIN_FILTER_RATE / fs))
    if factor <= 1:
        return signal.sosfilt(wk_sos(fs), x)
    y = signal.sosfilt(wk_sos(fs * factor), signal.resample_poly(x, factor, 1))
    return signal.resample_poly(y, 1, factor)[: x.size]


def weighted_rms(a: np.ndarray, fs: float, settle: float = 0.0) -> float:
    """a_w [m/s^2]: RMS of the Wk-weighted acceleration, skipping the first ``settle`` [s]."""
    y = weighted(a, fs)[int(round(settle * fs)):]
    return float(np.sqrt(np.mean(y * y)))
