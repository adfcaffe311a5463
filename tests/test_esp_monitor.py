"""The EspController's yaw-rate sensor monitor in the closed vehicle loop (real FMUs), with no
virtual sensor feeding it: zero false alarms over severe fault-free manoeuvres and rough roads with
each monitor reference that needs none (kinematic, lateral acceleration, both), and the detection
time of each fault type in straight driving and in a steady turn.

The fault-free runs carry two more EspController instances that only listen (same inputs, their
outputs go nowhere), one per single reference, so that one run checks all three references."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from vsensor.cosim.master import simulate
from vsensor.cosim.scenarios import manoeuvres as m
from vsensor.cosim.scenarios.spec import Scenario
from vsensor.cosim.units import DEG, KMH
from vsensor.cosim.enums import FaultType, MonitorReference, YawRateSource
from vsensor.cosim.vehicle import ESP, Fault, VehicleSetup, plant_to_controllers, vehicle_system

A = 22.7 * DEG                    # the plant's FMVSS 126 characteristic amplitude (test_closed_loop)
LISTENERS = {"esp_kinematic": MonitorReference.KINEMATIC,
             "esp_lateral_acceleration": MonitorReference.LATERAL_ACCELERATION}


@pytest.fixture(scope="module")
def fmus(fmu_dir, fmu_path):
    for name in ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector"):
        fmu_path(name)
    return fmu_dir


def severe_manoeuvres() -> list[Scenario]:
    """Fault-free, severe: step steer 0.66 g at 120 km/h, sine with dwell (6.5 A also at mu 0.5), lane change, split-mu
    braking, braking in a turn, full throttle, the ISO 4138 circle to 0.8 g, rough roads."""
    scs = [m.step_steer(d * 35 * DEG, 120 * KMH) for d in (1, -1)]
    scs += [m.sine_with_dwell(A, k, d) for k in (3.0, 5.0, 6.5) for d in (1, -1)]
    scs += [m.sine_with_dwell(A, 6.5, d, friction=0.5) for d in (1, -1)]
    scs += [m.lane_change(60 * KMH), m.split_mu_braking(), m.split_mu_braking(friction_left=0.3, friction_right=1.0)]
    scs += [m.braking_in_turn(d * 25 * DEG, brake_demand=b) for d, b in ((1, 2500.0), (-1, 5000.0))]
    scs += [m.full_throttle(), m.full_throttle(friction_left=1.0)]
    scs += [m.steady_state_circle(direction=d) for d in (1, -1)]
    scs += [m.ride(c, v * KMH, duration=30.0, seed=s) for c, v, s in
            (("C", 80, 0), ("C", 100, 1), ("D", 60, 2), ("D", 80, 3), ("E", 40, 4))]
    return scs


def _listening(setup_esp: dict) -> tuple[dict, tuple[tuple[str, str], ...]]:
    extra = {name: (None, {"monitor_reference": int(ref), **setup_esp}) for name, ref in LISTENERS.items()}
    conns = tuple((s, t.replace(f"{ESP}.", f"{name}.", 1)) for name in LISTENERS
                  for s, t in plant_to_controllers() if t.startswith(f"{ESP}."))
    return extra, conns


def test_no_false_alarm_over_severe_fault_free_manoeuvres(fmus, tmp_path):
    extra, conns = _listening({})
    setup = VehicleSetup(extra={k: (fmus / "EspController.fmu", v) for k, (_, v) in extra.items()},
                         extra_connections=conns)
    rows, seconds = [], 0.0
    for sc in severe_manoeuvres():
        df = simulate(vehicle_system(sc, fmus, tmp_path / sc.name, setup), progress=False)
        seconds += float(df["time"].iloc[-1])
        row = {"scenario": sc.name, "duration": float(df["time"].iloc[-1]),
               "max_ay_g": float(df["plant.ay"].abs().max() / 9.80665)}
        for name, label in ((ESP, "both"), ("esp_kinematic", "kinematic"),
                            ("esp_lateral_acceleration", "lateral_acceleration")):
            row[f"alarm_{label}"] = bool(df[f"{name}.sensor_fault"].any())
            row[f"residual_samples_{label}"] = int(((df[f"{name}.fault_code"] & 4) > 0).sum())
        rows.append(row)
    table = pd.DataFrame(rows)
    table.to_csv(tmp_path / "false_alarms.csv", index=False)
    print(table.to_string(index=False))
    alarms = {label: int(table[f"alarm_{label}"].sum()) for label in ("both", "kinematic", "lateral_acceleration")}
    print(f"fault-free: {len(table)} runs, {seconds / 60:.1f} min of driving, peak ay up to "
          f"{table['max_ay_g'].max():.2f} g; runs with a false alarm: {alarms}")
    assert table["max_ay_g"].max() > 0.8 and seconds > 5 * 60
    # both references together (the vehicle loop's default without a virtual sensor): none at all
    assert alarms["both"] == 0, table[table["alarm_both"]]
    # the kinematic reference alone (step steer 0.66 g at 120 km/h included; not trusted on a
    # rough road, where the wheel speeds themselves are disturbed): none either
    assert alarms["kinematic"] == 0, table[table["alarm_kinematic"]]
    # the lateral acceleration alone reads the sideslip rate of every transient as yaw rate (it is
    # only a plausibility check); shown, not asserted


#: fault type label -> (FaultType, magnitude [signal unit]); sign flip is a gain of -1
FAULTS = {
    "stuck zero": (FaultType.STUCK_VALUE, 0.0),
    "stuck last": (FaultType.STUCK_LAST, 0.0),
    "offset 5 deg/s": (FaultType.OFFSET, 5 * DEG),
    "offset 10 deg/s": (FaultType.OFFSET, 10 * DEG),
    "drift 2 deg/s2": (FaultType.DRIFT, 2 * DEG),
    "noise 5 deg/s": (FaultType.NOISE, 5 * DEG),
    "dropout": (FaultType.DROPOUT, 0.0),
    "sign flip": (FaultType.GAIN, -1.0),
    "gain 0.5": (FaultType.GAIN, 0.5),
    "invalid": (FaultType.INVALID, 0.0),
    "nan": (FaultType.NAN, 0.0),
}
FAULT_START = 4.0
#: the faults of 5 deg/s and more at their onset (straight driving: the yaw rate is about zero, so
#: a stuck, sign-flipped or halved sensor reads right there)
LARGE = {"straight": ("offset 5 deg/s", "offset 10 deg/s", "noise 5 deg/s", "dropout", "invalid", "nan"),
         "steady turn": ("stuck zero", "offset 5 deg/s", "offset 10 deg/s", "noise 5 deg/s", "dropout",
                         "sign flip", "gain 0.5", "invalid", "nan")}


#: Known exceptions to the 100 ms: a sensor reading half the yaw rate in a steady turn makes the
#: ESP brake the inner rear wheel at once (it sees understeer), which takes the kinematic reference
#: away; with both references the lateral acceleration alone finds it later, with the kinematic
#: reference alone (limit None) not at all.
SLOWER = {"kinematic_and_lateral_acceleration": {("steady turn", "gain 0.5"): 1.0},
          "kinematic": {("steady turn", "gain 0.5"): None}}


def _conditions() -> dict[str, Scenario]:
    return {"straight": m.straight_line(80 * KMH, duration=FAULT_START + 3.0),
            "steady turn": m.step_steer(m.step_steer_angle(A, 4.0), 80 * KMH, hold=FAULT_START + 2.0)}


@pytest.mark.parametrize("reference", ["kinematic_and_lateral_acceleration", "kinematic"])
def test_detection_time_per_fault_type(fmus, tmp_path, reference):
    rows = []
    for cond, sc in _conditions().items():
        for label, (kind, magnitude) in FAULTS.items():
            setup = VehicleSetup(yaw_rate_source=YawRateSource.AUTO, virtual_sensors="truth",
                                 esp={"monitor_reference": int(MonitorReference[reference.upper()])},
                                 faults=(Fault("esp.yaw_rate_sensor", kind, FAULT_START, 0.0, magnitude),))
            df = simulate(vehicle_system(sc, fmus, tmp_path / f"{cond}_{label}", setup), progress=False)
            t = df["time"].to_numpy()
            fault = df["esp.sensor_fault"].to_numpy()
            late = t >= FAULT_START - 1e-9
            r = df["plant.yaw_rate"][late].abs().mean()
            detected = bool(fault[late].any())
            rows.append({"condition": cond, "fault": label, "yaw_rate_deg_s": float(r / DEG),
                         "false_alarm_before": bool(fault[~late].any()), "detected": detected,
                         "detection_time_s": float(t[late][np.argmax(fault[late])] - FAULT_START) if detected
                         else math.nan,
                         "limp_home": bool(df["esp.limp_home"].iloc[-1])})
    table = pd.DataFrame(rows)
    table.to_csv(tmp_path / "detection.csv", index=False)
    print(f"monitor reference {reference}:\n" + table.to_string(index=False))
    assert not table["false_alarm_before"].any()
    for cond, labels in LARGE.items():
        for label in labels:
            limit = SLOWER.get(reference, {}).get((cond, label), 0.1)
            row = table[(table["condition"] == cond) & (table["fault"] == label)].iloc[0]
            if limit is None:
                continue
            assert row["detected"] and row["detection_time_s"] <= limit + 1e-9, row
    assert (table["detected"] == table["limp_home"]).all()


# ---- faults that start while the kinematic reference is not trusted ------------------------------------

@pytest.fixture(scope="module")
def shipped_observers(fmus, tmp_path_factory):
    """The yaw-rate observers of the shipped default specs, with and without ay (as `vsensor limp-home`)."""
    from vsensor.cosim.observer_fmu import package_or_reuse
    from vsensor.cosim.vehicle import Observers
    from vsensor.identify import default_specs
    out = tmp_path_factory.mktemp("shipped_observers")
    return {name: Observers(yaw_rate=package_or_reuse(default_specs.path(spec), out / name / "YawRateObserver.fmu")[0])
            for name, spec in (("ay", "yaw-rate"), ("no-ay", "yaw-rate-no-ay"))}


#: the loops of the braking-in-a-turn test: the ESP on its sensor with no virtual sensor in the loop
#: (kinematic and ay references), and the limp-home campaign's auto mode with each observer (without
#: ay: esp.ay_sensor stuck at zero from the fault's start too)
BRAKING_LOOPS = ("no virtual sensor", "observer ay", "observer no-ay, ay failed")


def test_offset_of_5_deg_s_during_braking_in_a_turn_is_detected_within_100_ms(fmus, shipped_observers, tmp_path):
    """The limp-home campaign's braking in a turn (from 3 s, ABS cycling on the inner rear wheel at
    mu 1), an offset of +-5 deg/s from 3.2 s: the kinematic reference is not trusted and the
    residual check has no reference it may use alone; the jump check finds the step."""
    from vsensor.cosim import limp_home as lh
    case = next(c for c in lh.manoeuvre_cases() if c.name == "braking in turn")
    rows = []
    for mu in (1.0, 0.5):
        sc, start = case.build(mu, A), case.during_at(mu)
        for sign in (1, -1):
            for loop in BRAKING_LOOPS:
                faults = (Fault("esp.yaw_rate_sensor", FaultType.OFFSET, start, 0.0, sign * 5 * DEG),)
                if loop == "no virtual sensor":
                    setup = VehicleSetup(faults=faults)
                else:
                    obs = loop.split(" ")[1].rstrip(",")
                    if "failed" in loop:
                        faults += (Fault("esp.ay_sensor", FaultType.STUCK_VALUE, start, 0.0, 0.0),)
                    setup = VehicleSetup(yaw_rate_source=YawRateSource.AUTO, virtual_sensors="observer",
                                         observers=shipped_observers[obs], faults=faults)
                df = simulate(vehicle_system(sc, fmus, tmp_path / f"{mu}_{sign}_{len(rows)}", setup), progress=False)
                t, alarm = df["time"].to_numpy(), df["esp.sensor_fault"].to_numpy(bool)
                late = t >= start - 1e-9
                first = int(np.argmax(alarm & late))
                rows.append({"friction": mu, "offset_deg_s": 5 * sign, "loop": loop,
                             "rear_abs_or_braked": bool((df["esp.brake_torque_rl"].to_numpy()[late] > 0).any()),
                             "alarm_before": bool(alarm[~late].any()), "detected": bool(alarm[late].any()),
                             "detection_time_s": float(t[first] - start) if alarm[late].any() else math.nan,
                             "jump_code": bool(df["esp.fault_code"].to_numpy()[first] & 32)})
    table = pd.DataFrame(rows)
    print(table.to_string(index=False))
    assert table["rear_abs_or_braked"].all()               # the rear wheels are braked when the fault comes
    assert not table["alarm_before"].any()
    assert table["detected"].all() and (table["detection_time_s"] <= 0.1 + 1e-9).all(), table
    assert table["jump_code"].all()                        # found by the jump check


def test_no_false_alarm_on_the_limp_home_fault_free_set_with_the_observers_in_the_loop(fmus, shipped_observers, tmp_path):
    """The limp-home campaign's fault-free drives (over 30 min each way: the sine-with-dwell series up to
    270 deg both ways, severe step and reversal steer, split-mu braking, braking in a turn, rough
    roads, the circle), auto mode with each shipped observer: the monitor, jump check included, never
    raises its alarm."""
    from vsensor.cosim import limp_home as lh
    free = lh.run_fault_free(lh.fault_free_drives(A), fmus, shipped_observers, A, tmp_path, progress=False)
    summary = lh.false_alarms(free)
    print(summary.to_string(index=False))
    assert (free["error"] == "").all(), free[free["error"] != ""]
    assert (summary["driving_time"] >= 30 * 60).all()
    assert not free["alarm_before_fault"].any(), free[free["alarm_before_fault"]][["manoeuvre", "observer", "first_alarm"]]


def test_a_gain_of_half_before_the_sine_with_dwell_is_found_on_the_front_wheels(fmus, shipped_observers, tmp_path):
    """The limp-home campaign's gain of 0.5 from the straight run-up, then the sine with dwell: the
    ESP, seeing half the yaw rate, brakes the inner rear wheel as if the car understeered, so the rear
    kinematic reference is not trusted and ay / v lags the yaw rate; the transient gain check (the
    front wheels' kinematic yaw rate and the virtual sensor) finds it in the first lobe, limp-home
    follows and the manoeuvre passes, with either observer and on both frictions. Without that check
    (gain_transient_filter_time 0) the car spins at mu 1, the fault found late (more than 1 s after
    its error reached 5 deg/s, once the car slides) or not at all."""
    from vsensor.cosim import limp_home as lh
    gain = next(f for f in lh.fault_cases() if f.name == "gain-0.5")
    rows = []
    for obs in ("ay", "no-ay"):
        for mu in (1.0, 0.5):
            spec = lh.RunSpec("sine with dwell", mu, gain, "before", obs, ay_failed=obs == "no-ay")
            rows.append({"check": "on", **lh.run_one(spec, fmus, shipped_observers, A, tmp_path / f"{obs}{mu}")})
    off = lh.RunSpec("sine with dwell", 1.0, gain, "before", "ay", esp={"gain_transient_filter_time": 0.0})
    rows.append({"check": "off", **lh.run_one(off, fmus, shipped_observers, A, tmp_path / "off")})
    table = pd.DataFrame(rows)
    print(table[["check", "observer", "friction", "detected", "detection_time", "error_onset", "detection_latency",
                 "passed", "max_sideslip"]].to_string(index=False))
    assert (table["error"] == "").all(), table
    on = table[table["check"] == "on"]
    assert on["detected"].all() and on["passed"].all(), on
    assert (on["detection_latency"] <= 0.3).all()          # s after the sensor's error reached 5 deg/s
    assert not on["alarm_before_fault"].any()
    off = table[table["check"] == "off"].iloc[0]
    assert not off["passed"] and (not off["detected"] or off["detection_latency"] > 1.0), off
    # found by the gain check, while the ESP brakes a rear wheel
    spec = lh.RunSpec("sine with dwell", 1.0, gain, "before", "ay")
    swd = next(c for c in lh.manoeuvre_cases() if c.name == "sine with dwell")
    df = simulate(vehicle_system(swd.build(1.0, A), fmus, tmp_path / "log",
                                 lh._setup(spec, shipped_observers, lh.BEFORE)), progress=False)
    first = int(np.argmax(df["esp.sensor_fault"].to_numpy(bool)))
    window = slice(max(first - 10, 0), first + 1)          # the debounce time before the alarm
    assert (df["esp.fault_code"].to_numpy(int)[window] & 64).any()
    assert (df[["esp.brake_torque_rl", "esp.brake_torque_rr"]].to_numpy()[window] > 0).any()


#: the fault-free drives of the limp-home campaign nearest the transient gain check: the sine with dwell
#: where a front wheel braked for oversteer spins up again as the rear is braked, full drive torque at the
#: friction limit, a driven front wheel nearly unloaded on a rough road in a turn
GAIN_NEAR_MISSES = ("sine with dwell 8 A +1", "sine with dwell 8 A -1", "sine with dwell 8.5 A +1",
                    "sine with dwell 8.5 A -1", "sine with dwell 9 A +1", "sine with dwell 9 A -1",
                    "severe step steer", "rough turn D 60 km/h 4 m/s2")


def test_the_gain_checks_stay_silent_where_the_front_wheels_mislead(fmus, shipped_observers, tmp_path):
    """Not one sample of fault_code 64 (either gain check) on a healthy sensor in those drives, with
    either observer in auto mode: the front kinematic yaw rate is used only once the front wheels have
    rolled freely for gain_transient_settle_time and without drive torque."""
    from vsensor.cosim import limp_home as lh
    drives = [d for d in lh.fault_free_drives(A) if d.name in GAIN_NEAR_MISSES]
    assert len(drives) == len(GAIN_NEAR_MISSES)
    rows = []
    for obs in ("ay", "no-ay"):
        for d in drives:
            setup = lh._setup(lh.RunSpec(d.name, 1.0, observer=obs), shipped_observers, None)
            df = simulate(vehicle_system(d.scenario, fmus, tmp_path / f"{obs}{len(rows)}", setup), progress=False)
            rows.append({"drive": d.name, "observer": obs,
                         "gain_samples": int(((df["esp.fault_code"].to_numpy(int) & 64) > 0).sum()),
                         "rear_braked": bool((df[["esp.brake_torque_rl", "esp.brake_torque_rr"]].to_numpy() > 0).any())})
    table = pd.DataFrame(rows)
    print(table.to_string(index=False))
    assert table["rear_braked"].sum() >= 12                 # the check's condition does arise
    assert (table["gain_samples"] == 0).all(), table
