"""The identification dataset format: round trip, validation messages, a user's own CSV."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from vsensor.identify.dataset import (DatasetError, Experiment, import_table, load_dataset, save_experiment,
                                      write_index)
from vsensor.identify.design import default_design


def _experiment(name: str = "e1", split: str = "train", n: int = 50) -> Experiment:
    t = np.arange(n) * 0.005
    data = pd.DataFrame({"time": t, "yaw_rate_sensor": np.sin(t), "wheel_speed_fl": 70 + t})
    units = {"time": "s", "yaw_rate_sensor": "rad/s", "wheel_speed_fl": "rad/s"}
    return Experiment(name, data, split, 0.005, units, {"manoeuvre": "test"}, {"mass": 1400.0}, 3, ("x",))


def test_round_trip(tmp_path):
    a, b = _experiment("a"), _experiment("b", "test")
    for e in (a, b):
        save_experiment(e, tmp_path)
    write_index(tmp_path, ["a", "b"])
    ds = load_dataset(tmp_path)
    assert ds.names() == ["a", "b"]
    assert ds.split("test").names() == ["b"]
    back = ds["a"]
    np.testing.assert_array_equal(back.data.to_numpy(), a.data.to_numpy())
    assert back.units == a.units and back.parameters == {"mass": 1400.0} and back.tags == ("x",)
    assert back.data.attrs["units"]["yaw_rate_sensor"] == "rad/s"


@pytest.mark.parametrize("change, message", [
    (lambda d, u: (d.assign(time=d.time * 1.5), u), "not uniform"),
    (lambda d, u: (d, {k: v for k, v in u.items() if k != "wheel_speed_fl"}), "no unit for column(s) wheel_speed_fl"),
    (lambda d, u: (d.assign(yaw_rate_sensor=np.r_[np.nan, d.yaw_rate_sensor[1:]]), u), "non-finite"),
])
def test_experiment_validation_names_the_problem(change, message):
    e = _experiment()
    data, units = change(e.data, dict(e.units))
    with pytest.raises(DatasetError, match=message.replace("(", r"\(").replace(")", r"\)")):
        Experiment("bad", data, "train", 0.005, units)


def test_bad_split_and_metadata(tmp_path):
    with pytest.raises(DatasetError, match="split 'training'"):
        Experiment("e", _experiment().data, "training", 0.005, _experiment().units)
    save_experiment(_experiment("e"), tmp_path)
    meta = json.loads((tmp_path / "e.json").read_text())
    meta["version"] = 99
    (tmp_path / "e.json").write_text(json.dumps(meta))
    with pytest.raises(DatasetError, match="'version' = 99"):
        load_dataset(tmp_path)


def test_user_csv_with_other_column_names(tmp_path):
    """A measured log with its own names and a 10 ms grid becomes a dataset experiment."""
    t = np.arange(0, 2.0, 0.01)
    pd.DataFrame({"t_s": t, "SAS_Angle": 0.1 * np.sin(t), "YawRate_IMU": 0.02 * t}).to_csv(tmp_path / "log.csv", index=False)
    e = import_table(tmp_path / "log.csv", {"SAS_Angle": "steering_wheel_angle_sensor", "YawRate_IMU": "yaw_rate_sensor"},
                     {"steering_wheel_angle_sensor": "rad", "yaw_rate_sensor": "rad/s"}, "drive1", "test",
                     time_column="t_s")
    assert e.sample_time == pytest.approx(0.01)
    assert list(e.data.columns) == ["time", "steering_wheel_angle_sensor", "yaw_rate_sensor"]
    np.testing.assert_allclose(e.column("yaw_rate_sensor"), 0.02 * t[: len(e.data)], atol=1e-12)
    with pytest.raises(DatasetError, match="no column\\(s\\) Speed"):
        import_table(tmp_path / "log.csv", {"Speed": "vx"}, {"vx": "m/s"}, "d", "test", time_column="t_s")


def test_design_splits_are_whole_experiments_and_tests_held_out():
    design = default_design()
    names = [s.name for s in design]
    assert len(names) == len(set(names))
    test = [s for s in design if s.split == "test"]
    train = [s for s in design if s.split != "test"]
    # every test experiment differs from each training/validation one in what defines it
    keys = {(s.manoeuvre, s.args, s.variant) for s in train}
    assert all((s.manoeuvre, s.args, s.variant) not in keys for s in test)
    assert {"yaw-rate", "modal"} <= {k for s in test for k in s.sensors}
    assert any("radius_mismatch" in s.tags for s in test)
