"""Road profiles: ISO 8608 random roads and 1-cos bumps, as two tracks by distance.

ISO 8608 displacement PSD: Gd(n) = Gd(n0) (n / n0)^-w, n0 = 0.1 cycle/m, waviness w = 2. The class
value is the geometric mean of the class (A 16, B 64, C 256, D 1024, E 4096 ... x 1e-6 m^3); the class
limits are half and twice that, never the class value.

Synthesis is harmonic superposition, z(x) = sum_i sqrt(2 Gd(n_i) dn) cos(2 pi n_i x + phi_i), with
phi_i uniform on [0, 2 pi) from a seeded generator. The harmonics sit at n_i = i / L (L the profile
length, so the profile does not repeat along itself) and the sum is evaluated exactly on the grid
with an inverse real FFT.

Left/right coherence model (phase sharing): each harmonic of the right track either reuses the left
track's phase, with probability rho(n) = exp(-decay * n * track), or takes an independent uniform
phase. Both tracks keep exactly the class PSD; the expected cross-spectrum is rho(n) Gd(n), so the
coherence (magnitude squared) is rho(n)^2: long waves are shared by both tracks, short ones are not.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pandas as pd
from scipy import fft

from .spec import road_table

N0 = 0.1
"""Reference spatial frequency n0 of ISO 8608 [cycle/m]."""

ISO8608_GD_N0: Mapping[str, float] = MappingProxyType(
    {c: 16e-6 * 4**i for i, c in enumerate("ABCDEFGH")}
)
"""Class value Gd(n0) [m^3] (geometric mean of the class): A 16e-6, B 64e-6 ... H 262144e-6."""

ISO8608_BAND = (0.011, 2.83)
"""Spatial-frequency band of ISO 8608 [cycle/m]."""


def class_psd(road_class: str, n: np.ndarray | float, waviness: float = 2.0) -> np.ndarray:
    """Displacement PSD Gd(n) [m^3] of an ISO 8608 class at spatial frequencies n [cycle/m]."""
    key = road_class.upper()
    if key not in ISO8608_GD_N0:
        raise ValueError(f"road_class: must be one of {sorted(ISO8608_GD_N0)}, got {road_class!r}")
    return ISO8608_GD_N0[key] * (np.asarray(n, dtype=float) / N0) ** (-waviness)


def track_correlation(n: np.ndarray | float, track: float = 1.5, decay: float = 2.0) -> np.ndarray:
    """Correlation rho(n) [-] between left and right harmonics at n [cycle/m]; coherence is rho^2."""
    return np.exp(-decay * np.asarray(n, dtype=float) * track)


@dataclass(frozen=True, eq=False)
class RoadProfile:
    """Two road tracks sampled by distance: distance [m], left and right heights [m]."""

    distance: np.ndarray
    left: np.ndarray
    right: np.ndarray

    def to_table(self, friction_left: float = 1.0, friction_right: float = 1.0) -> pd.DataFrame:
        """The ``road.csv`` table of this profile with constant friction [-] per track."""
        return road_table(self.distance, self.left, self.right, friction_left, friction_right)


@dataclass(frozen=True)
class RandomRoadSpec:
    """An ISO 8608 random road.

    Attributes:
        road_class: ISO 8608 class letter, A (best) to H.
        length: profile length [m].
        seed: seed of the phase generator.
        dx: sampling step [m].
        band: spatial-frequency band of the harmonics [cycle/m].
        waviness: exponent w of Gd(n) = Gd(n0)(n/n0)^-w [-].
        track: distance between the left and right tracks [m].
        coherence_decay: the decay of rho(n) = exp(-decay * n * track) [-]; 0 gives identical tracks.
    """

    road_class: str
    length: float
    seed: int = 0
    dx: float = 0.05
    band: tuple[float, float] = ISO8608_BAND
    waviness: float = 2.0
    track: float = 1.5
    coherence_decay: float = 2.0

    def __post_init__(self) -> None:
        class_psd(self.road_class, N0)
        if not self.length > 0 or not self.dx > 0:
            raise ValueError(f"length and dx: must be > 0 m, got {self.length!r}, {self.dx!r}")
        low, high = self.band
        if not 0 < low < high:
            raise ValueError(f"band: needs 0 < low < high cycle/m, got {self.band!r}")
        if high > 0.5 / self.dx:
            raise ValueError(f"band: upper end {high} cycle/m above the Nyquist frequency {0.5 / self.dx} of dx")


def random_road(spec: RandomRoadSpec) -> RoadProfile:
    """Synthesise both tracks of an ISO 8608 road (see the module docstring for the method)."""
    size = fft.next_fast_len(int(np.ceil(spec.length / spec.dx)) + 1, real=True)
    dn = 1.0 / (size * spec.dx)
    n = np.arange(size // 2 + 1) * dn
    low, high = spec.band
    inside = (n >= low) & (n <= high)
    amplitude = np.zeros_like(n)
    amplitude[inside] = np.sqrt(2.0 * class_psd(spec.road_class, n[inside], spec.waviness) * dn)

    rng = np.random.default_rng(spec.seed)
    phase_left = rng.uniform(0.0, 2.0 * np.pi, n.size)
    phase_own = rng.uniform(0.0, 2.0 * np.pi, n.size)
    shared = rng.uniform(size=n.size) < track_correlation(n, spec.track, spec.coherence_decay)
    phase_right = np.where(shared, phase_left, phase_own)

    # irfft(X)[j] = (1/N) sum X_k e^{2 pi i k j / N} (twice for 0 < k < N/2): X_k = N/2 a_k e^{i phi_k}
    # gives sum_k a_k cos(2 pi n_k x_j + phi_k) exactly at x_j = j dx.
    def track(phase: np.ndarray) -> np.ndarray:
        return fft.irfft(0.5 * size * amplitude * np.exp(1j * phase), n=size)

    count = int(np.floor(spec.length / spec.dx)) + 1
    distance = np.arange(count) * spec.dx
    return RoadProfile(distance, track(phase_left)[:count], track(phase_right)[:count])


def bump_1cos(distance: np.ndarray, start: float, length: float, height: float) -> np.ndarray:
    """Height [m] of a 1-cos bump h/2 (1 - cos(2 pi (x - start) / length)) at distances x [m]."""
    x = (np.asarray(distance, dtype=float) - start) / length
    return np.where((x >= 0) & (x <= 1), 0.5 * height * (1.0 - np.cos(2.0 * np.pi * x)), 0.0)


def bump_road(start: float, length: float, height: float, total_length: float, points: int = 64) -> RoadProfile:
    """A level road of ``total_length`` [m] with one symmetric 1-cos bump on both tracks.

    Args:
        start: distance of the bump's leading edge [m].
        length: bump length along the road [m].
        height: bump height [m] (negative for a pothole).
        total_length: road length [m], beyond the bump's end.
        points: rows across the bump (linear interpolation in between).
    """
    if not (0 < start and length > 0 and total_length > start + length):
        raise ValueError(
            f"bump: needs 0 < start, length > 0 and total_length > start + length; "
            f"got start={start!r}, length={length!r}, total_length={total_length!r}"
        )
    distance = np.concatenate(([0.0], start + np.linspace(0.0, length, points), [total_length]))
    heights = bump_1cos(distance, start, length, height)
    return RoadProfile(distance, heights, heights.copy())


def fade_in_road(profile: RoadProfile, length: float) -> RoadProfile:
    """The profile multiplied by a raised-cosine ramp 0 -> 1 over its first ``length`` [m] (level start)."""
    if length <= 0:
        return profile
    s = np.clip((profile.distance - profile.distance[0]) / length, 0.0, 1.0)
    ramp = 0.5 * (1.0 - np.cos(np.pi * s))
    return RoadProfile(profile.distance, profile.left * ramp, profile.right * ramp)
