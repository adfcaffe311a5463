"""What a model-based yaw-rate filter computes from the sensors before it filters: the road-wheel
angle, the vehicle speed and the two axles' kinematic yaw rates from the wheel speeds.

- speed v = mean of the rear (non-driven) wheels' R omega, at least ``V_MIN``;
- rear kinematic yaw rate R (omega_rr R_rr/R - omega_rl R_rl/R) / track_rear;
- front kinematic yaw rate the same over track_front, divided by cos(delta): the front wheels roll in
  the steered direction, so their speed difference is r t cos(delta).

A rolling-radius error of the wheels of an axle adds v (eps_left - eps_right) / track to its
kinematic yaw rate: the filters carry that as a state per axle (``v`` times a constant).

Wheel slip: braking (and driving, on the front axle) slips the wheels of an axle by different
amounts, which ruins its kinematic yaw rate (several deg/s at 5 m/s2 of braking in a turn, tens of
deg/s under anti-lock control). An axle's kinematic yaw rate is marked invalid while the mean
acceleration of its wheels (smoothed over ``SLIP_WINDOW``) exceeds ``SLIP_ACCEL`` in magnitude,
and for ``SLIP_HOLD`` after; while the rear axle is invalid the speed is the fastest wheel's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dataset import Experiment

V_MIN = 1.0
"""Speed floor [m/s] of the single-track model (its slip angles divide by v)."""
WHEEL_COLUMNS = ("wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr")
STEER_COLUMN = "steering_wheel_angle_sensor"
AY_COLUMN = "ay_sensor"
SLIP_ACCEL = 2.0
"""Axle wheel acceleration [m/s2] beyond which its kinematic yaw rate is not used."""
SLIP_WINDOW = 0.05
SLIP_HOLD = 0.3


def _slipping(axle_speed: np.ndarray, sample_time: float) -> np.ndarray:
    """Samples where an axle's mean wheel speed [m/s] accelerates beyond SLIP_ACCEL (causal: the
    slope over the last SLIP_WINDOW), held for SLIP_HOLD."""
    k = max(int(round(SLIP_WINDOW / sample_time)), 1)
    acc = np.zeros_like(axle_speed)
    acc[k:] = (axle_speed[k:] - axle_speed[:-k]) / (k * sample_time)
    bad = np.abs(acc) > SLIP_ACCEL
    hold = int(round(SLIP_HOLD / sample_time))
    idx = np.arange(bad.size)
    last = np.maximum.accumulate(np.where(bad, idx, -hold - 1))
    return idx - last <= hold


@dataclass(frozen=True)
class YawSignals:
    """The per-sample signals of one experiment (each shape (n,))."""

    delta: np.ndarray      # road-wheel angle [rad]
    v: np.ndarray          # speed [m/s]
    ay: np.ndarray         # lateral accelerometer [m/s2] (zeros when the sensor is not used)
    r_front: np.ndarray    # front-axle kinematic yaw rate [rad/s]
    r_rear: np.ndarray     # rear-axle kinematic yaw rate [rad/s]
    front_valid: np.ndarray   # bool: no wheel slip on the front axle
    rear_valid: np.ndarray    # bool: no wheel slip on the rear axle

    def __len__(self) -> int:
        return self.v.size

    @property
    def valid(self) -> np.ndarray:
        """(n, 2): front and rear kinematic yaw rates usable."""
        return np.stack([self.front_valid, self.rear_valid], axis=1)


def yaw_signals(experiment: Experiment, steering_ratio: float, radii: tuple[float, float, float, float],
                track_front: float, track_rear: float, with_ay: bool = True) -> YawSignals:
    """The filter's signals of ``experiment`` with the wheels' rolling ``radii`` (fl, fr, rl, rr)."""
    w = np.stack([experiment.column(c) for c in WHEEL_COLUMNS], axis=1) * np.asarray(radii, float)
    delta = experiment.column(STEER_COLUMN) / steering_ratio
    h = experiment.sample_time
    front_ok = ~_slipping(0.5 * (w[:, 0] + w[:, 1]), h)
    rear_ok = ~_slipping(0.5 * (w[:, 2] + w[:, 3]), h)
    v = np.where(rear_ok, 0.5 * (w[:, 2] + w[:, 3]), np.max(w, axis=1))
    v = np.maximum(v, V_MIN)
    ay = experiment.column(AY_COLUMN) if with_ay else np.zeros_like(v)
    return YawSignals(delta=delta, v=v, ay=ay, r_front=(w[:, 1] - w[:, 0]) / (track_front * np.cos(delta)),
                      r_rear=(w[:, 3] - w[:, 2]) / track_rear, front_valid=front_ok, rear_valid=rear_ok)
