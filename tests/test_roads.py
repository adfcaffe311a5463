"""ISO 8608 road synthesis and bumps."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from vsensor.cosim.scenarios.roads import (
    ISO8608_GD_N0,
    N0,
    RandomRoadSpec,
    bump_1cos,
    bump_road,
    class_psd,
    fade_in_road,
    random_road,
    track_correlation,
)

DX = 0.05
OCTAVES = [(0.02, 0.04), (0.04, 0.08), (0.08, 0.16), (0.16, 0.32), (0.32, 0.64), (0.64, 1.28), (1.28, 2.5)]


def welch(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided displacement PSD [m^3] against spatial frequency [cycle/m]."""
    return signal.welch(z, fs=1.0 / DX, nperseg=8192)


@pytest.fixture(scope="module")
def road_c():
    return random_road(RandomRoadSpec("C", 3000.0, seed=7))


def test_class_values_are_geometric_means_not_upper_limits():
    expected = {"A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6, "E": 4096e-6}
    for c, value in expected.items():
        assert ISO8608_GD_N0[c] == pytest.approx(value, rel=1e-12)
        assert class_psd(c, N0) == pytest.approx(value, rel=1e-12)
    assert class_psd("c", 1.0) == pytest.approx(256e-6 / 100.0)  # waviness 2: (1 / 0.1)^-2


@pytest.mark.parametrize("track", ["left", "right"])
def test_welch_psd_matches_class_c_in_octave_bands(road_c, track):
    f, p = welch(getattr(road_c, track))
    for low, high in OCTAVES:
        band = (f >= low) & (f < high)
        ratio = np.mean(p[band] / class_psd("C", f[band]))
        assert ratio == pytest.approx(1.0, abs=0.10), (low, high, ratio)


def test_fitted_class_value_and_waviness(road_c):
    f, p = welch(road_c.left)
    band = (f >= 0.02) & (f <= 2.5)
    slope, intercept = np.polyfit(np.log(f[band] / N0), np.log(p[band]), 1)
    assert slope == pytest.approx(-2.0, abs=0.05)
    assert np.exp(intercept) == pytest.approx(256e-6, rel=0.08)  # the class upper limit 512e-6 would fail


@pytest.mark.parametrize("road_class", ["A", "E"])
def test_other_classes_scale_by_four_per_class(road_class):
    road = random_road(RandomRoadSpec(road_class, 1000.0, seed=1))
    f, p = welch(road.left)
    band = (f >= 0.05) & (f <= 1.0)
    assert np.mean(p[band] / class_psd(road_class, f[band])) == pytest.approx(1.0, abs=0.1)


def test_rms_height_equals_psd_integral(road_c):
    low, high = 0.011, 2.83
    variance = 256e-6 * N0**2 * (1.0 / low - 1.0 / high)  # integral of Gd(n) over the band
    assert np.std(road_c.left) == pytest.approx(np.sqrt(variance), rel=0.02)  # 15.2 mm for class C


def test_left_right_coherence_follows_model(road_c):
    f, coh = signal.coherence(road_c.left, road_c.right, fs=1.0 / DX, nperseg=2048)
    low = (f >= 0.05) & (f <= 0.15)
    expected = np.mean(track_correlation(f[low]) ** 2)  # 0.55 with track 1.5 m, decay 2
    assert np.mean(coh[low]) == pytest.approx(expected, abs=0.1)
    high = (f >= 1.0) & (f <= 2.0)
    assert np.mean(coh[high]) < 0.1  # short waves independent (model 0.0004, plus estimator bias)


def test_zero_decay_gives_identical_tracks():
    road = random_road(RandomRoadSpec("B", 200.0, seed=2, coherence_decay=0.0))
    np.testing.assert_array_equal(road.left, road.right)


def test_seeded_and_sampled():
    a = random_road(RandomRoadSpec("D", 300.0, seed=5))
    b = random_road(RandomRoadSpec("D", 300.0, seed=5))
    c = random_road(RandomRoadSpec("D", 300.0, seed=6))
    np.testing.assert_array_equal(a.left, b.left)
    assert not np.allclose(a.left, c.left)
    assert a.distance[0] == 0.0 and a.distance[-1] == pytest.approx(300.0)
    np.testing.assert_allclose(np.diff(a.distance), DX)


def test_spec_validation_messages():
    with pytest.raises(ValueError, match="road_class: must be one of"):
        RandomRoadSpec("Z", 100.0)
    with pytest.raises(ValueError, match="Nyquist"):
        RandomRoadSpec("A", 100.0, dx=0.5)
    with pytest.raises(ValueError, match="length and dx"):
        RandomRoadSpec("A", -1.0)


def test_fade_in_starts_level():
    road = fade_in_road(random_road(RandomRoadSpec("C", 100.0, seed=1)), 10.0)
    assert road.left[0] == 0.0 and road.right[0] == 0.0
    raw = random_road(RandomRoadSpec("C", 100.0, seed=1))
    after = road.distance >= 10.0
    np.testing.assert_array_equal(road.left[after], raw.left[after])


def test_bump_1cos_shape():
    x = np.linspace(0.0, 10.0, 10001)
    h = bump_1cos(x, start=4.0, length=2.0, height=0.05)
    assert h.max() == pytest.approx(0.05)
    assert x[np.argmax(h)] == pytest.approx(5.0)
    assert np.all(h[(x < 4.0) | (x > 6.0)] == 0.0)
    assert np.trapezoid(h, x) == pytest.approx(0.05 * 2.0 / 2.0, rel=1e-6)  # area h L / 2


def test_bump_road_symmetric_and_validated():
    road = bump_road(20.0, 1.0, 0.03, 100.0)
    np.testing.assert_array_equal(road.left, road.right)
    assert np.interp(20.5, road.distance, road.left) == pytest.approx(0.03, rel=1e-3)
    table = road.to_table(0.8, 0.8)
    assert list(table.columns) == ["distance", "height_left", "height_right", "friction_left", "friction_right", "bank_angle"]
    with pytest.raises(ValueError, match="total_length > start \\+ length"):
        bump_road(20.0, 1.0, 0.03, 20.5)
