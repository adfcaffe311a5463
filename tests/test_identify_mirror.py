"""The left-right mirror of training experiments (identify.mirror): what it negates, swaps and
leaves out, and that a yaw-rate observer fitted with the mirrors reads a mirrored manoeuvre as the
mirror of its reading, even from a campaign that turns mostly one way."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import signal

from vsensor.identify import select
from vsensor.identify.dataset import Dataset, Experiment
from vsensor.identify.linear import LinearDVS
from vsensor.identify.mirror import SUFFIX, mirrored, with_mirrored_training
from vsensor.identify.signals import MODAL, YAW_RATE
from vsensor.identify.spec import predict

H = 0.005
UNITS = {"time": "s", "steering_wheel_angle_sensor": "rad", "wheel_speed_fl": "rad/s", "wheel_speed_fr": "rad/s",
         "wheel_speed_rl": "rad/s", "wheel_speed_rr": "rad/s", "ay_sensor": "m/s2", "yaw_rate_sensor": "rad/s",
         "yaw_rate": "rad/s", "vx": "m/s", "body_accel_rl": "m/s2", "stroke_fl": "m", "stroke_fr": "m"}


def _turns(n: int, seed: int, bias: float) -> pd.DataFrame:
    """Random steering around ``bias`` [rad] (a campaign that turns one way), the wheel speeds and ay
    of a car turning with it, and a yaw-rate sensor that reads the inner front wheel a little more
    in left turns than in right ones (an asymmetry a one-sided fit picks up)."""
    rng = np.random.default_rng(seed)
    b, a = signal.butter(2, 2.0, fs=1 / H)
    steer = bias + signal.lfilter(b, a, rng.normal(0, 1.0, n))
    r = signal.lfilter(*signal.butter(1, 1.5, fs=1 / H), 0.3 * steer)
    v = 25.0 + signal.lfilter(b, a, rng.normal(0, 3.0, n))
    w, dw = v / 0.3, 0.75 * r / 0.3
    df = pd.DataFrame({"time": H * np.arange(n), "steering_wheel_angle_sensor": steer,
                       "wheel_speed_fl": w - 1.1 * dw + rng.normal(0, 0.02, n),
                       "wheel_speed_fr": w + 1.1 * dw + rng.normal(0, 0.02, n),
                       "wheel_speed_rl": w - dw + rng.normal(0, 0.02, n), "wheel_speed_rr": w + dw + rng.normal(0, 0.02, n),
                       "ay_sensor": v * r + rng.normal(0, 0.05, n), "yaw_rate": r, "vx": v,
                       "body_accel_rl": rng.normal(0, 1.0, n), "stroke_fl": rng.normal(0, 0.01, n),
                       "stroke_fr": rng.normal(0, 0.01, n)})
    df["yaw_rate_sensor"] = r + 0.02 * np.maximum(r, 0.0) ** 2
    return df


def _experiment(name: str, split: str, df: pd.DataFrame) -> Experiment:
    return Experiment(name, df, split, H, {c: UNITS[c] for c in df.columns}, {"manoeuvre": "synthetic"},
                      tags=("yaw-rate",))


@pytest.fixture(scope="module")
def campaign() -> Dataset:
    return Dataset(tuple(_experiment(f"e{i}", split, _turns(3000, i, bias))
                         for i, (split, bias) in enumerate((("train", 0.4), ("train", 0.3), ("validation", 0.0)))))


def test_the_mirror_negates_the_odd_signals_swaps_the_sides_and_leaves_out_what_it_cannot_mirror(campaign):
    e = campaign["e0"]
    m = mirrored(e)
    assert m.name == "e0" + SUFFIX and "mirrored" in m.tags and m.split == "train"
    for c in ("steering_wheel_angle_sensor", "ay_sensor", "yaw_rate_sensor", "yaw_rate"):
        np.testing.assert_array_equal(m.column(c), -e.column(c))
    for a, b in (("wheel_speed_fl", "wheel_speed_fr"), ("wheel_speed_rl", "wheel_speed_rr"), ("stroke_fl", "stroke_fr")):
        np.testing.assert_array_equal(m.column(a), e.column(b))
        np.testing.assert_array_equal(m.column(b), e.column(a))
    np.testing.assert_array_equal(m.column("vx"), e.column("vx"))
    np.testing.assert_array_equal(m.column("time"), e.column("time"))
    assert "body_accel_rl" not in m.data.columns          # no rear-right partner
    twice = mirrored(m)
    pd.testing.assert_frame_equal(twice.data, e.data.drop(columns=["body_accel_rl"]))
    # an odd signal mirrored about its offset keeps the offset; per-wheel parameters swap sides
    e2 = Experiment("p", e.data, "train", H, e.units, {}, {"rolling_radius_fl": 0.31, "rolling_radius_fr": 0.30,
                                                           "mass": 1500.0})
    m2 = mirrored(e2, {"ay_sensor": 0.02})
    np.testing.assert_allclose(m2.column("ay_sensor"), 0.04 - e.column("ay_sensor"))
    np.testing.assert_array_equal(m2.column("yaw_rate"), -e.column("yaw_rate"))
    assert dict(m2.parameters) == {"rolling_radius_fr": 0.31, "rolling_radius_fl": 0.30, "mass": 1500.0}


def test_every_column_the_campaign_records_is_mirrored_or_knowingly_left_out() -> None:
    """A column collect records must be odd, even, a corner that swaps sides, or listed in LEFT_OUT:
    a new plant output is not dropped from the mirrored experiments without saying so."""
    from vsensor.identify.collect import CORNERS, ESP_COLUMNS, PLANT_COLUMNS
    from vsensor.identify.mirror import LEFT_OUT, mirror_column
    from vsensor.identify.modal_reference import COLUMNS as REFERENCE_COLUMNS
    recorded = set(PLANT_COLUMNS) | set(ESP_COLUMNS) | set(REFERENCE_COLUMNS) | {"time"}
    recorded |= {f"damper_current_{c}" for c in CORNERS}
    unclassified = sorted(c for c in recorded if mirror_column(c) is None and c not in LEFT_OUT)
    assert not unclassified, f"columns neither mirrored nor listed in mirror.LEFT_OUT: {unclassified}"
    assert LEFT_OUT <= recorded and all(mirror_column(c) is None for c in LEFT_OUT)
    # a corner column swaps with its partner, which must be recorded too
    for c in sorted(recorded - LEFT_OUT):
        source, _ = mirror_column(c)
        assert source in recorded, f"{c} is mirrored from {source}, which the campaign does not record"


def test_only_the_training_experiments_of_a_yaw_rate_sensor_get_mirrors(campaign):
    out = with_mirrored_training(campaign, YAW_RATE)
    assert sorted(out.names()) == sorted(["e0", "e1", "e2", "e0" + SUFFIX, "e1" + SUFFIX])
    assert all(out[n].split == "train" for n in ("e0" + SUFFIX, "e1" + SUFFIX))
    assert with_mirrored_training(campaign, MODAL) is campaign


def _antisymmetry(spec, e: Experiment) -> float:
    """Largest |zhat(mirror e) + zhat(e)| over the RMS of zhat(e)."""
    z = predict(spec, e)["yaw_rate_virtual"].to_numpy()
    zm = predict(spec, mirrored(e))["yaw_rate_virtual"].to_numpy()
    return float(np.max(np.abs(zm + z)) / np.sqrt(np.mean(z ** 2)))


def test_an_observer_fitted_with_the_mirrors_reads_a_mirrored_manoeuvre_as_the_mirror_of_its_reading(campaign):
    cand = select.Candidate("linear yaw nu=5 ny=5", "linear", {}, lambda: LinearDVS(nu=5, ny=5, features="yaw"))
    kw = {"candidates": [cand], "corrections": (), "progress": False}
    with_mirror = select.identify(YAW_RATE, campaign, **kw)
    without = select.identify(YAW_RATE, campaign, mirror=False, **kw)
    names = [row["name"] for row in with_mirror.training["experiments"]]
    assert names == [row["name"] for row in without.training["experiments"]] and "e0" + SUFFIX not in names
    assert with_mirror.training["mirrored"]["experiments"] == 2 and without.training["mirrored"] is None
    assert set(with_mirror.training["mirrored"]["centres"]) == {"ay_sensor"}
    val = campaign["e2"]
    print("antisymmetry with the mirrors", _antisymmetry(with_mirror, val), "without", _antisymmetry(without, val))
    assert _antisymmetry(with_mirror, val) < 1e-6
    assert _antisymmetry(without, val) > 1e-2
