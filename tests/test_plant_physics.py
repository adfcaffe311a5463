"""Physics of VehiclePlant.fmu: the real FMU, built once for this module and driven through fmpy.

Every reference figure is computed here from the plant's own parameters (read from its model
description), never taken from the plant's outputs:

1. linear-range yaw-rate gain against the single-track formula (60/80/100 km/h, ay <= 0.3 g);
2. heave, pitch and wheel-hop frequencies against their analytic values;
3. no drift on a flat road at constant speed;
4. without ESP, a sine with dwell at 6.5 A spins the car (FMVSS 126 1.75 s ratio > 20 %);
5. halving the internal step changes the yaw-rate trace by < 1 %;
plus the steady-state lateral load-transfer balance, the load-dependent effective rolling radius
(Pacejka MF 6.1) in a steady turn, the road bank (standing and driving straight on a cross-slope),
braking to a stop, the damper map, the sensors (seeded, switchable, per-wheel radius) and the
parameter checks.
"""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from scipy.signal import butter, filtfilt

from vsensor.cosim.build import build_fmu

G = 9.80665
DEG = math.pi / 180.0
CORNERS = ("fl", "fr", "rl", "rr")
H = 0.005                       # communication step of every test
NO_RESISTANCE = {"rolling_resistance": 0.0, "drag_area": 0.0}


@pytest.fixture(scope="module")
def plant_fmu(tmp_path_factory):
    return build_fmu("VehiclePlant", tmp_path_factory.mktemp("plant"))


@pytest.fixture(scope="module")
def amplitude_a(plant_fmu):
    """FMVSS 126 A of the default plant (see slowly_increasing_steer_a)."""
    return slowly_increasing_steer_a(plant_fmu)


class Plant:
    """One FMU2Slave instance: parameters set in initialisation mode, then fixed-step runs."""

    def __init__(self, fmu, params=None, logger=None):
        self.md = read_model_description(str(fmu))
        self.var = {v.name: v for v in self.md.modelVariables}
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.dir = extract(str(fmu))
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                           modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="plant")
        callbacks = None
        if logger is not None:
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = logger
        self.s.instantiate(callbacks=callbacks)
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        for name, value in (params or {}).items():
            kind = self.var[name].type
            if kind == "Real":
                self.s.setReal([self.vr[name]], [float(value)])
            elif kind == "Integer":
                self.s.setInteger([self.vr[name]], [int(value)])
            else:
                self.s.setBoolean([self.vr[name]], [bool(value)])
        self.s.exitInitializationMode()
        self.t = 0.0

    def par(self, name):
        """A parameter or calculated parameter, as the plant holds it."""
        return self.s.getReal([self.vr[name]])[0]

    def get(self, *names):
        return self.s.getReal([self.vr[n] for n in names])

    def run(self, duration, outputs, inputs=None):
        """Run for duration; inputs(t, plant) -> {name: value} is called before each step with
        the step's start time. Returns (t, {output: array}) including the initial point."""
        n = int(round(duration / H))
        vrs = [self.vr[o] for o in outputs]
        data = np.empty((n + 1, len(outputs)))
        times = self.t + H * np.arange(n + 1)
        data[0] = self.s.getReal(vrs)
        for k in range(n):
            if inputs is not None:
                u = inputs(self.t, self)
                if u:
                    self.s.setReal([self.vr[a] for a in u], [float(v) for v in u.values()])
            self.s.doStep(self.t, H)
            self.t += H
            data[k + 1] = self.s.getReal(vrs)
        return times, {o: data[:, i] for i, o in enumerate(outputs)}

    def close(self):
        self.s.terminate()
        self.s.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def start(fmu, params):
    return Plant(fmu, dict({"ideal_sensors": True}, **params))


def hold_speed(v_target, gain=2000.0):
    """Drive-torque P controller on the true vx (keeps the speed in steady-state tests)."""
    return lambda p: gain * (v_target - p.get("vx")[0])


# ---- reference figures from the parameters ---------------------------------------------------

def tyre_cornering_stiffness(c0, fz, fz0, k):
    """C(Fz) = C0 f (1 + k (1 - f)), f = Fz/Fz0, held at its maximum beyond f = (1 + k) / 2k."""
    f = fz / fz0
    if k > 0:
        f = min(f, (1 + k) / (2 * k))
    return c0 * f * (1 + k * (1 - f))


def single_track(p):
    """Static axle loads, axle cornering stiffnesses and understeer gradient from the parameters."""
    m, L, a = p.par("mass"), p.par("wheelbase"), p.par("cog_to_front_axle")
    b = L - a
    fz0, k = p.par("tyre_nominal_load"), p.par("tyre_cornering_stiffness_load_sensitivity")
    fz_front, fz_rear = m * G * b / L / 2, m * G * a / L / 2          # per wheel
    cf = 2 * tyre_cornering_stiffness(p.par("tyre_cornering_stiffness_front"), fz_front, fz0, k)
    cr = 2 * tyre_cornering_stiffness(p.par("tyre_cornering_stiffness_rear"), fz_rear, fz0, k)
    K = m / L * (b / cf - a / cr)
    return dict(m=m, L=L, a=a, b=b, fz_front=fz_front, fz_rear=fz_rear, cf=cf, cr=cr, K=K,
                ratio=p.par("steering_ratio"))


def test_calculated_parameters_match_the_single_track_figures(plant_fmu):
    p = start(plant_fmu, {})
    st = single_track(p)
    assert p.par("static_normal_force_front") == pytest.approx(st["fz_front"], rel=1e-9)
    assert p.par("static_normal_force_rear") == pytest.approx(st["fz_rear"], rel=1e-9)
    assert p.par("cornering_stiffness_front") == pytest.approx(st["cf"], rel=1e-9)
    assert p.par("cornering_stiffness_rear") == pytest.approx(st["cr"], rel=1e-9)
    assert p.par("understeer_gradient") == pytest.approx(st["K"], rel=1e-9)
    p.close()


# ---- 1. linear-range yaw-rate gain ---------------------------------------------------------

def steady_turn(fmu, v, ay_target, params=None, duration=8.0, extra=()):
    """Constant steer (ramped in over 1 s) at constant speed; means over the last second."""
    p = start(fmu, dict(NO_RESISTANCE, vx_start=v, **(params or {})))
    st = single_track(p)
    delta = st["L"] * ay_target / v**2 + st["K"] * ay_target      # road-wheel angle for ay_target
    swa = delta * st["ratio"]
    drive = hold_speed(v)
    outs = ["vx", "yaw_rate", "ay", "roll"] + [f"normal_force_{c}" for c in CORNERS] + list(extra)
    t, r = p.run(duration, outs, lambda t, q: {"steering_wheel_angle": swa * min(t, 1.0), "drive_torque": drive(q)})
    tail = t > duration - 1.0
    mean = {k: float(np.mean(val[tail])) for k, val in r.items()}
    mean["swa"] = swa
    mean["yaw_rate_ripple"] = float(np.ptp(r["yaw_rate"][tail]))
    p_info = {n: p.par(n) for n in ("sprung_mass", "sprung_cog_height", "roll_axis_height",
                                     "track_front", "track_rear", "cog_height", "cog_to_front_axle",
                                     "wheelbase", "tyre_nominal_load", "tyre_vertical_stiffness",
                                     "tyre_effective_radius_b", "tyre_effective_radius_d",
                                     "tyre_effective_radius_f")}
    p_info.update({f"{n}_{c}": p.par(f"{n}_{c}") for n in ("rolling_radius", "unloaded_radius")
                   for c in CORNERS})
    p.close()
    return mean, st, p_info


@pytest.mark.parametrize("kmh", [60.0, 80.0, 100.0])
def test_linear_yaw_rate_gain_matches_single_track(plant_fmu, kmh):
    """Steady-state r / steering-wheel angle = (v / L) / (1 + K v^2 / L) / steering_ratio, with
    K = m/L (b/Cf - a/Cr) from the static loads; 5 % tolerance, ay = 0.1, 0.2, 0.3 g. The measured
    understeer gradient K_m = (delta - L r / v) / ay agrees with K within 10 % at 0.2 and 0.3 g
    (it is a small difference of two angles)."""
    v = kmh / 3.6
    for g_level in (0.1, 0.2, 0.3):
        m, st, _ = steady_turn(plant_fmu, v, g_level * G)
        assert m["yaw_rate_ripple"] < 1e-5, "not in steady state"
        assert m["ay"] <= 0.31 * G
        gain = m["yaw_rate"] / m["swa"]
        formula = (m["vx"] / st["L"]) / (1 + st["K"] * m["vx"] ** 2 / st["L"]) / st["ratio"]
        print(f"yaw-rate gain {kmh:.0f} km/h {g_level} g: {gain:.5f} 1/s, single track {formula:.5f} 1/s, "
              f"{(gain / formula - 1) * 100:+.2f} %")
        assert gain == pytest.approx(formula, rel=0.05), f"{kmh} km/h, {g_level} g"
        assert st["K"] > 0.0
        if g_level >= 0.2:
            k_measured = (m["swa"] / st["ratio"] - st["L"] * m["yaw_rate"] / m["vx"]) / m["ay"]
            print(f"understeer gradient {kmh:.0f} km/h {g_level} g: measured {k_measured:.4e}, "
                  f"formula {st['K']:.4e} rad/(m/s2), {(k_measured / st['K'] - 1) * 100:+.1f} %")
            assert k_measured > 0.0
            assert k_measured == pytest.approx(st["K"], rel=0.10), f"{kmh} km/h, {g_level} g"


def test_steady_lateral_load_transfer_balances_the_moment(plant_fmu):
    """In a steady turn the whole-vehicle roll moment balance holds:
    sum over axles (Fz_right - Fz_left) t / 2 = m ay h + ms g (h_s - h_roll_axis) roll,
    i.e. the total load transfer is m ay h / t plus the sideways shift of the rolled sprung mass
    (here about 5 % of it at the default roll gradient). Tolerance 0.5 %."""
    for g_level in (0.1, 0.3, 0.5):
        m, st, q = steady_turn(plant_fmu, 80 / 3.6, g_level * G)
        fz = [m[f"normal_force_{c}"] for c in CORNERS]
        moment = (fz[1] - fz[0]) * q["track_front"] / 2 + (fz[3] - fz[2]) * q["track_rear"] / 2
        shift = q["sprung_mass"] * G * (q["sprung_cog_height"] - q["roll_axis_height"]) * m["roll"]
        expected = st["m"] * m["ay"] * q["cog_height"] + shift
        assert moment == pytest.approx(expected, rel=0.005), f"{g_level} g"
        assert sum(fz) == pytest.approx(st["m"] * G, rel=1e-4)


# ---- effective rolling radius --------------------------------------------------------------

def effective_radius(q, corner, fz):
    """Pacejka MF 6.1: R_e = R_0 - rho_0 (D atan(B rho) + F rho), rho = (Fz / Cz) / rho_0,
    rho_0 = Fz0 / Cz; R_0 from rolling_radius_* at the corner's static load (computed here)."""
    cz, fz0 = q["tyre_vertical_stiffness"], q["tyre_nominal_load"]
    b, d, f = (q[f"tyre_effective_radius_{k}"] for k in "bdf")
    rho0 = fz0 / cz
    drop = lambda load: rho0 * (d * np.arctan(b * load / fz0) + f * load / fz0)
    fz_static = q["static_front" if corner[0] == "f" else "static_rear"]
    r0 = q[f"rolling_radius_{corner}"] + drop(fz_static)
    return r0, r0 - drop(fz)


def corner_position(q, corner):
    """x, y of a corner relative to the centre of gravity."""
    a, L = q["cog_to_front_axle"], q["wheelbase"]
    track = q["track_front"] if corner[0] == "f" else q["track_rear"]
    return (a if corner[0] == "f" else a - L), (0.5 if corner[1] == "l" else -0.5) * track


@pytest.mark.parametrize("kmh", [80.0, 120.0])
def test_effective_rolling_radius_follows_the_load_in_a_steady_turn(plant_fmu, kmh):
    """A 0.4 g steady left turn: each wheel's effective rolling radius is the MF 6.1 formula at its
    measured normal force (1e-7 m), the free-rolling rear wheels turn at omega R_e = vx - r y_i
    (1e-6), so the rear right/left wheel-speed ratio is the geometric one times R_e,rl / R_e,rr:
    the loaded outer wheel spins faster than the geometry says by a few tenths of a percent, which
    the rear-axle kinematic yaw rate (omega_rr - omega_rl) R / t reads as extra yaw rate. With
    D_reff = F_reff = 0 the radius is constant and the ratio is the geometric one."""
    rear = [f"{n}_{c}" for n in ("wheel_angular_velocity", "effective_rolling_radius") for c in CORNERS]
    m, st, q = steady_turn(plant_fmu, kmh / 3.6, 0.4 * G, extra=rear)
    q.update(static_front=st["fz_front"], static_rear=st["fz_rear"])
    for c in CORNERS:
        r0, re = effective_radius(q, c, m[f"normal_force_{c}"])
        assert q[f"unloaded_radius_{c}"] == pytest.approx(r0, abs=1e-12), c
        assert m[f"effective_rolling_radius_{c}"] == pytest.approx(re, abs=1e-7), c
    ground = {}
    for c in ("rl", "rr"):
        _, y = corner_position(q, c)
        ground[c] = m["vx"] - m["yaw_rate"] * y
        assert m[f"wheel_angular_velocity_{c}"] * m[f"effective_rolling_radius_{c}"] == pytest.approx(
            ground[c], rel=1e-6), c
    ratio = m["wheel_angular_velocity_rr"] / m["wheel_angular_velocity_rl"]
    geometric = ground["rr"] / ground["rl"]
    formula = geometric * (effective_radius(q, "rl", m["normal_force_rl"])[1]
                           / effective_radius(q, "rr", m["normal_force_rr"])[1])
    kinematic = ((m["wheel_angular_velocity_rr"] - m["wheel_angular_velocity_rl"]) * q["rolling_radius_rl"]
                 / q["track_rear"])
    front = m["wheel_angular_velocity_fr"] / m["wheel_angular_velocity_fl"]
    print(f"0.4 g turn at {kmh:.0f} km/h (ay {m['ay'] / G:.3f} g): rear right/left wheel speed "
          f"{(ratio - 1) * 100:+.3f} % (geometry {(geometric - 1) * 100:+.3f} %, radius "
          f"{(ratio / geometric - 1) * 100:+.3f} %), front {(front - 1) * 100:+.3f} %; rear kinematic yaw "
          f"rate {kinematic / DEG:.2f} deg/s against {m['yaw_rate'] / DEG:.2f} deg/s "
          f"(error {(kinematic - m['yaw_rate']) / DEG:+.2f} deg/s)")
    assert ratio == pytest.approx(formula, rel=1e-6)
    assert 0.002 < ratio / geometric - 1 < 0.01              # a few tenths of a percent
    assert kinematic > m["yaw_rate"]

    m, _, _ = steady_turn(plant_fmu, kmh / 3.6, 0.4 * G, extra=rear,
                          params={"tyre_effective_radius_d": 0.0, "tyre_effective_radius_f": 0.0})
    for c in CORNERS:
        assert m[f"effective_rolling_radius_{c}"] == pytest.approx(0.3, abs=1e-12), c
    _, y_rl = corner_position(q, "rl")
    _, y_rr = corner_position(q, "rr")
    assert (m["wheel_angular_velocity_rr"] / m["wheel_angular_velocity_rl"]
            == pytest.approx((m["vx"] - m["yaw_rate"] * y_rr) / (m["vx"] - m["yaw_rate"] * y_rl), rel=1e-6))


# ---- road bank ---------------------------------------------------------------------------------

BANK = math.atan(0.05)          # a 5 % cross-slope, left edge higher


def test_standing_on_a_bank_reads_g_sin_bank_and_loads_the_downhill_wheels(plant_fmu):
    """Standing still on a 5 % cross-slope (left edge higher): once the start transient has died
    out, the lateral accelerometers read the specific force g sin(bank + roll) with no motion
    (ay = 0), i.e. g sin(bank) plus the body's roll down the slope (roll > 0, right side down);
    the tyres carry m g cos(bank); the load moves to the right (downhill) wheels by the moment
    of the lateral gravity component,
    sum over axles (Fz_right - Fz_left) t / 2 = m g sin(bank) h + ms g cos(bank) (h_s - h_roll) roll."""
    p = start(plant_fmu, {"vx_start": 0.0, "road_bank_angle": BANK})
    q = {n: p.par(n) for n in ("mass", "sprung_mass", "sprung_cog_height", "roll_axis_height",
                               "track_front", "track_rear", "cog_height")}
    outs = ["ay", "roll", "vy", "ay_sensor", "ay_front_sensor", "ay_rear_sensor"] + [f"normal_force_{c}" for c in CORNERS]
    t, r = p.run(6.0, outs)
    p.close()
    tail = t > 5.0
    m = {k: float(np.mean(v[tail])) for k, v in r.items()}
    reading = G * math.sin(BANK + m["roll"])
    print(f"standing on a 5 % cross-slope: ay_sensor {m['ay_sensor']:.4f} m/s2, g sin(bank) "
          f"{G * math.sin(BANK):.4f}, g sin(bank + roll) {reading:.4f} (roll {m['roll'] / DEG:.3f} deg)")
    assert abs(m["ay"]) < 1e-3 and np.max(np.abs(r["vy"][tail])) < 1e-3
    assert 0.0 < m["roll"] < 0.5 * BANK
    for s in ("ay_sensor", "ay_front_sensor", "ay_rear_sensor"):
        assert m[s] == pytest.approx(reading, abs=2e-3), s
        # what is left of the start transient (damped at standstill by the tyres' low-speed damping)
        assert np.ptp(r[s][tail]) < 0.05, s
    assert m["ay_sensor"] > G * math.sin(BANK)
    fz = [m[f"normal_force_{c}"] for c in CORNERS]
    assert sum(fz) == pytest.approx(q["mass"] * G * math.cos(BANK), rel=1e-5)
    moment = (fz[1] - fz[0]) * q["track_front"] / 2 + (fz[3] - fz[2]) * q["track_rear"] / 2
    shift = q["sprung_mass"] * G * math.cos(BANK) * (q["sprung_cog_height"] - q["roll_axis_height"]) * m["roll"]
    assert moment == pytest.approx(q["mass"] * G * math.sin(BANK) * q["cog_height"] + shift, rel=0.005)


def test_at_standstill_the_tyres_low_speed_damping_settles_the_cars_sway(plant_fmu):
    """At vanishing speed the relaxation-length tyre is a spring without damping: the car, set
    swaying on its tyres by the start on a cross-slope, would rock for ever (3 Hz, the lateral tyre
    springs against the mass). With the low-speed damping (tyre_low_speed, Pacejka 2006, 7.2) the
    sway dies out: its lateral velocity and yaw rate over the last second are a small fraction of
    those without it, and at speed (above tyre_low_speed) nothing changes."""
    sway = {}
    for v_low in (0.0, 2.0):
        p = start(plant_fmu, {"vx_start": 0.0, "road_bank_angle": BANK, "tyre_low_speed": v_low})
        t, r = p.run(4.0, ["vy", "yaw_rate"])
        p.close()
        tail = t > 3.0
        sway[v_low] = (float(np.sqrt(np.mean(r["vy"][tail] ** 2))), float(np.sqrt(np.mean(r["yaw_rate"][tail] ** 2))))
    print(f"sway at standstill over 3-4 s, RMS vy / yaw rate: undamped {sway[0.0][0]:.2e} m/s / "
          f"{sway[0.0][1] / DEG:.3f} deg/s, with the low-speed damping {sway[2.0][0]:.2e} / {sway[2.0][1] / DEG:.3f}")
    assert sway[2.0][0] < 0.1 * sway[0.0][0] and sway[2.0][1] < 0.1 * sway[0.0][1]
    # driving: identical with and without (the damping has faded out above tyre_low_speed)
    runs = []
    for v_low in (0.0, 2.0):
        p = start(plant_fmu, {"vx_start": 20.0, "tyre_low_speed": v_low})
        runs.append(p.run(1.0, ["vy", "yaw_rate", "vx"])[1])
        p.close()
    for k in ("vy", "yaw_rate", "vx"):
        np.testing.assert_array_equal(runs[0][k], runs[1][k])


@pytest.mark.parametrize("kmh", [80.0, 120.0])
def test_driving_straight_on_a_bank_needs_the_understeer_steer(plant_fmu, kmh):
    """Straight ahead on a 5 % cross-slope (left edge higher), heading held by a PI steering
    controller: the tyres must hold m g sin(bank) up the slope with no yaw, which in the single-track
    model takes the road-wheel angle K g sin(bank) (K the understeer gradient: an understeering car
    steers left, up the slope) while the car crabs with vy = -v (m g sin(bank) a / L) / Cr;
    ay = 0 but every lateral accelerometer reads g sin(bank + roll). Left alone the car turns right
    (downhill)."""
    v = kmh / 3.6
    outs = ["vy", "yaw_rate", "ay", "roll", "ay_sensor", "ay_front_sensor", "ay_rear_sensor"]
    p = start(plant_fmu, dict(NO_RESISTANCE, vx_start=v, road_bank_angle=BANK))
    st = single_track(p)
    drive = hold_speed(v)
    integral = [0.0]

    def heading_hold(t, q):
        yaw, r = q.get("yaw", "yaw_rate")
        integral[0] += yaw * H
        swa = -(1.0 * yaw + 0.1 * r + 0.5 * integral[0]) * st["ratio"]
        return {"steering_wheel_angle": swa, "drive_torque": drive(q)}

    steer = []
    t, r = p.run(10.0, outs, lambda t, q: steer.append(heading_hold(t, q)) or steer[-1])
    p.close()
    swa = np.array([u["steering_wheel_angle"] for u in steer])
    tail = t[1:] > 8.0
    m = {k: float(np.mean(val[1:][tail])) for k, val in r.items()}
    gs = G * math.sin(BANK)
    expected = st["K"] * gs * st["ratio"]
    vy = -v * (st["m"] * gs * st["a"] / st["L"]) / st["cr"]
    print(f"straight on a 5 % cross-slope at {kmh:.0f} km/h: steering-wheel angle {np.mean(swa[tail]) / DEG:.3f} deg "
          f"(single track {expected / DEG:.3f} deg), vy {m['vy']:.4f} m/s ({vy:.4f}), ay {m['ay']:.1e}, "
          f"ay_sensor {m['ay_sensor']:.4f} m/s2 (g sin(bank) {gs:.4f}, roll {m['roll'] / DEG:.3f} deg)")
    assert np.ptp(swa[tail]) < 1e-3 * expected * 10 and abs(m["yaw_rate"]) < 1e-4
    assert np.mean(swa[tail]) == pytest.approx(expected, rel=0.03)
    assert m["vy"] == pytest.approx(vy, rel=0.05)
    assert abs(m["ay"]) < 2e-3
    for s in ("ay_sensor", "ay_front_sensor", "ay_rear_sensor"):
        assert m[s] == pytest.approx(G * math.sin(BANK + m["roll"]), abs=2e-3), s

    p = start(plant_fmu, dict(NO_RESISTANCE, vx_start=v, road_bank_angle=BANK))
    _, r = p.run(3.0, ["yaw_rate", "y"], lambda t, q: {"drive_torque": drive(q)})
    p.close()
    assert r["yaw_rate"][-1] < -1e-3 and r["y"][-1] < -0.1


# ---- 2. ride frequencies -----------------------------------------------------------------------

def peak_frequency(signal, lo, hi):
    """Frequency of the largest spectral peak in [lo, hi] Hz (Hann window, 16x zero padding)."""
    x = signal - np.mean(signal)
    n_fft = 16 * x.size
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size), n_fft))
    f = np.fft.rfftfreq(n_fft, H)
    band = (f >= lo) & (f <= hi)
    return float(f[band][np.argmax(spec[band])])


def ride_analytic(p):
    """Bounce-pitch of the sprung mass on the ride rates (spring and tyre in series, per axle
    k = 2 ks kt / (ks + kt)), with the pitch-centre pendulum's gravity moment -ms g e theta and
    the pitch inertia Iy + ms e^2 (1 - ms/m) of a body free to move fore-aft (e = h_s - h_pc);
    wheel hop of the front unsprung mass between spring and tyre, sqrt((ks + kt) / mu) / 2 pi.
    Returns (heave, pitch, wheel hop) in Hz; heave is the mode with the larger heave share."""
    m, ms, L, a = p.par("mass"), p.par("sprung_mass"), p.par("wheelbase"), p.par("cog_to_front_axle")
    a_s = (m * a - 2 * p.par("unsprung_mass_rear") * L) / ms
    b_s = L - a_s
    kt = p.par("tyre_vertical_stiffness")
    ksf, ksr = p.par("spring_stiffness_front"), p.par("spring_stiffness_rear")
    kf, kr = 2 * ksf * kt / (ksf + kt), 2 * ksr * kt / (ksr + kt)
    e = p.par("sprung_cog_height") - p.par("pitch_centre_height")
    stiffness = np.array([[kf + kr, -(kf * a_s - kr * b_s)],
                          [-(kf * a_s - kr * b_s), kf * a_s**2 + kr * b_s**2 - ms * G * e]])
    mass = np.diag([ms, p.par("pitch_inertia") + ms * e * e * (1 - ms / m)])
    w2, modes = np.linalg.eig(np.linalg.solve(mass, stiffness))
    freqs = np.sqrt(w2) / (2 * np.pi)
    radius = math.sqrt(mass[1, 1] / ms)
    heave_like = np.abs(modes[0]) > np.abs(modes[1]) * radius
    assert heave_like.sum() == 1
    hop = math.sqrt((ksf + kt) / p.par("unsprung_mass_front")) / (2 * np.pi)
    return float(freqs[heave_like][0]), float(freqs[~heave_like][0]), hop


def free_response(fmu, steps, duration=20.0):
    """Dampers off (damper_force_scale = 0), tyre damping off, 10 m/s straight; at 0.1 s the road
    steps by steps[corner] under the wheels. Returns the record after 0.2 s."""
    p = start(fmu, dict(NO_RESISTANCE, vx_start=10.0, damper_force_scale=0.0, tyre_vertical_damping=0.0))
    analytic = ride_analytic(p)
    t, r = p.run(duration, ["heave", "pitch", "wheel_accel_fl"],
                 lambda t, q: {f"road_height_{c}": (s if t >= 0.1 else 0.0) for c, s in steps.items()})
    p.close()
    keep = t > 0.2
    return {k: v[keep] for k, v in r.items()}, analytic


def test_ride_frequencies_match_analytic(plant_fmu):
    """Heave: a 10 mm step under all four wheels (excites the bounce mode), spectral peak of the
    heave in 0.5-3 Hz. Pitch: +10 mm front / -10 mm rear, peak of the pitch in 0.5-3 Hz. Wheel hop:
    peak of the front-left wheel acceleration in 5-30 Hz after the four-wheel step. 20 s of
    undamped free response each (frequency resolution 0.05 Hz before zero padding). 10 %."""
    heave_run, (f_heave, f_pitch, f_hop) = free_response(plant_fmu, {c: 0.01 for c in CORNERS})
    pitch_run, _ = free_response(plant_fmu, {"fl": 0.01, "fr": 0.01, "rl": -0.01, "rr": -0.01})
    for mode, run, sig, band, f in (("heave", heave_run, "heave", (0.5, 3.0), f_heave),
                                    ("pitch", pitch_run, "pitch", (0.5, 3.0), f_pitch),
                                    ("wheel hop", heave_run, "wheel_accel_fl", (5.0, 30.0), f_hop)):
        measured = peak_frequency(run[sig], *band)
        print(f"{mode}: {measured:.3f} Hz, analytic {f:.3f} Hz, {(measured / f - 1) * 100:+.2f} %")
    assert peak_frequency(heave_run["heave"], 0.5, 3.0) == pytest.approx(f_heave, rel=0.10)
    assert peak_frequency(pitch_run["pitch"], 0.5, 3.0) == pytest.approx(f_pitch, rel=0.10)
    assert peak_frequency(heave_run["wheel_accel_fl"], 5.0, 30.0) == pytest.approx(f_hop, rel=0.10)


# ---- 3. no drift -------------------------------------------------------------------------------

def test_flat_road_constant_speed_does_not_drift(plant_fmu):
    """Zero inputs, flat road, 80 km/h, no drag or rolling resistance, 20 s: every state stays at
    its static-equilibrium start (velocities within 1e-6 m/s, angles 1e-6 rad, heave 1e-6 m,
    normal forces 1e-3 N of the static loads). With the default resistances the lateral, yaw and
    roll motion stays exactly zero (symmetry) while vx decays smoothly."""
    v = 80 / 3.6
    outs = ["vx", "vy", "yaw_rate", "roll", "pitch", "heave", "y", "yaw"] + [f"normal_force_{c}" for c in CORNERS]
    p = start(plant_fmu, dict(NO_RESISTANCE, vx_start=v))
    fz_static = [p.par("static_normal_force_front")] * 2 + [p.par("static_normal_force_rear")] * 2
    _, r = p.run(20.0, outs)
    p.close()
    print("drift over 20 s: " + ", ".join(f"{k} {np.max(np.abs(r[k] - (v if k == 'vx' else 0.0))):.1e}"
                                          for k in ("vx", "vy", "yaw_rate", "roll", "pitch", "heave", "y", "yaw")))
    assert np.max(np.abs(r["vx"] - v)) < 1e-6
    for k in ("vy", "yaw_rate", "roll", "pitch", "heave", "y", "yaw"):
        assert np.max(np.abs(r[k])) < 1e-6, k
    for c, fz in zip(CORNERS, fz_static):
        assert np.max(np.abs(r[f"normal_force_{c}"] - fz)) < 1e-3, c

    p = start(plant_fmu, dict(vx_start=v))
    _, r = p.run(10.0, outs)
    p.close()
    for k in ("vy", "yaw_rate", "roll", "y", "yaw"):
        assert np.max(np.abs(r[k])) < 1e-9, k
    assert np.all(np.diff(r["vx"]) < 0) and 19.0 < r["vx"][-1] < v


# ---- 4. sine with dwell ------------------------------------------------------------------------

def sine_dwell_angle(t, amplitude, t0=0.5, f=0.7, dwell=0.5):
    t2 = t0 + 0.75 / f
    t3 = t2 + dwell
    if t < t0:
        return 0.0
    if t < t2:
        return amplitude * math.sin(2 * math.pi * f * (t - t0))
    if t < t3:
        return -amplitude
    if t < t3 + 0.25 / f:
        return amplitude * math.sin(2 * math.pi * f * (t - dwell - t0))
    return 0.0


def slowly_increasing_steer_a(fmu):
    """FMVSS 126 A: at 80 km/h (held), steer ramped at 13.5 deg/s; linear regression of the
    steering-wheel angle on ay over 0.1-0.375 g, read at 0.3 g, rounded to 0.1 deg."""
    v = 80 / 3.6
    p = start(fmu, {"vx_start": v})
    drive = hold_speed(v, 3000.0)
    rate = 13.5 * DEG
    t, r = p.run(6.0, ["ay"], lambda t, q: {"steering_wheel_angle": rate * max(t + H / 2 - 0.5, 0.0),
                                            "drive_torque": drive(q)})
    p.close()
    swa = rate * np.maximum(t - H / 2 - 0.5, 0.0)       # the angle held over the step ending at t
    ay = r["ay"]
    band = (ay > 0.1 * G) & (ay < 0.375 * G)
    slope, offset = np.polyfit(ay[band], swa[band], 1)
    return round(np.degrees(slope * 0.3 * G + offset), 1) * DEG


def sine_with_dwell(fmu, amplitude, params=None, duration=5.0):
    """Coasting from 80 km/h (default drag and rolling resistance), no ESP."""
    p = start(fmu, dict({"vx_start": 80 / 3.6}, **(params or {})))
    t, r = p.run(duration, ["yaw_rate", "yaw"],
                 lambda t, q: {"steering_wheel_angle": sine_dwell_angle(t + H / 2, amplitude)})
    p.close()
    return t, r


def fmvss_ratios(t, yaw_rate, t0=0.5, f=0.7, dwell=0.5):
    """Yaw rate (6 Hz, 12-pole phaseless Butterworth) 1.0 s and 1.75 s after completion of steer,
    over the first yaw-rate peak after the steering reverses."""
    b, a = butter(6, 6.0 / (0.5 / H))
    yr = filtfilt(b, a, yaw_rate)
    cos = t0 + 1.0 / f + dwell
    window = (t > t0 + 0.5 / f) & (t < cos)
    peak = yr[window][np.argmax(np.abs(yr[window]))]
    return float(np.interp(cos + 1.0, t, yr) / peak), float(np.interp(cos + 1.75, t, yr) / peak)


def test_sine_with_dwell_spins_without_esp(plant_fmu, amplitude_a):
    """A from the plant itself; at 6.5 A the car spins (heading change beyond 90 deg) or at
    least fails the 1.75 s criterion (ratio > 20 %). At 1.5 A it passes both criteria (35 % at
    1.0 s, 20 % at 1.75 s): the instability is the limit behaviour, not a broken plant."""
    amp = amplitude_a
    assert 10 * DEG < amp < 40 * DEG
    t, r = sine_with_dwell(plant_fmu, 6.5 * amp)
    r10, r175 = fmvss_ratios(t, r["yaw_rate"])
    spun = np.max(np.abs(r["yaw"])) > 90 * DEG
    print(f"sine with dwell, no ESP, A = {amp / DEG:.1f} deg, 6.5 A: ratios {r10:.3f} / {r175:.3f}, "
          f"max heading change {np.max(np.abs(r['yaw'])) / DEG:.0f} deg")
    assert spun or r175 > 0.20, (r10, r175)
    t, r = sine_with_dwell(plant_fmu, 1.5 * amp)
    r10, r175 = fmvss_ratios(t, r["yaw_rate"])
    assert r10 < 0.35 and r175 < 0.20


# ---- 5. internal step --------------------------------------------------------------------------

@pytest.mark.parametrize("factor", [1.5, 6.5])
def test_halving_the_internal_step_changes_the_yaw_rate_by_less_than_1_percent(plant_fmu, amplitude_a,
                                                                              factor):
    """Sine with dwell at 1.5 A and 6.5 A (the spin), 5 s: the largest difference of the yaw-rate
    traces at the default internal step h and at h/2, over the largest |yaw rate|, is < 1 %."""
    amp = amplitude_a
    h_int = start(plant_fmu, {})
    base = h_int.par("internal_step")
    h_int.close()
    _, coarse = sine_with_dwell(plant_fmu, factor * amp, {"internal_step": base})
    _, fine = sine_with_dwell(plant_fmu, factor * amp, {"internal_step": base / 2})
    diff = np.max(np.abs(coarse["yaw_rate"] - fine["yaw_rate"])) / np.max(np.abs(fine["yaw_rate"]))
    print(f"halving the internal step {base * 1e3:g} ms at {factor} A: max |dr| / max |r| = {diff:.2e}")
    assert diff < 0.01


# ---- brakes, dampers, sensors, parameter checks ----------------------------------------------

def elastic_deflection(p, force, fz):
    """The longitudinal tyre deflection [m] that carries ``force`` at load ``fz`` (linear range)."""
    return force * p.par("relaxation_length_longitudinal") / (p.par("tyre_slip_stiffness") * fz / p.par("tyre_nominal_load"))


def stop_run(fmu, params, brake, duration=8.0):
    """From 20 m/s, ``brake`` (front, rear) N m per wheel from 0.5 s on: (t, outputs, stop index, the
    front tyres' linear deflection at their brake force, and at tyre_friction_front x their static
    load)."""
    torques = {f"brake_torque_{c}": (brake[0] if c[0] == "f" else brake[1]) for c in CORNERS}
    p = start(fmu, dict({"vx_start": 20.0}, **params))
    st = single_track(p)
    braked = elastic_deflection(p, brake[0] / p.par("rolling_radius_fl"), st["fz_front"])
    sliding = elastic_deflection(p, p.par("tyre_friction_front") * st["fz_front"], st["fz_front"])
    t, r = p.run(duration, ["vx", "x", "ax"] + [f"wheel_angular_velocity_{c}" for c in CORNERS],
                 lambda t, q: torques if t >= 0.5 else None)
    p.close()
    return t, r, int(np.argmax(r["vx"] < 0.01)), braked, sliding


def deceleration_kept(t, r, stop):
    """The deceleration over the last 0.3 s before the stop (to 20 ms before it) over that at 1.5 to 2 s."""
    sliding = -r["ax"][(t > 1.5) & (t < 2.0)].mean()
    return -r["ax"][(t > t[stop] - 0.3) & (t < t[stop] - 0.02)].mean() / sliding


def test_braking_to_a_stop_is_smooth_and_does_not_reverse(plant_fmu):
    """900 N m front and 400 N m rear brake torque per wheel from 20 m/s, held after the stop. The
    brakes are Coulomb friction and stick at rest (Karnopp): the deceleration holds to the stop
    (within 5 %), the wheels never turn backwards, the car stops (|vx| < 1 mm/s after 6 s) and springs
    back by about its tyres' elastic deflection at the brake force (the front tyres' 5.3 mm; within
    0.5 to 1.3 times). With the stick off (``brake_hold_speed`` 0) the brake fades below
    ``brake_speed_threshold``, a viscous brake: the deceleration sags by a third near the stop and
    the wheels turn back."""
    t, r, stop, braked, _ = stop_run(plant_fmu, {}, (900.0, 400.0))
    back = r["x"].max() - r["x"][-1]
    assert np.all(np.abs(r["vx"][t > 6.0]) < 1e-3)
    assert abs(deceleration_kept(t, r, stop) - 1.0) < 0.05, deceleration_kept(t, r, stop)
    assert min(r[f"wheel_angular_velocity_{c}"].min() for c in CORNERS) >= 0.0
    assert 0.5 * braked < back < 1.3 * braked, (back, braked)
    t, r, stop, _, _ = stop_run(plant_fmu, {"brake_hold_speed": 0.0}, (900.0, 400.0))
    assert deceleration_kept(t, r, stop) < 0.8                # the test can fail: the fading brake
    assert min(r[f"wheel_angular_velocity_{c}"].min() for c in CORNERS) < -0.01


def test_a_locked_wheel_stop_does_not_spring_the_car_back(plant_fmu):
    """2000 / 1000 N m per wheel from 20 m/s lock the wheels (no ABS here): held at zero spin, the
    tyres slide with their slip near -1, a relaxation-length deflection of about sigma_x (0.15 m),
    which sprang the car back 97 mm at 1 m/s once it had stopped. A contact patch come to rest now
    carries the deflection of its force only: the car springs back by no more than 1.3 times the
    front tyres' linear deflection at tyre_friction_front x their static load (7.0 mm; about their
    sliding force's), at less than 0.3 m/s; the wheels stay
    locked at zero through the slide and never turn back; the sliding tyres keep their force to the
    stop (the deceleration of its last 0.3 s within 5 % of that at 1.5 to 2 s). Without the stick
    (``brake_hold_speed`` 0) the fading brake lets the 'locked' wheels turn."""
    t, r, stop, _, sliding = stop_run(plant_fmu, {}, (2000.0, 1000.0), duration=6.0)
    wheels = np.column_stack([r[f"wheel_angular_velocity_{c}"] for c in CORNERS])
    assert 1.5 < t[stop] < 4.0
    assert r["x"].max() - r["x"][-1] < 1.3 * sliding, (r["x"].max() - r["x"][-1], sliding)
    assert r["vx"][stop:].min() > -0.3
    assert np.all(np.abs(r["vx"][t > 5.0]) < 1e-3)
    assert abs(deceleration_kept(t, r, stop) - 1.0) < 0.05, deceleration_kept(t, r, stop)
    assert np.all(wheels[(t > 1.0) & (t < t[stop])] == 0.0) and wheels[stop:].min() >= 0.0
    t, r, stop, _, _ = stop_run(plant_fmu, {"brake_hold_speed": 0.0}, (2000.0, 1000.0), duration=6.0)
    assert np.abs(r["wheel_angular_velocity_fl"][(t > 1.0) & (t < t[stop])]).max() > 0.1


@pytest.mark.parametrize("torque", [1800.0, 2100.0, 2200.0, 2300.0, 2600.0])
def test_a_wheel_braked_beyond_its_tyre_locks_at_zero(plant_fmu, torque):
    """25 m/s, the front brakes alone at ``torque`` N m per wheel (beyond what the tyre turns the
    wheel with): once the front wheels have come to rest they stay locked at exactly zero spin while
    the car slides on (down to 2 m/s), and no front-wheel spin jumps by more than 1 rad/s between
    samples after that. The
    Coulomb brake's direction is frozen within an RK4 step: taken from each stage's own spin, a stage
    past zero got the full opposite torque and threw the wheel back up, and at 2100 to 2300 N m the
    wheel chattered between 0.2 and 1.4 rad/s instead of locking."""
    brake = {"brake_torque_fl": torque, "brake_torque_fr": torque}
    p = start(plant_fmu, {"vx_start": 25.0})
    t, r = p.run(1.5, ["vx", "wheel_angular_velocity_fl", "wheel_angular_velocity_fr"],
                 lambda t, q: brake if t >= 0.2 else None)
    p.close()
    front = np.column_stack([r["wheel_angular_velocity_fl"], r["wheel_angular_velocity_fr"]])
    rest = int(np.argmax(np.all(front == 0.0, axis=1)))
    assert rest > 0 and t[rest] < 0.6, "the front wheels never came to rest"
    sliding = slice(rest, int(np.argmax(r["vx"] < 2.0)) if r["vx"].min() < 2.0 else len(t))
    assert np.all(front[sliding] == 0.0), np.abs(front[sliding]).max()
    assert np.abs(np.diff(front[rest:], axis=0)).max() < 1.0


def test_a_drive_torque_ramped_against_the_brakes_does_not_make_them_chatter(plant_fmu):
    """Standing with 300 N m of brake on each wheel, the drive torque ramped at 200 N m/s to 800 N m
    (the car held: see the test below): where the front wheels' drive passes their brake torque they turn no faster
    than 0.05 rad/s and ax steps by less than 0.05 m/s2 between samples. With the brake's direction
    taken from each RK4 stage the wheel was kicked up to 0.15 rad/s and ax jumped 0.21 m/s2."""
    brake = {f"brake_torque_{c}": 300.0 for c in CORNERS}
    p = start(plant_fmu, {"vx_start": 0.0})
    t, r = p.run(5.0, ["x", "ax", "wheel_angular_velocity_fl", "wheel_angular_velocity_fr"],
                 lambda t, q: dict(brake, drive_torque=min(200.0 * t, 800.0)))
    p.close()
    spin = max(np.abs(r[f"wheel_angular_velocity_{c}"]).max() for c in ("fl", "fr"))
    assert spin < 0.05 and np.abs(np.diff(r["ax"])).max() < 0.05, (spin, np.abs(np.diff(r["ax"])).max())
    assert abs(r["x"][-1]) < 3e-3


def test_the_brakes_hold_the_car_against_a_drive_torque_they_can_hold(plant_fmu):
    """300 N m of brake torque on each wheel (the front wheels are driven, half the drive torque
    each). Standing: a drive torque of 500 or 800 N m is held (at 800 N m the rear brakes hold what
    the front ones cannot; the car moves no more than its tyres' elastic deflection, < 3 mm); 2000 N m
    overcomes them and the car drives off. Rolling in at 1 m/s with 500 N m of drive, the brakes stop
    the car and hold it (the fading brake of ``brake_hold_speed`` 0 balanced the drive with the
    wheels turning: the car crept on at 0.12 m/s)."""
    brake = {f"brake_torque_{c}": 300.0 for c in CORNERS}
    moved = {}
    for drive in (500.0, 800.0, 2000.0):
        p = start(plant_fmu, {"vx_start": 0.0})
        t, r = p.run(3.0, ["vx", "x"], lambda t, q: dict(brake, drive_torque=drive if t >= 0.5 else 0.0))
        p.close()
        moved[drive] = r["x"][-1] - r["x"][int(0.5 / H)]
    assert abs(moved[500.0]) < 3e-3 and abs(moved[800.0]) < 3e-3 and moved[2000.0] > 0.1, moved
    creep = {}
    for hold in (0.1, 0.0):
        p = start(plant_fmu, {"vx_start": 1.0, "brake_hold_speed": hold})
        t, r = p.run(6.0, ["vx"], lambda t, q: dict(brake, drive_torque=500.0))
        p.close()
        creep[hold] = np.abs(r["vx"][t > 4.0]).max()
    assert creep[0.1] < 1e-3 and creep[0.0] > 0.05, creep


def damper_map(p, current, v):
    """The documented map (vs_damper.h): shape(v) = v (r + (1 - r) / (1 + |v| / v_knee)),
    c = F_ref / shape(v_ref), F = shape(v) (c_soft + lambda (c_hard - c_soft))."""
    r, vk, vref = p.par("damper_digressivity"), p.par("damper_knee_velocity"), p.par("damper_reference_velocity")
    shape = lambda x: x * (r + (1 - r) / (1 + np.abs(x) / vk))
    i0, i1 = p.par("damper_current_min"), p.par("damper_current_max")
    lam = np.clip((current - i0) / (i1 - i0), 0, 1)
    soft = np.where(v > 0, p.par("damper_force_soft_compression"), p.par("damper_force_soft_rebound"))
    hard = np.where(v > 0, p.par("damper_force_hard_compression"), p.par("damper_force_hard_rebound"))
    return shape(v) * (soft + lam * (hard - soft)) / shape(vref)


def test_damper_force_follows_the_map_and_the_current_lags(plant_fmu):
    """On a rough road with the current switched soft -> hard, the damper force of every sample
    equals the map at the actual current and stroke velocity; the actual current follows the
    command with the first-order lag damper_time_constant (exact for a step)."""
    p = start(plant_fmu, {"vx_start": 15.0})
    tau = p.par("damper_time_constant")
    rng = np.random.default_rng(3)
    road = np.cumsum(rng.normal(0, 2e-3, (2000, 4)), axis=0)
    outs = ([f"damper_force_{c}" for c in CORNERS] + [f"suspension_velocity_{c}" for c in CORNERS]
            + [f"damper_current_actual_{c}" for c in CORNERS])
    def inputs(t, q):
        k = int(round(t / H))
        u = {f"road_height_{c}": road[k, i] for i, c in enumerate(CORNERS)}
        u.update({f"damper_current_{c}": (0.3 if k < 400 else 1.6) for c in CORNERS})   # soft until 2 s
        return u
    t, r = p.run(4.0, outs, inputs)
    for c in CORNERS:
        model = damper_map(p, r[f"damper_current_actual_{c}"], r[f"suspension_velocity_{c}"])
        assert np.allclose(r[f"damper_force_{c}"], model, rtol=1e-9, atol=1e-6), c
        assert np.max(np.abs(r[f"suspension_velocity_{c}"])) > 0.05
        after = t >= 2.0
        expected = 1.6 + (0.3 - 1.6) * np.exp(-(t[after] - 2.0) / tau)
        assert np.allclose(r[f"damper_current_actual_{c}"][after], expected, atol=1e-5), c
    # the ride-comfort range of the brief: about 1 kN soft, 3-5 kN hard at 0.5 m/s rebound, less in compression
    assert 800 < -damper_map(p, 0.3, -0.5) < 1200 and 3000 <= -damper_map(p, 1.6, -0.5) <= 5000
    assert damper_map(p, 1.6, 0.5) < -damper_map(p, 1.6, -0.5)
    p.close()


SENSORS = (["yaw_rate_sensor", "ay_sensor", "ay_front_sensor", "ay_rear_sensor", "sideslip_sensor",
            "steering_wheel_angle_sensor", "body_accel_fl", "body_accel_fr", "body_accel_rl",
            "wheel_accel_fl", "wheel_accel_fr"] + [f"wheel_speed_{c}" for c in CORNERS]
           + [f"stroke_{c}" for c in CORNERS])


def sensor_run(fmu, params):
    p = Plant(fmu, dict({"vx_start": 20.0}, **params))
    _, r = p.run(2.0, SENSORS + ["yaw_rate", "wheel_angular_velocity_rl"],
                 lambda t, q: {"steering_wheel_angle": 0.3 * math.sin(2 * t)})
    p.close()
    return r


def test_sensors_are_seeded_switchable_and_realistic(plant_fmu):
    """Same seed, same traces; another seed, other noise; ideal_sensors gives the truth; the
    yaw-rate sensor's noise has the stated standard deviation and its quantum shows; a rear-left
    rolling radius 1 % larger slows that wheel by 1 %."""
    a, b, c = (sensor_run(plant_fmu, {"seed": s}) for s in (7, 7, 8))
    for name in SENSORS:
        assert np.array_equal(a[name], b[name]), name
    assert not np.array_equal(a["yaw_rate_sensor"], c["yaw_rate_sensor"])
    ideal = sensor_run(plant_fmu, {"ideal_sensors": True})
    assert np.array_equal(ideal["yaw_rate_sensor"], ideal["yaw_rate"])
    assert np.array_equal(ideal["wheel_speed_rl"], ideal["wheel_angular_velocity_rl"])
    p = Plant(plant_fmu, {})
    noise, bias, quantum = (p.par(f"yaw_rate_sensor_{k}") for k in ("noise", "bias", "quantum"))
    p.close()
    err = a["yaw_rate_sensor"] - a["yaw_rate"]
    assert np.std(err) == pytest.approx(noise, rel=0.15)
    assert np.mean(err) == pytest.approx(bias, abs=4 * noise / math.sqrt(err.size))
    assert np.allclose(a["yaw_rate_sensor"] / quantum, np.round(a["yaw_rate_sensor"] / quantum), atol=1e-6)
    zero = sensor_run(plant_fmu, {"yaw_rate_sensor_noise": 0, "yaw_rate_sensor_bias": 0, "yaw_rate_sensor_quantum": 0})
    assert np.array_equal(zero["yaw_rate_sensor"], zero["yaw_rate"])
    p = start(plant_fmu, dict(NO_RESISTANCE, vx_start=20.0, rolling_radius_rl=0.303))
    _, r = p.run(1.0, ["wheel_angular_velocity_rl", "wheel_angular_velocity_rr"])
    p.close()
    assert r["wheel_angular_velocity_rl"][-1] / r["wheel_angular_velocity_rr"][-1] == pytest.approx(0.30 / 0.303, rel=1e-6)


@pytest.mark.parametrize("name,value", [("mass", -1.0), ("tyre_vertical_stiffness", 0.0),
                                        ("cog_to_front_axle", 3.0), ("internal_step", 0.05),
                                        ("damper_force_hard_rebound", 100.0),
                                        ("tyre_effective_radius_d", -0.1), ("tyre_effective_radius_f", 20.0)])
def test_bad_parameters_are_refused_with_their_name(plant_fmu, name, value):
    messages = []

    def log(env, instance, status, category, message):  # noqa: ANN001
        messages.append(message.decode())

    logger = fmi2CallbackLoggerTYPE(log)
    md = read_model_description(str(plant_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(plant_fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="bad")
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = logger
    s.instantiate(callbacks=callbacks)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr[name]], [value])
    with pytest.raises(Exception):
        s.exitInitializationMode()
    s.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
    assert any(name in m for m in messages), messages


def test_damper_inverse_map_inverts_the_force_map(tmp_path):
    """vs_damper_current (used by the skyhook controller) inverts vs_damper_force exactly inside
    the band the damper can give, and clips outside it (soft for active or too-small demands,
    hard above the hard curve). Compiled from fmu_src/common/vs_damper.c with exported wrappers."""
    import ctypes
    import subprocess
    from vsensor.cosim.build import fmu_source_dir

    wrapper = tmp_path / "damper_test.c"
    wrapper.write_text(
        '#include "vs_damper.c"\n'
        "#define EXPORT __attribute__((visibility(\"default\")))\n"
        "static VsDamperMap map;\n"
        "EXPORT int setup(const double *p) { const char *n; double v;\n"
        "  map.current_min = p[0]; map.current_max = p[1]; map.v_ref = p[2];\n"
        "  map.f_soft_rebound = p[3]; map.f_hard_rebound = p[4]; map.f_soft_compression = p[5];\n"
        "  map.f_hard_compression = p[6]; map.v_knee = p[7]; map.digressivity = p[8];\n"
        "  return vs_damper_setup(&map, &n, &v); }\n"
        "EXPORT double force(double i, double v) { return vs_damper_force(&map, i, v); }\n"
        "EXPORT double current(double f, double v) { return vs_damper_current(&map, f, v); }\n")
    lib = tmp_path / "damper_test.so"
    subprocess.run(["cc", "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror",
                    f"-I{fmu_source_dir() / 'common'}", "-o", str(lib), str(wrapper), "-lm"], check=True)
    so = ctypes.CDLL(str(lib))
    for fn in (so.force, so.current):
        fn.restype, fn.argtypes = ctypes.c_double, [ctypes.c_double, ctypes.c_double]
    params = (0.3, 1.6, 0.5, 1000.0, 4000.0, 500.0, 1800.0, 0.15, 0.5)     # the plant's defaults
    assert so.setup((ctypes.c_double * 9)(*params)) == 0
    assert so.setup((ctypes.c_double * 9)(0.3, 0.2, 0.5, 1000, 4000, 500, 1800, 0.15, 0.5)) == 1
    assert so.setup((ctypes.c_double * 9)(*params)) == 0
    assert so.force(0.3, -0.5) == pytest.approx(-1000.0) and so.force(1.6, -0.5) == pytest.approx(-4000.0)
    assert so.force(0.3, 0.5) == pytest.approx(500.0) and so.force(1.6, 0.5) == pytest.approx(1800.0)
    for v in (-1.2, -0.5, -0.05, -0.001, 0.002, 0.1, 0.5, 1.5):
        for i in np.linspace(0.3, 1.6, 7):
            f = so.force(i, v)
            assert so.current(f, v) == pytest.approx(i, abs=1e-9), (v, i)
        soft, hard = so.force(0.3, v), so.force(1.6, v)
        assert so.current(-soft, v) == 0.3                     # active (wrong-sign) demand
        assert so.current(0.5 * soft, v) == 0.3                # below the soft curve
        assert so.current(2.0 * hard, v) == 1.6                # above the hard curve
    assert so.current(500.0, 0.0) == 0.3
    # digressive: the force grows less than linearly with the stroke speed
    assert 0 > so.force(1.6, -1.0) > 2 * so.force(1.6, -0.5)


def test_rollover_ends_the_run_with_an_error_not_nonsense(plant_fmu):
    """On a friction of 1.6 a steering-wheel angle of 340 deg at 80 km/h lifts the inner wheels and
    rolls the car over (ay beyond t / 2h): the plant stops with fmi2Error and says why, instead of
    continuing a small-angle body model past 0.5 rad of roll."""
    messages = []
    logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append(msg.decode()))
    p = Plant(plant_fmu, {"ideal_sensors": True}, logger=logger)
    with pytest.raises(Exception):
        p.run(6.0, ["normal_force_fl"], lambda t, q: dict({f"friction_{c}": 1.6 for c in CORNERS},
                                                          steering_wheel_angle=6.0 * min(t, 1.0)))
    assert any("rolling over" in m for m in messages), messages
    p.s.freeInstance()
    shutil.rmtree(p.dir, ignore_errors=True)
