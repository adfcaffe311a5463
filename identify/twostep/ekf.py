"""Extended Kalman filter on the single-track model with a saturating tyre and the road friction
as a state.

Each axle's lateral force is the pure-slip magic formula normalised as VehiclePlant's tyre is:

    Fy = D sin(C atan(X - E (X - atan X))),   X = B tan(alpha),   B = C_alpha / (C D),   D = mu F,

with F the axle's peak force per unit friction (its normal load times the tyre's friction
coefficient), so its slope at zero slip is the cornering stiffness C_alpha whatever mu is. The
state is x = [vy, r, b_front, b_rear, (b_ay,) mu]: the linear filter's states and the friction, a
first-order Gauss-Markov process that returns to its first guess with time constant ``MU_TAU``
unless the measurements hold it away (the friction shows only where the tyres saturate; a random
walk would drift on what the model misses at moderate slip; ``mu_tau`` is tuned on the validation
experiments with the noise intensities), kept within ``MU_RANGE``. The model is discretised by Euler steps (the 5 ms sample
resolves its fastest pole at 1 m/s), the Jacobians are analytic.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .measure import YawSignals
from .single_track import SingleTrack

MU_RANGE = (0.1, 1.5)
MU_TAU = 3.0
"""Default time constant [s] of the friction state's return to its first guess (the filters tune it on
the validation experiments with the noise intensities)."""


@dataclass(frozen=True)
class TyreCurve:
    """Saturation of the two axles: shape C and curvature E of the magic formula, and each axle's
    peak lateral force per unit road friction [N]."""

    shape: float
    curvature: float
    peak_front: float
    peak_rear: float

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


def axle_force(alpha: float, c_alpha: float, peak: float, shape: float, curvature: float) -> tuple[float, float, float]:
    """Fy, dFy/dalpha, dFy/dpeak of one axle at slip angle ``alpha`` (peak = mu F > 0)."""
    t = math.tan(alpha)
    B = c_alpha / (shape * peak)
    X = B * t
    at = math.atan(X)
    psi = X - curvature * (X - at)
    phi = math.atan(psi)
    g = math.sin(shape * phi)
    dg = math.cos(shape * phi) * shape / (1.0 + psi * psi) * (1.0 - curvature * (1.0 - 1.0 / (1.0 + X * X)))
    fy = peak * g
    d_alpha = peak * dg * B * (1.0 + t * t)
    d_peak = g - X * dg            # D g(B t) with B ~ 1/D
    return fy, d_alpha, d_peak


def run(model: SingleTrack, tyre: TyreCurve, s: YawSignals, with_ay: bool, q: np.ndarray, r: np.ndarray,
        x0: np.ndarray, P0: np.ndarray, sample_time: float, mu_tau: float = MU_TAU) -> np.ndarray:
    """The filtered states over one run (n, nx); ``q`` continuous process-noise intensities per state,
    ``r`` measurement variances (ay if used, front, rear kinematic yaw rate)."""
    m, iz, a, b, cf, cr, k_ay = (model.mass, model.yaw_inertia, model.a, model.b, model.cf, model.cr,
                                 model.ay_gain)
    C, E, Pf, Pr = tyre.shape, tyre.curvature, tyre.peak_front, tyre.peak_rear
    h = sample_time
    n = len(s)
    nx = x0.size
    imu = nx - 1
    ib = 4 if with_ay else None
    x = np.array(x0, float)
    P = np.array(P0, float)
    Qd = np.diag(np.asarray(q, float) * h)
    big = 1e12
    ys = np.stack(([s.ay] if with_ay else []) + [s.r_front, s.r_rear], axis=1)
    valid = np.concatenate([np.ones((n, 1), bool), s.valid], axis=1) if with_ay else s.valid
    Rall = np.where(valid, np.asarray(r, float)[None, :], big)
    ny = ys.shape[1]
    out = np.empty((n, nx))
    F = np.eye(nx)
    H = np.zeros((ny, nx))
    eye = np.eye(nx)
    lo, hi = MU_RANGE
    mu0 = float(x0[imu])
    keep = 1.0 - h / max(mu_tau, h)
    F[imu, imu] = keep
    for k in range(n):
        v, delta = float(s.v[k]), float(s.delta[k])
        vy, yr, mu = x[0], x[1], x[imu]
        af = delta - (vy + a * yr) / v
        ar = -(vy - b * yr) / v
        fyf, dff, dfp = axle_force(af, cf, mu * Pf, C, E)
        fyr, drf, drp = axle_force(ar, cr, mu * Pr, C, E)
        # measurement Jacobian and prediction at the prior
        ay_m = (fyf + fyr) / m
        row = 0
        yhat = np.empty(ny)
        H[:] = 0.0
        if with_ay:
            H[0, 0] = k_ay * (-dff / v - drf / v) / m
            H[0, 1] = k_ay * (-dff * a / v + drf * b / v) / m
            H[0, ib] = 1.0
            H[0, imu] = k_ay * (dfp * Pf + drp * Pr) / m
            yhat[0] = k_ay * ay_m + x[ib]
            row = 1
        H[row, 1] = 1.0
        H[row, 2] = v
        H[row + 1, 1] = 1.0
        H[row + 1, 3] = v
        yhat[row] = yr + v * x[2]
        yhat[row + 1] = yr + v * x[3]
        S = H @ P @ H.T + np.diag(Rall[k])
        K = np.linalg.solve(S, H @ P).T
        x = x + K @ (ys[k] - yhat)
        P = (eye - K @ H) @ P
        x[imu] = min(max(x[imu], lo), hi)
        out[k] = x
        # predict with the posterior
        vy, yr, mu = x[0], x[1], x[imu]
        af = delta - (vy + a * yr) / v
        ar = -(vy - b * yr) / v
        fyf, dff, dfp = axle_force(af, cf, mu * Pf, C, E)
        fyr, drf, drp = axle_force(ar, cr, mu * Pr, C, E)
        F[0, 0] = 1.0 + h * (-dff / v - drf / v) / m
        F[0, 1] = h * ((-dff * a / v + drf * b / v) / m - v)
        F[0, imu] = h * (dfp * Pf + drp * Pr) / m
        F[1, 0] = h * (-a * dff / v + b * drf / v) / iz
        F[1, 1] = 1.0 + h * (-a * a * dff / v - b * b * drf / v) / iz
        F[1, imu] = h * (a * dfp * Pf - b * drp * Pr) / iz
        x[0] = vy + h * ((fyf + fyr) / m - v * yr)
        x[1] = yr + h * (a * fyf - b * fyr) / iz
        x[imu] = mu0 + keep * (mu - mu0)
        P = F @ P @ F.T + Qd
    return out

