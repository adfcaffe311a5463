"""The named scenarios of `vsensor run`: how each is built from the run
options, and which metrics judge it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from . import manoeuvres
from ..metrics import fmvss126, iso3888, iso4138, iso7401, ride
from ..metrics.views import as_dict
from ..units import DEG, KMH, G
from .spec import Scenario


@dataclass(frozen=True)
class RunOptions:
    """Options of one scenario run (SI units unless the name says otherwise)."""

    speed_kmh: float | None = None
    amplitude: float = 6.5          # sine with dwell: steering amplitude as a multiple of A
    A_deg: float | None = None      # characteristic amplitude; None: found by slowly increasing steer
    direction: int = 1              # +1 left first, -1 right first
    road_class: str = "C"
    duration: float | None = None
    seed: int = 0
    friction: float = 1.0
    bump_height: float = 0.04
    steering_ratio: float = 15.0    # for the ISO 4138 evaluation

    def __post_init__(self) -> None:
        if self.speed_kmh is not None and not 0.0 < self.speed_kmh <= 250.0:
            raise ValueError(f"speed = {self.speed_kmh} km/h is outside (0, 250]")
        if self.direction not in (-1, 1):
            raise ValueError(f"direction = {self.direction} must be +1 (left) or -1 (right)")
        if not self.amplitude > 0.0:
            raise ValueError(f"amplitude = {self.amplitude} (multiple of A) must be > 0")
        if self.A_deg is not None and not 0.0 < self.A_deg < 300.0:
            raise ValueError(f"A = {self.A_deg} deg is outside (0, 300)")
        if self.road_class not in "ABCDEFGH" or len(self.road_class) != 1:
            raise ValueError(f"road class {self.road_class!r} is not one of A..H")
        if not 0.0 < self.friction <= 1.5:
            raise ValueError(f"friction = {self.friction} is outside (0, 1.5]")

    def speed(self, default_kmh: float) -> float:
        return (self.speed_kmh if self.speed_kmh is not None else default_kmh) * KMH


#: Returns A [rad] for the options (runs the slowly increasing steer when needed).
AProvider = Callable[[], float]


@dataclass(frozen=True)
class Entry:
    description: str
    build: Callable[[RunOptions, AProvider], Scenario]
    evaluate: Callable[[pd.DataFrame, Scenario, RunOptions], dict[str, Any]]
    needs_A: bool = False


def _sine_with_dwell(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.sine_with_dwell(A(), o.amplitude, o.direction, o.speed(80.0), friction=o.friction)


def _eval_sine_with_dwell(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    return as_dict(fmvss126.sine_with_dwell_result(log, **dict(s.metadata)))


def _sis(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.slowly_increasing_steer(o.speed(80.0), direction=o.direction, friction=o.friction)


def _eval_sis(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    angle = fmvss126.angle_at_03g(log)
    return {"angle_at_03g": angle, "angle_at_03g_deg": angle / DEG, "units": {"angle_at_03g": "rad"}}


def _step(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.step_steer(o.direction * manoeuvres.step_steer_angle(A()), o.speed(80.0),
                                friction=o.friction)


def _reversal(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.reversal_steer(o.direction * manoeuvres.step_steer_angle(A()), o.speed(80.0),
                                    friction=o.friction)


def _eval_step(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    return as_dict(iso7401.step_steer_result(log))


def _extend(base: dict[str, Any], values: dict[str, float], units: dict[str, str]) -> dict[str, Any]:
    """base metrics (with their "units") plus more values and their units."""
    return {**base, **values, "units": {**base["units"], **units}}


def _eval_reversal(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    return _extend(_eval_straight(log, s, o), {"max_abs_sideslip": float(np.max(np.abs(log["sideslip"])))},
                   {"max_abs_sideslip": "rad"})


def _lane_change(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.lane_change(o.speed(60.0), friction=o.friction)


def _eval_lane_change(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    course = iso3888.iso3888_2_course(float(s.metadata["vehicle_width"]), float(s.metadata["entry"]))
    return as_dict(iso3888.cone_check(log, course))


def _circle(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.steady_state_circle(direction=o.direction, friction=o.friction,
                                         duration=o.duration or 120.0)


def _eval_circle(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    return as_dict(iso4138.circle_result(log, o.steering_ratio))


def _straight(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.straight_line(o.speed(80.0), o.duration or 10.0)


def _eval_straight(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    return {"max_abs_yaw_rate": float(np.max(np.abs(log["yaw_rate"]))),
            "max_abs_y": float(np.max(np.abs(log["y"]))),
            "final_vx": float(log["vx"].iloc[-1]),
            "units": {"max_abs_yaw_rate": "rad/s", "max_abs_y": "m", "final_vx": "m/s"}}


BANK_SLOPE = 0.05
"""Cross-slope of the banked-road scenario (5 %, left edge higher)."""
BANK_RAMP = (30.0, 20.0)
"""Where the banked-road scenario's cross-slope ramps in: start and length [m]."""


def _banked(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.straight_line(o.speed(80.0), o.duration or 10.0, hold_lane=True,
                                   bank=manoeuvres.cross_slope_ramp(BANK_SLOPE, *BANK_RAMP))


def _eval_banked(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    """Means on the banked section (from 10 m past the end of the ramp): what the lateral
    accelerometer reads with no turn, and the steering that holds the lane."""
    on = log["x"].to_numpy() > sum(BANK_RAMP) + 10.0
    if not on.any():
        raise ValueError("banked-road: the run ended before the car reached the banked section")
    mean = {k: float(np.mean(log[k].to_numpy()[on]))
            for k in ("ay_sensor", "ay", "yaw_rate", "steering_wheel_angle", "roll")}
    values = {f"mean_{k}_on_bank": v for k, v in mean.items()}
    values["bank_angle"] = float(np.arctan(BANK_SLOPE))
    values["g_sin_bank"] = G * float(np.sin(values["bank_angle"]))
    return _extend(_eval_straight(log, s, o), values,
                   {"mean_ay_sensor_on_bank": "m/s2", "mean_ay_on_bank": "m/s2", "mean_yaw_rate_on_bank": "rad/s",
                    "mean_steering_wheel_angle_on_bank": "rad", "mean_roll_on_bank": "rad", "bank_angle": "rad",
                    "g_sin_bank": "m/s2"})


def _split_mu(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.split_mu_braking(o.speed(80.0))


def _eval_split_mu(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    moving = log["vx"].to_numpy() > 0.5
    stop = int(np.argmin(moving)) if not moving.all() else len(log) - 1
    return _extend(_eval_straight(log, s, o),
                   {"stopping_distance": float(log["x"].iloc[stop]), "max_abs_yaw": float(np.max(np.abs(log["yaw"])))},
                   {"stopping_distance": "m", "max_abs_yaw": "rad"})


FULL_THROTTLE_SETTLE = 0.3
"""Time after the throttle step that the full-throttle figures leave out [s]."""


def _full_throttle(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.full_throttle(o.speed(30.0), o.friction, o.friction, duration=o.duration or 3.0)


def _eval_full_throttle(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    """Mean acceleration and the largest drive slip of the front (driven) wheels from
    FULL_THROTTLE_SETTLE after the throttle step."""
    t, vx = log["time"].to_numpy(), log["vx"].to_numpy()
    t0 = float(s.metadata["throttle_start"]) + FULL_THROTTLE_SETTLE
    after = t >= t0
    slip = max(float(log[f"slip_ratio_{c}"][after].max()) for c in ("fl", "fr"))
    return {"mean_acceleration": float((vx[-1] - np.interp(t0, t, vx)) / (t[-1] - t0)),
            "max_drive_slip": slip, "final_vx": float(vx[-1]),
            "units": {"mean_acceleration": "m/s2", "max_drive_slip": "1", "final_vx": "m/s"}}


def _ride(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.ride(o.road_class, o.speed(80.0), duration=o.duration or 20.0, seed=o.seed)


def _eval_ride(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    return as_dict(ride.ride_summary(log, settle=float(s.metadata["settle_time"])))


def _bump(o: RunOptions, A: AProvider) -> Scenario:
    return manoeuvres.bump(o.speed(80.0), height=o.bump_height)


def _eval_bump(log: pd.DataFrame, s: Scenario, o: RunOptions) -> dict[str, Any]:
    return as_dict(ride.ride_summary(log, settle=1.0))


CATALOG: dict[str, Entry] = {
    "sine-with-dwell": Entry("FMVSS 126 sine with dwell (0.7 Hz, 500 ms dwell) at --amplitude x A",
                             _sine_with_dwell, _eval_sine_with_dwell, needs_A=True),
    "slowly-increasing-steer": Entry("FMVSS 126 slowly increasing steer at 13.5 deg/s (finds A)",
                                     _sis, _eval_sis),
    "step-steer": Entry("ISO 7401 step steer to about 4 m/s2", _step, _eval_step, needs_A=True),
    "reversal-steer": Entry("Reversal steer (step one way, then the other)", _reversal, _eval_reversal,
                            needs_A=True),
    "lane-change": Entry("ISO 3888-2 obstacle-avoidance lane change, path follower", _lane_change,
                         _eval_lane_change),
    "circle": Entry("ISO 4138 steady-state circle, slowly increasing speed", _circle, _eval_circle),
    "straight": Entry("Straight line at constant speed", _straight, _eval_straight),
    "banked-road": Entry("Straight line onto a 5 % cross-slope (left edge higher), path follower holding "
                         "the lane", _banked, _eval_banked),
    "split-mu": Entry("Braking on split friction (1.0 left / 0.3 right)", _split_mu, _eval_split_mu),
    "full-throttle": Entry("Full throttle from --speed (30 km/h) on --friction, steering straight (traction control)",
                           _full_throttle, _eval_full_throttle),
    "ride": Entry("ISO 8608 random road of --road-class at --speed", _ride, _eval_ride),
    "bump": Entry("Symmetric 1-cos bump at --speed", _bump, _eval_bump),
}


def entry(name: str) -> Entry:
    try:
        return CATALOG[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(CATALOG)}") from None
