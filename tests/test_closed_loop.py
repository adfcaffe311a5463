"""Closed-loop verification with the physical sensors: plant, driver, ESP and
skyhook FMUs in the fmpy master (the figures go into the issue's note). The
skyhook's comfort against the passive sweep is in test_skyhook_comfort.py."""

from __future__ import annotations

import fmpy
import numpy as np
import pandas as pd
import pytest
from scipy import signal

from vsensor.cosim.master import simulate
from vsensor.cosim.metrics import fmvss126
from vsensor.cosim.metrics.iso2631 import weighted_rms
from vsensor.cosim.metrics.views import plant_log
from vsensor.cosim.run_scenario import characteristic_amplitude
from vsensor.cosim.scenarios import manoeuvres
from vsensor.cosim.scenarios.catalog import RunOptions
from vsensor.cosim.vehicle import Fault, FaultType, VehicleSetup, YawRateSource, vehicle_system

DEG = np.pi / 180.0


@pytest.fixture(scope="module")
def fmus(fmu_dir, fmu_path):
    for name in ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector"):
        fmu_path(name)
    return fmu_dir


@pytest.fixture(scope="module")
def A(fmus, tmp_path_factory) -> float:
    """FMVSS 126 characteristic amplitude of the plant, from slowly increasing steer both ways."""
    return characteristic_amplitude(VehicleSetup(), RunOptions(), fmus, tmp_path_factory.mktemp("sis"))


def _series(A: float, fmus, work, setup: VehicleSetup):
    results = []
    for direction in (1, -1):
        for k, sc in enumerate(manoeuvres.sine_with_dwell_series(A, direction=direction)):
            df = simulate(vehicle_system(sc, fmus, work / f"{direction:+d}_{k}", setup), progress=False)
            results.append(fmvss126.sine_with_dwell_result(plant_log(df), **dict(sc.metadata)))
    large = [r for r in results if r.amplitude >= 5 * A * (1 - 1e-9)]
    print(f"sine with dwell, ESP {'on' if setup.esp_enabled else 'off'}, A = {A / DEG:.1f} deg: {len(results)} runs "
          f"({results[0].amplitude / DEG:.1f} to {max(r.amplitude for r in results) / DEG:.1f} deg, both ways), "
          f"{sum(r.passed for r in results)} pass, {sum(r.spin for r in results)} spin; max ratio 1.000 s "
          f"{max(r.ratio_1000 for r in results):.3f}, 1.750 s {max(r.ratio_1750 for r in results):.3f}; "
          f"min displacement at >= 5 A {min(r.lateral_displacement for r in large):.2f} m")
    return results


def test_characteristic_amplitude_is_plausible(A):
    # a compact car with a steering ratio of 15 needs about 15-40 deg for 0.3 g at 80 km/h
    assert 10 * DEG < A < 40 * DEG


def test_sine_with_dwell_esp_off_fails_at_high_amplitude(A, fmus, tmp_path):
    results = _series(A, fmus, tmp_path, VehicleSetup(esp_enabled=False))
    high = [r for r in results if r.amplitude >= 6.5 * A * (1 - 1e-9)]
    assert high
    assert not any(r.passed for r in high), [(r.amplitude / A, r.ratio_1750, r.spin) for r in high]
    # each fails on stability, not on a technicality: it spins or exceeds the 1.75 s ratio
    assert all(r.spin or r.ratio_1750 > 0.20 for r in high)
    assert not fmvss126.series_passed(results)


def test_sine_with_dwell_esp_on_with_the_sensor_passes_every_amplitude(A, fmus, tmp_path):
    results = _series(A, fmus, tmp_path, VehicleSetup(esp_enabled=True, yaw_rate_source=YawRateSource.SENSOR))
    assert len(results) >= 2 * 10
    failed = [(r.direction, round(r.amplitude / A, 2), r.ratio_1000, r.ratio_1750, r.lateral_displacement, r.spin)
              for r in results if not r.passed]
    assert not failed
    assert fmvss126.series_passed(results)


def test_yaw_rate_sensor_fault_latches_limp_home(fmus, tmp_path):
    """A yaw-rate sensor stuck at zero on a step steer: with source auto the
    monitor declares it faulty and the ESP falls back (here to the plant's
    true yaw rate standing in for a virtual sensor)."""
    sc = manoeuvres.step_steer(40 * DEG)
    setup = VehicleSetup(yaw_rate_source=YawRateSource.AUTO,
                         faults=(Fault("esp.yaw_rate_sensor", FaultType.STUCK_VALUE, 1.2, 0.0, 0.0),),
                         extra_connections=(("plant.yaw_rate", "esp.yaw_rate_virtual"),))
    df = simulate(vehicle_system(sc, fmus, tmp_path, setup), progress=False)
    t = df["time"].to_numpy()
    assert not df["esp.limp_home"][t < 1.2].any()
    assert df["esp.limp_home"].iloc[-1]
    late = t > t[np.argmax(df["esp.limp_home"].to_numpy())] + 0.05
    np.testing.assert_allclose(df["esp.yaw_rate_used"][late], df["plant.yaw_rate"][late], atol=1e-9)


def test_exported_ssp_runs_in_fmpy_and_matches_the_harness(A, fmus, tmp_path):
    """The vehicle loop of a 6.5 A sine with dwell, exported with `export_system` + `save_ssp`,
    run by our master (loaded back from the .ssp) and by fmpy.ssp.simulate_ssp.

    simulate_ssp is Jacobi: every connection is delayed by one step, every connected input is 0
    over the first step, and its row labelled t_k holds the values at t_k+1.  Our master in
    coupling="jacobi" has exactly these semantics, so the two must agree to rounding: 1e-9 of
    each output's peak (the only difference is how the time is accumulated, t + h + h ... in
    simulate_ssp against t0 + k h here).

    Our default Gauss-Seidel run differs from simulate_ssp by the extra step of delay that Jacobi
    puts on the plant -> controller (sensor) connections (the controller -> plant ones are
    delayed in both): the ESP acts on sensor values h = 5 ms older, so the yaw rate behaves as if
    the control came h later and differs by about h max|dr/dt|; we allow twice that."""
    from fmpy.ssp.simulation import simulate_ssp
    from vsensor.cosim.run_scenario import export_system
    from vsensor.cosim.ssp import load_ssp, save_ssp, ssp_parameter_set
    options = RunOptions(A_deg=A / DEG, amplitude=6.5)
    ssp = save_ssp(export_system("sine-with-dwell", options, VehicleSetup(), fmus, tmp_path / "tables"),
                   tmp_path / "swd.ssp")
    system = load_ssp(ssp, tmp_path / "loaded")
    theirs = simulate_ssp(str(ssp), stop_time=system.stop_time, step_size=system.step_size,
                          parameter_set=ssp_parameter_set(system))
    n = len(theirs)

    jacobi = simulate(system, progress=False, coupling="jacobi")
    worst, compared = 0.0, 0
    for col in theirs.dtype.names[1:]:
        if col not in jacobi.columns:             # simulate_ssp also records the input connectors
            continue
        compared += 1
        a = jacobi[col].to_numpy(dtype=float)[1:n + 1]
        b = np.asarray(theirs[col], dtype=float)[:len(a)]
        worst = max(worst, float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-12)))
    print(f"SSP vs harness (jacobi): worst difference over {compared} outputs {worst:.1e} of the output's peak")
    assert compared > 30 and worst < 1e-9

    ours = simulate(system, progress=False)
    r_ours = ours["plant.yaw_rate"].to_numpy()
    r_theirs = np.asarray(theirs["plant.yaw_rate"])
    m = min(len(r_ours) - 1, n)
    tolerance = 2.0 * np.max(np.abs(np.diff(r_ours)))          # 2 h max|dr/dt|
    diff = np.max(np.abs(r_ours[1:m + 1] - r_theirs[:m]))
    print(f"SSP vs harness (gauss-seidel): max |r(t_k+1) - r_ssp(t_k)| = {diff:.4f} rad/s, tolerance "
          f"{tolerance:.4f} rad/s, peak |r| {np.max(np.abs(r_ours)):.3f} rad/s")
    assert np.max(np.abs(r_ours)) > 0.5          # a real manoeuvre, not a trivial match
    assert diff <= tolerance, (diff, tolerance)
    assert diff > 1e-6                           # Gauss-Seidel really is a different coupling


def quarter_car(df: pd.DataFrame, corner: str, fmus, settle: float) -> tuple[float, float]:
    """An independent figure for one corner: a linear quarter car (sprung mass = the corner's share
    of the static load less the unsprung mass, spring, tyre stiffness and damping of the plant's
    parameters, the damper as the equivalent linear damping sum(F v) / sum(v^2) of the plant's own
    damper force and velocity) driven by the road heights of the same run.
    Returns (ISO 2631 a_w of the sprung mass [m/s2], RMS dynamic tyre load [N]) after settle [s]."""
    md = fmpy.read_model_description(str(fmus / "VehiclePlant.fmu"))
    p = {v.name: float(v.start) for v in md.modelVariables if v.type == "Real" and v.start is not None}
    axle = "front" if corner[0] == "f" else "rear"
    share = (p["wheelbase"] - p["cog_to_front_axle"] if axle == "front" else p["cog_to_front_axle"]) / p["wheelbase"]
    mu = p[f"unsprung_mass_{axle}"]
    ms = p["mass"] * share / 2 - mu
    ks, kt, ct = p[f"spring_stiffness_{axle}"], p["tyre_vertical_stiffness"], p["tyre_vertical_damping"]
    t = df["time"].to_numpy()
    keep = t >= settle
    force, speed = df[f"plant.damper_force_{corner}"].to_numpy(), df[f"plant.suspension_velocity_{corner}"].to_numpy()
    c = abs(float(np.sum(force[keep] * speed[keep]) / np.sum(speed[keep] ** 2)))
    zr = df[f"driver.road_height_{corner}"].to_numpy()
    a = np.array([[0, 1, 0, 0], [-ks / ms, -c / ms, ks / ms, c / ms], [0, 0, 0, 1],
                  [ks / mu, c / mu, -(ks + kt) / mu, -(c + ct) / mu]])
    b = np.array([[0, 0], [0, 0], [0, 0], [kt / mu, ct / mu]])
    out = np.array([[-ks / ms, -c / ms, ks / ms, c / ms], [0, 0, -kt, -ct]])   # body acceleration, tyre force
    _, y, _ = signal.lsim(signal.StateSpace(a, b, out, np.array([[0, 0], [kt, ct]])),
                          np.c_[zr, np.gradient(zr, t)], t)
    load = y[keep, 1]
    return weighted_rms(y[:, 0], 1.0 / (t[1] - t[0]), settle=settle), float(np.std(load))


def test_catalogue_scenarios_run_in_closed_loop(fmus, tmp_path):
    """Every scenario of `vsensor run` runs in the loop and gives sane metrics (A given: 22.7 deg)."""
    from vsensor.cosim.run_scenario import run_scenario
    from vsensor.cosim.scenarios.catalog import CATALOG
    setup, opts = VehicleSetup(), RunOptions(A_deg=22.7, duration=None)
    got, runs = {}, {}
    for name in CATALOG:
        if name in ("sine-with-dwell", "slowly-increasing-steer"):
            continue                      # shown above
        runs[name] = run_scenario(name, opts, setup, fmus, tmp_path / name, plots=False)
        got[name] = runs[name].metrics["result"]
    lane = got["lane-change"]
    print(f"lane change 60 km/h, ESP on: completed {lane['completed']}, cones touched {lane['hits']}, "
          f"worst cone violation {lane['max_violation']:.3f} m")
    assert lane["completed"] and not lane["hit"] and lane["max_violation"] == 0.0
    circle = got["circle"]
    print(f"circle: understeer gradient {circle['understeer_gradient']:.4e} rad/(m/s2)")
    # single track at static loads: K = m/L (b/Cf - a/Cr) = 2.49e-3 rad/(m/s2) (the plant's
    # understeer_gradient, checked against the formula in test_plant_physics); steady turns give it
    # within 10 % at 0.2-0.3 g, and the circle's fit over 0.1-0.4 g adds the load transfer on the
    # load-sensitive tyres, which raises it (2.89e-3)
    assert 0.9 * 2.49e-3 < circle["understeer_gradient"] < 1.35 * 2.49e-3
    step = got["step-steer"]
    print(f"step steer: response time {step['yaw_rate']['response_time']:.3f} s, "
          f"overshoot {step['yaw_rate']['overshoot']:.3f}")
    assert 0.05 < step["yaw_rate"]["response_time"] < 0.5 and step["yaw_rate"]["overshoot"] < 0.5
    assert got["straight"]["max_abs_yaw_rate"] < 0.01
    bank = got["banked-road"]     # held in the lane on a 5 % cross-slope: no turn, yet ay_sensor reads the slope
    print(f"banked road 80 km/h: ay_sensor {bank['mean_ay_sensor_on_bank']:.3f} m/s2 (g sin(bank) "
          f"{bank['g_sin_bank']:.3f}), ay {bank['mean_ay_on_bank']:.3f} m/s2, steering "
          f"{bank['mean_steering_wheel_angle_on_bank'] / DEG:+.2f} deg")
    expected = 9.80665 * np.sin(bank["bank_angle"] + bank["mean_roll_on_bank"])
    assert abs(bank["mean_ay_sensor_on_bank"] - expected) < 0.05           # sensor bias and noise
    assert abs(bank["mean_ay_on_bank"]) < 0.02 and abs(bank["mean_yaw_rate_on_bank"]) < 0.002
    assert bank["mean_steering_wheel_angle_on_bank"] > 0.5 * DEG             # steers up the slope
    assert got["reversal-steer"]["max_abs_sideslip"] < 10 * DEG
    # ride and bump against a linear quarter car on the same road input: the tyre load is a wheel-hop
    # figure the quarter car gets to a few %; the body acceleration at a corner adds the pitch and
    # roll the quarter car lacks (front corners about 25 % above it, rear under 10 %)
    ride_settle = float(runs["ride"].scenario.metadata["settle_time"])
    bump_df = runs["bump"].results
    for corner in ("fl", "fr", "rl", "rr"):
        aw_qc, load_qc = quarter_car(runs["ride"].results, corner, fmus, ride_settle)
        load = got["ride"]["tyre_load"]["dynamic"][corner]
        aw = got["ride"]["a_w"].get(f"body_accel_{corner}")
        print(f"ride class C 80 km/h {corner}: dynamic tyre load {load:.0f} N (quarter car {load_qc:.0f} N)"
              + (f", a_w {aw:.3f} m/s2 (quarter car {aw_qc:.3f} m/s2)" if aw is not None else ""))
        assert 0.9 < load / load_qc < 1.1, corner
        if aw is not None:
            assert 0.9 < aw / aw_qc < 1.4, corner
        # the whole bump record: the metric's 1 s settling skips the front wheels' impact at 0.9 s
        _, bump_qc = quarter_car(bump_df, corner, fmus, 0.0)
        bump = float(np.std(bump_df[f"plant.normal_force_{corner}"]))
        print(f"bump {corner}: dynamic tyre load {bump:.0f} N (quarter car {bump_qc:.0f} N)")
        assert 0.85 < bump / bump_qc < 1.15, corner
        if corner[0] == "r":
            assert 0.85 < got["bump"]["tyre_load"]["dynamic"][corner] / quarter_car(bump_df, corner, fmus, 1.0)[1] < 1.15
    split = got["split-mu"]
    print(f"split-mu braking 80 km/h: stopping distance {split['stopping_distance']:.1f} m, "
          f"max heading change {split['max_abs_yaw'] / DEG:.0f} deg")
    assert split["stopping_distance"] > 0
    assert split["max_abs_yaw"] < 90 * DEG       # anti-lock plus yaw control: no spin (driver does not steer)


def test_lane_change_entry_speed_sweep(fmus, tmp_path):
    """The preview driver passes the ISO 3888-2 lane change (ESP on) without a cone at 50 to 60 km/h; at
    70 km/h (about 9.5 m/s^2 on the planned path, beyond the tyres on a coasting car) it touches cones."""
    from vsensor.cosim.speed_sweep import highest_clean_speed, lane_change_sweep
    sweep = lane_change_sweep(fmus, [50.0, 55.0, 60.0, 70.0], work=tmp_path, progress=False)
    print(sweep.to_string(index=False))
    assert sweep["clean"].tolist() == [True, True, True, False]
    assert (sweep["max_violation"][:3] == 0.0).all() and sweep["max_violation"].iloc[3] > 0.05
    assert highest_clean_speed(sweep) == 60.0
    assert np.isnan(highest_clean_speed(sweep.iloc[[3]]))          # the slowest run failed
