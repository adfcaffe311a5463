"""Error figures against hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest

from vsensor.identify.scores import delay_samples, fit_percent, peak_errors, score, straight_mask


def test_delay_of_a_shifted_signal():
    rng = np.random.default_rng(0)
    x = np.convolve(rng.standard_normal(2000), np.ones(20) / 20, mode="same")
    assert delay_samples(np.roll(x, 3), x) == pytest.approx(3.0, abs=0.05)
    assert delay_samples(x, x) == pytest.approx(0.0, abs=1e-9)


def test_fit_and_peak_error():
    t = np.linspace(0, 10, 2001)
    z = np.sin(t)
    assert fit_percent(z, z) == 100.0
    assert fit_percent(np.full_like(z, z.mean()), z) == pytest.approx(0.0, abs=1e-12)
    # a 10 % low estimate misses every peak by 10 %
    np.testing.assert_allclose(peak_errors(0.9 * z, z), 0.1, rtol=1e-9)


def test_straight_mask_needs_the_hold_time():
    steer = np.r_[np.zeros(300), np.ones(10), np.zeros(100)]
    m = straight_mask(steer, 0.005, limit=0.5, hold=1.0)
    assert not m[:199].any() and m[199:300].all() and not m[300:].any()


def test_score_of_an_offset_estimate():
    t = np.arange(0, 10, 0.005)
    z = np.where(t > 5, 0.2, 0.0)
    s = score(z + 0.01, z, 0.005, steering=np.where(t > 5, 0.5, 0.0))
    assert s.rms == pytest.approx(0.01) and s.max == pytest.approx(0.01)
    assert s.mean_straight == pytest.approx(0.01)
    assert np.isnan(s.peak_error)


def test_stateful_and_damper_features():
    """filter: a leaky integral and a low-passed derivative sample by sample; digressive: the damper shape."""
    from vsensor.identify.features import Feature, FeatureSet
    h, a = 0.005, float(np.exp(-0.005 / 0.01))
    x = np.sin(np.arange(400) * h * 2 * np.pi)[:, None]
    fs = FeatureSet(("s",), (Feature("s", "input", ("s",)),
                             Feature("i", "filter", ("s",), (0.9, h, 0.0)),
                             Feature("v", "filter", ("s",), (a, (1 - a) / h, -(1 - a) / h)),
                             Feature("d", "digressive", ("v",), (0.5, 0.15))))
    f = fs.evaluate(x)
    i_ref, v_ref, prev_i, prev_v, prev_s = [], [], 0.0, 0.0, 0.0
    for s in x[:, 0]:
        prev_i = 0.9 * prev_i + h * s
        prev_v = a * prev_v + (1 - a) / h * (s - prev_s)
        prev_s = s
        i_ref.append(prev_i)
        v_ref.append(prev_v)
    np.testing.assert_allclose(f[:, 1], i_ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(f[:, 2], v_ref, rtol=1e-12, atol=1e-12)
    v = np.array(v_ref)
    np.testing.assert_allclose(f[:, 3], v * (0.5 + 0.5 / (1 + np.abs(v) / 0.15)), rtol=1e-12)
    with pytest.raises(ValueError, match="op 'filter' needs three weights"):
        Feature("bad", "filter", ("s",), (1.2, h, 0.0))
