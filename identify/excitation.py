"""Identification manoeuvres that the handling test catalogue does not have: band-limited random and
multisine steering, braking and accelerating in a turn, one-sided bumps and potholes, rough roads in
a turn. Each returns a :class:`vsensor.cosim.scenarios.spec.Scenario` (angles in rad, speeds in m/s)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import signal

from vsensor.cosim.scenarios.roads import RandomRoadSpec, RoadProfile, bump_road, fade_in_road, random_road
from vsensor.cosim.scenarios.spec import Scenario, controls_table, flat_road
from vsensor.cosim.units import KMH

CONTROL_SAMPLE = 0.01
"""Row spacing of the generated steering tables [s]."""


def steer_for_ay(ay: float, speed: float, wheelbase: float = 2.6, understeer: float = 2.49e-3,
                 steering_ratio: float = 15.0) -> float:
    """Steady-state steering-wheel angle [rad] for lateral acceleration ``ay`` [m/s²] at ``speed`` [m/s]
    (single track: delta = (L / v² + K) ay at the road wheels)."""
    return steering_ratio * (wheelbase / speed**2 + understeer) * ay


def _scenario(name: str, description: str, speed: float, time: np.ndarray, steer: np.ndarray,
              vx: np.ndarray | float, hold: np.ndarray | float = 1.0, brake: np.ndarray | float = 0.0,
              road: pd.DataFrame | None = None, metadata: dict | None = None) -> Scenario:
    stop = float(time[-1])
    length = max(speed, 5.0) * stop * 1.3 + 80.0
    return Scenario(name=name, description=description, stop_time=stop, initial_speed=speed,
                    steering_mode="open_loop", controls=controls_table(time, steer, vx, hold, brake),
                    road=road if road is not None else flat_road(length), path=None,
                    metadata={"speed": speed, **(metadata or {})})


def _fade(t: np.ndarray, lead: float, ramp: float = 1.0) -> np.ndarray:
    return np.clip((t - lead) / ramp, 0.0, 1.0)


def random_steer(speed: float, ay_rms: float, duration: float, seed: int, bandwidth: float = 1.5,
                 friction: float = 1.0, lead: float = 1.0, **vehicle: float) -> Scenario:
    """Band-limited (Butterworth, ``bandwidth`` Hz) Gaussian steering, scaled to ``ay_rms`` [m/s²] in the
    linear range; the speed is held."""
    t = np.arange(0.0, duration + CONTROL_SAMPLE / 2, CONTROL_SAMPLE)
    rng = np.random.default_rng(seed)
    sos = signal.butter(4, bandwidth, fs=1.0 / CONTROL_SAMPLE, output="sos")
    x = signal.sosfiltfilt(sos, rng.standard_normal(t.size))
    x *= _fade(t, lead) / max(np.std(x), 1e-12)
    steer = steer_for_ay(ay_rms, speed, **vehicle) * x
    road = flat_road(speed * duration * 1.3 + 80.0, friction, friction)
    return _scenario(f"random_steer_{speed / KMH:.0f}kmh_mu{friction:g}_s{seed}",
                     f"Random steering ({bandwidth:g} Hz band, {ay_rms:g} m/s2 RMS target) at "
                     f"{speed / KMH:.0f} km/h, mu {friction:g}", speed, t, steer, speed, road=road,
                     metadata={"manoeuvre": "random_steer", "friction": friction, "seed": seed})


def multisine_steer(speed: float, ay_peak: float, duration: float, seed: int, f_low: float = 0.1,
                    f_high: float = 3.0, lines: int = 24, friction: float = 1.0, lead: float = 1.0,
                    **vehicle: float) -> Scenario:
    """A random-phase multisine of ``lines`` log-spaced frequencies in [f_low, f_high] Hz, amplitudes
    falling as 1/f so that ay stays in range, peak scaled to ``ay_peak`` [m/s²]."""
    t = np.arange(0.0, duration + CONTROL_SAMPLE / 2, CONTROL_SAMPLE)
    rng = np.random.default_rng(seed)
    f = np.geomspace(f_low, f_high, lines)
    phase = rng.uniform(0, 2 * np.pi, lines)
    x = (np.sin(2 * np.pi * np.outer(t, f) + phase) / np.sqrt(f / f_low)).sum(axis=1)
    x *= _fade(t, lead) / np.max(np.abs(x))
    steer = steer_for_ay(ay_peak, speed, **vehicle) * x
    road = flat_road(speed * duration * 1.3 + 80.0, friction, friction)
    return _scenario(f"multisine_{speed / KMH:.0f}kmh_mu{friction:g}_s{seed}",
                     f"Multisine steering {f_low:g}-{f_high:g} Hz at {speed / KMH:.0f} km/h, mu {friction:g}",
                     speed, t, steer, speed, road=road,
                     metadata={"manoeuvre": "multisine", "friction": friction, "seed": seed})


def turn_with_longitudinal(speed: float, ay: float, action: str, level: float, duration: float = 8.0,
                           friction: float = 1.0, split_friction: tuple[float, float] | None = None,
                           **vehicle: float) -> Scenario:
    """Steer into a steady turn of ``ay`` [m/s²], then from 3 s either brake with total torque
    ``level`` [N.m] (``action='brake'``) or accelerate towards ``speed + level`` [m/s] (``'accelerate'``)."""
    t = np.arange(0.0, duration + CONTROL_SAMPLE / 2, CONTROL_SAMPLE)
    steer = steer_for_ay(ay, speed, **vehicle) * _fade(t, 0.5, 1.0)
    if action == "brake":
        hold = np.where(t < 3.0, 1.0, 0.0)
        brake = level * _fade(t, 3.0, 0.3)
        vx = np.full_like(t, speed)
    elif action == "accelerate":
        hold, brake = 1.0, 0.0
        vx = speed + level * _fade(t, 3.0, 0.5)
    else:
        raise ValueError(f"action {action!r}: must be 'brake' or 'accelerate'")
    left, right = split_friction if split_friction is not None else (friction, friction)
    road = flat_road(speed * duration * 1.5 + 80.0, left, right)
    tag = f"mu{left:g}-{right:g}" if split_friction is not None else f"mu{friction:g}"
    return _scenario(f"{action}_in_turn_{speed / KMH:.0f}kmh_{ay:g}ay_{level:g}_{tag}",
                     f"{action.capitalize()} ({level:g}) in a {ay:g} m/s2 turn at {speed / KMH:.0f} km/h, {tag}",
                     speed, t, steer, vx, hold, brake, road=road,
                     metadata={"manoeuvre": f"{action}_in_turn", "ay": ay, "level": level,
                               "friction_left": left, "friction_right": right})


def one_sided_bump(speed: float, height: float, side: str = "left", length: float = 0.6,
                   distance: float = 20.0, after: float = 3.0) -> Scenario:
    """A 1-cos bump (``height`` > 0) or pothole (< 0) [m] under one track only."""
    stop = (distance + length) / speed + after
    total = speed * stop + 80.0
    both = bump_road(distance, length, height, total)
    zero = np.zeros_like(both.left)
    profile = RoadProfile(both.distance, both.left if side == "left" else zero,
                          both.right if side == "right" else zero)
    t = np.array([0.0, stop])
    kind = "bump" if height > 0 else "pothole"
    return _scenario(f"{kind}_{side}_{speed / KMH:.0f}kmh_{abs(height) * 1000:.0f}mm",
                     f"One-sided {kind} {abs(height) * 1000:.0f} mm under the {side} track at {speed / KMH:.0f} km/h",
                     speed, t, np.zeros(2), speed, road=profile.to_table(),
                     metadata={"manoeuvre": f"one_sided_{kind}", "height": height, "side": side})


def rough_turn(road_class: str, speed: float, ay: float, duration: float, seed: int,
               **vehicle: float) -> Scenario:
    """A steady turn of ``ay`` [m/s²] on an ISO 8608 road of ``road_class``."""
    t = np.arange(0.0, duration + CONTROL_SAMPLE / 2, CONTROL_SAMPLE)
    steer = steer_for_ay(ay, speed, **vehicle) * _fade(t, 0.5, 1.5)
    length = speed * duration * 1.2 + 80.0
    profile = fade_in_road(random_road(RandomRoadSpec(road_class, length, seed=seed)), 10.0)
    return _scenario(f"rough_turn_{road_class}_{speed / KMH:.0f}kmh_{ay:g}ay_s{seed}",
                     f"Steady {ay:g} m/s2 turn on an ISO 8608 class {road_class} road at {speed / KMH:.0f} km/h",
                     speed, t, steer, speed, road=profile.to_table(),
                     metadata={"manoeuvre": "rough_turn", "road_class": road_class, "ay": ay, "seed": seed})


def rig_sweep(mode: str, f_start: float = 0.5, f_end: float = 20.0, duration: float = 30.0,
              velocity: float = 0.05, lead: float = 1.0, rear_delay: float = 0.0) -> Scenario:
    """A 4-post-rig sine sweep at standstill: the actuators follow a logarithmic sweep from ``f_start``
    to ``f_end`` [Hz] of constant velocity amplitude ``velocity`` [m/s] (so the displacement falls as
    1/f), ``mode`` ``heave`` (all four in phase) or ``roll`` (left against right); the rear actuators
    play it ``rear_delay`` [s] later (pitch content). The Driver reads the road table by time."""
    if mode not in ("heave", "roll"):
        raise ValueError(f"rig mode {mode!r}: must be 'heave' or 'roll'")
    t = np.arange(0.0, duration + lead + 1.0, 0.002)
    tau = np.clip(t - lead, 0.0, duration)
    k = np.log(f_end / f_start) / duration
    f = f_start * np.exp(k * tau)
    phase = 2 * np.pi * f_start * (np.exp(k * tau) - 1.0) / k
    env = np.clip(tau / 0.5, 0, 1) * np.clip((duration - tau) / 0.5, 0, 1)
    z = env * velocity / (2 * np.pi * f) * np.sin(phase)
    left, right = z, (z if mode == "heave" else -z)
    road = RoadProfile(t, left, right).to_table()
    stop = float(t[-1]) - 0.5
    ctl = np.array([0.0, stop])
    return Scenario(name=f"rig_{mode}_{f_start:g}-{f_end:g}Hz", description=(
        f"4-post rig {mode} sine sweep {f_start:g}-{f_end:g} Hz at {velocity:g} m/s velocity amplitude, standstill"),
        stop_time=stop, initial_speed=0.0, steering_mode="open_loop",
        controls=controls_table(ctl, 0.0, 0.0, 1.0, 0.0), road=road, path=None,
        metadata={"manoeuvre": "rig_sweep", "mode": mode, "speed": 0.0, "road_by_time": 1,
                  "rig_rear_delay": rear_delay})
