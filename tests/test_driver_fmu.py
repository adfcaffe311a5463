"""Driver.fmu loaded with fmpy, open loop: table playback, the speed controller on a first-order
car emulated here, the rear road delayed by one wheelbase, path following, and table errors."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy import calloc, free
from fmpy.validation import validate_fmu

from vsensor.cosim.build import build_fmu

H = 0.01
WHEELBASE = 2.6


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    out = tmp_path_factory.mktemp("driver_fmu")
    path = build_fmu("Driver", out)
    unzip = extract(str(path), str(out / "unzip"))
    yield path, unzip
    shutil.rmtree(unzip, ignore_errors=True)


class Driver:
    """One Driver instance; messages logged by the FMU are kept in ``log``."""

    def __init__(self, fmu, **params):
        path, unzip = fmu
        md = read_model_description(str(path))
        self.vars = {v.name: v for v in md.modelVariables}
        self.log: list[str] = []

        def logger(_comp, _name, status, _category, message):
            self.log.append(message.decode("utf-8", "replace"))

        self._cb = fmi2CallbackFunctions()
        self._cb.logger = fmi2CallbackLoggerTYPE(logger)
        self._cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName="drv")
        self.slave.instantiate(callbacks=self._cb, loggingOn=True)
        self.slave.setupExperiment(startTime=0.0)
        self.t = 0.0
        for name, value in params.items():
            self.set(name, value)

    def set(self, name, value):
        v = self.vars[name]
        {"Real": lambda: self.slave.setReal([v.valueReference], [float(value)]),
         "Integer": lambda: self.slave.setInteger([v.valueReference], [int(value)]),
         "Boolean": lambda: self.slave.setBoolean([v.valueReference], [bool(value)]),
         "String": lambda: self.slave.setString([v.valueReference], [str(value)])}[
            "Integer" if v.type == "Enumeration" else v.type]()

    def get(self, name):
        v = self.vars[name]
        if v.type == "Boolean":
            return self.slave.getBoolean([v.valueReference])[0]
        return self.slave.getReal([v.valueReference])[0]

    def init(self):
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        return self

    def step(self, h=H, **inputs):
        for name, value in inputs.items():
            self.set(name, value)
        self.slave.doStep(self.t, h)
        self.t += h

    def close(self):
        try:
            self.slave.terminate()
        except FMICallException:
            pass
        self.slave.freeInstance()


def write_csv(path: Path, header: str, rows) -> Path:
    lines = [header] + [",".join(f"{v:.10g}" for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_validates(fmu):
    assert validate_fmu(str(fmu[0])) == []


def test_defaults_straight_flat_coast(fmu):
    d = Driver(fmu).init()
    d.step(vx=10.0)
    assert d.get("steering_wheel_angle") == 0.0
    assert d.get("drive_torque") == 0.0 and d.get("brake_demand") == 0.0
    for corner in ("fl", "fr", "rl", "rr"):
        assert d.get(f"road_height_{corner}") == 0.0
        assert d.get(f"friction_{corner}") == 1.0
    d.close()


def test_table_playback_matches_csv(fmu, tmp_path):
    t = np.array([0.0, 0.5, 1.2, 2.0])
    swa = np.array([0.0, 0.3, -0.2, 0.1])
    brake = np.array([0.0, 0.0, 800.0, 200.0])
    rows = np.column_stack([t, swa, np.full(4, 20.0), np.zeros(4), brake])
    scn = write_csv(tmp_path / "scenario.csv", "time,steering_wheel_angle,vx_target,speed_control,brake_demand",
                    rows)
    d = Driver(fmu, scenario_file=str(scn)).init()
    times, got_swa, got_brake, got_drive = [], [], [], []
    for _ in range(300):
        d.step(vx=20.0)
        times.append(d.t)
        got_swa.append(d.get("steering_wheel_angle"))
        got_brake.append(d.get("brake_demand"))
        got_drive.append(d.get("drive_torque"))
    d.close()
    times = np.array(times)
    np.testing.assert_allclose(got_swa, np.interp(times, t, swa), atol=1e-12)
    np.testing.assert_allclose(got_brake, np.interp(times, t, brake), atol=1e-9)
    assert max(got_drive) == 0.0                       # speed_control = 0: coast
    assert got_swa[-1] == pytest.approx(0.1) and got_brake[-1] == pytest.approx(200.0)  # held


def test_relative_path_resolves_in_resources(fmu):
    _, unzip = fmu
    res = Path(unzip) / "resources"
    res.mkdir(exist_ok=True)
    write_csv(res / "steer.csv", "time,steering_wheel_angle,vx_target,speed_control,brake_demand",
              [[0, 0.25, 0, 0, 0]])
    d = Driver(fmu, scenario_file="steer.csv").init()
    d.step(vx=0.0)
    assert d.get("steering_wheel_angle") == pytest.approx(0.25)
    d.close()


def test_speed_controller_converges_on_first_order_car(fmu, tmp_path):
    # vx target 15 m/s, 25 m/s from 20 s, 10 m/s from 40 s; the car emulated here:
    # m r dv/dt = T_drive - T_brake - m r c v
    scn = write_csv(tmp_path / "s.csv", "time,steering_wheel_angle,vx_target,speed_control,brake_demand",
                    [[0, 0, 15, 1, 0], [20, 0, 15, 1, 0], [20.01, 0, 25, 1, 0], [40, 0, 25, 1, 0],
                     [40.01, 0, 10, 1, 0]])
    m, r, c = 1350.0, 0.3, 0.02
    d = Driver(fmu, scenario_file=str(scn)).init()
    v, log = 10.0, []
    for _ in range(int(55 / H)):
        d.step(vx=v)
        drive, brake = d.get("drive_torque"), d.get("brake_demand")
        assert 0.0 <= drive <= 2000.0 + 1e-9 and 0.0 <= brake <= 3000.0 + 1e-9
        assert drive == 0.0 or brake == 0.0
        v = max(v + H * ((drive - brake) / (m * r) - c * v), 0.0)
        log.append((d.t, v, drive, brake, d.get("vx_target")))
    d.close()
    log = np.array(log)
    t, vel = log[:, 0], log[:, 1]
    assert vel[np.searchsorted(t, 19.9)] == pytest.approx(15.0, abs=0.1)
    assert vel[np.searchsorted(t, 39.9)] == pytest.approx(25.0, abs=0.1)
    assert vel[-1] == pytest.approx(10.0, abs=0.1)
    # the step to 25 m/s saturates the drive torque; anti-windup keeps the overshoot small
    up = (t > 20) & (t < 40)
    assert log[up, 2].max() == pytest.approx(2000.0) and vel[up].max() < 25.25
    # the step down to 10 m/s is braked by the speed controller, and the undershoot is small
    down = t > 40
    assert log[down, 3].max() == pytest.approx(3000.0) and vel[down].min() > 9.5
    np.testing.assert_allclose(log[t > 40.02, 4], 10.0)


def test_speed_controller_brakes_only_when_allowed(fmu, tmp_path):
    scn = write_csv(tmp_path / "s.csv", "time,steering_wheel_angle,vx_target,speed_control,brake_demand",
                    [[0, 0, 10, 1, 100]])
    for allowed in (True, False):
        d = Driver(fmu, scenario_file=str(scn), speed_control_brakes=allowed).init()
        d.step(vx=20.0)
        drive, brake = d.get("drive_torque"), d.get("brake_demand")
        d.close()
        assert drive == 0.0
        if allowed:   # P part alone: 800 * 10 = 8000 N.m -> limited to 3000, plus the table's 100
            assert brake == pytest.approx(100.0 + 3000.0)
        else:
            assert brake == pytest.approx(100.0)


def test_rear_road_is_front_road_one_wheelbase_later(fmu, tmp_path):
    dist = np.arange(0.0, 60.0, 0.5)
    hl = 0.05 * np.exp(-((dist - 20.0) / 1.5) ** 2)
    hr = 0.02 * np.sin(dist / 3.0)
    mul = np.where(dist < 30.0, 1.0, 0.3)
    mur = np.full_like(dist, 0.9)
    road = write_csv(tmp_path / "road.csv", "distance,height_left,height_right,friction_left,friction_right",
                     np.column_stack([dist, hl, hr, mul, mur]))
    vx = 12.0
    d = Driver(fmu, road_file=str(road)).init()
    out = []
    for _ in range(350):
        d.step(vx=vx)
        out.append([d.t, d.get("distance")] + [d.get(f"road_height_{c}") for c in ("fl", "fr", "rl", "rr")]
                   + [d.get(f"friction_{c}") for c in ("fl", "fr", "rl", "rr")] + [d.get("road_bank_angle")])
    d.close()
    out = np.array(out)
    t, s = out[:, 0], out[:, 1]
    np.testing.assert_allclose(s, vx * t, rtol=1e-12)
    np.testing.assert_allclose(out[:, 2], np.interp(s, dist, hl), atol=1e-12)
    np.testing.assert_allclose(out[:, 3], np.interp(s, dist, hr), atol=1e-12)
    np.testing.assert_allclose(out[:, 4], np.interp(s - WHEELBASE, dist, hl), atol=1e-12)
    np.testing.assert_allclose(out[:, 5], np.interp(s - WHEELBASE, dist, hr), atol=1e-12)
    # the rear bump peak comes wheelbase / vx after the front one
    lag = t[np.argmax(out[:, 4])] - t[np.argmax(out[:, 2])]
    assert lag == pytest.approx(WHEELBASE / vx, abs=H)
    np.testing.assert_allclose(out[:, 6], np.interp(s, dist, mul), atol=1e-12)
    np.testing.assert_allclose(out[:, 8], np.interp(s - WHEELBASE, dist, mul), atol=1e-12)
    np.testing.assert_allclose(out[:, 7], 0.9)
    np.testing.assert_allclose(out[:, 9], 0.9)
    assert np.all(out[:, 10] == 0.0)          # a table without bank_angle is a level road


def test_road_bank_angle_is_the_mean_under_the_two_axles(fmu, tmp_path):
    # the optional bank_angle column, in any column position: a 5 % cross-slope ramped in from 10 m
    # to 20 m; the car's bank is the mean of the table at the front and the rear axle
    dist = np.array([0.0, 10.0, 20.0, 100.0])
    bank = np.array([0.0, 0.0, math.atan(0.05), math.atan(0.05)])
    road = write_csv(tmp_path / "road.csv", "distance,bank_angle,height_left,height_right,friction_left,friction_right",
                     np.column_stack([dist, bank, np.zeros(4), np.zeros(4), np.ones(4), np.ones(4)]))
    d = Driver(fmu, road_file=str(road)).init()
    out = []
    for _ in range(600):
        d.step(vx=10.0)
        out.append([d.get("distance"), d.get("road_bank_angle"), d.get("road_height_fl"), d.get("friction_rr")])
    d.close()
    s, got = np.array(out)[:, 0], np.array(out)[:, 1]
    expected = 0.5 * (np.interp(s, dist, bank) + np.interp(s - WHEELBASE, dist, bank))
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert got.max() == pytest.approx(math.atan(0.05)) and np.ptp(got[s < 10.0]) == 0.0
    np.testing.assert_allclose(np.array(out)[:, 2:], [[0.0, 1.0]] * len(out))


def test_path_follower_steers_towards_the_path_with_limits(fmu, tmp_path):
    # straight path along y = 2 (left of the car): the follower steers left, rate limited,
    # and a kinematic car driven by it converges onto the path
    xs = np.linspace(0.0, 400.0, 81)
    path = write_csv(tmp_path / "path.csv", "x,y", np.column_stack([xs, np.full_like(xs, 2.0)]))
    d = Driver(fmu, path_file=str(path), steering_mode=1).init()
    x = y = yaw = 0.0
    v, L, ratio = 15.0, WHEELBASE, 15.0
    prev, errs = 0.0, []
    for _ in range(int(12 / H)):
        d.step(vx=v, x=x, y=y, yaw=yaw)
        swa = d.get("steering_wheel_angle")
        assert abs(swa - prev) <= math.radians(1000.0) * H + 1e-12
        assert abs(swa) <= math.radians(540.0) + 1e-12
        prev = swa
        errs.append(d.get("path_lateral_error"))
        x += v * math.cos(yaw) * H
        y += v * math.sin(yaw) * H
        yaw += v / L * math.tan(swa / ratio) * H
    d.close()
    assert errs[0] == pytest.approx(-2.0, abs=0.05)      # car right of the path: negative
    assert abs(errs[-1]) < 0.05 and abs(y - 2.0) < 0.05


def _follow_bend(fmu, tmp_path, radius: float, v: float, **params) -> list[float]:
    """A kinematic car (no slip, no lag) driven by the path follower along 30 m of straight into a
    circle of ``radius`` [m] to the left; the path's lateral error at every step."""
    s = np.arange(0.0, 2.5 * np.pi * radius, 0.5)
    straight = np.arange(-30.0, 0.0, 0.5)
    xy = np.vstack([np.column_stack([straight, np.zeros_like(straight)]),
                    np.column_stack([radius * np.sin(s / radius), radius * (1 - np.cos(s / radius))])])
    path = write_csv(tmp_path / "bend.csv", "x,y", xy)
    d = Driver(fmu, path_file=str(path), steering_mode=1, **params).init()
    x, y, yaw = -30.0, 0.0, 0.0
    errs = []
    for _ in range(int(10 / H)):
        d.step(vx=v, x=x, y=y, yaw=yaw)
        swa = d.get("steering_wheel_angle")
        errs.append(d.get("path_lateral_error"))
        x += v * math.cos(yaw) * H
        y += v * math.sin(yaw) * H
        yaw += v / WHEELBASE * math.tan(swa / 15.0) * H
    d.close()
    return errs


def test_preview_follower_takes_a_bend_that_pure_pursuit_cuts(fmu, tmp_path):
    # the preview controller steers the path's curvature where the car is and corrects the predicted
    # error; pure pursuit aims at a point of the bend ahead and turns in early, inside the bend
    preview = np.array(_follow_bend(fmu, tmp_path, 40.0, 15.0, understeer_gradient=0.0, prediction_time=0.0))
    pursuit = np.array(_follow_bend(fmu, tmp_path, 40.0, 15.0, path_controller=0, preview_distance=3.0,
                                    preview_time=0.3))
    assert pursuit.max() > 0.1                      # left of the path: inside the left bend
    assert np.abs(preview).max() < pursuit.max() / 3
    assert np.abs(preview[int(6 / H):]).max() < 0.01    # on the circle (one step of delay)


def test_path_controller_is_checked(fmu, tmp_path):
    path = write_csv(tmp_path / "p.csv", "x,y", np.array([[0.0, 0.0], [10.0, 0.0]]))
    for params, expected in (({"path_controller": 2}, "path_controller = 2 is not one of 0 (pure_pursuit), 1 (preview)"),
                             ({"prediction_time": -0.1}, "prediction_time = -0.1 must be >= 0")):
        d = Driver(fmu, path_file=str(path), steering_mode=1, **params)
        d.slave.enterInitializationMode()
        with pytest.raises(FMICallException):
            d.slave.exitInitializationMode()
        log = "\n".join(d.log)
        d.slave.freeInstance()
        assert expected in log, log


BAD_CASES = {
    "missing": (None, "cannot open"),
    "header": ("time,steering,vx_target,speed_control,brake_demand\n0,0,0,0,0\n", "column 'steering_wheel_angle' is missing"),
    "cell": ("time,steering_wheel_angle,vx_target,speed_control,brake_demand\n0,0,0,0,0\n1,0,abc,0,0\n", "line 3, column 'vx_target': 'abc' is not a number"),
    "time": ("time,steering_wheel_angle,vx_target,speed_control,brake_demand\n0,0,0,0,0\n1,0,0,0,0\n1,0,0,0,0\n", "line 4, column 'time'"),
    "cells": ("time,steering_wheel_angle,vx_target,speed_control,brake_demand\n0,0,0,0\n", "line 2: 4 cells"),
    "empty": ("", "empty"),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_scenario_file_gives_error_naming_file_and_line(fmu, tmp_path, case):
    text, expected = BAD_CASES[case]
    path = tmp_path / f"bad_{case}.csv"
    if text is not None:
        path.write_text(text)
    d = Driver(fmu, scenario_file=str(path))
    d.slave.enterInitializationMode()
    with pytest.raises(FMICallException):
        d.slave.exitInitializationMode()
    log = "\n".join(d.log)
    d.slave.freeInstance()
    assert str(path) in log and "scenario_file" in log
    assert expected in log


def test_bad_road_distance_and_path(fmu, tmp_path):
    road = tmp_path / "road.csv"
    road.write_text("distance,height_left,height_right,friction_left,friction_right\n0,0,0,1,1\n5,0,0,1,1\n4,0,0,1,1\n")
    banked = tmp_path / "banked.csv"
    banked.write_text("distance,height_left,height_right,friction_left,friction_right,bank_angle\n"
                      "0,0,0,1,1,0\n5,0,0,1,1,0.7\n")
    path = tmp_path / "path.csv"
    path.write_text("x,y\n0,0\n0,0\n")
    for params, expected in (({"road_file": str(road)}, f"'{road}': line 4, column 'distance'"),
                             ({"road_file": str(banked)}, "line 3, column 'bank_angle': 0.7 is outside [-0.5, 0.5]"),
                             ({"path_file": str(path), "steering_mode": 1}, "lines 2 and 3"),
                             ({"steering_mode": 1}, "needs path_file")):
        d = Driver(fmu, **params)
        d.slave.enterInitializationMode()
        with pytest.raises(FMICallException):
            d.slave.exitInitializationMode()
        log = "\n".join(d.log)
        d.slave.freeInstance()
        assert expected in log, log


def _play(d: Driver, n: int) -> list[float]:
    """n steps at 10 m/s; the steering-wheel angle after each."""
    out = []
    for _ in range(n):
        d.step(vx=10.0)
        out.append(d.get("steering_wheel_angle"))
    return out


def test_state_restore_keeps_the_tables(fmu, tmp_path):
    """A steering ramp (0.1 rad/s): after a restore to t = 0.5 s the Driver plays the table from
    0.5 s again, not from where it had got to (1.0 s), in this instance and, serialised, in a
    fresh one."""
    scn = write_csv(tmp_path / "s.csv", "time,steering_wheel_angle,vx_target,speed_control,brake_demand",
                    [[0, 0.0, 0, 0, 0], [10, 1.0, 0, 0, 0]])
    d = Driver(fmu, scenario_file=str(scn)).init()
    _play(d, 50)
    state, t_state = d.slave.getFMUstate(), d.t
    blob = d.slave.serializeFMUstate(state)
    first = _play(d, 10)
    assert _play(d, 40)[-1] == pytest.approx(0.1 * 1.0, abs=0.002)
    d.slave.setFMUstate(state)
    d.t = t_state
    again = _play(d, 10)
    d.slave.freeFMUstate(state)
    d.close()
    fresh = Driver(fmu, scenario_file=str(scn)).init()
    restored = fresh.slave.deSerializeFMUstate(blob)
    fresh.slave.setFMUstate(restored)
    fresh.t = t_state
    other = _play(fresh, 10)
    fresh.slave.freeFMUstate(restored)
    fresh.close()
    assert first == again == other                   # bit for bit
    assert first == pytest.approx(0.1 * (0.5 + H * np.arange(1, 11)), abs=0.002)   # the ramp from 0.5 s
