"""EspController.fmu loaded with fmpy, open loop with prescribed inputs: the reference yaw rate
against the formula, differential braking side and sign, dead band and hysteresis, the speed
estimate, and the sensor monitor with limp-home on the virtual sensor."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from vsensor.cosim.build import build_fmu

H = 0.002
R_WHEEL, L, K_US, RATIO, TRACK = 0.3, 2.6, 0.0029, 15.0, 1.5
KP, KI, DEAD_BAND = 10000.0, 20000.0, 0.035
DEBOUNCE = 0.05
JUMP_DEBOUNCE = 0.03
G = 9.80665
WHEELS = ("fl", "fr", "rl", "rr")
INPUTS = ("steering_wheel_angle", "yaw_rate_sensor", "yaw_rate_virtual", "ay_sensor", "brake_demand",
          "monitor_reset", "drive_torque_request")
BOOLEAN_INPUTS = ("monitor_reset", "yaw_rate_sensor_valid")


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return str(build_fmu("EspController", tmp_path_factory.mktemp("esp_fmu")))


def run(fmu, stop=1.0, params=None, **signals):
    """Simulate with inputs given as constants or functions of the time array; return the result.

    fmpy sets the inputs at t, steps to t + H and records there: the output recorded at t comes
    from the inputs at t - H (see ``held``). The monitor compares the sensor with ``yaw_rate_virtual``
    (monitor_reference 0) and the controller keeps to the estimate while it brakes a wheel
    (braked_axle_kinematic false) unless ``params`` say otherwise: these open-loop inputs carry no
    turn in the wheel speeds or ay."""
    t = np.arange(0.0, stop + H / 2, H)
    speed = signals.pop("speed", 20.0)
    values = {f"wheel_speed_{w}": np.full_like(t, speed / R_WHEEL) for w in WHEELS}
    values.update({n: np.zeros_like(t) for n in INPUTS})
    values["yaw_rate_sensor_valid"] = np.ones_like(t)
    for name, sig in signals.items():
        values[name] = sig(t) if callable(sig) else np.full_like(t, float(sig))
    dtype = [("time", float)] + [(n, bool if n in BOOLEAN_INPUTS else float) for n in values]
    inputs = np.zeros(t.size, dtype=dtype)
    inputs["time"] = t
    for name, v in values.items():
        inputs[name] = v
    return simulate_fmu(fmu, start_time=0.0, stop_time=stop, step_size=H, output_interval=H,
                        start_values={"monitor_reference": 0, "braked_axle_kinematic": False, **(params or {})}, input=inputs, validate=False)


def held(sig, t):
    """The input a recorded output at t was computed from."""
    return sig(np.maximum(t - H, 0.0))


def r_ref_formula(v, swa):
    r = v * (swa / RATIO) / (L + K_US * v * v)
    lim = 1.0 * G / max(v, 1.0)
    return max(-lim, min(lim, r))


def test_validates(fmu):
    assert validate_fmu(fmu) == []


@pytest.mark.parametrize("v, swa", [(20.0, 0.5), (30.0, -0.8), (10.0, 0.2), (20.0, 3.0), (25.0, -3.0)])
def test_reference_yaw_rate_formula(fmu, v, swa):
    res = run(fmu, stop=0.02, speed=v, steering_wheel_angle=swa, yaw_rate_sensor=r_ref_formula(v, swa))
    assert res["vehicle_speed"][-1] == pytest.approx(v, rel=1e-12)
    assert res["yaw_rate_reference"][-1] == pytest.approx(r_ref_formula(v, swa), rel=1e-9)


def test_reference_lag(fmu):
    # a steering step at 0.1 s: the reference follows with the 0.1 s first-order lag
    res = run(fmu, stop=0.5, speed=20.0, steering_wheel_angle=lambda t: np.where(t < 0.1, 0.0, 0.5),
              yaw_rate_sensor=lambda t: np.where(t < 0.1, 0.0, r_ref_formula(20.0, 0.5)))
    t, ref = res["time"], res["yaw_rate_reference"]
    steady = r_ref_formula(20.0, 0.5)
    expected = np.where(t <= 0.1 + H / 2, 0.0, steady * (1 - np.exp(-(t - 0.1) / 0.1)))
    np.testing.assert_allclose(ref, np.maximum(expected, 0.0), atol=1e-9)


def test_reference_numbers():
    # the figures the formula gives: 20 m/s, 0.5 rad at the wheel -> 0.17730 rad/s; 3 rad -> mu g / v
    assert r_ref_formula(20.0, 0.5) == pytest.approx(0.6666667 / 3.76, rel=1e-6)
    assert r_ref_formula(20.0, 3.0) == pytest.approx(G / 20.0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("case", ["oversteer", "understeer"])
def test_differential_braking_side_and_sign(fmu, sign, case):
    v, swa = 20.0, 0.5 * sign
    r_ref = r_ref_formula(v, swa)
    r = r_ref * (2.0 if case == "oversteer" else 0.3)   # yaws more / less than the reference
    res = run(fmu, stop=0.1, speed=v, steering_wheel_angle=swa, yaw_rate_sensor=r, brake_demand=0.0)
    mz = res["yaw_moment_demand"][-1]
    assert res["esp_active"][-1]
    e = r_ref - r
    assert np.sign(mz) == np.sign(e)
    if case == "oversteer":                  # outer front: right in a left turn
        braked = "fr" if sign > 0 else "fl"
    else:                                    # inner rear: left in a left turn
        braked = "rl" if sign > 0 else "rr"
    torques = {w: res[f"brake_torque_{w}"][-1] for w in WHEELS}
    assert torques[braked] > 0.0
    assert all(torques[w] == 0.0 for w in WHEELS if w != braked)
    assert torques[braked] == pytest.approx(2.0 * abs(mz) / TRACK * R_WHEEL, rel=1e-9)
    # braking a left wheel turns the car left: the moment's sign is that of the side
    assert (mz > 0) == (braked in ("fl", "rl"))
    # PI on the error beyond the dead band (constant error: integral = e_db * elapsed time)
    edb = abs(e) - DEAD_BAND
    t = res["time"][-1]
    assert abs(mz) == pytest.approx(min(KP * edb + KI * edb * t, 5000.0), rel=2e-2)


def test_dead_band_and_hysteresis(fmu):
    v, swa = 20.0, 0.5
    r_ref = r_ref_formula(v, swa)
    # yaw-rate error: 0.03 (inside), 0.06 (activates), 0.04 (stays active), 0.02 (deactivates)
    err = lambda t: np.select([t < 0.2, t < 0.4, t < 0.6], [0.03, 0.06, 0.04], 0.02)
    res = run(fmu, stop=0.8, speed=v, steering_wheel_angle=swa, yaw_rate_sensor=lambda t: r_ref - err(t))
    t, active, mz = res["time"], res["esp_active"], res["yaw_moment_demand"]
    phase = lambda a, b: (t > a + 0.01) & (t < b - 0.01)
    assert not active[phase(0.0, 0.2)].any() and (mz[phase(0.0, 0.2)] == 0).all()
    assert active[phase(0.2, 0.4)].all() and (mz[phase(0.2, 0.4)] > 0).all()
    assert active[phase(0.4, 0.6)].all()
    assert not active[phase(0.6, 0.8)].any()
    assert sum(res[f"brake_torque_{w}"][phase(0.6, 0.8)].sum() for w in WHEELS) == 0.0


def test_no_stability_braking_when_disabled_or_slow(fmu):
    swa = 0.5
    for params, speed in (({"enabled": False}, 20.0), ({}, 4.0)):
        res = run(fmu, stop=0.2, params=params, speed=speed, steering_wheel_angle=swa,
                  yaw_rate_sensor=1.0, brake_demand=1000.0)
        assert not res["esp_active"].any() and (res["yaw_moment_demand"] == 0).all()
        np.testing.assert_allclose(res["brake_torque_fl"], 325.0)
        np.testing.assert_allclose(res["brake_torque_fr"], 325.0)
        np.testing.assert_allclose(res["brake_torque_rl"], 175.0)
        np.testing.assert_allclose(res["brake_torque_rr"], 175.0)


def test_speed_estimate_robust_to_a_locked_rear_wheel(fmu):
    t_lock = 0.1
    rl = lambda t: np.where(t < t_lock, 20.0 / R_WHEEL, 0.0)     # rear left locks under braking
    rr = lambda t: np.full_like(t, 19.0 / R_WHEEL)
    braking = run(fmu, stop=0.2, speed=19.0, brake_demand=2000.0, wheel_speed_rl=rl, wheel_speed_rr=rr)
    assert braking["vehicle_speed"][-1] == pytest.approx(19.0)
    # under braking the fastest of the four wheels counts, whichever it is
    front = run(fmu, stop=0.2, speed=18.0, brake_demand=2000.0, wheel_speed_fl=lambda t: np.full_like(t, 19.5 / R_WHEEL),
                wheel_speed_rl=rl, wheel_speed_rr=rr)
    assert front["vehicle_speed"][-1] == pytest.approx(19.5)
    coasting = run(fmu, stop=0.2, wheel_speed_rl=lambda t: np.full_like(t, 20.0 / R_WHEEL),
                   wheel_speed_rr=rr)
    assert coasting["vehicle_speed"][-1] == pytest.approx(19.5)
    # kinematic yaw rate from the rear wheels: R (w_rr - w_rl) / track_rear
    assert coasting["yaw_rate_kinematic"][-1] == pytest.approx(-1.0 / 1.48)


def virtual(t):
    return 0.3 * np.sin(2 * np.pi * 0.5 * t)


@pytest.mark.parametrize("fault", ["stuck", "offset", "offset without jump check", "range"])
def test_monitor_latches_limp_home_with_source_auto(fmu, fault):
    t_fault = 1.0
    faulty = {"stuck": lambda t: np.where(t < t_fault, virtual(t), virtual(t_fault)),
              "offset": lambda t: virtual(t) + np.where(t < t_fault, 0.0, 0.2),
              "range": lambda t: np.where(t < t_fault, virtual(t), 6.0)}[fault.split(" ")[0]]
    params = {"yaw_rate_source": 2, **({"jump_window": 0.0} if "without" in fault else {})}
    # the fault goes away again at 2.5 s: the latch stays
    sensor = lambda t: np.where(t < 2.5, faulty(t), virtual(t))
    res = run(fmu, stop=3.0, params=params, yaw_rate_sensor=sensor, yaw_rate_virtual=virtual)
    t = res["time"]
    limp = res["limp_home"]
    assert not limp[t < t_fault].any() and not res["sensor_fault"][t < t_fault].any()
    t_latch = t[np.argmax(limp)]
    assert limp.any() and t_latch < t_fault + 0.6, "fault not detected in time"
    if fault == "range":   # an immediate condition: exactly the debounce time
        assert t_latch == pytest.approx(t_fault + DEBOUNCE, abs=2 * H)
    if fault.startswith("offset"):
        # the residual's lag first: 0.2 rad/s crosses 0.06 after 0.02 ln(0.2/0.14) s; the jump check
        # (fault_code 32) confirms the step once the lagged residual has moved by half of it, after
        # 0.02 ln 2 s, and from then the counter rises to the debounce time within JUMP_DEBOUNCE
        t_residual, t_jump = 0.02 * math.log(0.2 / 0.14), 0.02 * math.log(2.0)
        jump = (res["fault_code"] & 32) > 0
        if "without" in fault:
            assert not jump.any()
            assert t_latch == pytest.approx(t_fault + DEBOUNCE + t_residual, abs=2 * H)
        else:
            assert t[np.argmax(jump)] == pytest.approx(t_fault + t_jump, abs=2 * H) and jump[t == t_latch][0]
            rest = (DEBOUNCE - (t_jump - t_residual)) * JUMP_DEBOUNCE / DEBOUNCE
            assert t_latch == pytest.approx(t_fault + t_jump + rest, abs=2 * H)
    assert limp[t >= t_latch].all()                           # latched, even once healthy again
    after = t > t_latch
    np.testing.assert_allclose(res["yaw_rate_used"][after], held(virtual, t[after]), atol=1e-9)
    before = t < t_fault
    np.testing.assert_allclose(res["yaw_rate_used"][before], held(sensor, t[before]), atol=1e-9)
    assert not res["sensor_fault"][t > 2.9].any()                # sensor_fault itself clears
    assert np.isfinite(res["yaw_moment_demand"]).all()


@pytest.mark.parametrize("gain_ratio_min", [0.75, 0.0])
def test_gain_check_finds_a_sensor_reading_half_the_yaw_rate_in_a_steady_turn(fmu, gain_ratio_min):
    """A steady turn at 20 m/s and 0.3 rad/s (ay / v and the virtual sensor agree), the sensor's gain
    falling from 1 at 1 s to 0.5 at 2 s (no step); the residual check is kept out of it (a wide
    threshold): the gain check (fault_code 64) finds it once the gain is below 0.75, and not at all
    when it is off (gain_ratio_min 0)."""
    r, v = 0.3, 20.0
    rng = np.random.default_rng(3)
    ay_noise = rng.normal(0.0, 0.05, 4000)                   # a healthy accelerometer moves every sample
    gain = lambda t: np.clip(1.0 - 0.5 * (t - 1.0), 0.5, 1.0)
    params = {"monitor_reference": 3, "virtual_reference": True, "residual_threshold": 10.0,
              "gain_ratio_min": gain_ratio_min, "yaw_rate_source": 2}
    res = run(fmu, stop=2.5, params=params, speed=v, yaw_rate_sensor=lambda t: r * gain(t),
              yaw_rate_virtual=r, ay_sensor=lambda t: r * v / 0.919 + ay_noise[: t.size])
    t, code = res["time"], res["fault_code"]
    if gain_ratio_min == 0.0:
        assert not res["sensor_fault"].any() and not (code & 64).any()
        return
    found = t[np.argmax((code & 64) > 0)]
    assert not res["sensor_fault"][t < 1.5].any() and not (code[t < 1.5] & 64).any()
    assert 1.5 < found < 1.6                                 # gain 0.75 at 1.5 s, through the 0.05 s lag
    assert res["sensor_fault"][t > found + DEBOUNCE + 2 * H].all() and res["limp_home"][-1]


def test_source_sensor_and_virtual_select(fmu):
    sensor = lambda t: virtual(t) + np.where(t < 0.5, 0.0, 0.2)
    for source, expect in ((0, sensor), (1, virtual)):
        res = run(fmu, stop=1.5, params={"yaw_rate_source": source}, yaw_rate_sensor=sensor,
                  yaw_rate_virtual=virtual)
        t = res["time"]
        np.testing.assert_allclose(res["yaw_rate_used"], held(expect, t), atol=1e-9)
        assert res["sensor_fault"][t > 0.8].all()          # the monitor reports either way
        assert not res["limp_home"].any()                  # but only source 2 latches


def test_healthy_noisy_sensor_raises_no_fault(fmu):
    rng = np.random.default_rng(1)
    noise = rng.normal(0.0, 0.007, 2000)                    # 0.4 deg/s RMS, ESP grade
    sensor = lambda t: virtual(t) + 0.03 + noise[: t.size]  # and a 1.7 deg/s offset
    res = run(fmu, stop=3.0, params={"yaw_rate_source": 2}, yaw_rate_sensor=sensor,
              yaw_rate_virtual=virtual)
    assert not res["sensor_fault"].any() and not res["limp_home"].any()


def test_monitor_reset_releases_the_latch(fmu):
    sensor = lambda t: virtual(t) + np.where(t < 0.5, 0.0, np.where(t < 1.0, 0.3, 0.0))
    reset = lambda t: (t > 1.5) & (t < 1.6)
    res = run(fmu, stop=2.0, params={"yaw_rate_source": 2}, yaw_rate_sensor=sensor,
              yaw_rate_virtual=virtual, monitor_reset=reset)
    t = res["time"]
    assert res["limp_home"][(t > 0.8) & (t < 1.5)].all()
    assert not res["limp_home"][t > 1.65].any()
    np.testing.assert_allclose(res["yaw_rate_used"][t > 1.65], held(sensor, t[t > 1.65]), atol=1e-9)


@pytest.mark.parametrize("params, text", [({"yaw_rate_source": 3}, "yaw_rate_source"),
                                          ({"track": 0.0}, "track"),
                                          ({"brake_balance": 1.5}, "brake_balance")])
def test_bad_parameters_give_an_error(fmu, params, text):
    messages = []
    with pytest.raises(FMICallException):
        simulate_fmu(fmu, stop_time=0.01, step_size=H, start_values=params, validate=False,
                     logger=lambda *args: messages.append(args[-1].decode()))
    assert any(text in m for m in messages), messages


def test_anti_lock_releases_a_locking_wheel_and_reapplies(fmu):
    """Driver braking 2000 N.m at 20 m/s: the front-left wheel shows 30 % slip from 0.1 s to
    0.3 s, then rolls again. Its torque falls while it slips (abs_active), the other wheels keep
    theirs, and it comes back once the slip is gone."""
    slipping = lambda t: np.where((t >= 0.1) & (t < 0.3), 14.0 / R_WHEEL, 20.0 / R_WHEEL)
    res = run(fmu, stop=0.8, brake_demand=2000.0, wheel_speed_fl=slipping)
    t = res["time"]
    full = 0.5 * 0.65 * 2000.0
    assert res["brake_torque_fl"][t < 0.1].min() == pytest.approx(full)
    assert res["abs_active"][(t > 0.12) & (t < 0.3)].all()
    assert res["brake_torque_fl"][(t > 0.25) & (t < 0.3)].max() < 0.1 * full
    np.testing.assert_allclose(res["brake_torque_fr"], full)
    assert not res["abs_active"][t > 0.32].any()
    assert res["brake_torque_fl"][-1] == pytest.approx(full)
    off = run(fmu, stop=0.3, params={"abs_enabled": False}, brake_demand=2000.0, wheel_speed_fl=slipping)
    np.testing.assert_allclose(off["brake_torque_fl"], full)


FRONT, REAR = 0.5 * 0.65, 0.5 * 0.35       # each wheel's share of the driver's demand
GMA_RATE = 1000.0                           # abs_gma_rate, N.m/s


def live(ay):
    """A lateral acceleration ay with a small ripple, as a working sensor reads it (one that does not
    change at all for ay_stuck_time counts as failed)."""
    return lambda t: ay + 1e-3 * np.sin(200.0 * t)


def split_braking(fmu, stop=1.0, params=None, slipping=("fr",), **signals):
    """The driver's demand ramps from 0 at 0.05 s to 4000 N.m at 0.25 s at 20 m/s; the wheels in
    ``slipping`` show 30 % slip from 0.1 s to 0.15 s (a low-friction wheel locking), then roll."""
    demand = lambda t: np.clip((t - 0.05) / 0.2, 0.0, 1.0) * 4000.0
    slip = lambda t: np.where((t >= 0.1) & (t < 0.15), 14.0, 20.0) / R_WHEEL
    signals.setdefault("ay_sensor", live(0.0))   # a working ay sensor, braking straight
    return run(fmu, stop=stop, params=params, brake_demand=demand,
               **{f"wheel_speed_{w}": slip for w in slipping}, **signals), demand


def test_yaw_moment_build_up_delay_on_split_friction(fmu):
    """The front-right wheel alone locks at 0.1 s while the driver's demand still rises: the
    front-left (high-friction) wheel's driver torque is held at what the right one carried when it
    began to slip and rises from there at abs_gma_rate, while the others follow the demand."""
    res, demand = split_braking(fmu, stop=1.5)
    t = res["time"]
    onset = t[np.argmax(res["abs_split_friction"])]
    assert 0.1 <= onset <= 0.1 + 3 * H
    lock = FRONT * held(demand, np.array([onset]))[0]          # fr's torque when it began to slip
    late = t > onset + 2 * H
    share = FRONT * held(demand, t)
    limit = lock + GMA_RATE * (t - onset)
    assert res["abs_split_friction"][late].all()
    np.testing.assert_allclose(res["brake_torque_fl"][late], np.minimum(limit, share)[late], atol=5.0)
    assert res["abs_gma_active"][late & (limit < share - 5.0)].all()
    assert not res["abs_gma_active"][limit > share + 5.0].any()      # the limit has reached the demand
    np.testing.assert_allclose(res["brake_torque_rr"][late], REAR * held(demand, t[late]))
    off, _ = split_braking(fmu, stop=1.5, params={"abs_gma_enabled": False})
    np.testing.assert_allclose(off["brake_torque_fl"], share)
    assert off["abs_split_friction"][late].all() and not off["abs_gma_active"].any()


def test_split_friction_state_is_saved_restored_and_serialised(load_fmu):
    """The anti-lock and split-friction state (shares, release phases, the build-up limit, the
    reference speed, split side) in an FMU state: saved during the build-up delay on the virtual yaw
    rate, the run from there is reproduced exactly, also by a fresh instance from the serialised state."""
    ld = load_fmu("EspController")
    names = ["brake_torque_fl", "brake_torque_fr", "brake_torque_rl", "brake_torque_rr", "yaw_rate_used",
             "yaw_moment_demand", "abs_reference_speed"]
    flags = ["abs_gma_active", "abs_split_friction", "abs_active", "esp_active"]

    def step(fmu, k):
        t = k * H
        fmu.setReal([ld.vr["brake_demand"], ld.vr["ay_sensor"], ld.vr["yaw_rate_virtual"]],
                    [min(max((t - 0.05) / 0.2, 0.0), 1.0) * 4000.0, 0.0 if t < 0.2 else 4.0, 0.05])
        w = [20.0 / R_WHEEL] * 4
        if 0.1 <= t < 0.15 or 0.3 <= t < 0.32:
            w[1] = 14.0 / R_WHEEL
        fmu.setReal([ld.vr[f"wheel_speed_{c}"] for c in WHEELS], w)
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        return tuple(fmu.getReal([ld.vr[n] for n in names])) + tuple(fmu.getBoolean([ld.vr[n] for n in flags]))

    fmu, _ = ld.slave()
    fmu.setInteger([ld.vr["yaw_rate_source"]], [1])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    before = [step(fmu, k) for k in range(125)]
    assert before[-1][len(names)] and before[-1][len(names) + 1]        # build-up delay, split friction
    state = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(state)
    reference = [step(fmu, k) for k in range(125, 200)]
    fmu.setFMUstate(state)
    assert [step(fmu, k) for k in range(125, 200)] == reference
    other, _ = ld.slave("other")
    restored = other.deSerializeFMUstate(blob)
    other.setFMUstate(restored)
    assert [step(other, k) for k in range(125, 200)] == reference
    for f, st in ((fmu, state), (other, restored)):
        f.freeFMUstate(st)
        f.freeInstance()


def test_braked_axle_kinematic_state_is_saved_restored_and_serialised(load_fmu):
    """The braked-axle state (the axles' free times and holds, the controller's own braking) in an
    FMU state: saved during a hold on the rear kinematic yaw rate (the oversteer case of
    test_braked_axle_kinematic_holds_after_the_front_brake_is_released), the run from there is
    reproduced exactly, also by a fresh instance from the serialised state."""
    ld = load_fmu("EspController")
    r_ref = r_ref_formula(20.0, 0.5)
    half = 0.5 * 1.5 * r_ref
    names = ["brake_torque_fr", "brake_torque_rl", "yaw_rate_used", "yaw_moment_demand", "yaw_rate_kinematic_front"]
    flags = ["braked_axle_kinematic_active", "esp_active"]

    def step(fmu, k):
        t = k * H
        fmu.setReal([ld.vr["steering_wheel_angle"], ld.vr["ay_sensor"], ld.vr["yaw_rate_virtual"], ld.vr["yaw_rate_sensor"]],
                    [0.5, float(live(0.5)(t)), 2.0 * r_ref, 2.0 * r_ref])
        fmu.setReal([ld.vr[f"wheel_speed_{c}"] for c in WHEELS],
                    [20.0 / R_WHEEL, 20.0 / R_WHEEL, (20.0 - half) / R_WHEEL, (20.0 + half) / R_WHEEL])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        return tuple(fmu.getReal([ld.vr[n] for n in names])) + tuple(fmu.getBoolean([ld.vr[n] for n in flags]))

    fmu, _ = ld.slave()
    fmu.setInteger([ld.vr["yaw_rate_source"]], [1])
    fmu.setReal([ld.vr["track_rear"], ld.vr["braked_axle_kinematic_hold_time"]], [1.5, 0.05])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fr, active = names.index("brake_torque_fr"), len(names)
    k = 0
    while True:                       # on to a step in the hold after the front brake
        out = step(fmu, k)
        k += 1
        if k > 50 and out[active] and out[fr] == 0.0:
            break
        assert k < 200, "no hold on the rear kinematic yaw rate"
    state = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(state)
    reference = [step(fmu, j) for j in range(k, k + 90)]
    assert any(not r[active] for r in reference) and any(r[active] for r in reference)
    fmu.setFMUstate(state)
    assert [step(fmu, j) for j in range(k, k + 90)] == reference
    other, _ = ld.slave("other")
    restored = other.deSerializeFMUstate(blob)
    other.setFMUstate(restored)
    assert [step(other, j) for j in range(k, k + 90)] == reference
    for f, st in ((fmu, state), (other, restored)):
        f.freeFMUstate(st)
        f.freeInstance()


@pytest.mark.parametrize("case", ["both front wheels", "in a turn"])
def test_no_yaw_moment_build_up_delay_on_even_friction_or_in_a_turn(fmu, case):
    """Both front wheels locking together (even friction), or the inner one in a turn (|ay_sensor|
    beyond abs_straight_ay_max): no split friction, nothing holds the left wheel back."""
    both = case == "both front wheels"
    res, demand = split_braking(fmu, stop=0.5, **({"slipping": ("fl", "fr")} if both else {"ay_sensor": live(3.0)}))
    assert not res["abs_split_friction"].any() and not res["abs_gma_active"].any()
    expected = res["brake_torque_fr"] if both else FRONT * held(demand, res["time"])
    np.testing.assert_allclose(res["brake_torque_fl"], expected)


@pytest.mark.parametrize("ay, r, select_low", [(live(0.0), 0.0, True), (live(3.0), 0.0, False),
                                             (0.0, 0.15, False), (3.0, 0.0, True)])
def test_rear_select_low_while_braking_straight(fmu, ay, r, select_low):
    """Driver braking 2000 N.m, the rear-left wheel slips from 0.3 s to 0.5 s: braking straight the
    rear right is let through at the rear left's share (select-low); in a turn it keeps its own. A
    failed ay (constant for ay_stuck_time, 0.1 s: stuck at 0 in a turn of 0.15 rad/s at 20 m/s,
    3 m/s2, steered for it; or at 3 m/s2 while going straight) does not decide: v times the yaw
    rate does."""
    slipping = lambda t: np.where((t >= 0.3) & (t < 0.5), 14.0 / R_WHEEL, 20.0 / R_WHEEL)
    swa = 0.15 * (L + K_US * 20.0 ** 2) * RATIO / 20.0          # the reference yaw rate is r: no ESP
    res = run(fmu, stop=0.7, brake_demand=2000.0, ay_sensor=ay, wheel_speed_rl=slipping, yaw_rate_sensor=r,
              steering_wheel_angle=swa if r else 0.0)
    t, full = res["time"], REAR * 2000.0
    released = (t > 0.35) & (t < 0.5)
    assert res["brake_torque_rl"][released].max() < 0.5 * full
    if select_low:
        np.testing.assert_allclose(res["brake_torque_rr"], res["brake_torque_rl"])
    else:
        np.testing.assert_allclose(res["brake_torque_rr"], full)
    off = run(fmu, stop=0.7, params={"abs_rear_select_low": False}, brake_demand=2000.0, ay_sensor=ay,
              wheel_speed_rl=slipping, yaw_rate_sensor=r, steering_wheel_angle=swa if r else 0.0)
    np.testing.assert_allclose(off["brake_torque_rr"], full)


def test_estimated_yaw_rate_on_split_friction_is_not_trusted_to_read_low(fmu):
    """Split friction found at 0.1 s (the right front wheel locks first: the car yaws left); from
    0.2 s the virtual sensor reads 0.05 rad/s and ay_sensor / v gives 0.2 rad/s: on the virtual
    yaw rate the controller uses the larger towards the left, with its gains doubled; on the sensor,
    or with split_friction_virtual false, the yaw rate as it is."""
    ay = lambda t: np.where(t < 0.2, 0.0, 0.2 * 20.0 / 0.919)
    common = dict(yaw_rate_virtual=0.05, yaw_rate_sensor=0.05, ay_sensor=ay)
    res, _ = split_braking(fmu, stop=0.4, params={"yaw_rate_source": 1}, **common)
    t = res["time"]
    late = t > 0.2 + 2 * H
    np.testing.assert_allclose(res["yaw_rate_used"][late], 0.2, rtol=1e-9)
    for params in ({"yaw_rate_source": 0}, {"yaw_rate_source": 1, "split_friction_virtual": False}):
        plain, _ = split_braking(fmu, stop=0.4, params=params, **common)
        np.testing.assert_allclose(plain["yaw_rate_used"][late], 0.05)
    # the same error with the gain 1 and 2: twice the moment while neither is limited
    one, _ = split_braking(fmu, stop=0.4, params={"yaw_rate_source": 1, "split_friction_virtual_gain": 1.0}, **common)
    window = late & (t < 0.25)
    assert res["esp_active"][window].all() and (np.abs(res["yaw_moment_demand"][window]) < 5000.0).all()
    np.testing.assert_allclose(res["yaw_moment_demand"][window], 2.0 * one["yaw_moment_demand"][window], rtol=1e-9)


def test_stability_braking_while_the_driver_brakes_releases_the_other_side_first(fmu):
    """Braking straight (no steering) while the car yaws left at 0.3 rad/s: the controller needs a
    moment to the right, and takes it first from the left wheels' driver torque."""
    res = run(fmu, stop=0.3, brake_demand=2000.0, yaw_rate_sensor=0.3)
    late = res["time"] > 0.2
    assert res["esp_active"][late].all() and (res["yaw_moment_demand"][late] < 0).all()
    full_front, full_rear = 0.5 * 0.65 * 2000.0, 0.5 * 0.35 * 2000.0
    assert (res["brake_torque_fl"][late] < full_front).all()
    assert (res["brake_torque_fr"][late] >= full_front).all() and (res["brake_torque_rr"][late] >= full_rear).all()


def test_invalid_qualifier_is_a_fault_within_one_sample_and_goes_to_limp_home(fmu):
    """yaw_rate_sensor_valid false from 1.0 s (the sensor's value, here a plausible one, is
    flagged lost): sensor_fault and fault_code 8 at the first sample that sees it, limp-home with
    source auto, and the invalid value is never used."""
    t_fault = 1.0
    valid = lambda t: t < t_fault
    sensor = lambda t: np.where(t < t_fault, virtual(t), 0.25)
    res = run(fmu, stop=1.5, params={"yaw_rate_source": 2}, yaw_rate_sensor=sensor, yaw_rate_virtual=virtual,
              yaw_rate_sensor_valid=valid)
    t = res["time"]
    seen = held(valid, t) == 0                  # outputs computed from an invalid qualifier
    assert not res["sensor_fault"][~seen].any() and res["sensor_fault"][seen].all()
    assert ((res["fault_code"][seen] & 8) == 8).all() and not (res["fault_code"][~seen] & 8).any()
    assert res["limp_home"][seen].all()
    np.testing.assert_allclose(res["yaw_rate_used"][seen], held(virtual, t[seen]), atol=1e-9)
    # source sensor: the controller keeps the last valid value instead of the flagged one
    own = run(fmu, stop=1.5, yaw_rate_sensor=sensor, yaw_rate_virtual=virtual, yaw_rate_sensor_valid=valid)
    np.testing.assert_allclose(own["yaw_rate_used"][seen], sensor(np.array([t_fault - H]))[0], atol=1e-12)
    assert not own["limp_home"].any() and own["sensor_fault"][seen].all()


def test_drive_torque_passes_through_without_wheel_spin(fmu):
    res = run(fmu, stop=0.2, drive_torque_request=lambda t: 1500.0 * t)
    np.testing.assert_allclose(res["drive_torque"], 1500.0 * held(lambda t: t, res["time"]), atol=1e-9)
    assert not res["asr_active"].any()


@pytest.mark.parametrize("spinning", ["fl", "fr"])
def test_traction_control_reduces_torque_and_brakes_the_spinning_wheel(fmu, spinning):
    """Both front wheels at 20 % drive slip from 0.1 s: the drive torque falls, no wheel is braked;
    one front wheel alone at 30 %: it is braked, the other is not."""
    spin = lambda t: np.where(t < 0.1, 20.0, 20.0 * 1.2) / R_WHEEL
    both = run(fmu, stop=0.4, drive_torque_request=1500.0, wheel_speed_fl=spin, wheel_speed_fr=spin)
    t = both["time"]
    assert both["drive_torque"][t < 0.1].min() == pytest.approx(1500.0)
    assert both["drive_torque"][-1] < 500.0 and both["asr_active"][-1]
    assert both["drive_slip_fl"][-1] == pytest.approx(0.2)
    assert (both["asr_brake_torque_fl"] == 0).all() and (both["brake_torque_fr"] == 0).all()
    one = run(fmu, stop=0.4, drive_torque_request=1500.0,
              **{f"wheel_speed_{spinning}": lambda t: np.where(t < 0.1, 20.0, 26.0) / R_WHEEL})
    other = "fr" if spinning == "fl" else "fl"
    assert one[f"asr_brake_torque_{spinning}"][-1] > 500.0
    assert one[f"brake_torque_{spinning}"][-1] == pytest.approx(one[f"asr_brake_torque_{spinning}"][-1])
    assert (one[f"brake_torque_{other}"] == 0).all()
    assert one["drive_torque"][-1] == pytest.approx(1500.0)     # the other wheel does not slip
    off = run(fmu, stop=0.4, params={"asr_enabled": False}, drive_torque_request=1500.0,
              wheel_speed_fl=spin, wheel_speed_fr=spin)
    np.testing.assert_allclose(off["drive_torque"], 1500.0)
    assert (off["brake_torque_fl"] == 0).all()


def test_split_friction_is_withdrawn_when_the_other_front_wheel_locks_soon_after(fmu):
    """Both front wheels lock 20 ms apart (uniform low friction, not split): the split-friction
    finding of the first release is withdrawn at the second, with the build-up delay; on true split
    friction (one wheel alone) it stays."""
    demand = lambda t: np.clip((t - 0.05) / 0.2, 0.0, 1.0) * 4000.0
    fr = lambda t: np.where((t >= 0.10) & (t < 0.15), 14.0, 20.0) / R_WHEEL
    fl = lambda t: np.where((t >= 0.12) & (t < 0.17), 14.0, 20.0) / R_WHEEL
    res = run(fmu, stop=1.0, brake_demand=demand, wheel_speed_fr=fr, wheel_speed_fl=fl)
    t = res["time"]
    assert res["abs_split_friction"][(t > 0.1) & (t < 0.12)].any()        # found at the first release
    assert not res["abs_split_friction"][t > 0.12 + 3 * H].any()          # and withdrawn at the second
    assert not res["abs_gma_active"][t > 0.12 + 3 * H].any()
    alone, _ = split_braking(fmu, stop=1.0)
    assert alone["abs_split_friction"][alone["time"] > 0.2].all()


def test_no_fault_from_a_healthy_sensor_at_a_coarse_step(fmu):
    """At communication steps of 0.1 s and 0.2 s (beyond twice debounce_time) a healthy sensor that
    agrees with the virtual one raises no fault: an empty debounce counter is never 'reached'."""
    for step in (0.1, 0.2):
        t = np.arange(0.0, 3.0 + step / 2, step)
        values = {f"wheel_speed_{w}": np.full_like(t, 20.0 / R_WHEEL) for w in WHEELS}
        values.update({n: np.zeros_like(t) for n in INPUTS})
        values["yaw_rate_sensor_valid"] = np.ones_like(t)
        inputs = np.zeros(t.size, dtype=[("time", float)] + [(n, bool if n in BOOLEAN_INPUTS else float)
                                                              for n in values])
        inputs["time"] = t
        for name, v in values.items():
            inputs[name] = v
        res = simulate_fmu(fmu, start_time=0.0, stop_time=3.0, step_size=step, output_interval=step,
                           start_values={"yaw_rate_source": 2}, input=inputs, validate=False)
        assert not res["sensor_fault"].any() and not res["limp_home"].any(), f"step {step} s"


def _turn_with_kinematics(fmu, r_virtual, r_rear, params, stop=0.3, v=20.0, swa=0.5, r_front=None):
    """A left turn at v where the virtual sensor reads r_virtual, the rear wheels' speeds give the
    kinematic yaw rate r_rear (track_rear 1.5 m) and the front wheels' r_front (track_front 1.55 m,
    steered by swa / 15; default: both front wheels at v), and ay_sensor is a small value with a
    ripple (an ay that does not change at all counts as failed; a small one keeps the load-transfer
    correction of the rear kinematic yaw rate small)."""
    half = 0.5 * 1.5 * r_rear
    front = {}
    if r_front is not None:
        half_f = 0.5 * 1.55 * r_front * math.cos(swa / RATIO)
        front = {"wheel_speed_fl": (v - half_f) / R_WHEEL, "wheel_speed_fr": (v + half_f) / R_WHEEL}
    return run(fmu, stop=stop, speed=v, steering_wheel_angle=swa, yaw_rate_virtual=r_virtual, ay_sensor=live(0.5),
               yaw_rate_sensor=r_virtual, wheel_speed_rl=(v - half) / R_WHEEL, wheel_speed_rr=(v + half) / R_WHEEL,
               **front, params={"track_rear": 1.5, "track_front": 1.55, "braked_axle_kinematic": True, **params})


def test_estimated_yaw_rate_gives_way_to_the_free_rear_wheels_while_a_front_wheel_is_braked(fmu):
    """Oversteer on the virtual yaw rate: the controller brakes the outer front wheel. Once the rear
    wheels have rolled freely for braked_axle_kinematic_rear_free_time (0.1 s) it uses their
    kinematic yaw rate (corrected for load transfer) instead of the estimate; not on the sensor, and
    not with the option off."""
    r_ref = r_ref_formula(20.0, 0.5)
    res = _turn_with_kinematics(fmu, 2.0 * r_ref, 1.8 * r_ref, {"yaw_rate_source": 1})
    t = res["time"]
    early, late = t < 0.1 - H / 2, t > 0.1 + 1.5 * H
    kin = res["yaw_rate_kinematic_corrected"]
    assert (res["brake_torque_fr"][t > 0.01] > 0.0).all()      # still oversteer on the kinematic yaw rate
    assert (kin[late] > 1.5 * r_ref).all() and (kin[late] < 1.8 * r_ref).all()
    np.testing.assert_allclose(res["yaw_rate_used"][early], 2.0 * r_ref, rtol=1e-9)
    np.testing.assert_allclose(res["yaw_rate_used"][late], kin[late], rtol=1e-12)
    assert res["braked_axle_kinematic_active"][late].all() and not res["braked_axle_kinematic_active"][early].any()
    for params in ({"yaw_rate_source": 0}, {"yaw_rate_source": 1, "braked_axle_kinematic": False}):
        plain = _turn_with_kinematics(fmu, 2.0 * r_ref, 1.8 * r_ref, params)
        np.testing.assert_allclose(plain["yaw_rate_used"], 2.0 * r_ref, rtol=1e-9)
        assert not plain["braked_axle_kinematic_active"].any()


def test_estimated_yaw_rate_gives_way_to_the_free_front_wheels_while_a_rear_wheel_is_braked(fmu):
    """Understeer on the virtual yaw rate: the controller brakes the inner rear wheel and, the front
    wheels rolling freely (braked_axle_kinematic_front_free_time 0), uses their kinematic yaw rate
    rolling_radius (w_fr - w_fl) / (track_front cos delta) from the next update on; not with the
    option off, not while a front wheel still slips, and not while the driver brakes (brake_demand
    beyond braking_threshold), though the controller then brakes the inner rear wheel harder than
    the driver's share."""
    r_ref = r_ref_formula(20.0, 0.5)
    res = _turn_with_kinematics(fmu, 0.3 * r_ref, 0.2 * r_ref, {"yaw_rate_source": 1}, r_front=0.4 * r_ref)
    t = res["time"]
    np.testing.assert_allclose(res["yaw_rate_kinematic_front"], 0.4 * r_ref, rtol=1e-9)
    assert (res["brake_torque_rl"][t > 0.01] > 0.0).all()       # still understeer on the front kinematic
    late = t > 1.5 * H
    np.testing.assert_allclose(res["yaw_rate_used"][late], 0.4 * r_ref, rtol=1e-9)
    assert res["braked_axle_kinematic_active"][late].all()
    off = _turn_with_kinematics(fmu, 0.3 * r_ref, 0.2 * r_ref, {"yaw_rate_source": 1, "braked_axle_kinematic": False},
                                r_front=0.4 * r_ref)
    np.testing.assert_allclose(off["yaw_rate_used"], 0.3 * r_ref, rtol=1e-9)
    # a front wheel still slipping (10 % below the vehicle speed: released, not yet spun up) is not free
    slow = run(fmu, stop=0.1, speed=20.0, steering_wheel_angle=0.5, yaw_rate_virtual=0.3 * r_ref,
               yaw_rate_sensor=0.3 * r_ref, wheel_speed_fl=0.9 * 20.0 / R_WHEEL,
               ay_sensor=live(0.5), params={"yaw_rate_source": 1, "braked_axle_kinematic": True})
    assert (slow["brake_torque_rl"][slow["time"] > 0.01] > 0.0).all()
    assert not slow["braked_axle_kinematic_active"].any()
    np.testing.assert_allclose(slow["yaw_rate_used"], 0.3 * r_ref, rtol=1e-9)
    braking = run(fmu, stop=0.1, speed=20.0, steering_wheel_angle=0.5, yaw_rate_virtual=0.3 * r_ref,
                  yaw_rate_sensor=0.3 * r_ref, brake_demand=500.0, ay_sensor=live(0.5),
                  params={"yaw_rate_source": 1, "braked_axle_kinematic": True})
    t_b = braking["time"]
    assert (braking["brake_torque_rl"][t_b > 0.01] > braking["brake_torque_rr"][t_b > 0.01]).all()  # stability braking
    assert not braking["braked_axle_kinematic_active"].any()
    np.testing.assert_allclose(braking["yaw_rate_used"], 0.3 * r_ref, rtol=1e-9)


def test_braked_axle_kinematic_holds_after_the_front_brake_is_released(fmu):
    """The rear wheels say the car yaws as the reference wants: once the controller uses them it
    deactivates and releases the front brake, and keeps using them for
    braked_axle_kinematic_hold_time (here 0.05 s); then the estimate is back and it brakes again."""
    r_ref = r_ref_formula(20.0, 0.5)
    res = _turn_with_kinematics(fmu, 2.0 * r_ref, r_ref, {"yaw_rate_source": 1, "braked_axle_kinematic_hold_time": 0.05},
                                stop=0.4)
    t, fr, active = res["time"], res["brake_torque_fr"], res["braked_axle_kinematic_active"]
    release = t[(t > 0.1 - H / 2) & (fr == 0.0)].min()
    assert release < 0.1 + 1.5 * H
    assert active[(t > 0.1 - H / 2) & (t < release + 0.05 - H / 2)].all()
    back = (t > release + 0.05 - H / 2) & (t < release + 0.05 + 1.5 * H)
    assert (~active[back]).sum() == 1              # one sample on the estimate, which brakes again
    np.testing.assert_allclose(res["yaw_rate_used"][back & ~active], 2.0 * r_ref, rtol=1e-9)
    assert (fr[t > release + 0.05 + 3 * H] > 0.0).any()


def test_braked_axle_kinematic_holds_after_the_rear_brake_is_released(fmu):
    """Understeer on the virtual yaw rate, the front wheels saying the car yaws as the reference
    wants: once the controller uses their kinematic yaw rate it deactivates and releases the inner
    rear brake, keeps using them for braked_axle_kinematic_hold_time (here 0.05 s), then the
    estimate is back and it brakes the inner rear wheel again."""
    r_ref = r_ref_formula(20.0, 0.5)
    res = _turn_with_kinematics(fmu, 0.3 * r_ref, 0.2 * r_ref, {"yaw_rate_source": 1, "braked_axle_kinematic_hold_time": 0.05},
                                stop=0.4, r_front=r_ref)
    t, rl, active = res["time"], res["brake_torque_rl"], res["braked_axle_kinematic_active"]
    assert rl[0] > 0.0 and res["esp_active"][0]     # the estimate: understeer, the inner rear wheel braked
    release = t[(t > 0.0) & (rl == 0.0)].min()
    assert release < 1.5 * H
    np.testing.assert_allclose(res["yaw_rate_used"][(t > release - H / 2) & (t < release + 0.05 - H / 2)], r_ref, rtol=1e-9)
    assert active[(t > release - H / 2) & (t < release + 0.05 - H / 2)].all()
    back = (t > release + 0.05 - H / 2) & (t < release + 0.05 + 1.5 * H)
    assert (~active[back]).sum() == 1               # one sample on the estimate, which brakes again
    np.testing.assert_allclose(res["yaw_rate_used"][back & ~active], 0.3 * r_ref, rtol=1e-9)
    assert (rl[t > release + 0.05 + 3 * H] > 0.0).any()
    assert not (res["brake_torque_fl"] > 0.0).any() and not (res["brake_torque_fr"] > 0.0).any()
