"""The identified yaw-rate observer in the closed vehicle loop: the ESP on the virtual yaw rate
against the ESP on the sensor (sine with dwell), and the limp-home campaign's machinery (a stuck
sensor detected, auto mode passing where the sensor-only ESP fails, no monitor alarm on severe
fault-free runs, an offset of 10 deg/s detected within 100 ms).

The observer is identified here from the yaw-rate experiments of the quick campaign (collected on
the plant; its train and validation splits) with one fixed structure, then packaged: a real YawRateObserver.fmu, smaller than the
default one."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from vsensor.cosim import limp_home as lh
from vsensor.cosim.master import simulate
from vsensor.cosim.scenarios import manoeuvres
from vsensor.cosim.units import DEG
from vsensor.cosim.vehicle import YAW_OBSERVER, Observers, VehicleSetup, YawRateSource, vehicle_system
from vsensor.cosim.virtual_esp import sine_with_dwell_agreement, sine_with_dwell_comparison

#: the plant's characteristic amplitude with the default parameters (test_closed_loop finds it)
A = 22.7 * DEG


@pytest.fixture(scope="module")
def observers(loop_fmus, tmp_path_factory) -> Observers:
    from vsensor.cosim.observer_fmu import package
    from vsensor.identify.collect import collect
    from vsensor.identify.design import default_design
    from vsensor.identify.select import identify, lpv_candidates
    from vsensor.identify.signals import kind
    design = [e for e in default_design(quick=True) if "yaw-rate" in e.sensors and e.split != "test"]
    data = collect(tmp_path_factory.mktemp("yaw_data"), loop_fmus, design, progress=False).dataset
    spec = identify(kind("yaw-rate"), data, candidates=lpv_candidates(orders=(10,), features="yaw"), progress=False)
    out = tmp_path_factory.mktemp("observers")
    package(spec, out / "YawRateObserver.fmu")
    return Observers.from_dir(out)


def test_observer_mode_needs_observer_fmus():
    with pytest.raises(ValueError, match="needs observer FMUs"):
        VehicleSetup(virtual_sensors="observer")
    with pytest.raises(ValueError, match="not a file"):
        Observers(yaw_rate="no/such/YawRateObserver.fmu")


def test_observer_in_the_loop_tracks_the_yaw_rate_on_a_step_steer(loop_fmus, observers, tmp_path):
    """The observer on the plant's sensors in the loop: within the seed's 3 deg/s straight-line
    tolerance before the step, and its estimate is what the ESP uses with yaw_rate_source virtual."""
    sc = manoeuvres.step_steer(manoeuvres.step_steer_angle(A))
    setup = VehicleSetup(yaw_rate_source=YawRateSource.VIRTUAL, virtual_sensors="observer", observers=observers)
    df = simulate(vehicle_system(sc, loop_fmus, tmp_path, setup), progress=False)
    t = df["time"].to_numpy()
    est, truth = df[f"{YAW_OBSERVER}.yaw_rate_virtual"].to_numpy(), df["plant.yaw_rate"].to_numpy()
    straight = (t > 0.3) & (t < 1.0)
    print(f"step steer: |virtual - true| before the step max {np.max(np.abs(est - truth)[straight]) / DEG:.2f} deg/s, "
          f"RMS over the run {np.sqrt(np.mean((est - truth) ** 2)) / DEG:.2f} deg/s")
    assert np.max(np.abs(est - truth)[straight]) < 3.0 * DEG
    np.testing.assert_allclose(df["esp.yaw_rate_used"].to_numpy(), est, atol=1e-12)
    assert np.sqrt(np.mean((est - truth) ** 2)) < 3.0 * DEG


def test_virtual_esp_sine_with_dwell_matches_the_sensor_esp(loop_fmus, observers, tmp_path):
    """FMVSS 126 at 3 A and 6.5 A to the left: the ESP on the virtual yaw rate passes where the
    sensor-based one does, its ratios within 5 points; at 3 A its first peak within 10 %."""
    import pandas as pd
    runs = []
    for amplitude in (3.0, 6.5):
        sc = manoeuvres.sine_with_dwell(A, amplitude)
        for source in ("sensor", "virtual"):
            from vsensor.cosim.metrics import fmvss126
            from vsensor.cosim.metrics.views import plant_log
            from vsensor.cosim.virtual_esp import setup_for
            df = simulate(vehicle_system(sc, loop_fmus, tmp_path / f"{source}{amplitude}", setup_for(source, observers)),
                          progress=False)
            r = fmvss126.sine_with_dwell_result(plant_log(df), **dict(sc.metadata))
            runs.append({"source": source, "direction": 1, "amplitude_A": amplitude, "amplitude": r.amplitude / DEG,
                         "ratio_1000": r.ratio_1000, "ratio_1750": r.ratio_1750,
                         "peak_yaw_rate": r.peak_yaw_rate / DEG, "passed": bool(r.passed)})
    agree = sine_with_dwell_agreement(pd.DataFrame(runs))
    print(agree.to_string(index=False))
    assert agree["passed_sensor"].all() and agree["passed_virtual"].all()
    assert (agree[["d_ratio_1000_points", "d_ratio_1750_points"]].abs() <= 5.0).all().all()
    low = agree[agree["amplitude_A"] == 3.0].iloc[0]
    assert abs(low["peak_ratio"] - 1.0) <= 0.10


def test_virtual_esp_on_low_friction_uses_the_free_axle_while_braking_a_wheel(loop_fmus, observers, tmp_path):
    """Sine with dwell at 6.5 A on friction 0.5, ESP on the virtual yaw rate: with
    braked_axle_kinematic (the default) the car is stable by FMVSS 126 (both yaw-rate ratios, no
    spin), and while the controller brakes a wheel of one axle the yaw rate it uses (the other
    axle's kinematic one) is closer to the truth than the observer's estimate is. (This test's small
    observer makes the controller brake early, so the run falls short of the responsiveness
    criterion; the shipped observer's series is in the closing figures of esp-compare --friction
    0.5.)"""
    import dataclasses
    from vsensor.cosim.metrics import fmvss126
    from vsensor.cosim.metrics.views import plant_log
    from vsensor.cosim.virtual_esp import setup_for
    sc = manoeuvres.sine_with_dwell(A, 6.5, friction=0.5)
    results = {}
    for flag in (True, False):
        setup = dataclasses.replace(setup_for("virtual", observers), esp={"braked_axle_kinematic": flag})
        df = simulate(vehicle_system(sc, loop_fmus, tmp_path / str(flag), setup), progress=False)
        results[flag] = (df, fmvss126.sine_with_dwell_result(plant_log(df), **dict(sc.metadata)))
        r = results[flag][1]
        print(f"mu 0.5, 6.5 A, braked_axle_kinematic {flag}: ratios {r.ratio_1000:.3f} / {r.ratio_1750:.3f}, "
              f"max sideslip {np.degrees(r.max_sideslip):.1f} deg, spin {r.spin}, passed {r.passed}")
    df, r = results[True]
    on = df["esp.braked_axle_kinematic_active"].to_numpy(bool)
    truth = df["plant.yaw_rate"].to_numpy()
    used = np.abs(df["esp.yaw_rate_used"].to_numpy() - truth)[on]
    est = np.abs(df[f"{YAW_OBSERVER}.yaw_rate_virtual"].to_numpy() - truth)[on]
    print(f"kinematic in use {on.mean():.1%} of the run; mean |error| there: used {np.mean(used) / DEG:.2f}, "
          f"estimate {np.mean(est) / DEG:.2f} deg/s")
    assert r.yaw_1000_ok and r.yaw_1750_ok and not r.spin
    assert on.any() and np.mean(used) < 0.5 * np.mean(est)
    assert not results[False][0]["esp.braked_axle_kinematic_active"].to_numpy(bool).any()


def test_comparison_table_has_both_sources(loop_fmus, observers, tmp_path):
    df = sine_with_dwell_comparison(A, loop_fmus, observers, tmp_path, directions=(1,), progress=False)
    assert set(df["source"]) == {"sensor", "virtual"}
    assert len(df) == 2 * len(manoeuvres.sine_with_dwell_amplitudes(A))
    assert df.attrs["units"]["peak_yaw_rate"] == "deg/s"


def test_stuck_at_zero_is_detected_and_auto_mode_passes_where_the_sensor_esp_fails(loop_fmus, observers, tmp_path):
    """A yaw-rate sensor stuck at zero during a step steer is detected within 100 ms; during the
    6.5 A sine with dwell the ESP in auto mode (falling back to the observer) passes, the ESP on the
    stuck sensor alone fails."""
    stuck = next(f for f in lh.fault_cases() if f.name == "stuck-zero")
    specs = [lh.RunSpec("sine with dwell", 1.0, stuck, "during"),
             lh.RunSpec("sine with dwell", 1.0, stuck, "during", source=YawRateSource.SENSOR),
             lh.RunSpec("step steer", 1.0, stuck, "during"),
             lh.RunSpec("step steer", 1.0), lh.RunSpec("straight", 1.0)]
    df = lh.run_campaign(specs, loop_fmus, {"ay": observers}, A, tmp_path, progress=False)
    print(df.drop(columns=["error"]).to_string(index=False))
    auto, sensor, step, *free = (df.iloc[k] for k in range(len(df)))
    # the step steer: detected within 100 ms of the fault, limp-home, the car stable
    assert step["detected"] and step["limp_home"] and not step["alarm_before_fault"]
    assert 0.0 <= step["detection_time"] <= 0.100
    assert step["passed"]
    # the sine with dwell: detected, no alarm before the fault, limp-home, and the car passes; on
    # the stuck sensor alone it fails
    assert auto["detected"] and not auto["alarm_before_fault"]
    assert auto["limp_home"] and auto["passed"]
    assert not sensor["passed"]
    for run in free:                   # no false alarm on the fault-free step steer and straight run
        assert not run["alarm_before_fault"] and not run["limp_home"] and run["passed"]
    rescued = lh.auto_against_sensor(df)
    assert rescued["auto_rescues"].all()


def test_no_false_alarm_on_severe_fault_free_runs_with_the_observer_in_the_loop(loop_fmus, observers, tmp_path):
    """Auto mode, the observer in the loop: the monitor (physical references, the observer only
    where neither is trusted and while valid) raises no alarm on the 6.5 A sine with dwell both ways
    at mu 1 and at mu 0.5, nor on the lane change at both frictions, though the observer leaves its
    domain on some of them; the car passes each."""
    specs = [lh.RunSpec(name, mu) for name in ("sine with dwell", "lane change") for mu in (1.0, 0.5)]
    df = lh.run_campaign(specs, loop_fmus, {"ay": observers}, A, tmp_path, progress=False)
    right = lh.run_one(lh.RunSpec("sine with dwell", 1.0), loop_fmus, {"ay": observers}, A, tmp_path / "right",
                       scenario=manoeuvres.sine_with_dwell(A, 6.5, direction=-1))
    df = pd.concat([df, pd.DataFrame([right])], ignore_index=True)
    print(df[["manoeuvre", "friction", "alarm_before_fault", "sensor_fault_time", "observer_invalid_time",
              "passed", "max_sideslip"]].to_string(index=False))
    assert df["error"].eq("").all()
    assert not df["alarm_before_fault"].any() and not df["limp_home"].any()
    assert df["passed"].all()
    assert df["observer_invalid_time"].max() > 0.0      # the observer did leave its domain


@pytest.mark.parametrize("manoeuvre", ["straight", "step steer"])
def test_offset_of_10_deg_s_is_detected_within_100_ms_with_the_observer_in_the_loop(loop_fmus, observers, tmp_path,
                                                                                    manoeuvre):
    """An offset of 10 deg/s before and during straight driving and the step steer: detected within
    100 ms of its onset, no alarm before it, limp-home and a stable car; the fault-free twin quiet."""
    offset = next(f for f in lh.fault_cases() if f.name == "offset-10")
    specs = [lh.RunSpec(manoeuvre, 1.0, offset, t) for t in ("before", "during")] + [lh.RunSpec(manoeuvre, 1.0)]
    df = lh.run_campaign(specs, loop_fmus, {"ay": observers}, A, tmp_path, progress=False)
    print(df[["manoeuvre", "timing", "detected", "detection_time", "error_onset", "detection_latency",
              "alarm_before_fault", "limp_home", "passed"]].to_string(index=False))
    faulty, free = df.iloc[:2], df.iloc[2]
    assert not free["alarm_before_fault"] and not free["limp_home"]
    assert faulty["detected"].all() and faulty["limp_home"].all() and faulty["passed"].all()
    assert not faulty["alarm_before_fault"].any()
    assert (faulty["error_onset"] <= 0.01).all()       # an offset errs at once
    assert (faulty["detection_latency"] <= 0.100 + 1e-9).all()


def test_a_limp_home_run_past_its_timeout_is_a_failed_row_that_says_so(loop_fmus, observers, tmp_path):
    spec = lh.RunSpec("sine with dwell", 1.0)
    row = lh.run_one(spec, loop_fmus, {"ay": observers}, A, tmp_path, timeout=1e-6)
    assert row["passed"] is False and str(row["error"]).startswith("timeout: ") and "time budget" in str(row["error"])
    assert lh.run_one(spec, loop_fmus, {"ay": observers}, A, tmp_path / "again")["error"] == ""


def test_limp_home_runs_on_a_dask_cluster_give_the_rows_of_the_plain_loop(loop_fmus, observers, tmp_path):
    """The same runs as tasks on a LocalCluster of two worker processes (the FMUs shipped to the
    workers, no shared folder needed) give the same rows, in the same order, as the plain loop."""
    from vsensor.cosim.limp_home_cluster import cluster_runner
    offset = next(f for f in lh.fault_cases() if f.name == "offset-10")
    specs = [lh.RunSpec("step steer", 1.0, offset, "during"), lh.RunSpec("straight", 1.0),
             lh.RunSpec("step steer", 1.0, offset, "before", observer="no-ay", ay_failed=True)]
    obs = {"ay": observers, "no-ay": observers}
    plain = lh.run_campaign(specs, loop_fmus, obs, A, tmp_path / "plain", progress=False)
    with cluster_runner(loop_fmus, obs, A, workers=2, progress=False) as run:
        dask = lh.run_campaign(specs, loop_fmus, obs, A, tmp_path / "dask", runner=run)
    print(dask[["manoeuvre", "timing", "observer", "detected", "detection_time", "passed", "error"]].to_string())
    assert dask["error"].eq("").all()
    pd.testing.assert_frame_equal(plain, dask)


def test_campaign_specs_cover_faults_manoeuvres_frictions_and_observers():
    specs = lh.fault_specs()
    faults, cases = lh.fault_cases(), lh.manoeuvre_cases()
    assert len(specs) == 2 * 2 * len(cases) * len(faults) * 2
    assert {s.observer for s in specs} == {"ay", "no-ay"}
    assert all(s.ay_failed == (s.observer == "no-ay") for s in specs)
    assert {f.name for f in faults} >= {"stuck-zero", "stuck-last", "offset-5", "offset-10", "drift-2", "noise-5",
                                        "dropout", "sign-flip", "gain-0.5"}
    assert sum(d.scenario.stop_time for d in lh.fault_free_drives(A)) >= 30 * 60
    with pytest.raises(ValueError, match="timing"):
        lh.RunSpec("straight", 1.0, faults[0], "none")


def test_cli_runs_the_observer_in_the_loop(loop_fmus, observers, tmp_path, capsys):
    import json
    from vsensor.cli import main
    out = tmp_path / "run"
    common = ["run", "step-steer", "--A", "22.7", "--yaw-source", "virtual", "--fmus", str(loop_fmus), "--no-plots"]
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(common + ["--virtual-sensors", "observer", "--observer-fmus", str(empty), "--out", str(out)]) == 2
    assert "holds neither YawRateObserver.fmu" in capsys.readouterr().err
    folder = str(observers.yaw_rate.parent)
    assert main(common + ["--virtual-sensors", "observer", "--observer-fmus", folder, "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["setup"]["virtual_sensors"] == "observer"
    assert metrics["setup"]["observers"]["yaw_rate"].endswith("YawRateObserver.fmu")
    assert main(common + ["--virtual-sensors", "truth", "--observer-fmus", folder, "--out", str(out)]) == 2
