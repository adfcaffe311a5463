"""SkyhookController.fmu loaded with fmpy, open loop with prescribed inputs: passive mode, the
signs of the modal skyhook corner forces, clipping to the semi-active band, the inverse damper
map checked through the forward map (vs_damper.h's formula, written again here), the
five-accelerometer estimate and the current rate limit."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from vsensor.cosim.build import build_fmu

H = 0.002
CORNERS = ("fl", "fr", "rl", "rr")
LF, LR, TF, TR = 1.04, 1.56, 1.5, 1.48
X = np.array([LF, LF, -LR, -LR])
Y = np.array([TF / 2, -TF / 2, TR / 2, -TR / 2])
GAINS = np.array([8000.0, 3000.0, 12000.0])      # c_heave, c_roll, c_pitch
#: the plain clipped modal skyhook these tests check (the tuned defaults add a lead, an envelope,
#: a velocity filter and the impact gains, tested below and in closed loop in test_skyhook_comfort.py; mode 2's
#: external velocities as they come: their default high-pass has its own test)
PLAIN = {"c_heave": GAINS[0], "c_roll": GAINS[1], "c_pitch": GAINS[2], "current_rate_max": 100.0,
         "stroke_velocity_lead": 0.0, "stroke_velocity_envelope_time_constant": 0.0,
         "velocity_filter_time_constant": 0.0, "external_highpass": False, "impact_crest_factor": 0.0}
I_MIN, I_MAX = 0.3, 1.6
TAU = 0.8                                         # integrator_time_constant
INPUTS = ("heave_velocity_in", "roll_rate_in", "pitch_rate_in", "body_accel_fl", "body_accel_fr",
          "body_accel_rl", "wheel_accel_fl", "wheel_accel_fr") + tuple(f"stroke_{c}" for c in CORNERS)


def shape(v, r=0.5, v_knee=0.15):
    return v * (r + (1 - r) / (1 + np.abs(v) / v_knee))


def damper_force(i, v):
    """vs_damper.h: F = shape(v) [c_soft + lambda(i) (c_hard - c_soft)], plant defaults."""
    s_ref = shape(0.5)
    soft = np.where(v > 0, 500.0, 1000.0) / s_ref
    hard = np.where(v > 0, 1800.0, 4000.0) / s_ref
    lam = np.clip((i - I_MIN) / (I_MAX - I_MIN), 0.0, 1.0)
    return shape(v) * (soft + lam * (hard - soft))


def allocation():
    g = np.vstack([np.ones(4), Y, -X])
    return np.linalg.pinv(g)


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return str(build_fmu("SkyhookController", tmp_path_factory.mktemp("skyhook_fmu")))


def run(fmu, stop=0.2, params=None, **signals):
    """Inputs as constants or functions of time (default 0); outputs recorded at t come from the
    inputs at t - H."""
    t = np.arange(0.0, stop + H / 2, H)
    inputs = np.zeros(t.size, dtype=[("time", float)] + [(n, float) for n in INPUTS])
    inputs["time"] = t
    for name, sig in signals.items():
        inputs[name] = sig(t) if callable(sig) else sig
    return simulate_fmu(fmu, start_time=0.0, stop_time=stop, step_size=H, output_interval=H,
                        start_values={**PLAIN, **(params or {})}, input=inputs, validate=False)


def strokes(rates):
    """Stroke ramps with the given stroke velocities (compression positive), by corner."""
    return {f"stroke_{c}": (lambda t, r=r: r * t) for c, r in zip(CORNERS, rates)}


def last(res, prefix):
    return np.array([res[f"{prefix}_{c}"][-1] for c in CORNERS])


def test_validates(fmu):
    assert validate_fmu(fmu) == []


def test_mode0_gives_the_passive_current(fmu):
    res = run(fmu, params={"mode": 0, "passive_current": 0.9}, heave_velocity_in=0.3,
              body_accel_fl=2.0, **strokes([0.1, -0.2, 0.3, -0.1]))
    for c in CORNERS:
        np.testing.assert_allclose(res[f"damper_current_{c}"], 0.9)
    np.testing.assert_allclose(last(res, "force_target"), damper_force(0.9, np.array([0.1, -0.2, 0.3, -0.1])),
                               rtol=1e-3)


def test_mode2_heave_up_hardens_the_corners_in_rebound(fmu):
    # body moving up at 0.2 m/s; front corners in rebound, rear ones in compression (slowly
    # enough that the skyhook force lies inside the band at 0.05 m/s: 142 to 569 N in rebound)
    rates = np.array([-0.05, -0.05, 0.05, 0.05])
    res = run(fmu, params={"mode": 2}, heave_velocity_in=0.2, **strokes(rates))
    current, force, v = last(res, "damper_current"), last(res, "force_target"), last(res, "stroke_velocity")
    np.testing.assert_allclose(v, rates, rtol=1e-6)
    assert (current[:2] > I_MIN + 0.05).all()        # rebound: harder, pulls the body down
    np.testing.assert_allclose(current[2:], I_MIN)   # compression would push it up: soft
    assert (force[:2] < 0).all() and (force[2:] > 0).all()
    # the rebound corners give the skyhook allocation itself (inside the band)
    wanted = allocation() @ (-GAINS * [0.2, 0.0, 0.0])
    np.testing.assert_allclose(force[:2], wanted[:2], rtol=1e-9)
    # the rear ones, asked for a downward force while compressing, give the soft force
    np.testing.assert_allclose(force[2:], damper_force(I_MIN, rates[2:]), rtol=1e-9)
    # round trip: the forward map at the commanded current gives the target force
    np.testing.assert_allclose(damper_force(current, v), force, rtol=1e-6)
    # the allocation reproduces the modal demand: heave force, no roll or pitch moment
    g = np.vstack([np.ones(4), Y, -X])
    np.testing.assert_allclose(g @ wanted, [-GAINS[0] * 0.2, 0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize("mode, rate, rates, sign", [
    ("roll", 0.5, [-0.2, 0.2, -0.2, 0.2], np.array([-1, 1, -1, 1])),    # left up: push left down
    ("pitch", 0.4, [0.2, 0.2, -0.2, -0.2], np.array([1, 1, -1, -1])),   # nose down: lift the front
])
def test_mode2_roll_and_pitch_signs(fmu, mode, rate, rates, sign):
    res = run(fmu, params={"mode": 2}, **{f"{mode}_rate_in": rate}, **strokes(rates))
    force, current = last(res, "force_target"), last(res, "damper_current")
    assert (np.sign(force) == sign).all()
    assert (current > I_MIN).all()
    modal = np.zeros(3)
    modal[1 if mode == "roll" else 2] = -GAINS[1 if mode == "roll" else 2] * rate
    wanted = allocation() @ modal
    lo = np.minimum(damper_force(I_MIN, np.array(rates)), damper_force(I_MAX, np.array(rates)))
    hi = np.maximum(damper_force(I_MIN, np.array(rates)), damper_force(I_MAX, np.array(rates)))
    np.testing.assert_allclose(force, np.clip(wanted, lo, hi), rtol=1e-9)
    np.testing.assert_allclose(damper_force(current, np.array(rates)), force, rtol=1e-6)


def test_mode2_external_highpass_is_the_accelerometer_band(fmu):
    # external velocities: an offset plus a 1.5 Hz sine; with external_highpass (the default) they
    # reach the law through the leaky integrators of the accelerometer estimate fed with their
    # difference quotient, started at rest: the offset never shows, the sine passes with the
    # integrators' gain and phase
    stop, f = 4.0, 1.5
    def heave(t):
        return 0.3 + 0.05 * np.sin(2 * np.pi * f * t)
    def roll(t):
        return -0.2 + 0.0 * t
    res = run(fmu, stop=stop, params={"mode": 2, "external_highpass": True}, heave_velocity_in=heave,
              roll_rate_in=roll)
    used = res["heave_velocity_used"]
    # recursion written again: the input at t - H drives the output recorded at t
    x = heave(res["time"] - H)
    x[0] = heave(0.0)
    a = np.exp(-H / TAU)
    want = np.zeros_like(x)
    for k in range(1, x.size):
        want[k] = want[k - 1] * a + (1 - a) * TAU * (x[k] - x[k - 1]) / H
    np.testing.assert_allclose(used, want, atol=1e-9)
    # the band the modal fit models the skyhook's with (identify's OutputFilter at its corner, a
    # bilinear first-order Butterworth): the same to 1e-5 of the signal
    from vsensor.identify.output_filter import SKYHOOK_CUTOFF, OutputFilter
    assert abs(1 / (2 * np.pi * TAU) - SKYHOOK_CUTOFF) < 1e-12
    model = OutputFilter().apply(x - x[0], H)
    assert np.max(np.abs(model - used)) < 1e-5 * np.max(np.abs(used))
    np.testing.assert_allclose(res["roll_rate_used"], 0.0, atol=1e-12)      # a constant: nothing
    late = res["time"] > 2.0
    gain = np.std(used[late]) / np.std(0.05 * np.sin(2 * np.pi * f * res["time"][late]))
    corner = 1 / (2 * np.pi * TAU)
    assert abs(gain - f / np.hypot(f, corner)) < 0.01
    assert abs(np.mean(used[late])) < 0.01                                # the offset is gone
    # on by default (the model description's start value), off: as they come
    from fmpy import read_model_description
    md = {v.name: v for v in read_model_description(fmu).modelVariables}
    assert md["external_highpass"].start in (True, "true")
    res = run(fmu, stop=0.1, params={"mode": 2}, heave_velocity_in=heave)
    np.testing.assert_allclose(res["heave_velocity_used"][1:], heave(res["time"][1:] - H), atol=1e-12)


def test_clipping_to_the_semi_active_band(fmu):
    # a huge heave demand: the rebound corners saturate at the hard curve
    rates = np.array([-0.05, -0.4, 0.1, 0.3])
    res = run(fmu, params={"mode": 2, "current_rate_max": 0.0}, heave_velocity_in=2.0, **strokes(rates))
    force, current = last(res, "force_target"), last(res, "damper_current")
    np.testing.assert_allclose(force[:2], damper_force(I_MAX, rates[:2]), rtol=1e-6)
    np.testing.assert_allclose(current[:2], I_MAX)
    np.testing.assert_allclose(force[2:], damper_force(I_MIN, rates[2:]), rtol=1e-6)
    np.testing.assert_allclose(current[2:], I_MIN)
    # current limits narrower than the map clip the command
    res = run(fmu, params={"mode": 2, "current_limit_min": 0.5, "current_limit_max": 1.2},
              heave_velocity_in=2.0, **strokes(rates))
    np.testing.assert_allclose(last(res, "damper_current"), [1.2, 1.2, 0.5, 0.5])


def test_inverse_map_round_trip_over_the_band(fmu):
    # demands spread over the band at several stroke velocities, in both directions
    for heave in (0.02, 0.05, 0.1, 0.2):
        for rate in (-0.6, -0.1, -0.02):
            rates = np.full(4, rate)
            res = run(fmu, stop=0.05, params={"mode": 2, "current_rate_max": 0.0},
                      heave_velocity_in=heave, **strokes(rates))
            force, current = last(res, "force_target"), last(res, "damper_current")
            v = last(res, "stroke_velocity")
            assert ((current >= I_MIN) & (current <= I_MAX)).all()
            np.testing.assert_allclose(damper_force(current, v), force, rtol=1e-9, atol=1e-9)


def corner_accels(heave, roll, pitch):
    """Vertical accelerations at the three body accelerometers (fl, fr, rl), from constant modal
    accelerations or functions of time."""
    f = [m if callable(m) else (lambda t, m=m: np.full_like(t, m)) for m in (heave, roll, pitch)]
    return {f"body_accel_{c}": (lambda t, k=k: f[0](t) - X[k] * f[2](t) + Y[k] * f[1](t))
            for k, c in enumerate(("fl", "fr", "rl"))}


@pytest.mark.parametrize("which", [0, 1, 2])
def test_five_accelerometer_estimate(fmu, which):
    acc = np.zeros(3)
    acc[which] = 1.0                     # heave [m/s2], roll, pitch [rad/s2] accelerations
    res = run(fmu, stop=0.5, params={"mode": 1}, **corner_accels(*acc))
    got = np.array([res["heave_velocity_used"][-1], res["roll_rate_used"][-1], res["pitch_rate_used"][-1]])
    # leaky integrator, exact for a held input: tau (1 - exp(-t / tau))
    t = res["time"][-1]
    expected = acc * TAU * (1 - np.exp(-t / TAU))
    np.testing.assert_allclose(got, expected, atol=1e-9)


def test_five_accelerometer_estimate_does_not_drift(fmu):
    # an accelerometer bias of 0.1 m/s2 on all three: the velocity settles at tau * bias
    res = run(fmu, stop=10.0, params={"mode": 1}, **corner_accels(0.1, 0.0, 0.0))
    assert abs(res["heave_velocity_used"][-1]) < 0.1 * TAU * 1.0001
    # a 1.2 Hz heave motion: the estimate is the true velocity through the high-pass
    # j w tau / (1 + j w tau) (gain 0.991, phase lead 6 deg at 1.2 Hz)
    w, amp = 2 * np.pi * 1.2, 0.02
    res = run(fmu, stop=8.0, params={"mode": 1},
              **corner_accels(lambda t: -amp * w * w * np.sin(w * t), 0.0, 0.0))
    t = res["time"]
    tail = t > 5.0
    gain = 1j * w * TAU / (1 + 1j * w * TAU)
    expected = np.real(amp * w * gain * np.exp(1j * w * (t - H / 2)))   # inputs held over a step
    err = res["heave_velocity_used"][tail] - expected[tail]
    assert np.max(np.abs(err)) < 0.01 * amp * w
    assert np.max(np.abs(res["roll_rate_used"])) < 1e-12 and np.max(np.abs(res["pitch_rate_used"])) < 1e-12


def test_mode1_front_stroke_velocity_from_accelerometers(fmu):
    # the wheel moves up relative to the body at a constant acceleration difference of 2 m/s2:
    # stroke s = t^2 (compression), stroke velocity 2 t
    res = run(fmu, stop=0.6, params={"mode": 1}, wheel_accel_fl=2.0, wheel_accel_fr=2.0,
              stroke_fl=lambda t: t ** 2, stroke_fr=lambda t: t ** 2)
    t = res["time"][-1]
    assert res["stroke_velocity_fl"][-1] == pytest.approx(2 * t, rel=0.03)
    assert res["stroke_velocity_fr"][-1] == pytest.approx(2 * t, rel=0.03)


def test_stroke_tracker(fmu):
    """stroke_tracker_acceleration > 0: an alpha-beta tracker per stroke. It follows a constant
    stroke velocity exactly once settled, and on a noisy stroke (the plant's sensor noise, 0.1 mm,
    at the loop's 5 ms step) it reads the velocity of a 1.5 Hz body motion closer than the filtered
    backward difference does (the default, stroke_tracker_acceleration 0)."""
    ramp = run(fmu, stop=1.0, params={"mode": 2, "stroke_tracker_acceleration": 2.5}, **strokes([0.1, -0.2, 0.05, 0.3]))
    np.testing.assert_allclose(last(ramp, "stroke_velocity"), [0.1, -0.2, 0.05, 0.3], rtol=1e-6)
    h = 0.005
    t = np.arange(0.0, 4.0 + h / 2, h)
    rng = np.random.default_rng(2)
    stroke = 0.01 * np.sin(2 * np.pi * 1.5 * t) + 1e-4 * rng.standard_normal(t.size)
    true = 0.01 * 2 * np.pi * 1.5 * np.cos(2 * np.pi * 1.5 * t)
    inputs = np.zeros(t.size, dtype=[("time", float)] + [(n, float) for n in INPUTS])
    inputs["time"] = t
    inputs["stroke_rl"] = stroke
    err = {}
    for a in (0.0, 2.5):
        res = simulate_fmu(fmu, start_time=0.0, stop_time=4.0, step_size=h, output_interval=h,
                           start_values={**PLAIN, "mode": 2, "stroke_tracker_acceleration": a}, input=inputs,
                           validate=False)
        v = np.interp(t, res["time"], res["stroke_velocity_rl"])
        # outputs at t come from the inputs held over the step before: compare with the velocity at t - h
        err[a] = float(np.sqrt(np.mean((v[200:] - np.interp(t[200:] - h, t, true)) ** 2)))
    print(f"stroke velocity RMS error: filtered difference {err[0.0]:.4f}, tracker {err[2.5]:.4f} m/s")
    assert err[2.5] < 0.7 * err[0.0]


def test_current_rate_limit(fmu):
    rates = np.array([-0.3, -0.3, -0.3, -0.3])
    heave = lambda t: np.where(t < 0.1, 0.0, 5.0)     # saturates: hard from soft
    res = run(fmu, params={"mode": 2, "current_rate_max": 50.0}, heave_velocity_in=heave, **strokes(rates))
    i = res["damper_current_fl"]
    assert np.max(np.abs(np.diff(i))) <= 50.0 * H + 1e-12
    assert i[-1] == pytest.approx(I_MAX)
    rise = res["time"][np.argmax(i > I_MAX - 1e-9)] - res["time"][np.argmax(i > I_MIN + 1e-9)]
    assert rise == pytest.approx((I_MAX - I_MIN) / 50.0, abs=2 * H)


@pytest.mark.parametrize("params, text", [({"mode": 5}, "mode"), ({"damper_digressivity": 0.0}, "digressivity"),
                                          ({"lf": -1.0}, "lf")])
def test_bad_parameters_give_an_error(fmu, params, text):
    messages = []
    with pytest.raises(FMICallException):
        simulate_fmu(fmu, stop_time=0.01, step_size=H, start_values=params, validate=False,
                     logger=lambda *args: messages.append(args[-1].decode()))
    assert any(text in m for m in messages), messages


# ---- the terms of the tuned law: ADD, mixed SH-ADD, groundhook, lead, envelope ----

def _heave_ramp(fmu, params, accel=2.0, rate=-0.05):
    """Mode 2, the heave velocity rising at ``accel`` [m/s2], every stroke at ``rate``; the last
    force targets (all corners alike)."""
    res = run(fmu, params={"mode": 2, "current_rate_max": 0.0, **params},
              heave_velocity_in=lambda t: accel * t, **strokes([rate] * 4))
    return last(res, "force_target")


@pytest.mark.parametrize("crossover, heave_force", [
    (0.0, -(450.0 * 2.0 + 2000.0 * 2.0 * (0.2 - H))),   # the sum of both terms
    (1.0, -(2000.0 * 2.0 * (0.2 - H))),                 # 2 pi 1 Hz |0.4| >= |2|: skyhook alone
    (0.5, -(450.0 * 2.0)),                              # 2 pi 0.5 Hz |0.4| < |2|: ADD alone
])
def test_add_term_and_mixed_sh_add(fmu, crossover, heave_force):
    """At the end the heave velocity is about 0.4 m/s (the input at 0.2 s - H) and its acceleration
    2 m/s2; corners in rebound
    at 0.05 m/s (band 142 to 569 N): F_heave = -c_heave w - add_heave a, or one of them."""
    force = _heave_ramp(fmu, {"c_heave": 2000.0, "add_heave": 450.0, "sh_add_crossover": crossover})
    np.testing.assert_allclose(force, allocation() @ [heave_force, 0.0, 0.0], rtol=1e-6)


def test_groundhook_pushes_on_a_rising_wheel(fmu):
    """Body still, every wheel rising at 0.05 m/s (compression): F_i = groundhook * 0.05 upward."""
    res = run(fmu, params={"mode": 2, "current_rate_max": 0.0, "c_heave": 0.0, "c_roll": 0.0,
                           "c_pitch": 0.0, "groundhook": 4000.0}, **strokes([0.05] * 4))
    np.testing.assert_allclose(last(res, "force_target"), 200.0, rtol=1e-6)


def test_lead_sets_the_current_for_the_stroke_velocity_ahead(fmu):
    """Strokes accelerating into rebound at 1 m/s2, no demand: the soft force at v + lead dv/dt."""
    lead = 0.012
    res = run(fmu, params={"mode": 2, "stroke_velocity_lead": lead},
              **{f"stroke_{c}": (lambda t: -0.5 * t ** 2) for c in CORNERS})
    v = last(res, "stroke_velocity")
    np.testing.assert_allclose(last(res, "force_target"), damper_force(I_MIN, v - lead), rtol=1e-6)


def test_envelope_holds_the_recent_stroke_speed(fmu):
    """A stroke that slowed from 0.2 to 0.05 m/s in rebound 0.1 s ago: the current is set for the
    decaying peak 0.2 exp(-0.1 / te), not for the present speed."""
    te = 10.0
    stroke = lambda t: np.where(t < 0.1, -0.2 * t, -0.02 - 0.05 * (t - 0.1))
    res = run(fmu, params={"mode": 2, "stroke_velocity_envelope_time_constant": te},
              **{f"stroke_{c}": stroke for c in CORNERS})
    np.testing.assert_allclose(last(res, "stroke_velocity"), -0.05, rtol=1e-3)
    np.testing.assert_allclose(last(res, "force_target"), damper_force(I_MIN, -0.2 * np.exp(-0.1 / te)),
                               rtol=2e-3)


@pytest.mark.parametrize("crest", [5.0, 0.0])
def test_an_impact_raises_the_gains_for_the_hold_time(fmu, crest):
    """The body rising at 0.2 m/s over strokes at 0.05 m/s (front rebound, rear compression), and at
    0.5 s a 10 ms stroke of 3 m/s at the rear right (a pothole's edge: 60 times its RMS): for
    impact_hold_time after it the front corners give impact_gain_heave times the skyhook force
    (inside the band); no impact before it, none with impact_crest_factor 0, and none at the start,
    where the strokes' RMS is still 0 but their speed is below impact_velocity_min."""
    hold, gain = 0.3, 1.1
    rates = [-0.05, -0.05, 0.05, 0.05]
    sig = strokes(rates)
    sig["stroke_rr"] = lambda t: 0.05 * t + 3.0 * np.clip(t - 0.5, 0.0, 0.01)
    res = run(fmu, stop=1.0, params={"mode": 2, "impact_crest_factor": crest, "impact_hold_time": hold,
                                     "impact_gain_heave": gain}, heave_velocity_in=0.2, **sig)
    t, active = res["time"], res["impact_active"].astype(bool)
    at = lambda s: int(np.argmin(np.abs(t - s)))
    front = lambda s: np.array([res[f"force_target_{c}"][at(s)] for c in ("fl", "fr")])
    wanted = allocation() @ (-GAINS * [0.2, 0.0, 0.0])
    np.testing.assert_allclose(front(0.45), wanted[:2], rtol=1e-9)
    assert not active[t < 0.5].any()
    if crest:
        assert active[(t > 0.52) & (t < 0.5 + hold)].all() and not active[t > 0.52 + hold].any()
        np.testing.assert_allclose(front(0.7), gain * wanted[:2], rtol=1e-9)
        np.testing.assert_allclose(front(0.95), wanted[:2], rtol=1e-9)
    else:
        assert not active.any()
        np.testing.assert_allclose(front(0.7), wanted[:2], rtol=1e-9)


def test_an_impact_is_judged_against_the_strokes_own_rms(fmu):
    """A rough stroke: 1.2 m/s sine strokes at 8 Hz at every corner (above impact_velocity_min, but
    no crest: peak / RMS = 1.4) never count as an impact, from the first step on; a spike of 12 m/s at
    0.6 s does (7 times the RMS). Then a huge but finite stroke sample (1e6 m) at 1.0 s: its square is capped, so the mean square stays
    finite and decays, and an impact 2.5 s later is found again."""
    w = 2 * np.pi * 8.0
    rough = lambda t: 1.2 / w * np.sin(w * t)
    sig = {f"stroke_{c}": rough for c in CORNERS}
    sig["stroke_fl"] = lambda t: (rough(t) + 0.12 * np.clip(t - 0.6, 0.0, 0.01) / 0.01
                                  + 1e6 * ((t >= 1.0) & (t < 1.0 + H / 2)) + 0.12 * np.clip(t - 3.5, 0.0, 0.01) / 0.01)
    params = {"mode": 2, "impact_crest_factor": 5.0, "impact_hold_time": 0.2}
    res = run(fmu, stop=3.8, params=params, pitch_rate_in=0.02, **sig)
    t, active = res["time"], res["impact_active"].astype(bool)
    assert not active[t < 0.6].any()
    assert active[(t > 0.62) & (t < 0.78)].all() and not active[(t > 0.85) & (t < 1.0)].any()
    assert active[(t > 3.52) & (t < 3.68)].all()


@pytest.mark.parametrize("mode, rate, rates", [
    ("pitch", 0.065, [0.05, 0.05, -0.05, -0.05]),     # nose down: lift the front, pull the rear down
    ("roll", 0.158, [-0.05, 0.05, -0.05, 0.05]),      # left up: pull the left down, push the right up
])
def test_an_impact_raises_the_roll_and_pitch_gains_too(fmu, mode, rate, rates):
    """As the heave case: after a stroke spike at the rear right the front corners give
    impact_gain_<mode> (1.5) times the skyhook allocation of that mode (inside the band)."""
    sig = strokes(rates)
    sig["stroke_rr"] = lambda t: rates[3] * t + 3.0 * np.clip(t - 0.5, 0.0, 0.01)
    res = run(fmu, stop=0.8, params={"mode": 2, "impact_crest_factor": 5.0, f"impact_gain_{mode}": 1.5},
              **{f"{mode}_rate_in": rate}, **sig)
    t = res["time"]
    at = lambda s: int(np.argmin(np.abs(t - s)))
    front = lambda s: np.array([res[f"force_target_{c}"][at(s)] for c in ("fl", "fr")])
    demand = np.zeros(3)
    demand[1 if mode == "roll" else 2] = rate
    wanted = allocation() @ (-GAINS * demand)
    np.testing.assert_allclose(front(0.45), wanted[:2], rtol=1e-9)
    np.testing.assert_allclose(front(0.7), 1.5 * wanted[:2], rtol=1e-9)
