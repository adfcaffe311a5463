"""The manoeuvre library: one function per manoeuvre, each returning a :class:`Scenario`.

All angles are in rad, speeds in m/s, times in s, distances in m. Steps in the control tables are
short linear ramps of ``STEP`` seconds (the Driver interpolates linearly between rows).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import pandas as pd

from ..metrics.iso3888 import iso3888_2_course
from .path_planning import PathPlan, plan_lane_change
from .roads import RandomRoadSpec, bump_road, fade_in_road, random_road
from ..units import DEG, KMH, G
from .spec import Bank, Scenario, banked_road, controls_table, flat_road, path_table

STEP = 0.01
"""Duration of a step in a control table [s]."""
SPEED_80 = 80.0 * KMH
"""The handling tests' speed, 80 km/h [m/s]."""

Channel = float | tuple[Sequence[float], Sequence[float]]
"""A control channel: a constant, or breakpoints (times [s], values) interpolated linearly."""


def _controls(stop_time: float, steering: Channel = 0.0, vx: Channel = 0.0,
              hold: Channel = 1.0, brake: Channel = 0.0) -> pd.DataFrame:
    """The controls table on the union of the channels' breakpoints within [0, stop_time]."""
    channels = [steering, vx, hold, brake]
    knots = [np.asarray(c[0], dtype=float) for c in channels if isinstance(c, tuple)]
    time = np.unique(np.concatenate([[0.0, stop_time], *knots]))
    time = time[(time >= 0.0) & (time <= stop_time)]

    def sample(c: Channel) -> np.ndarray | float:
        return np.interp(time, np.asarray(c[0], float), np.asarray(c[1], float)) if isinstance(c, tuple) else c

    return controls_table(time, *(sample(c) for c in channels))


def _release(at: float) -> Channel:
    """speed_control: 1 (hold the speed) until ``at`` [s], 0 (coast) from ``at + STEP``."""
    return ([at, at + STEP], [1.0, 0.0])


def _road_for(speed: float, stop_time: float, friction_left: float = 1.0, friction_right: float = 1.0) -> pd.DataFrame:
    """A level road long enough for ``stop_time`` [s] at ``speed`` [m/s]."""
    return flat_road(speed * stop_time * 1.2 + 50.0, friction_left, friction_right)


def _scenario(name: str, description: str, speed: float, stop_time: float, controls: pd.DataFrame,
              metadata: dict[str, float | int | str], friction: tuple[float, float] = (1.0, 1.0),
              road: pd.DataFrame | None = None, path: pd.DataFrame | None = None) -> Scenario:
    """A Scenario starting at ``speed`` [m/s]: path following iff ``path`` is given, level road by default."""
    return Scenario(
        name=name, description=description, stop_time=stop_time, initial_speed=speed,
        steering_mode="path" if path is not None else "open_loop", controls=controls,
        road=road if road is not None else _road_for(speed, stop_time, *friction), path=path, metadata=metadata,
    )


def _side(direction: int) -> str:
    if direction not in (1, -1):
        raise ValueError(f"direction: must be +1 (left first) or -1 (right first), got {direction!r}")
    return "left" if direction > 0 else "right"


# ---- FMVSS 126 ------------------------------------------------------------------------------------

def slowly_increasing_steer(speed: float = SPEED_80, rate: float = 13.5 * DEG, direction: int = 1,
                            max_angle: float = 120.0 * DEG, lead: float = 1.0,
                            friction: float = 1.0) -> Scenario:
    """FMVSS 126 slowly increasing steer: hold ``speed`` [m/s], steer at ``rate`` [rad/s] from ``lead`` [s].

    The ramp stops at ``max_angle`` [rad] (FMVSS 126 stops near 0.5 g); A follows from
    :func:`vsensor.cosim.metrics.fmvss126.characteristic_amplitude`.
    """
    side = _side(direction)
    ramp_end = lead + max_angle / rate
    stop_time = ramp_end + 0.5
    return _scenario(
        f"slowly_increasing_steer_{side}",
        f"FMVSS 126 slowly increasing steer to the {side} at {rate / DEG:.1f} deg/s, "
        f"{speed / KMH:.0f} km/h held",
        speed, stop_time,
        _controls(stop_time, steering=([lead, ramp_end], [0.0, direction * max_angle]), vx=speed),
        {"manoeuvre": "slowly_increasing_steer", "direction": direction, "rate": rate,
                  "steer_start": lead, "speed": speed},
        friction=(friction, friction),
    )


def sine_with_dwell(A: float, amplitude_factor: float, direction: int = 1, speed: float = SPEED_80,
                    frequency: float = 0.7, dwell: float = 0.5, lead: float = 1.0, after: float = 3.0,
                    friction: float = 1.0, sample: float = 0.005) -> Scenario:
    """FMVSS 126 sine with dwell of amplitude ``amplitude_factor * A`` [rad], first to ``direction``.

    A ``frequency`` [Hz] sine starting at ``lead`` [s], held for ``dwell`` [s] at its second peak, then
    completed; the throttle is released (coasting) at the start of steer; the run ends ``after`` [s]
    past the completion of steer. The steering table is sampled every ``sample`` [s].
    """
    side = _side(direction)
    amplitude = amplitude_factor * A
    period = 1.0 / frequency
    w = 2.0 * np.pi * frequency
    tau1 = np.linspace(0.0, 0.75 * period, int(np.ceil(0.75 * period / sample)) + 1)
    tau2 = np.linspace(0.75 * period, period, int(np.ceil(0.25 * period / sample)) + 1)
    t = np.concatenate((lead + tau1, lead + dwell + tau2))
    delta = direction * amplitude * np.sin(w * np.concatenate((tau1, tau2)))
    delta[np.isclose(t, lead + period + dwell)] = 0.0
    completion = lead + period + dwell
    stop_time = completion + after
    return _scenario(
        f"sine_with_dwell_{side}_{amplitude / DEG:.1f}deg",
        f"FMVSS 126 sine with dwell, {amplitude / DEG:.1f} deg ({amplitude_factor:g} A) to the "
        f"{side} first, {speed / KMH:.0f} km/h coasting",
        speed, stop_time,
        _controls(stop_time, steering=(t, delta), vx=speed, hold=_release(lead)),
        {"manoeuvre": "sine_with_dwell", "A": A, "amplitude": amplitude,
         "amplitude_factor": amplitude_factor, "direction": direction, "steer_start": lead,
         "steer_end": completion, "frequency": frequency, "dwell": dwell, "speed": speed},
        friction=(friction, friction),
    )


def sine_with_dwell_amplitudes(A: float) -> np.ndarray:
    """FMVSS 126 series amplitudes [rad]: 1.5 A, then + 0.5 A up to max(6.5 A, 270 deg), capped at 300 deg."""
    if not A > 0:
        raise ValueError(f"A: must be > 0 rad, got {A!r}")
    final = min(max(6.5 * A, 270.0 * DEG), 300.0 * DEG)
    steps = 0.5 * A * np.arange(3, int(np.ceil(final / (0.5 * A))) + 1)
    return np.append(steps[steps < final * (1.0 - 1e-9)], final)


def sine_with_dwell_series(A: float, direction: int = 1, speed: float = SPEED_80, **options: float) -> list[Scenario]:
    """The FMVSS 126 series of sine-with-dwell runs for ``A`` [rad], one per amplitude, to ``direction``."""
    return [sine_with_dwell(A, amplitude / A, direction, speed, **options)
            for amplitude in sine_with_dwell_amplitudes(A)]


# ---- ISO 7401 -------------------------------------------------------------------------------------

def step_steer_angle(A: float, target_ay: float = 4.0) -> float:
    """First guess of the step-steer angle [rad] for ``target_ay`` [m/s^2], scaling A [rad] (0.3 g) linearly."""
    return A * target_ay / (0.3 * G)


def _check_ramp(ramp_time: float) -> None:
    if not 0 < 0.8 * ramp_time <= 0.15:
        raise ValueError(f"ramp_time: the 10-90 % rise 0.8 x {ramp_time!r} s must be in (0, 0.15] s (ISO 7401)")


def step_steer(angle: float, speed: float = SPEED_80, ramp_time: float = 0.15, lead: float = 1.0,
               hold: float = 4.0, target_ay: float = 4.0, friction: float = 1.0) -> Scenario:
    """ISO 7401 step steer to ``angle`` [rad] (chosen for ``target_ay`` [m/s^2] steady state).

    A linear ramp of ``ramp_time`` [s] from ``lead`` [s] (10-90 % in 0.8 ramp_time <= 0.15 s), held for
    ``hold`` [s]; the speed controller holds ``speed`` [m/s]. A positive angle steers left.
    """
    _check_ramp(ramp_time)
    stop_time = lead + ramp_time + hold
    return _scenario(
        f"step_steer_{angle / DEG:.1f}deg",
        f"ISO 7401 step steer to {angle / DEG:.1f} deg at {speed / KMH:.0f} km/h "
        f"(aimed at {target_ay:g} m/s2)",
        speed, stop_time,
        _controls(stop_time, steering=([lead, lead + ramp_time], [0.0, angle]), vx=speed),
        {"manoeuvre": "step_steer", "angle": angle, "steer_start": lead, "ramp_time": ramp_time,
         "target_ay": target_ay, "speed": speed},
        friction=(friction, friction),
    )


def reversal_steer(angle: float, speed: float = SPEED_80, ramp_time: float = 0.15, lead: float = 1.0,
                   hold: float = 2.0, friction: float = 1.0) -> Scenario:
    """Reversal steer: 0 -> ``angle`` -> -``angle`` -> 0 [rad], each hold ``hold`` [s], at one steering rate.

    The first ramp takes ``ramp_time`` [s], the reversal twice that, the return once; speed held.
    """
    _check_ramp(ramp_time)
    t = lead + np.cumsum([0.0, ramp_time, hold, 2 * ramp_time, hold, ramp_time])
    delta = angle * np.array([0.0, 1.0, 1.0, -1.0, -1.0, 0.0])
    stop_time = float(t[-1] + hold)
    return _scenario(
        f"reversal_steer_{angle / DEG:.1f}deg",
        f"Reversal steer +/-{angle / DEG:.1f} deg at {speed / KMH:.0f} km/h",
        speed, stop_time,
        _controls(stop_time, steering=(t, delta), vx=speed),
        {"manoeuvre": "reversal_steer", "angle": angle, "steer_start": lead, "ramp_time": ramp_time,
         "speed": speed},
        friction=(friction, friction),
    )


# ---- path following -------------------------------------------------------------------------------

def lane_change(speed: float = SPEED_80, vehicle_width: float = 1.75, entry: float = 30.0,
                run_out: float = 40.0, dx: float = 0.25, friction: float = 1.0,
                plan: PathPlan | None = None) -> Scenario:
    """ISO 3888-2 obstacle-avoidance lane change, path following, throttle released at the entry.

    The path runs straight on y = 0 from x = 0, then along :func:`plan_lane_change` for the course of
    ``vehicle_width`` [m] starting at x = ``entry`` [m] (the car's whole outline ``plan.margin`` inside
    the lanes, least peak curvature), then straight to ``run_out`` [m] past the exit, every ``dx`` [m].
    """
    plan = plan if plan is not None else PathPlan(speed=speed)
    course = iso3888_2_course(vehicle_width, entry)
    px, py = plan_lane_change(course, plan=plan)
    before = np.arange(0.0, px[0] - dx / 2, dx)
    after = np.arange(px[-1] + dx, course.end + run_out + dx / 2, dx)
    x = np.concatenate([before, px, after])
    y = np.concatenate([np.zeros(before.size), py, np.full(after.size, py[-1])])
    release = entry / speed
    stop_time = (course.end + run_out) / speed + 1.0
    return _scenario(
        f"lane_change_iso3888_2_{speed / KMH:.0f}kmh",
        f"ISO 3888-2 obstacle avoidance lane change at {speed / KMH:.0f} km/h for a "
        f"{vehicle_width:g} m wide car",
        speed, stop_time,
        _controls(stop_time, vx=speed, hold=_release(release)),
        {"manoeuvre": "lane_change_iso3888_2", "vehicle_width": vehicle_width, "entry": entry,
         "speed": speed, "path_margin": plan.margin},
        friction=(friction, friction),
        path=path_table(x, y),
    )


def steady_state_circle(radius: float = 100.0, speed_start: float = 20.0 * KMH, speed_end: float = 100.0 * KMH,
                        duration: float = 120.0, direction: int = 1, lead: float = 2.0, dx: float = 0.5,
                        friction: float = 1.0) -> Scenario:
    """ISO 4138 constant-radius circle: follow a circle of ``radius`` [m] to ``direction``, speed rising slowly.

    vx_target goes linearly from ``speed_start`` to ``speed_end`` [m/s] over ``duration`` [s] after
    ``lead`` [s]. The path starts at the origin heading +x and laps the circle as often as needed
    (a path follower must track progress along the path, laps overlap in x, y).
    """
    side = _side(direction)
    stop_time = lead + duration + 1.0
    length = speed_start * lead + 0.5 * (speed_start + speed_end) * duration + speed_end + 50.0
    s = np.arange(0.0, length + dx, dx)
    x = radius * np.sin(s / radius)
    y = direction * radius * (1.0 - np.cos(s / radius))
    return _scenario(
        f"steady_state_circle_{side}_R{radius:g}",
        f"ISO 4138 steady-state circle of {radius:g} m to the {side}, "
        f"{speed_start / KMH:.0f} to {speed_end / KMH:.0f} km/h in {duration:g} s",
        speed_start, stop_time,
        _controls(stop_time, vx=([lead, lead + duration], [speed_start, speed_end])),
        {"manoeuvre": "steady_state_circle", "radius": radius, "direction": direction,
         "ramp_start": lead, "ramp_end": lead + duration},
        road=flat_road(length + 50.0, friction, friction),
        path=path_table(x, y),
    )


# ---- road bank ------------------------------------------------------------------------------------

def on_bank(scenario: Scenario, bank: Bank) -> Scenario:
    """``scenario`` on a cross-slope: its road with the ``bank`` profile (a constant angle [rad], or
    breakpoints (distances [m], angles [rad]); positive when the road's left edge is higher)."""
    if bank == 0.0:
        return scenario
    angles = np.asarray(bank[1] if isinstance(bank, tuple) else [bank], dtype=float)
    peak = float(angles[np.argmax(np.abs(angles))])
    return dataclasses.replace(
        scenario, name=f"{scenario.name}_bank{100 * np.tan(peak):+.1f}pct", road=banked_road(scenario.road, bank),
        description=f"{scenario.description}, on a cross-slope up to {100 * np.tan(peak):+.1f} %",
        metadata={**scenario.metadata, "bank_angle": peak},
    )


def cross_slope_ramp(slope: float, start: float = 30.0, length: float = 20.0) -> Bank:
    """A bank profile: level, then ramped over ``length`` [m] from ``start`` [m] to a cross-slope of
    ``slope`` (0.05 = 5 %, the left edge higher when positive), held."""
    return ([start, start + length], [0.0, float(np.arctan(slope))])


# ---- straight ahead -------------------------------------------------------------------------------

def straight_line(speed: float = SPEED_80, duration: float = 10.0, road: pd.DataFrame | None = None,
                  name: str = "straight_line", bank: Bank = 0.0, hold_lane: bool = False) -> Scenario:
    """Straight ahead at ``speed`` [m/s] for ``duration`` [s] on ``road`` (level by default) with the
    ``bank`` profile (see :func:`on_bank`): zero steering, or with ``hold_lane`` the path follower on
    the line y = 0 (on a bank it steers up the slope)."""
    path = None
    if hold_lane:
        x = np.arange(0.0, speed * duration * 1.2 + 60.0, 5.0)
        path = path_table(x, np.zeros_like(x))
    return on_bank(_scenario(
        name,
        f"Straight line at {speed / KMH:.0f} km/h for {duration:g} s" + (", holding the lane" if hold_lane else ""),
        speed, duration,
        _controls(duration, vx=speed),
        {"manoeuvre": "straight_line", "speed": speed},
        road=road, path=path,
    ), bank)


def split_mu_braking(speed: float = SPEED_80, friction_left: float = 1.0, friction_right: float = 0.3,
                     brake_demand: float = 4000.0, brake_start: float = 1.0, brake_ramp: float = 0.2,
                     stop_time: float = 8.0) -> Scenario:
    """Braking from ``speed`` [m/s] with ``friction_left`` / ``friction_right`` [-], steering held straight.

    At ``brake_start`` [s] the throttle is released and the total brake torque rises to
    ``brake_demand`` [N.m] in ``brake_ramp`` [s].
    """
    return _scenario(
        f"split_mu_braking_{friction_left:g}_{friction_right:g}",
        f"Split-mu braking from {speed / KMH:.0f} km/h, friction {friction_left:g} left, "
        f"{friction_right:g} right, {brake_demand:g} N.m",
        speed, stop_time,
        _controls(stop_time, vx=speed, hold=_release(brake_start),
                  brake=([brake_start, brake_start + brake_ramp], [0.0, brake_demand])),
        {"manoeuvre": "split_mu_braking", "brake_start": brake_start, "speed": speed,
         "friction_left": friction_left, "friction_right": friction_right},
        friction=(friction_left, friction_right),
    )


def braking_in_turn(angle: float, speed: float = 100.0 * KMH, lead: float = 1.0, ramp_time: float = 0.3,
                    brake_start: float = 4.0, brake_demand: float = 2500.0, brake_ramp: float = 0.2,
                    after: float = 3.0, friction: float = 1.0) -> Scenario:
    """Braking in a turn: steer to ``angle`` [rad] in ``ramp_time`` [s] from ``lead`` [s] at ``speed``
    [m/s] (speed held), then at ``brake_start`` [s] release the throttle and raise the total brake
    torque to ``brake_demand`` [N.m] in ``brake_ramp`` [s], steering held, for ``after`` [s]."""
    stop_time = brake_start + after
    return _scenario(
        f"braking_in_turn_{angle / DEG:.1f}deg_{brake_demand:g}Nm",
        f"Braking in a turn: {angle / DEG:.1f} deg at {speed / KMH:.0f} km/h, then {brake_demand:g} N.m",
        speed, stop_time,
        _controls(stop_time, steering=([lead, lead + ramp_time], [0.0, angle]), vx=speed,
                  hold=_release(brake_start), brake=([brake_start, brake_start + brake_ramp], [0.0, brake_demand])),
        {"manoeuvre": "braking_in_turn", "angle": angle, "brake_start": brake_start, "speed": speed},
        friction=(friction, friction),
    )


def full_throttle(speed: float = 30.0 * KMH, friction_left: float = 0.3, friction_right: float = 0.3,
                  throttle_start: float = 0.5, duration: float = 3.0, target: float = 250.0 * KMH) -> Scenario:
    """Full throttle, steering straight: hold ``speed`` [m/s] until ``throttle_start`` [s], then a step
    of the speed target to ``target`` [m/s] (the speed controller saturates at the Driver's
    ``drive_torque_max``) held for ``duration`` [s], on ``friction_left`` / ``friction_right`` [-]
    (traction control: wheel spin under power)."""
    stop_time = throttle_start + duration
    return _scenario(
        f"full_throttle_{friction_left:g}_{friction_right:g}",
        f"Full throttle from {speed / KMH:.0f} km/h, friction {friction_left:g} left, {friction_right:g} right",
        speed, stop_time,
        _controls(stop_time, vx=([throttle_start, throttle_start + STEP], [speed, target])),
        {"manoeuvre": "full_throttle", "throttle_start": throttle_start, "speed": speed,
         "friction_left": friction_left, "friction_right": friction_right},
        friction=(friction_left, friction_right),
    )


# ---- ride -----------------------------------------------------------------------------------------

def ride(road_class: str, speed: float, duration: float = 20.0, seed: int = 0, fade_in: float = 10.0,
         track: float = 1.5, coherence_decay: float = 2.0, bank: Bank = 0.0) -> Scenario:
    """Straight ahead at ``speed`` [m/s] for ``duration`` [s] on an ISO 8608 road of ``road_class``.

    The road (see :mod:`vsensor.cosim.scenarios.roads`) is faded in over the first ``fade_in`` [m] so the car
    starts on level ground; left/right tracks ``track`` [m] apart, partly coherent; ``bank`` is the
    road's cross-slope profile (see :func:`on_bank`).
    """
    length = speed * duration + 50.0
    profile = random_road(RandomRoadSpec(road_class, length, seed=seed, track=track, coherence_decay=coherence_decay))
    profile = fade_in_road(profile, fade_in)
    return on_bank(_scenario(
        f"ride_{road_class.upper()}_{speed / KMH:.0f}kmh_seed{seed}",
        f"Straight ahead on an ISO 8608 class {road_class.upper()} road at {speed / KMH:.0f} km/h",
        speed, duration,
        _controls(duration, vx=speed),
        {"manoeuvre": "ride", "road_class": road_class.upper(), "seed": seed, "speed": speed,
         "settle_time": fade_in / speed + 1.0},
        road=profile.to_table(),
    ), bank)


def bump(speed: float, height: float = 0.04, length: float = 0.8, distance: float = 20.0,
         after: float = 3.0) -> Scenario:
    """A symmetric 1-cos bump of ``height`` and ``length`` [m] on both tracks, ``distance`` [m] ahead.

    Straight ahead at ``speed`` [m/s]; the run ends ``after`` [s] once the front wheels left the bump.
    """
    stop_time = (distance + length) / speed + after
    total = speed * stop_time + 50.0
    return _scenario(
        f"bump_{speed / KMH:.0f}kmh_{height * 1000:.0f}mm",
        f"Symmetric 1-cos bump {height * 1000:.0f} mm x {length:g} m at {speed / KMH:.0f} km/h",
        speed, stop_time,
        _controls(stop_time, vx=speed),
        {"manoeuvre": "bump", "height": height, "length": length, "bump_start": distance,
         "bump_time": distance / speed, "speed": speed},
        road=bump_road(distance, length, height, total).to_table(),
    )


def bump_series(speeds: Sequence[float] = tuple(v * KMH for v in range(40, 161, 20)),
                **options: float) -> list[Scenario]:
    """Symmetric bumps at each of ``speeds`` [m/s] (default 40 to 160 km/h every 20)."""
    return [bump(speed, **options) for speed in speeds]
