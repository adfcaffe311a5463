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

:func:`run_many` steps any number of runs together, each array holding one value per run, so that
the noise tuning's passes over the validation experiments cost one Python loop over the longest
instead of one per experiment.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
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


def axle_force(alpha: np.ndarray, c_alpha: np.ndarray, peak: np.ndarray, shape: np.ndarray,
               curvature: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fy, dFy/dalpha, dFy/dpeak of one axle at slip angle ``alpha`` (peak = mu F > 0), elementwise."""
    t = np.tan(alpha)
    B = c_alpha / (shape * peak)
    X = B * t
    at = np.arctan(X)
    psi = X - curvature * (X - at)
    phi = np.arctan(psi)
    g = np.sin(shape * phi)
    dg = np.cos(shape * phi) * shape / (1.0 + psi * psi) * (1.0 - curvature * (1.0 - 1.0 / (1.0 + X * X)))
    fy = peak * g
    d_alpha = peak * dg * B * (1.0 + t * t)
    d_peak = g - X * dg            # D g(B t) with B ~ 1/D
    return fy, d_alpha, d_peak


@dataclass(frozen=True)
class Run:
    """One run of the filter: its model, tyre, signals, prior and friction return time."""

    model: SingleTrack
    tyre: TyreCurve
    signals: YawSignals
    x0: np.ndarray
    mu_tau: float = MU_TAU


def run_many(runs: Sequence[Run], with_ay: bool, q: np.ndarray, r: np.ndarray, P0: np.ndarray,
             sample_time: float) -> list[np.ndarray]:
    """The filtered states of every run, each (n_i, nx): the runs step together, one batch of
    arrays per sample (the shorter ones padded at their last speed with no measurement, the padding
    dropped from the result), so that one Python loop serves them all."""
    if not runs:
        return []
    B = len(runs)
    lengths = [len(u.signals) for u in runs]
    n = max(lengths)

    def col(get: Callable[[Run], float]) -> np.ndarray:
        return np.array([float(get(u)) for u in runs])

    m, iz = col(lambda u: u.model.mass), col(lambda u: u.model.yaw_inertia)
    a, b = col(lambda u: u.model.a), col(lambda u: u.model.b)
    cf, cr, k_ay = col(lambda u: u.model.cf), col(lambda u: u.model.cr), col(lambda u: u.model.ay_gain)
    C, E = col(lambda u: u.tyre.shape), col(lambda u: u.tyre.curvature)
    Pf, Pr = col(lambda u: u.tyre.peak_front), col(lambda u: u.tyre.peak_rear)
    keep = 1.0 - sample_time / np.maximum(col(lambda u: u.mu_tau), sample_time)
    h = sample_time
    x = np.stack([np.asarray(u.x0, float) for u in runs])
    nx = x.shape[1]
    imu = nx - 1
    ib = 4 if with_ay else None
    mu0 = x[:, imu].copy()
    P = np.repeat(np.asarray(P0, float)[None], B, axis=0)
    Qd = np.diag(np.asarray(q, float) * h)
    big = 1e12
    ny = 3 if with_ay else 2
    # signals, padded: speeds (n, B), road-wheel angles by axle (n, 2, B; the rear axle does not
    # steer), measurement rows (n, B, ny), their variances (n, B, ny)
    v = np.empty((n, B))
    steer = np.zeros((n, 2, B))
    ys = np.zeros((n, B, ny))
    Rall = np.full((n, B, ny), big)
    rvar = np.asarray(r, float)
    for j, (u, nj) in enumerate(zip(runs, lengths)):
        s = u.signals
        v[:nj, j] = s.v
        v[nj:, j] = s.v[-1] if nj else 1.0
        steer[:nj, 0, j] = s.delta
        ys[:nj, j] = np.stack(([s.ay] if with_ay else []) + [s.r_front, s.r_rear], axis=1)
        valid = np.concatenate([np.ones((nj, 1), bool), s.valid], axis=1) if with_ay else s.valid
        Rall[:nj, j] = np.where(valid, rvar[None, :], big)
    out = np.empty((n, B, nx))
    # the two axles side by side (axis 0: front, rear): slip angle alpha = steer - (vy + arm r) / v
    arm = np.stack([a, -b])
    c_alpha = np.stack([cf, cr])
    peak = np.stack([Pf, Pr])
    shape, curv = np.stack([C, C]), np.stack([E, E])
    inv_v = 1.0 / v
    F = np.repeat(np.eye(nx)[None], B, axis=0)
    F[:, imu, imu] = keep
    H = np.zeros((B, ny, nx))
    row = 1 if with_ay else 0
    H[:, row, 1] = 1.0
    H[:, row + 1, 1] = 1.0
    if with_ay:
        H[:, 0, ib] = 1.0
    lo, hi = MU_RANGE
    yhat = np.empty((B, ny))
    diag = np.arange(ny)
    k_m = k_ay / m
    h_m, h_iz = h / m, h / iz

    def forces(x: np.ndarray, k: int) -> tuple[np.ndarray, ...]:
        """Axle forces (2, B), their slopes in slip angle over v, in friction, at state ``x``."""
        alpha = steer[k] - (x[:, 0] + arm * x[:, 1]) * inv_v[k]
        fy, d_alpha, d_peak = axle_force(alpha, c_alpha, x[:, imu] * peak, shape, curv)
        return fy, d_alpha * inv_v[k], d_peak * peak

    for k in range(n):
        vk = v[k]
        # measurement Jacobian and prediction at the prior
        fy, dv, dp = forces(x, k)
        yr = x[:, 1]
        if with_ay:
            H[:, 0, 0] = -k_m * (dv[0] + dv[1])
            H[:, 0, 1] = -k_m * (arm * dv).sum(axis=0)
            H[:, 0, imu] = k_m * (dp[0] + dp[1])
            yhat[:, 0] = k_m * (fy[0] + fy[1]) + x[:, ib]
        H[:, row, 2] = vk
        H[:, row + 1, 3] = vk
        yhat[:, row] = yr + vk * x[:, 2]
        yhat[:, row + 1] = yr + vk * x[:, 3]
        HP = H @ P
        S = HP @ H.transpose(0, 2, 1)
        S[:, diag, diag] += Rall[k]
        K = np.linalg.solve(S, HP).transpose(0, 2, 1)
        x = x + (K @ (ys[k] - yhat)[:, :, None])[:, :, 0]
        P = P - K @ HP
        x[:, imu] = np.clip(x[:, imu], lo, hi)
        out[k] = x
        # predict with the posterior
        fy, dv, dp = forces(x, k)
        adv = arm * dv
        F[:, 0, 0] = 1.0 - h_m * (dv[0] + dv[1])
        F[:, 0, 1] = -h_m * (adv[0] + adv[1]) - h * vk
        F[:, 0, imu] = h_m * (dp[0] + dp[1])
        F[:, 1, 0] = -h_iz * (adv[0] + adv[1])
        F[:, 1, 1] = 1.0 - h_iz * (arm * adv).sum(axis=0)
        F[:, 1, imu] = h_iz * (arm * dp).sum(axis=0)
        xn = x.copy()
        xn[:, 0] = x[:, 0] + h * ((fy[0] + fy[1]) / m - vk * x[:, 1])
        xn[:, 1] = x[:, 1] + h_iz * (arm * fy).sum(axis=0)
        xn[:, imu] = mu0 + keep * (x[:, imu] - mu0)
        x = xn
        P = F @ P @ F.transpose(0, 2, 1) + Qd
    return [out[:nj, j] for j, nj in enumerate(lengths)]
