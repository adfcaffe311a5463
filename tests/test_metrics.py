"""Metrics on synthetic signals with known answers (no FMU needed)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import optimize, signal

from vsensor.cosim.scenarios import manoeuvres as S
from vsensor.cosim.metrics import (
    Footprint,
    characteristic_amplitude,
    circle_result,
    comfort,
    cone_check,
    dynamic_tyre_load,
    iso3888_2_course,
    rms_rates,
    series_passed,
    sine_with_dwell_result,
    step_steer_result,
    weighted,
    wk_magnitude,
    wk_sos,
)
from vsensor.cosim.metrics._signals import G, lowpass_phaseless, signals

DEG = np.pi / 180.0

# ---- ISO 2631-1 Wk -----------------------------------------------------------------------------------

WK_CHECK = {0.5: 0.418, 1.0: 0.482, 2.0: 0.531, 4.0: 0.967, 5.0: 1.039, 6.3: 1.054, 8.0: 1.036,
            12.5: 0.902, 20.0: 0.636, 31.5: 0.405}
F_CHECK = np.array(list(WK_CHECK))
WK_VALUES = np.array(list(WK_CHECK.values()))


def test_wk_analog_matches_check_values():
    # the check values are given to 3 decimals: within rounding (0.0005) plus 0.0005
    np.testing.assert_allclose(wk_magnitude(F_CHECK), WK_VALUES, atol=1e-3, rtol=0)


def test_wk_is_not_the_shifted_table():
    assert wk_magnitude(3.15)[0] == pytest.approx(0.804, abs=0.002)  # the shifted table puts 1.054 here
    assert wk_magnitude(6.3)[0] == pytest.approx(1.054, abs=1e-3)


def test_wk_discrete_1000_hz_filter_response():
    _, h = signal.sosfreqz(wk_sos(1000.0), worN=F_CHECK, fs=1000.0)
    np.testing.assert_allclose(np.abs(h), WK_VALUES, rtol=5e-3)


def test_wk_discrete_200_hz_filter_response_below_nyquist_warp():
    # the bare 200 Hz bilinear filter is within 0.5 % up to 12.5 Hz; near Nyquist (20, 31.5 Hz) the warp
    # costs 2-7 %, which is why weighted() filters at >= 1 kHz (next test)
    _, h = signal.sosfreqz(wk_sos(200.0), worN=F_CHECK, fs=200.0)
    low = F_CHECK <= 12.5
    np.testing.assert_allclose(np.abs(h[low]), WK_VALUES[low], rtol=5e-3)


@pytest.mark.parametrize("fs", [200.0, 1000.0])
def test_wk_gain_of_sines_through_weighted(fs):
    gains = []
    for f in F_CHECK:
        t = np.arange(0.0, 40.0, 1.0 / fs)
        y = weighted(np.sin(2 * np.pi * f * t), fs)
        tail = y[t >= 40.0 - 20.0 / 0.5 * 0.5]  # last 20 s: whole periods of every check frequency
        gains.append(np.sqrt(2.0 * np.mean(tail**2)))
    np.testing.assert_allclose(gains, WK_VALUES, rtol=1e-2)


def test_comfort_a_w_of_a_sine():
    fs = 500.0
    t = np.arange(0.0, 30.0, 1.0 / fs)
    log = pd.DataFrame({"time": t, "body_accel_fl": 2.0 * np.sin(2 * np.pi * 6.3 * t) + 9.81})
    a_w = comfort(log, columns=("body_accel_fl",), settle=5.0)["body_accel_fl"]
    assert a_w == pytest.approx(2.0 * 1.054 / np.sqrt(2.0), rel=1e-2)  # the DC (gravity) is removed


# ---- 6 Hz phaseless Butterworth ---------------------------------------------------------------------------

def test_phaseless_butterworth_gain_and_zero_phase():
    fs = 500.0
    t = np.arange(0.0, 20.0, 1.0 / fs)
    mid = (t > 5.0) & (t < 15.0)
    for f, gain in [(1.0, 1.0), (6.0, 0.5), (12.0, (1 / (1 + 2.0**12)))]:  # |H|^2 of a 6th order pass
        y = lowpass_phaseless(np.sin(2 * np.pi * f * t), fs, 6.0)
        assert np.sqrt(2 * np.mean(y[mid] ** 2)) == pytest.approx(gain, rel=1e-2, abs=1e-4)
    y = lowpass_phaseless(np.sin(2 * np.pi * 1.0 * t), fs, 6.0)
    lag = np.argmax(np.correlate(y[mid], np.sin(2 * np.pi * t[mid]), "full")) - (mid.sum() - 1)
    assert lag == 0


# ---- FMVSS 126 -------------------------------------------------------------------------------------------

def gamma(u: np.ndarray) -> np.ndarray:
    """u e^(1-u) for u > 0: peak 1 at u = 1."""
    return np.where(u > 0, u * np.exp(1 - np.clip(u, 0, None)), 0.0)


def swd_log(direction: int = 1, tp: float = 0.5, peak: float = 0.5, ay_level: float = 12.0,
            fs: float = 500.0, decay: bool = True, sideslip: float | None = None) -> tuple[pd.DataFrame, dict]:
    """A sine-with-dwell log: the scenario's steering, a yaw rate of known shape, a smooth ay from BOS."""
    scn = S.sine_with_dwell(20 * DEG, 5.0, direction=direction, lead=1.0)
    t = np.arange(0.0, scn.stop_time, 1.0 / fs)
    steer = np.interp(t, scn.controls["time"], scn.controls["steering_wheel_angle"])
    t0, amp, w = 1.0, 100 * DEG, 2 * np.pi * 0.7
    t_rev = t0 + 0.5 / 0.7
    bos = t0 + np.arcsin(5.0 / 100.0) / w
    first = np.where((t > t0) & (t < t_rev), 0.3 * np.sin(np.pi * (t - t0) / (t_rev - t0)), 0.0)
    second = gamma((t - t_rev) / tp) if decay else np.where(t > t_rev, np.minimum((t - t_rev) / tp, 1.0), 0.0)
    r = direction * (first - peak * second)
    wa = 2 * np.pi * 0.5
    ay = direction * np.where(t > bos, 0.5 * ay_level * (1 - np.cos(wa * (t - bos))), 0.0)
    log = pd.DataFrame({"time": t, "steering_wheel_angle": steer, "yaw_rate": r, "ay": ay})
    if sideslip is not None:
        log["sideslip"] = sideslip * np.sin(np.pi * t / t[-1])
    tau = 1.07
    expected = {
        "bos": bos, "cos": t0 + 1 / 0.7 + 0.5, "peak_time": t_rev + tp, "peak": -direction * peak,
        "ratio_1000": float(gamma((t0 + 1 / 0.7 + 0.5 + 1.0 - t_rev) / tp)),
        "ratio_1750": float(gamma((t0 + 1 / 0.7 + 0.5 + 1.75 - t_rev) / tp)),
        "displacement": 0.5 * ay_level * (tau**2 / 2 - (1 - np.cos(wa * tau)) / wa**2),
        "scenario": scn,
    }
    return log, expected


@pytest.mark.parametrize("direction", [1, -1])
def test_sine_with_dwell_known_ratios_and_displacement(direction):
    log, exp = swd_log(direction, tp=0.5)
    res = sine_with_dwell_result(log, **exp["scenario"].metadata)
    assert res.direction == direction
    assert res.bos == pytest.approx(exp["bos"], abs=1e-3)
    assert res.cos == pytest.approx(exp["cos"], abs=2e-3)  # one sample: the trace reaches 0 on a sample
    assert res.peak_time == pytest.approx(exp["peak_time"], abs=0.01)
    assert res.peak_yaw_rate == pytest.approx(exp["peak"], rel=5e-3)
    assert res.ratio_1000 == pytest.approx(exp["ratio_1000"], abs=5e-3)  # 0.143
    assert res.ratio_1750 == pytest.approx(exp["ratio_1750"], abs=5e-3)  # 0.043
    assert res.lateral_displacement == pytest.approx(exp["displacement"], rel=1e-2)  # 2.23 m
    assert res.yaw_1000_ok and res.yaw_1750_ok and res.displacement_ok is True
    assert not res.spin and res.passed


def test_sine_with_dwell_slow_decay_fails_ratios():
    log, exp = swd_log(tp=1.0)
    res = sine_with_dwell_result(log, **exp["scenario"].metadata)
    assert res.ratio_1000 == pytest.approx(exp["ratio_1000"], abs=5e-3)  # 0.658
    assert res.ratio_1750 == pytest.approx(exp["ratio_1750"], abs=5e-3)  # 0.44
    assert not res.yaw_1000_ok and not res.yaw_1750_ok and not res.passed
    assert not series_passed([res])


def test_sine_with_dwell_displacement_criterion():
    log, exp = swd_log(ay_level=8.0)  # 1.49 m < 1.83 m
    meta = exp["scenario"].metadata
    res = sine_with_dwell_result(log, amplitude=meta["amplitude"], A=meta["A"])
    assert res.lateral_displacement == pytest.approx(exp["displacement"], rel=1e-2)
    assert res.displacement_ok is False and not res.passed
    small = sine_with_dwell_result(log, amplitude=4.5 * meta["A"], A=meta["A"])  # below 5 A: not judged
    assert small.displacement_ok is None and small.passed


def test_sine_with_dwell_detects_spin():
    log, exp = swd_log(decay=False, peak=0.8)  # the yaw rate never decays: 2.6 rad heading change
    res = sine_with_dwell_result(log, **exp["scenario"].metadata)
    assert res.spin and res.max_heading_change > np.pi / 2 and not res.passed
    log, exp = swd_log(sideslip=25 * DEG)
    res = sine_with_dwell_result(log, **exp["scenario"].metadata)
    assert res.spin and res.max_sideslip == pytest.approx(25 * DEG, rel=1e-3)


@pytest.mark.parametrize("how", ["sideslip", "heading"])
def test_a_spin_on_its_own_fails_the_run(how):
    """Every ratio and the displacement pass (the same log passes without the spin), but the
    car spins, by its sideslip or by its heading (the plant's yaw angle): the run fails."""
    log, exp = swd_log(tp=0.5)
    meta = exp["scenario"].metadata
    clean = sine_with_dwell_result(log, **meta)
    assert clean.passed and not clean.spin
    if how == "sideslip":
        log["sideslip"] = 25 * DEG * np.sin(np.pi * log["time"] / log["time"].iloc[-1])
    else:                 # heading turned by 120 deg after BOS, whatever the yaw-rate trace says
        log["yaw"] = 120 * DEG * np.clip((log["time"] - exp["bos"]) / 2.0, 0.0, 1.0)
    res = sine_with_dwell_result(log, **meta)
    assert res.yaw_1000_ok and res.yaw_1750_ok and res.displacement_ok is True
    assert res.spin and not res.passed and res.to_dict()["passed"] is False
    assert not series_passed([clean, res])


def sis_log(angle_03g_deg: float, direction: int = 1, noise: float = 0.01, seed: int = 0) -> pd.DataFrame:
    """Slowly increasing steer with steering = 1 deg + slope * ay (linear below 0.45 g, saturating above)."""
    scn = S.slowly_increasing_steer(direction=direction)
    t = np.arange(0.0, scn.stop_time, 0.01)
    steer = np.interp(t, scn.controls["time"], scn.controls["steering_wheel_angle"])
    slope = (angle_03g_deg - 1.0) * DEG / (0.3 * G)
    ay = direction * np.clip((direction * steer - 1.0 * DEG) / slope, 0.0, None)
    ay = np.where(np.abs(ay) > 0.45 * G, direction * (0.45 * G + 0.2 * (np.abs(ay) - 0.45 * G)), ay)
    ay = ay + np.random.default_rng(seed).normal(0.0, noise, t.size)
    return pd.DataFrame({"time": t, "steering_wheel_angle": steer, "ay": ay})


def test_characteristic_amplitude_from_regression():
    logs = [sis_log(21.37, 1, seed=1), sis_log(21.43, -1, seed=2), sis_log(21.40, 1, seed=3)]
    res = characteristic_amplitude(logs)
    np.testing.assert_allclose(np.array(res.runs) / DEG, [21.37, 21.43, 21.40], atol=0.03)
    assert res.A / DEG == pytest.approx(21.4, abs=1e-9)  # mean 21.40, rounded to 0.1 deg
    res = characteristic_amplitude([sis_log(21.31, 1, seed=1), sis_log(21.35, -1, seed=2)])
    assert res.A / DEG == pytest.approx(21.3, abs=1e-9)  # mean 21.33 -> 21.3


# ---- ISO 7401 ----------------------------------------------------------------------------------------------

def step_log(zeta: float, fn: float = 1.2, r_ss: float = 0.25, beta_ss: float = -1.5 * DEG,
             fs: float = 1000.0) -> tuple[pd.DataFrame, float]:
    """Steering ramp of 10 ms centred on t50 = 1 s; yaw rate and ay the ideal 2nd-order step response."""
    t = np.arange(0.0, 6.0, 1.0 / fs)
    t50 = 1.0
    steer = np.interp(t, [t50 - 0.005, t50 + 0.005], [0.0, 30 * DEG])
    wn = 2 * np.pi * fn
    after = t >= t50
    resp = np.zeros_like(t)
    resp[after] = signal.step(signal.lti([wn**2], [1, 2 * zeta * wn, wn**2]), T=t[after] - t50)[1]
    return pd.DataFrame({"time": t, "steering_wheel_angle": steer, "yaw_rate": r_ss * resp,
                         "ay": 22.2 * r_ss * resp, "sideslip": beta_ss * resp}), wn


def test_step_steer_second_order_response():
    zeta = 0.5
    log, wn = step_log(zeta)
    res = step_steer_result(log)
    wd = wn * np.sqrt(1 - zeta**2)
    s = lambda u: 1 - np.exp(-zeta * wn * u) * (np.cos(wd * u) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * u))
    t90 = optimize.brentq(lambda u: s(u) - 0.9, 1e-6, np.pi / wd)
    assert res.t50 == pytest.approx(1.0, abs=1e-4)
    assert res.steering_rise_time == pytest.approx(0.008, abs=1e-4)
    assert res.yaw_rate.steady == pytest.approx(0.25, rel=1e-3)
    assert res.yaw_rate.gain == pytest.approx(0.25 / (30 * DEG), rel=1e-3)
    assert res.yaw_rate.response_time == pytest.approx(t90, abs=2e-3)          # 0.282 s
    assert res.yaw_rate.peak_response_time == pytest.approx(np.pi / wd, abs=3e-3)  # 0.481 s
    overshoot = np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    assert res.yaw_rate.overshoot == pytest.approx(overshoot, abs=3e-3)       # 0.163
    assert res.ay.response_time == pytest.approx(t90, abs=2e-3)
    assert res.sideslip_steady == pytest.approx(-1.5 * DEG, rel=1e-3)
    assert res.tb_factor == pytest.approx(np.pi / wd * 1.5 * DEG, rel=1e-2)


def test_step_steer_without_overshoot():
    res = step_steer_result(step_log(1.3)[0])
    assert res.yaw_rate.overshoot == 0.0
    assert np.isnan(res.yaw_rate.peak_response_time) and np.isnan(res.tb_factor)


# ---- ISO 3888-2 cone check ----------------------------------------------------------------------------------

def test_cone_check_centre_line_is_clean():
    scn = S.lane_change()
    x, y = scn.path["x"].to_numpy(), scn.path["y"].to_numpy()
    yaw = np.arctan(np.gradient(y, x))
    log = pd.DataFrame({"time": x / scn.initial_speed, "x": x, "y": y, "yaw": yaw})
    res = cone_check(log, iso3888_2_course(1.75, scn.metadata["entry"]))
    assert not res.hit and res.max_violation == 0.0 and res.completed


def test_cone_check_offset_car_hits_lane_1():
    v = 20.0
    x = np.arange(0.0, 50.0, 0.05)
    log = pd.DataFrame({"time": x / v, "x": x, "y": np.full_like(x, 0.3), "yaw": np.zeros_like(x)})
    res = cone_check(log, iso3888_2_course(1.75, 30.0), Footprint(length=4.25, width=1.75, cog_to_front=1.9))
    assert res.hit and res.hits["lane 1"] > 0 and res.hits["lane 3"] == 0
    assert res.max_violation == pytest.approx(0.3 + 0.875 - 1.0875, abs=1e-9)
    assert res.first_hit_time == pytest.approx((30.0 - 1.9) / v, abs=0.05 / v + 1e-9)
    assert not res.completed


# ---- ride ---------------------------------------------------------------------------------------------------

def test_rms_rates_and_dynamic_tyre_load():
    fs = 200.0
    t = np.arange(0.0, 10.0, 1.0 / fs)
    s = np.sin(2 * np.pi * 1.5 * t)
    log = pd.DataFrame({"time": t, "roll_rate": 0.1 * s, "pitch_rate": 0.04 * s})
    static = {"fl": 4000.0, "fr": 4000.0, "rl": 3000.0, "rr": 3000.0}
    swing = {"fl": 800.0, "fr": 600.0, "rl": 400.0, "rr": 200.0}
    for c in static:
        log[f"normal_force_{c}"] = static[c] + swing[c] * s
    rates = rms_rates(log, settle=1.0)
    assert rates["roll_rate"] == pytest.approx(0.1 / np.sqrt(2), rel=1e-3)
    assert rates["pitch_rate"] == pytest.approx(0.04 / np.sqrt(2), rel=1e-3)
    dtl = dynamic_tyre_load(log, static=static)
    for c in static:
        assert dtl.dynamic[c] == pytest.approx(swing[c] / np.sqrt(2), rel=1e-3)
        assert dtl.relative[c] == pytest.approx(swing[c] / np.sqrt(2) / static[c], rel=1e-3)
    assert dtl.mean_dynamic == pytest.approx(500.0 / np.sqrt(2), rel=1e-3)
    assert dynamic_tyre_load(log).static["fl"] == pytest.approx(4000.0, abs=1.0)  # mean when not given


# ---- ISO 4138 --------------------------------------------------------------------------------------------------

def test_circle_understeer_gradient():
    t = np.arange(0.0, 100.0, 0.01)
    ay = -np.linspace(0.5, 7.0, t.size)  # right-hand circle
    K, ratio, R, L = 0.004, 15.0, 100.0, 2.6
    steer = ratio * (-L / R + K * ay)
    res = circle_result(pd.DataFrame({"time": t, "steering_wheel_angle": steer, "ay": ay}), steering_ratio=ratio)
    assert res.understeer_gradient == pytest.approx(K, rel=1e-3)
    assert res.steering_gradient == pytest.approx(ratio * K, rel=1e-3)


# ---- signal helpers ---------------------------------------------------------------------------------------------

def test_signals_resamples_non_uniform_time_and_names_missing_columns():
    t = np.array([0.0, 0.1, 0.2, 0.35, 0.4, 0.5])
    sig = signals(pd.DataFrame({"time": t, "a": 2 * t}), ["a"])
    np.testing.assert_allclose(np.diff(sig.time), 0.1)
    np.testing.assert_allclose(sig["a"], 2 * sig.time)
    with pytest.raises(KeyError, match=r"log lacks column\(s\) \['yaw_rate'\]"):
        signals(pd.DataFrame({"time": t}), ["yaw_rate"])
    with pytest.raises(ValueError, match="strictly increasing"):
        signals(pd.DataFrame({"time": t[::-1], "a": t}), ["a"])
