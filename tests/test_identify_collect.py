"""The identification campaign on the real plant FMU: a small design collected through the
harness, its files, the reuse on a rerun, and the off-line modal reference against the truth."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from vsensor.identify.collect import collect
from vsensor.identify.dataset import load_dataset
from vsensor.identify.design import Dampers, ExperimentSpec, Variant, default_design
from vsensor.identify.scores import fit_percent, highpass

KMH = 1 / 3.6


def _design() -> list[ExperimentSpec]:
    return [
        ExperimentSpec("rs", "random_steer", (("ay_rms", 1.5), ("duration", 4.0), ("friction", 0.8),
                                              ("seed", 3), ("speed", 25.0)), "train", ("yaw-rate",),
                       variant=Variant(radius_factor=(1.004, 1.0, 0.997, 1.0), payload=120.0)),
        ExperimentSpec("road", "ride", (("duration", 5.0), ("road_class", "C"), ("seed", 5), ("speed", 20.0)),
                       "test", ("modal",), dampers=Dampers("random", 0.9, 0.4, 4)),
    ]


@pytest.fixture(scope="module")
def collected(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("data")
    return out, collect(out, fmu_dir, _design(), progress=False)


def test_files_and_metadata(collected):
    out, result = collected
    assert result.ran == ("rs", "road") and not result.failed
    meta = json.loads((out / "rs.json").read_text())
    assert meta["split"] == "train" and meta["sample_time"] == 0.005
    assert meta["units"]["wheel_speed_fl"] == "rad/s" and meta["units"]["damper_current_fl"] == "A"
    # the variant's parameters are recorded: radius factors and payload on the plant's defaults
    assert meta["parameters"]["mass"] > 1300 and "rolling_radius_fl" in meta["parameters"]
    assert json.loads((out / "index.json").read_text())["experiments"] == ["road", "rs"]


def test_rerun_reuses_and_a_changed_spec_reruns(collected, fmu_dir):
    out, _ = collected
    again = collect(out, fmu_dir, _design(), progress=False)
    assert again.reused == ("rs", "road") and again.ran == ()
    changed = _design()
    changed[0] = ExperimentSpec(**{**changed[0].__dict__, "args": (("ay_rms", 1.0), *changed[0].args[1:])})
    assert collect(out, fmu_dir, changed, progress=False).ran == ("rs",)


def test_random_currents_vary_and_modal_reference_matches_truth(collected):
    out, _ = collected
    e = load_dataset(out)["road"]
    i = e.column("damper_current_fl")
    assert np.std(i) > 0.2 and np.ptp(i) > 0.8        # white noise of 0.4 A around 0.9 A
    k = int(1.0 / e.sample_time)
    for ref, true in (("heave_velocity_reference", "heave_velocity"), ("roll_rate_reference", "roll_rate"),
                      ("pitch_rate_reference", "pitch_rate")):
        fit = fit_percent(highpass(e.column(ref), 0.005)[k:], highpass(e.column(true), 0.005)[k:])
        print(f"off-line reference {ref}: fit {fit:.1f} % against the truth")
        assert fit > 85.0


def test_default_design_size():
    full, quick = default_design(), default_design(quick=True)
    assert len(quick) < len(full) / 2
    assert {s.split for s in quick} == {"train", "validation", "test"}


def test_cli_collect_refuses_a_file(tmp_path):
    f = tmp_path / "x"
    f.write_text("")
    r = subprocess.run([sys.executable, "-m", "vsensor", "collect", "--out", str(f), "--quick"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "is a file, not a folder" in r.stderr


def test_driver_plays_the_road_by_time_on_a_rig(fmu_dir, tmp_path):
    """road_by_time: the front wheels see the road table at time t, the rear ones rig_rear_delay later,
    whatever the car's speed (here standing still)."""
    from fmpy import simulate_fmu
    t = np.linspace(0.0, 4.0, 401)
    import pandas as pd
    pd.DataFrame({"distance": t, "height_left": 0.01 * np.sin(2 * np.pi * t), "height_right": -0.01 * t,
                  "friction_left": 1.0, "friction_right": 1.0}).to_csv(tmp_path / "road.csv", index=False)
    res = simulate_fmu(str(fmu_dir / "Driver.fmu"), stop_time=3.0, step_size=0.005, output_interval=0.005,
                       start_values={"road_file": str(tmp_path / "road.csv"), "road_by_time": True,
                                     "rig_rear_delay": 0.25},
                       output=["road_height_fl", "road_height_fr", "road_height_rl"])
    time = res["time"]
    np.testing.assert_allclose(res["road_height_fl"], 0.01 * np.sin(2 * np.pi * time), atol=2e-5)
    np.testing.assert_allclose(res["road_height_fr"], -0.01 * time, atol=1e-9)
    late = time >= 0.25
    np.testing.assert_allclose(res["road_height_rl"][late], 0.01 * np.sin(2 * np.pi * (time[late] - 0.25)), atol=2e-5)


def test_rig_and_bank_experiments(fmu_dir, tmp_path):
    design = [s for s in default_design() if s.name in ("rig_roll", "test_bank_straight_120_+5%")]
    design = [ExperimentSpec(**{**s.__dict__, "args": tuple((k, 4.0 if k == "duration" else v) for k, v in s.args)})
              for s in design]
    ds = collect(tmp_path, fmu_dir, design, progress=False).dataset
    rig = ds["rig_roll"]
    assert np.max(np.abs(rig.column("vx"))) < 0.05                       # standing on the rig
    assert np.std(rig.column("roll_rate")) > 5 * np.std(rig.column("heave_velocity")) / 1.5   # roll mode excited
    bank = ds["test_bank_straight_120_+5%"].data
    on = bank["time"] > 3.0
    # on a left-high 5 % cross-slope the accelerometer reads about g sin(bank) while the car goes straight
    assert bank.loc[on, "ay_sensor"].mean() == pytest.approx(9.80665 * np.sin(np.arctan(0.05)), rel=0.15)
    assert abs(bank.loc[on, "ay"].mean()) < 0.05


def test_experiments_collected_with_other_fmus_are_rerun(collected, fmu_dir, tmp_path):
    """The reuse check covers the FMUs: metadata recorded with another FMU signature is collected again."""
    out, _ = collected
    collect(out, fmu_dir, _design()[:1], progress=False)
    assert collect(out, fmu_dir, _design()[:1], progress=False).reused == ("rs",)
    meta = json.loads((out / "rs.json").read_text())
    meta["scenario"]["fmus"] = "0123456789abcdef"
    (out / "rs.json").write_text(json.dumps(meta))
    assert collect(out, fmu_dir, _design()[:1], progress=False).ran == ("rs",)
