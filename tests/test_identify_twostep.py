"""The two-step baseline (vehicle model + Kalman filter): cornering stiffnesses identified from
data of the real plant FMU, filter convergence on a synthetic single-track run with known noise,
and the structure round trip."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from vsensor.identify.collect import collect
from vsensor.identify.dataset import Dataset, Experiment
from vsensor.identify.design import KMH, Dampers, ExperimentSpec, _args
from vsensor.identify.select import for_sensor
from vsensor.identify.signals import YAW_RATE, YAW_RATE_NO_AY
from vsensor.identify.structures import from_structure
from vsensor.identify.twostep import ekf
from vsensor.identify.twostep.measure import YawSignals
from vsensor.identify.twostep.single_track import simulate
from vsensor.identify.twostep.vehicle import axle_cornering_stiffness, plant_defaults
from vsensor.identify.twostep.yaw_filters import SingleTrackEKF, SingleTrackKalman, YawNoise, design_gains, filter_run, nominal_model

H = 0.005
DEG = np.pi / 180


def _spec(name: str, speed_kmh: float, seed: int, split: str) -> ExperimentSpec:
    return ExperimentSpec(name, "random_steer", _args(speed=speed_kmh * KMH, ay_rms=2.0, duration=7.0, seed=seed),
                          split, ("yaw-rate",), ("random",), dampers=Dampers("passive", 0.8))


@pytest.fixture(scope="module")
def plant_data(fmu_path, tmp_path_factory) -> Dataset:
    """Three short random-steer runs of the real plant (default vehicle) through the harness."""
    fmu_dir = fmu_path("VehiclePlant").parent
    fmu_path("Driver"), fmu_path("EspController")
    design = [_spec("rs_a", 50, 11, "train"), _spec("rs_b", 100, 12, "train"), _spec("rs_c", 80, 13, "validation")]
    res = collect(tmp_path_factory.mktemp("twostep_data"), fmu_dir, design, progress=False)
    assert not res.failed, res.failed
    return res.dataset


def test_cornering_stiffness_identified_from_plant_data(plant_data: Dataset) -> None:
    est = SingleTrackKalman(parameters="identified", tune=False).fit(plant_data, YAW_RATE)
    cf, cr = axle_cornering_stiffness(plant_defaults())
    print(f"identified Cf {est.model_.cf:.0f} (plant {cf:.0f}), Cr {est.model_.cr:.0f} (plant {cr:.0f}) N/rad, "
          f"ay gain {est.model_.ay_gain:.3f}, {est.identification_}")
    # the plant's tyres relax (0.4 m) and the body rolls: a linear single-track fit lands within 15 %
    assert est.model_.cf == pytest.approx(cf, rel=0.15)
    assert est.model_.cr == pytest.approx(cr, rel=0.15)
    assert est.model_.understeer_gradient == pytest.approx(nominal_model(plant_defaults()).understeer_gradient,
                                                           rel=0.3)
    # and the identified filter tracks the plant's true yaw rate on the held-out run
    val = plant_data["rs_c"]
    z = est.predict(val)[:, 0]
    err = (z - val.column("yaw_rate"))[100:]
    print(f"held-out RMS error {np.sqrt(np.mean(err ** 2)) / DEG:.3f} deg/s")
    assert np.sqrt(np.mean(err ** 2)) < 1.0 * DEG


def _synthetic(n: int, seed: int, bias_front: float, bias_rear: float, ay_bias: float):
    """A single-track run of the exact plant model with known sensor noise and offsets."""
    rng = np.random.default_rng(seed)
    model = nominal_model(plant_defaults())
    t = np.arange(n) * H
    v = 20.0 + 5.0 * np.sin(2 * np.pi * t / 20.0)
    delta = 0.02 * np.sin(2 * np.pi * 0.4 * t) * (t > 2.0) + 0.01 * np.sin(2 * np.pi * 1.3 * t) * (t > 4.0)
    x = simulate(model, delta[None], v[None], H)[0]
    s_ay, s_kin = 0.06, 0.0065
    sig = YawSignals(delta=delta, v=v, ay=model.ay_gain * x[:, 2] + ay_bias + s_ay * rng.standard_normal(n),
                     r_front=x[:, 1] + v * bias_front + s_kin * rng.standard_normal(n),
                     r_rear=x[:, 1] + v * bias_rear + s_kin * rng.standard_normal(n),
                     front_valid=np.ones(n, bool), rear_valid=np.ones(n, bool))
    noise = YawNoise(q_vy=1e-4, q_r=1e-4, q_bias=1e-9, q_ay_bias=1e-7, r_ay=s_ay ** 2, r_kin=s_kin ** 2)
    return model, sig, x, noise


def test_kalman_filter_converges_on_synthetic_single_track() -> None:
    n = 6000
    bf, br, bay = 0.003, -0.002, 0.15      # kinematic offsets [rad/m] (0.4 % radius mismatch), ay offset
    model, sig, x, noise = _synthetic(n, 3, bf, br, bay)
    gains = design_gains(model, noise, True, H)
    xf = filter_run(gains, sig, True, warm_up=200)
    late = slice(n // 2, None)
    err = xf[late, 1] - x[late, 1]
    rms = np.sqrt(np.mean(err ** 2))
    raw = np.sqrt(np.mean((sig.r_rear[late] - sig.v[late] * br - x[late, 1]) ** 2))
    print(f"yaw-rate RMS error {rms / DEG:.3f} deg/s (one kinematic measurement alone {raw / DEG:.3f}); "
          f"offsets {xf[-1, 2]:.5f} {xf[-1, 3]:.5f} rad/m, ay {xf[-1, 4]:.3f} m/s2")
    assert rms < 0.35 * raw                          # the filter beats a single kinematic yaw rate
    assert abs(np.mean(err)) < 0.05 * DEG            # and has no offset: it learnt the radius mismatch
    assert xf[-1, 2] == pytest.approx(bf, abs=2e-4)
    assert xf[-1, 3] == pytest.approx(br, abs=2e-4)
    assert xf[-1, 4] == pytest.approx(bay, abs=0.03)
    # without learning the offsets (no bias states' process noise, prior zero) the error stays
    assert abs(np.mean(sig.r_rear[late] - x[late, 1])) > 10 * abs(np.mean(err))


def test_scanned_filter_equals_the_step_by_step_recursion() -> None:
    """The stationary part of kalman.run is a prefix scan: it must equal x_k+1 = F_k x_k + g_k
    stepped one sample at a time, on a scheduled, invalid-masked run."""
    from vsensor.identify.twostep import kalman
    n = 3001
    model, sig, x, noise = _synthetic(n, 5, 0.002, -0.001, 0.1)
    gains = design_gains(model, noise, True, H)
    y = np.column_stack([sig.ay, sig.r_front, sig.r_rear])[:, : gains.C.shape[1]]
    rng = np.random.default_rng(1)
    valid = rng.random(y.shape) > 0.05
    x0 = np.zeros(gains.Ad.shape[1])
    got = kalman.run(gains, sig.v, sig.delta[:, None], y, x0, valid=valid)
    Ad, Bd, C, D, M, _ = gains.at(sig.v)
    M = M * valid[:, None, :]
    xs, want = x0.copy(), np.empty_like(got)
    for k in range(n):
        xs = xs + M[k] @ (y[k] - D[k] @ sig.delta[k:k + 1] - C[k] @ xs)
        want[k] = xs
        xs = Ad[k] @ xs + Bd[k] @ sig.delta[k:k + 1]
    assert np.max(np.abs(got - want)) <= 1e-9 * np.max(np.abs(want))
    F = rng.normal(size=(7, 2, 2)) * 0.5
    g = rng.normal(size=(7, 2))
    seq = [np.ones(2)]
    for k in range(6):
        seq.append(F[k] @ seq[-1] + g[k])
    assert np.allclose(kalman.affine_scan(F, g, np.ones(2)), np.array(seq), rtol=1e-12, atol=1e-12)


def _experiment_from(sig: YawSignals, model, x: np.ndarray, split: str, name: str) -> Experiment:
    """The synthetic run as a dataset experiment (wheel speeds of radius 0.3 m, tracks 1.5/1.48 m)."""
    p = plant_defaults()
    R, tf, tr = p["rolling_radius_fl"], p["track_front"], p["track_rear"]
    cos = np.cos(sig.delta)
    vf_diff, vr_diff = sig.r_front * tf * cos, sig.r_rear * tr
    cols = {"time": np.arange(len(sig)) * H, "steering_wheel_angle_sensor": sig.delta * model.steering_ratio,
            "wheel_speed_fl": (sig.v - vf_diff / 2) / R, "wheel_speed_fr": (sig.v + vf_diff / 2) / R,
            "wheel_speed_rl": (sig.v - vr_diff / 2) / R, "wheel_speed_rr": (sig.v + vr_diff / 2) / R,
            "ay_sensor": sig.ay, "yaw_rate_sensor": x[:, 1], "yaw_rate": x[:, 1]}
    units = {c: "" for c in cols}
    return Experiment(name=name, data=pd.DataFrame(cols), split=split, sample_time=H, units=units,
                      tags=("yaw-rate",))


@pytest.mark.parametrize("cls", [SingleTrackKalman, SingleTrackEKF], ids=lambda c: c.TYPE)
@pytest.mark.parametrize("kind", [YAW_RATE, YAW_RATE_NO_AY], ids=lambda k: k.name)
def test_structure_round_trip(kind, cls) -> None:
    model, sig, x, noise = _synthetic(1200, 5, 0.001, 0.0, 0.0)
    exp = _experiment_from(sig, model, x, "train", "syn")
    est = cls(parameters="exact", noise=noise).fit(Dataset((exp,)), kind)
    err = est.predict(exp)[200:, 0] - x[200:, 1]
    assert np.sqrt(np.mean(err ** 2)) < 0.3 * DEG
    back = from_structure(est.to_structure())
    np.testing.assert_allclose(back.predict(exp), est.predict(exp), rtol=0, atol=1e-12)
    assert est.predict(exp).shape == (1200, 1)
    with pytest.raises(ValueError, match="parameters"):
        cls(parameters="perfect")


@pytest.mark.parametrize("kind", [YAW_RATE, YAW_RATE_NO_AY], ids=lambda k: k.name)
def test_the_extended_filter_runs_experiments_together_as_one_at_a_time(kind) -> None:
    """SingleTrackEKF steps several experiments of different lengths side by side (the noise
    tuning and predict_many do): each estimate equals that of the experiment run alone."""
    exps = []
    for i, n in enumerate((1200, 700, 1500)):
        model, sig, x, noise = _synthetic(n, 11 + i, 0.001 * i, -0.0005, 0.05 * i)
        exps.append(_experiment_from(sig, model, x, "train", f"syn{i}"))
    est = SingleTrackEKF(parameters="exact", noise=noise).fit(Dataset(tuple(exps)), kind)
    together = est.predict_many(exps)
    assert [z.shape for z in together] == [(1200, 1), (700, 1), (1500, 1)]
    for e, z in zip(exps, together):
        alone = est.predict(e)
        np.testing.assert_allclose(z, alone, rtol=0, atol=1e-12, err_msg=e.name)
        assert np.sqrt(np.mean((alone[200:, 0] - e.column("yaw_rate")[200:]) ** 2)) < 0.3 * DEG


# ---- the extended filter against the scalar loop it replaced -----------------------------------------
# (the per-sample loop of one run, kept here as the reference that ekf.run_many must reproduce; the
# magic formula itself is ekf.axle_force on scalars)

def _reference_ekf_run(model, tyre, s: YawSignals, with_ay: bool, q: np.ndarray, r: np.ndarray,
                       x0: np.ndarray, P0: np.ndarray, sample_time: float, mu_tau: float) -> np.ndarray:
    """The filtered states over one run (n, nx); ``q`` continuous process-noise intensities per state,
    ``r`` measurement variances (ay if used, front, rear kinematic yaw rate)."""
    m, iz, a, b, cf, cr, k_ay = (model.mass, model.yaw_inertia, model.a, model.b, model.cf, model.cr,
                                 model.ay_gain)
    C, E, Pf, Pr = tyre.shape, tyre.curvature, tyre.peak_front, tyre.peak_rear
    h = sample_time
    n = len(s)
    nx = x0.size
    imu = nx - 1
    ib = 4 if with_ay else None
    x = np.array(x0, float)
    P = np.array(P0, float)
    Qd = np.diag(np.asarray(q, float) * h)
    big = 1e12
    ys = np.stack(([s.ay] if with_ay else []) + [s.r_front, s.r_rear], axis=1)
    valid = np.concatenate([np.ones((n, 1), bool), s.valid], axis=1) if with_ay else s.valid
    Rall = np.where(valid, np.asarray(r, float)[None, :], big)
    ny = ys.shape[1]
    out = np.empty((n, nx))
    F = np.eye(nx)
    H = np.zeros((ny, nx))
    eye = np.eye(nx)
    lo, hi = ekf.MU_RANGE
    mu0 = float(x0[imu])
    keep = 1.0 - h / max(mu_tau, h)
    F[imu, imu] = keep
    for k in range(n):
        v, delta = float(s.v[k]), float(s.delta[k])
        vy, yr, mu = x[0], x[1], x[imu]
        af = delta - (vy + a * yr) / v
        ar = -(vy - b * yr) / v
        fyf, dff, dfp = ekf.axle_force(af, cf, mu * Pf, C, E)
        fyr, drf, drp = ekf.axle_force(ar, cr, mu * Pr, C, E)
        # measurement Jacobian and prediction at the prior
        ay_m = (fyf + fyr) / m
        row = 0
        yhat = np.empty(ny)
        H[:] = 0.0
        if with_ay:
            H[0, 0] = k_ay * (-dff / v - drf / v) / m
            H[0, 1] = k_ay * (-dff * a / v + drf * b / v) / m
            H[0, ib] = 1.0
            H[0, imu] = k_ay * (dfp * Pf + drp * Pr) / m
            yhat[0] = k_ay * ay_m + x[ib]
            row = 1
        H[row, 1] = 1.0
        H[row, 2] = v
        H[row + 1, 1] = 1.0
        H[row + 1, 3] = v
        yhat[row] = yr + v * x[2]
        yhat[row + 1] = yr + v * x[3]
        S = H @ P @ H.T + np.diag(Rall[k])
        K = np.linalg.solve(S, H @ P).T
        x = x + K @ (ys[k] - yhat)
        P = (eye - K @ H) @ P
        x[imu] = min(max(x[imu], lo), hi)
        out[k] = x
        # predict with the posterior
        vy, yr, mu = x[0], x[1], x[imu]
        af = delta - (vy + a * yr) / v
        ar = -(vy - b * yr) / v
        fyf, dff, dfp = ekf.axle_force(af, cf, mu * Pf, C, E)
        fyr, drf, drp = ekf.axle_force(ar, cr, mu * Pr, C, E)
        F[0, 0] = 1.0 + h * (-dff / v - drf / v) / m
        F[0, 1] = h * ((-dff * a / v + drf * b / v) / m - v)
        F[0, imu] = h * (dfp * Pf + drp * Pr) / m
        F[1, 0] = h * (-a * dff / v + b * drf / v) / iz
        F[1, 1] = 1.0 + h * (-a * a * dff / v - b * b * drf / v) / iz
        F[1, imu] = h * (a * dfp * Pf - b * drp * Pr) / iz
        x[0] = vy + h * ((fyf + fyr) / m - v * yr)
        x[1] = yr + h * (a * fyf - b * fyr) / iz
        x[imu] = mu0 + keep * (mu - mu0)
        P = F @ P @ F.T + Qd
    return out


@pytest.mark.parametrize("with_ay", [True, False], ids=["ay", "no-ay"])
def test_the_batched_extended_filter_reproduces_the_scalar_loop_on_runs_that_differ(with_ay) -> None:
    """ekf.run_many steps runs of different models, tyres, first guesses, friction return times,
    lengths, speed and steer profiles and measurement masks together: each equals the scalar
    per-sample loop run alone, to rounding."""
    from dataclasses import replace

    rng = np.random.default_rng(4)
    base = nominal_model(plant_defaults())
    runs, refs = [], []
    nx = 6 if with_ay else 5
    q = np.r_[1e-2, 2e-2, 1e-8, 1e-8, 1e-4, 1e-3][:nx] if with_ay else np.r_[1e-2, 2e-2, 1e-8, 1e-8, 1e-3]
    r = np.r_[0.06 ** 2, 0.0065 ** 2, 0.0065 ** 2] if with_ay else np.r_[0.0065 ** 2, 0.0065 ** 2]
    P0 = np.diag(np.r_[np.full(nx - 1, 1e-2), 0.01])
    for j, n in enumerate((1300, 1, 400, 900)):
        model = replace(base, mass=base.mass * (1 + 0.1 * j), yaw_inertia=base.yaw_inertia * (1 - 0.05 * j),
                        a=base.a + 0.05 * j, cf=base.cf * (1 + 0.2 * j), cr=base.cr * (1 - 0.1 * j),
                        ay_gain=1.0 + 0.02 * j)
        tyre = ekf.TyreCurve(shape=1.2 + 0.1 * j, curvature=-1.0 + 0.3 * j, peak_front=8000.0 + 500 * j,
                             peak_rear=7000.0 - 300 * j)
        t = np.arange(n) * H
        v = 15.0 + 10.0 * j + 3.0 * np.sin(2 * np.pi * t / (3.0 + j))
        delta = 0.03 * (1 + j) * np.sin(2 * np.pi * (0.5 + 0.3 * j) * t)
        sig = YawSignals(delta=delta, v=v, ay=rng.normal(0.0, 2.0, n), r_front=rng.normal(0.0, 0.1, n),
                         r_rear=rng.normal(0.0, 0.1, n), front_valid=rng.random(n) > 0.2,
                         rear_valid=rng.random(n) > 0.1)
        x0 = np.r_[np.zeros(nx - 1), 0.6 + 0.2 * j]
        runs.append(ekf.Run(model, tyre, sig, x0, 0.5 + j))
        refs.append(_reference_ekf_run(model, tyre, sig, with_ay, q, r, x0, P0, H, 0.5 + j))
    got = ekf.run_many(runs, with_ay, q, r, P0, H)
    assert [g.shape for g in got] == [x.shape for x in refs]
    for j, (g, x) in enumerate(zip(got, refs)):
        # rounding only (the covariance update is written P - K (H P) instead of (I - K H) P)
        np.testing.assert_allclose(g, x, rtol=1e-8, atol=1e-9, err_msg=f"run {j}")


# ---- the modal (ride) filter ------------------------------------------------------------------------

def _ride_run(n: int, seed: int):
    """A synthetic run of the ride model itself (1 ms steps, the damper map on the true stroke
    velocities, random-walk roads, random currents), strokes sampled at 5 ms with the sensor's noise."""
    from scipy.linalg import expm

    from vsensor.identify.twostep.ride import NX, ride_model, valve_current
    rng = np.random.default_rng(seed)
    model = ride_model(plant_defaults())
    sub = 5
    dt = H / sub
    Ad = expm(model.A * dt)
    Bd = np.linalg.solve(model.A, (Ad - np.eye(NX)) @ model.B)
    currents = np.clip(0.9 + 0.4 * rng.standard_normal((n, 4)), 0.3, 1.6)
    cur = valve_current(currents, model.tau_valve, H, model.damper)
    x = np.zeros(NX)
    truth = np.empty((n, NX))
    road_rate = 0.05 * rng.standard_normal((n, 4))     # road rate (m/s): ISO class C-like at 70 km/h
    for k in range(n):
        truth[k] = x
        for _ in range(sub):
            sd = model.S @ x
            x = Ad @ x + Bd @ (model.damper.force(cur[k], sd) - model.c_eq * sd)
            x[14:] += road_rate[k] * dt
    strokes = truth @ model.C.T + 1e-4 * rng.standard_normal((n, 4))
    return model, strokes, currents, truth


def test_ride_filter_on_synthetic_ride_model() -> None:
    from vsensor.identify.scores import fit_percent, highpass
    from vsensor.identify.twostep.ride import OUTPUT_STATES, RideNoise, gains, run
    n = 3000
    model, strokes, currents, truth = _ride_run(n, 7)
    noise = RideNoise(q_body=1e-4, q_wheel=10.0, q_road=1e-3, r_stroke=1e-8)
    Ad, Bd, M = gains(model, noise, H)
    est = run(model, Ad, Bd, M, strokes, currents, H)
    fits = [fit_percent(highpass(est[200:, j], H), highpass(truth[200:, j], H)) for j in OUTPUT_STATES]
    print(f"synthetic ride: fit heave {fits[0]:.1f} %, roll {fits[1]:.1f} %, pitch {fits[2]:.1f} %")
    # strokes do not see what the body and the road share (below the body's resonance the body rides
    # on the road): even on its own model the filter recovers only part of the motion, roll least
    assert fits[0] > 70.0 and fits[1] > 45.0 and fits[2] > 60.0
    # the damper map matters: a filter that takes the dampers for their mid-current slope does worse
    from dataclasses import replace
    lin = replace(model, damper=replace(model.damper, scale=0.0), c_eq=0.0)
    est_lin = run(lin, Ad, Bd, M, strokes, currents, H)
    fits_lin = [fit_percent(highpass(est_lin[200:, j], H), highpass(truth[200:, j], H)) for j in OUTPUT_STATES]
    print(f"  without the map's departure from c_eq: {np.round(fits_lin, 1)}")
    assert np.mean(fits_lin) < np.mean(fits)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the fits run in worker processes on Linux only")
def test_the_baselines_fitted_in_worker_processes_are_the_ones_fitted_here(plant_data: Dataset) -> None:
    """``two_step_predictors`` forks its fits into worker processes: the filters that come back
    were fitted in another process and estimate exactly what the same filters fitted here do, on
    the test experiments (estimated where they were fitted, the extended filters together) and on
    any other (estimated when asked)."""
    import os
    from dataclasses import replace
    from vsensor.identify.report import two_step_predictors
    # a test split: a copy of a training run under another name (what is scored does not matter here)
    data = Dataset(plant_data.experiments + (replace(plant_data["rs_a"], name="rs_a_test", split="test"),))
    here = two_step_predictors(YAW_RATE, data, workers=1)
    pooled = two_step_predictors(YAW_RATE, data, workers=2)
    assert list(pooled) == list(here) and len(here) == 4
    assert all(p.fitted_in == os.getpid() for p in here.values())
    assert all(p.fitted_in != os.getpid() for p in pooled.values())
    test = [e.name for e in for_sensor(data, YAW_RATE).split("test")]
    assert test == ["rs_a_test"] and all(sorted(p.estimates) == test for p in pooled.values())
    for label in here:
        for name in test + ["rs_c"]:
            e = data[name]
            np.testing.assert_array_equal(np.asarray(pooled[label](e)), np.asarray(here[label](e)),
                                          err_msg=f"{label} on {name}")
            np.testing.assert_allclose(np.asarray(pooled[label](e)).ravel(),
                                       np.asarray(here[label].estimator.predict(e)).ravel(),
                                       rtol=0, atol=1e-12, err_msg=f"{label} on {name}, one at a time")
