"""Scenario specification, Driver tables and the scenario library (no FMU needed)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from vsensor.cosim.scenarios import manoeuvres as S
from vsensor.cosim.metrics.iso3888 import Footprint, cone_check, iso3888_2_course
from vsensor.cosim.scenarios.path_planning import PathPlan, PathPlanningError, body_yaw, plan_lane_change
from vsensor.cosim.scenarios.spec import Scenario, ScenarioError, controls_table, flat_road, path_table

DEG = np.pi / 180.0


def interp(scn: Scenario, column: str, t: np.ndarray | float) -> np.ndarray:
    """A controls column as the Driver sees it (linear, held after the last row)."""
    return np.interp(t, scn.controls["time"], scn.controls[column])


# ---- the Scenario dataclass ------------------------------------------------------------------------

def test_write_tables_produces_the_driver_contract(tmp_path):
    scn = S.lane_change()
    paths = scn.write_tables(tmp_path)
    assert {k: p.name for k, p in paths.items()} == {"controls": "scenario.csv", "road": "road.csv", "path": "path.csv"}
    lines = paths["controls"].read_text().splitlines()
    assert lines[0] == "time,steering_wheel_angle,vx_target,speed_control,brake_demand"
    assert paths["road"].read_text().splitlines()[0] == "distance,height_left,height_right,friction_left,friction_right,bank_angle"
    assert paths["path"].read_text().splitlines()[0] == "x,y"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["path.csv", "road.csv", "scenario.csv"]
    back = pd.read_csv(paths["path"])
    np.testing.assert_allclose(back.to_numpy(), scn.path.to_numpy(), rtol=1e-9, atol=1e-12)


def test_open_loop_writes_no_path(tmp_path):
    assert set(S.straight_line().write_tables(tmp_path)) == {"controls", "road"}
    assert not (tmp_path / "path.csv").exists()


def test_save_and_load_round_trip(tmp_path):
    scn = S.sine_with_dwell(20 * DEG, 5.0, direction=-1)
    scn.save(tmp_path)
    back = Scenario.load(tmp_path)
    assert (back.name, back.steering_mode, back.stop_time) == (scn.name, scn.steering_mode, scn.stop_time)
    assert dict(back.metadata) == dict(scn.metadata)
    np.testing.assert_allclose(back.controls.to_numpy(), scn.controls.to_numpy(), rtol=1e-9, atol=1e-12)
    assert back.controls.attrs["units"]["brake_demand"] == "N.m"


def test_tables_carry_units():
    scn = S.lane_change()
    assert scn.controls.attrs["units"] == {"time": "s", "steering_wheel_angle": "rad", "vx_target": "m/s",
                                           "speed_control": "1", "brake_demand": "N.m"}
    assert scn.road.attrs["units"]["friction_left"] == "1"
    assert scn.path.attrs["units"] == {"x": "m", "y": "m"}


def _base(**changes: object) -> Scenario:
    good = dict(name="t", description="d", stop_time=2.0, initial_speed=10.0, steering_mode="open_loop",
                controls=controls_table(np.array([0.0, 1.0, 2.0]), 0.0, 10.0), road=flat_road(100.0))
    good.update(changes)
    return Scenario(**good)


@pytest.mark.parametrize(
    "changes, message",
    [
        (dict(controls=controls_table(np.array([0.0, 1.0, 1.0]), 0.0, 10.0)), r"controls\.time: must be strictly increasing; row 2"),
        (dict(controls=controls_table(np.array([0.5, 1.0]), 0.0, 10.0)), r"controls\.time: must start at 0"),
        (dict(controls=controls_table(np.array([0.0, 1.0]), np.array([0.0, np.nan]), 10.0)), r"controls\.steering_wheel_angle: non-finite"),
        (dict(controls=controls_table(np.array([0.0, 1.0]), 0.0, 10.0, 2.0)), r"controls\.speed_control: value 2\.0 at row 0 is above 1\.0"),
        (dict(controls=controls_table(np.array([0.0, 1.0]), 0.0, 10.0, 1.0, -5.0)), r"controls\.brake_demand"),
        (dict(controls=controls_table(np.array([0.0, 1.0]), 0.0, -1.0)), r"controls\.vx_target"),
        (dict(road=flat_road(100.0, friction_right=-0.1)), r"road\.friction_right: value -0\.1 at row 0 is below 0\.0"),
        (dict(road=flat_road(100.0).iloc[::-1]), r"road\.distance"),
        (dict(road=flat_road(100.0, bank_angle=0.6)), r"road\.bank_angle: value 0\.6 at row 0 is above 0\.5"),
        (dict(controls=controls_table(np.array([0.0, 1.0])).drop(columns="brake_demand")), r"controls: columns must be .* missing \['brake_demand'\]"),
        (dict(stop_time=0.0), r"stop_time: must be a finite number > 0"),
        (dict(initial_speed=float("nan")), r"initial_speed"),
        (dict(steering_mode="closed"), r"steering_mode: must be one of"),
        (dict(steering_mode="path"), r"path: steering_mode 'path' needs a path table"),
        (dict(path=path_table(np.array([0.0, 1.0]), np.array([0.0, 0.0]))), r"path: given, but steering_mode is 'open_loop'"),
        (dict(steering_mode="path", path=path_table(np.array([0.0, 1.0, 1.0]), np.array([0.0, 0.0, 0.0]))), r"path: points 1 and 2 coincide"),
        (dict(name=""), r"name: must be a non-empty string"),
        (dict(metadata={"A": [1.0]}), r"metadata\['A'\]"),
    ],
)
def test_validation_names_field_and_problem(changes, message):
    with pytest.raises(ScenarioError, match=message):
        _base(**changes)


def test_wrong_unit_is_refused():
    df = controls_table(np.array([0.0, 1.0]), 0.0, 10.0)
    df.attrs["units"]["steering_wheel_angle"] = "deg"
    with pytest.raises(ScenarioError, match=r"controls\.steering_wheel_angle: unit must be 'rad', got 'deg'"):
        _base(controls=df)


def test_scenario_is_frozen_and_revalidated_by_replace():
    scn = _base()
    with pytest.raises(dataclasses.FrozenInstanceError):
        scn.stop_time = 3.0  # type: ignore[misc]
    with pytest.raises(ScenarioError, match="stop_time"):
        dataclasses.replace(scn, stop_time=-1.0)


# ---- FMVSS 126 -------------------------------------------------------------------------------------

@pytest.mark.parametrize(
    "A_deg, expected_deg",
    [
        (20.0, list(np.arange(30.0, 271.0, 10.0))),          # 6.5 A = 130 < 270: steps up to 270
        (45.0, list(np.arange(67.5, 292.6, 22.5))),          # 6.5 A = 292.5 in [270, 300]
        (50.0, list(np.arange(75.0, 300.1, 25.0))),          # 6.5 A = 325 > 300: capped, 300 is a step
        (60.0, [90.0, 120.0, 150.0, 180.0, 210.0, 240.0, 270.0, 300.0]),
        (42.0, list(np.arange(63.0, 273.1, 21.0))),          # 6.5 A = 273
        (35.0, list(np.arange(52.5, 262.6, 17.5)) + [270.0]),  # 6.5 A = 227.5: last step 262.5, then 270
    ],
)
def test_sine_with_dwell_series_amplitudes(A_deg, expected_deg):
    got = S.sine_with_dwell_amplitudes(A_deg * DEG) / DEG
    np.testing.assert_allclose(got, expected_deg, atol=1e-9)
    assert got.max() <= 300.0 + 1e-9


def test_series_scenarios_follow_amplitudes():
    runs = S.sine_with_dwell_series(40 * DEG, direction=-1)
    amps = [r.metadata["amplitude"] for r in runs]
    np.testing.assert_allclose(amps, S.sine_with_dwell_amplitudes(40 * DEG))
    assert all(r.metadata["direction"] == -1 for r in runs)
    assert len({r.name for r in runs}) == len(runs)


def test_sine_with_dwell_profile():
    A, factor, lead = 20 * DEG, 5.0, 1.0
    scn = S.sine_with_dwell(A, factor, direction=1, lead=lead)
    amp = A * factor
    # first peak at T/4, dwell at -amp from 3T/4 for 0.5 s, back to zero at T + 0.5 s
    T = 1 / 0.7
    np.testing.assert_allclose(interp(scn, "steering_wheel_angle", lead + T / 4), amp, rtol=1e-4)
    dwell = interp(scn, "steering_wheel_angle", lead + 0.75 * T + np.array([0.0, 0.25, 0.5]))
    np.testing.assert_allclose(dwell, -amp, rtol=1e-12)
    np.testing.assert_allclose(interp(scn, "steering_wheel_angle", lead + T + 0.5 + np.array([0.0, 1.0])), 0.0, atol=1e-12)
    assert scn.metadata["steer_end"] == pytest.approx(lead + T + 0.5)
    # coasting: speed held before the steer, released from its start
    assert interp(scn, "speed_control", lead - 0.1) == 1.0
    assert interp(scn, "speed_control", lead + 0.02) == 0.0
    assert scn.initial_speed == pytest.approx(80 / 3.6)
    # mirrored for the other direction
    other = S.sine_with_dwell(A, factor, direction=-1, lead=lead)
    np.testing.assert_allclose(other.controls["steering_wheel_angle"], -scn.controls["steering_wheel_angle"])


def test_slowly_increasing_steer_rate():
    scn = S.slowly_increasing_steer(direction=-1)
    t = np.array([2.0, 4.0])
    rate = np.diff(interp(scn, "steering_wheel_angle", t)) / np.diff(t)
    assert rate[0] == pytest.approx(-13.5 * DEG)
    assert (scn.controls["speed_control"] == 1.0).all()


# ---- ISO 7401 ---------------------------------------------------------------------------------------

def test_step_steer_rise_time():
    scn = S.step_steer(30 * DEG)
    t = np.linspace(0, scn.stop_time, 100001)
    u = interp(scn, "steering_wheel_angle", t) / (30 * DEG)
    rise = t[np.argmax(u >= 0.9)] - t[np.argmax(u >= 0.1)]
    assert rise == pytest.approx(0.12, abs=1e-3)
    assert rise <= 0.15
    with pytest.raises(ValueError, match=r"ramp_time: the 10-90 % rise"):
        S.step_steer(30 * DEG, ramp_time=0.2)


def test_step_steer_angle_scales_A():
    assert S.step_steer_angle(20 * DEG, 4.0) / DEG == pytest.approx(20.0 * 4.0 / 2.941995, rel=1e-6)


def test_reversal_steer_shape():
    scn = S.reversal_steer(40 * DEG, hold=2.0, lead=1.0, ramp_time=0.1)
    got = interp(scn, "steering_wheel_angle", np.array([0.5, 2.0, 4.2, 6.5, scn.stop_time]))
    np.testing.assert_allclose(got / DEG, [0.0, 40.0, -40.0, 0.0, 0.0], atol=1e-9)


# ---- ISO 3888-2 ---------------------------------------------------------------------------------------

def test_lane_change_geometry_for_175_m():
    course = iso3888_2_course(1.75, entry=30.0)
    lane1, lane3, lane5 = course.gates
    assert [g.width for g in course.gates] == pytest.approx([2.175, 2.75, 3.0])  # lane 5: 2.525 -> 3 m minimum
    assert (lane1.x_start, lane1.x_end, lane3.x_start, lane3.x_end, lane5.x_start, lane5.x_end) == pytest.approx(
        (30.0, 42.0, 55.5, 66.5, 79.0, 91.0))
    assert lane3.right == pytest.approx(lane1.left + 1.0) == pytest.approx(2.0875)
    assert lane3.centre == pytest.approx(3.4625)
    assert lane5.right == pytest.approx(lane1.right) == pytest.approx(-1.0875)
    assert lane5.centre == pytest.approx(0.4125)


def test_lane_change_geometry_wide_car():
    lane1, lane3, lane5 = iso3888_2_course(2.2).gates
    assert [g.width for g in (lane1, lane3, lane5)] == pytest.approx([2.67, 3.2, 3.11])


def test_lane_change_path_keeps_the_car_inside_the_lanes():
    scn = S.lane_change(vehicle_width=1.75, entry=30.0)
    x, y = scn.path["x"].to_numpy(), scn.path["y"].to_numpy()
    assert x[0] == 0.0 and y[0] == 0.0 and np.all(np.diff(x) > 0)
    course = iso3888_2_course(1.75, 30.0)
    plan = PathPlan(speed=scn.initial_speed)
    slope = np.gradient(y, x)
    curvature = np.gradient(slope, x) / (1 + slope**2) ** 1.5
    # the whole outline, widened by the margin less 5 mm of linearisation, at the expected body yaw give or
    # take the planned sideslip, stays inside the lanes (the exact check, not the planner's linear one)
    yaw = np.arctan(slope) + body_yaw(x, curvature, plan)
    widened = Footprint(width=1.75 + 2 * (plan.margin - 0.005))
    for side in (-1, 1):
        log = pd.DataFrame({"time": x, "x": x, "y": y, "yaw": yaw + side * plan.sideslip})
        res = cone_check(log, course, widened)
        assert not res.hit and res.completed, res
    # gentler than the lane centres joined by quintic blends (peak 0.05 1/m), and smooth
    assert np.abs(curvature).max() < 0.6 * np.abs(np.gradient(np.gradient(course.centre_line(x), x), x)).max()
    assert np.abs(np.diff(curvature)).max() < 0.01
    assert np.abs(y[x < course.entry - plan.lead]).max() == 0.0
    assert np.abs(slope[x > course.end + plan.tail]).max() < 1e-9


def test_lane_change_path_refuses_a_car_too_wide_for_the_lanes():
    course = iso3888_2_course(1.75, 30.0)
    with pytest.raises(PathPlanningError, match="no path keeps a 1.75 m wide car 0.5 m inside"):
        plan_lane_change(course, plan=PathPlan(margin=0.5))
    with pytest.raises(ValueError, match="PathPlan.margin"):
        PathPlan(margin=-1.0)


def test_lane_change_throttle_released_at_entry():
    scn = S.lane_change(vehicle_width=1.75, entry=30.0)
    # throttle released at the entry
    t_entry = 30.0 / scn.initial_speed
    assert interp(scn, "speed_control", t_entry - 0.01) == 1.0
    assert interp(scn, "speed_control", t_entry + 0.02) == 0.0


# ---- other manoeuvres ------------------------------------------------------------------------------------

def test_steady_state_circle_path_radius_and_speed_ramp():
    scn = S.steady_state_circle(radius=50.0, direction=-1)
    x, y = scn.path["x"].to_numpy(), scn.path["y"].to_numpy()
    np.testing.assert_allclose(np.hypot(x, y + 50.0), 50.0, atol=1e-9)  # right turn: centre at (0, -50)
    distance = np.sum(np.hypot(np.diff(x), np.diff(y)))
    v = interp(scn, "vx_target", np.linspace(0, scn.stop_time, 2001))
    assert distance > np.trapezoid(v, np.linspace(0, scn.stop_time, 2001))
    assert v[0] == pytest.approx(20 / 3.6) and v[-1] == pytest.approx(100 / 3.6)
    assert scn.steering_mode == "path"


def test_split_mu_braking():
    scn = S.split_mu_braking(friction_left=1.0, friction_right=0.3, brake_demand=3000.0, brake_start=1.0)
    assert (scn.road["friction_left"] == 1.0).all() and (scn.road["friction_right"] == 0.3).all()
    assert interp(scn, "brake_demand", 0.9) == 0.0
    assert interp(scn, "brake_demand", 1.5) == 3000.0
    assert interp(scn, "speed_control", 1.5) == 0.0
    assert scn.road["distance"].iloc[-1] > scn.initial_speed * scn.stop_time


def test_ride_scenario_road_covers_run_and_starts_level():
    scn = S.ride("C", 60 / 3.6, duration=10.0, seed=3)
    road = scn.road
    assert road["distance"].iloc[-1] >= 60 / 3.6 * 10.0
    assert road["height_left"].iloc[0] == 0.0 and road["height_right"].iloc[0] == 0.0
    assert road["height_left"].std() > 1e-3
    assert (scn.controls["steering_wheel_angle"] == 0.0).all()
    again = S.ride("C", 60 / 3.6, duration=10.0, seed=3)
    np.testing.assert_array_equal(again.road.to_numpy(), road.to_numpy())
    other = S.ride("C", 60 / 3.6, duration=10.0, seed=4)
    assert not np.allclose(other.road["height_left"], road["height_left"])


def test_bump_series_speeds_and_profile():
    runs = S.bump_series(height=0.05, length=1.0)
    assert [round(r.initial_speed * 3.6) for r in runs] == [40, 60, 80, 100, 120, 140, 160]
    road = runs[0].road
    peak = road.loc[road["height_left"].idxmax()]
    assert peak["height_left"] == pytest.approx(0.05, rel=1e-3) and peak["distance"] == pytest.approx(20.5, abs=0.02)
    np.testing.assert_array_equal(road["height_left"], road["height_right"])


# ---- road bank -------------------------------------------------------------------------------------

def test_a_road_table_without_bank_angle_is_level(tmp_path):
    """Old road tables (five columns) keep working: the bank reads 0, also through save and load."""
    old = flat_road(100.0).drop(columns="bank_angle")
    scn = _base(road=old)
    assert list(scn.road.columns)[-1] == "bank_angle" and (scn.road["bank_angle"] == 0.0).all()
    assert scn.road.attrs["units"]["bank_angle"] == "rad"
    scn.save(tmp_path)
    (tmp_path / "road.csv").write_text("distance,height_left,height_right,friction_left,friction_right\n0,0,0,1,1\n100,0,0,1,1\n")
    assert (Scenario.load(tmp_path).road["bank_angle"] == 0.0).all()


def test_on_bank_adds_the_profile_and_keeps_the_road():
    """A bank profile by distance is added at its breakpoints; the heights and frictions at every
    distance are what they were (linear interpolation, as the Driver reads the table)."""
    base = S.ride("C", 20.0, duration=5.0)
    ramp = S.cross_slope_ramp(0.05, start=30.0, length=20.0)
    scn = S.on_bank(base, ramp)
    assert scn.name == base.name + "_bank+5.0pct" and scn.metadata["bank_angle"] == pytest.approx(np.arctan(0.05))
    road = scn.road
    assert {30.0, 50.0} <= set(road["distance"])
    s = np.linspace(0.0, base.road["distance"].iloc[-1], 5001)
    for column in ("height_left", "height_right", "friction_left"):
        np.testing.assert_allclose(np.interp(s, road["distance"], road[column]),
                                   np.interp(s, base.road["distance"], base.road[column]), atol=1e-12)
    np.testing.assert_allclose(np.interp(s, road["distance"], road["bank_angle"]),
                               np.interp(s, [30.0, 50.0], [0.0, np.arctan(0.05)]), atol=1e-12)
    assert S.on_bank(base, 0.0) is base
    constant = S.straight_line(bank=-0.03)
    assert (constant.road["bank_angle"] == -0.03).all()
    with pytest.raises(ScenarioError, match="bank angles"):
        S.on_bank(base, 0.7)
    with pytest.raises(ScenarioError, match="bank distances"):
        S.on_bank(base, ([10.0, 5.0], [0.0, 0.1]))


def test_straight_line_can_hold_its_lane():
    scn = S.straight_line(bank=S.cross_slope_ramp(0.05), hold_lane=True)
    assert scn.steering_mode == "path" and (scn.path["y"] == 0.0).all()
    assert scn.path["x"].iloc[-1] > scn.initial_speed * scn.stop_time
