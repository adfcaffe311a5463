"""The linear single-track (bicycle) model and the identification of its cornering stiffnesses and
accelerometer gain from sensor data by least squares.

States x = [vy, r] (lateral velocity at the CoG [m/s], yaw rate [rad/s]), input the road-wheel
angle delta, at speed v:

    m (vy' + v r) = Fyf + Fyr,   Iz r' = a Fyf - b Fyr,
    Fyf = Cf (delta - (vy + a r) / v),   Fyr = -Cr (vy - b r) / v.

The lateral accelerometer reads k (Fyf + Fyr) / m: k > 1 is the tilt of its axis as the body rolls
(g sin(roll), the roll growing with the lateral acceleration).

Identification (:func:`identify`): the nominal masses and geometry are data-sheet values; Cf, Cr
and k, with the constant offsets of the yaw-rate sensor and of the accelerometer, minimise the
simulation (output) error of r against the development yaw-rate sensor and of the accelerometer
reading, over every training experiment at once (scipy's least squares, robust loss, samples of
large lateral acceleration left out: the linear tyre holds only there).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from scipy import optimize

from .measure import YawSignals

AY_LINEAR = 3.0
"""Samples with |ay| above this [m/s2] are left out of the fit (the tyres leave their linear range)."""
V_FIT_MIN = 5.0
"""Samples slower than this [m/s] are left out of the fit."""


@dataclass(frozen=True)
class SingleTrack:
    """Parameters of the single-track model (SI units)."""

    mass: float
    yaw_inertia: float
    a: float                    # CoG to front axle
    b: float                    # CoG to rear axle
    cf: float                   # front axle cornering stiffness [N/rad]
    cr: float                   # rear axle cornering stiffness [N/rad]
    ay_gain: float = 1.0        # accelerometer reading per m/s2 of lateral acceleration
    steering_ratio: float = 15.0

    def __post_init__(self) -> None:
        for k, v in asdict(self).items():
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"SingleTrack.{k} = {v!r} must be a positive number")

    @property
    def wheelbase(self) -> float:
        return self.a + self.b

    @property
    def understeer_gradient(self) -> float:
        """K [rad per m/s2]: delta = L r / v + K ay in a steady turn."""
        return self.mass / self.wheelbase * (self.b / self.cf - self.a / self.cr)

    def matrices(self, v: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """A (..., 2, 2), B (..., 2), C_ay (..., 2), D_ay (...) at speeds ``v`` (any shape):
        x' = A x + B delta, (Fyf + Fyr) / m = C_ay x + D_ay delta."""
        v = np.asarray(v, float)
        m, iz, a, b, cf, cr = self.mass, self.yaw_inertia, self.a, self.b, self.cf, self.cr
        A = np.empty(v.shape + (2, 2))
        A[..., 0, 0] = -(cf + cr) / (m * v)
        A[..., 0, 1] = -v - (a * cf - b * cr) / (m * v)
        A[..., 1, 0] = -(a * cf - b * cr) / (iz * v)
        A[..., 1, 1] = -(a * a * cf + b * b * cr) / (iz * v)
        B = np.empty(v.shape + (2,))
        B[..., 0] = cf / m
        B[..., 1] = a * cf / iz
        C = np.empty(v.shape + (2,))
        C[..., 0] = -(cf + cr) / (m * v)
        C[..., 1] = -(a * cf - b * cr) / (m * v)
        return A, B, C, np.full(v.shape, cf / m)

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SingleTrack:
        names = set(cls.__dataclass_fields__)
        bad = sorted(set(d) - names)
        if bad:
            raise ValueError(f"single-track model: unknown field(s) {', '.join(bad)}")
        return cls(**{k: float(v) for k, v in d.items()})


def simulate(model: SingleTrack, delta: np.ndarray, v: np.ndarray, sample_time: float) -> np.ndarray:
    """The model's response over a batch of runs: ``delta`` and ``v`` shape (runs, n); returns
    (runs, n, 3) with vy, r and the lateral acceleration (Fyf + Fyr) / m, from rest.

    Each step is the trapezoidal (Tustin) discretisation at that sample's speed."""
    A, B, C, D = model.matrices(v)
    h = sample_time
    eye = np.eye(2)
    M = eye - 0.5 * h * A
    Ad = np.linalg.solve(M, eye + 0.5 * h * A)
    Bd = np.linalg.solve(M, (h * B)[..., None])[..., 0]
    runs, n = delta.shape
    x = np.zeros((runs, 2))
    out = np.empty((runs, n, 3))
    for k in range(n):
        out[:, k, :2] = x
        x = np.einsum("rij,rj->ri", Ad[:, k], x) + Bd[:, k] * delta[:, k, None]
    out[..., 2] = np.einsum("rni,rni->rn", C, out[..., :2]) + D * delta
    return out


def _stack(signals: Sequence[YawSignals], yaw_sensor: Sequence[np.ndarray]) -> dict[str, np.ndarray]:
    n = max(len(s) for s in signals)
    def pad(arrs: Sequence[np.ndarray], fill: float) -> np.ndarray:
        out = np.full((len(arrs), n), fill)
        for i, a in enumerate(arrs):
            out[i, :a.size] = a
        return out
    valid = pad([np.ones(len(s)) for s in signals], 0.0) > 0
    return {"delta": pad([s.delta for s in signals], 0.0), "v": pad([s.v for s in signals], 10.0),
            "ay": pad([s.ay for s in signals], 0.0), "r": pad(list(yaw_sensor), 0.0), "valid": valid}


def identify(nominal: SingleTrack, signals: Sequence[YawSignals], yaw_sensor: Sequence[np.ndarray],
             sample_time: float, fit_ay_gain: bool = True) -> tuple[SingleTrack, dict[str, float]]:
    """Cf, Cr (and the accelerometer gain) of ``nominal`` fitted to the training runs: their signals
    and the development yaw-rate sensor ``yaw_sensor`` of each. Returns the model and a report
    (cost, offsets, RMS residuals)."""
    if not signals:
        raise ValueError("single-track identification: no training experiment")
    d = _stack(signals, yaw_sensor)
    use = d["valid"] & (np.abs(d["ay"]) < AY_LINEAR) & (d["v"] > V_FIT_MIN)
    if use.sum() < 100:
        raise ValueError(f"single-track identification: only {int(use.sum())} usable samples "
                         f"(|ay| < {AY_LINEAR} m/s2, v > {V_FIT_MIN} m/s)")
    s_r = max(float(np.std(d["r"][use])), 1e-3)
    s_ay = max(float(np.std(d["ay"][use])), 1e-2)
    scale = np.array([nominal.cf, nominal.cr, 1.0, s_r, s_ay])

    def model_of(theta: np.ndarray) -> SingleTrack:
        t = theta * scale
        return replace(nominal, cf=t[0], cr=t[1], ay_gain=t[2] if fit_ay_gain else nominal.ay_gain)

    def residuals(theta: np.ndarray) -> np.ndarray:
        t = theta * scale
        y = simulate(model_of(theta), d["delta"], d["v"], sample_time)
        er = (y[..., 1] + t[3] - d["r"])[use] / s_r
        k = t[2] if fit_ay_gain else nominal.ay_gain
        ea = (k * y[..., 2] + t[4] - d["ay"])[use] / s_ay
        return np.concatenate([er, ea])

    x0 = np.array([1.0, 1.0, nominal.ay_gain, 0.0, 0.0])
    lb = np.array([0.2, 0.2, 0.8, -10, -10])
    ub = np.array([5.0, 5.0, 1.5, 10, 10])
    sol = optimize.least_squares(residuals, x0, bounds=(lb, ub), loss="soft_l1", f_scale=0.5,
                                 x_scale=np.ones(5), diff_step=1e-4, max_nfev=60)
    t = sol.x * scale
    res = residuals(sol.x)
    half = res.size // 2
    report = {"cost": float(sol.cost), "yaw_rate_sensor_offset": float(t[3]), "ay_sensor_offset": float(t[4]),
              "rms_yaw_rate": float(np.sqrt(np.mean(res[:half] ** 2)) * s_r),
              "rms_ay": float(np.sqrt(np.mean(res[half:] ** 2)) * s_ay), "samples": int(use.sum()),
              "evaluations": int(sol.nfev)}
    return model_of(sol.x), report
