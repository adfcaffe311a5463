"""Steady-state Kalman filters scheduled on a parameter (the speed), designed with python-control.

The plant x' = A(v) x + B(v) u + w, y = C(v) x + D(v) u + e is discretised (zero-order hold,
``control.c2d``) at each speed of a grid, and ``control.dlqe`` gives the stationary a priori
covariance P; the filter uses the a posteriori (current) form, so the estimate at sample k already
reads y_k:

    M = P C' (C P C' + R)^-1,   x_k|k = x_k|k-1 + M (y_k - C x_k|k-1 - D u_k),
    x_k+1|k = Ad x_k|k + Bd u_k.

Between grid speeds the discrete matrices and gains are interpolated linearly. The first
``warm_up`` samples run the time-varying filter from the prior covariance ``P0`` (its gains fall
from wide open to the stationary ones), then the stationary gains take over.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np

Plant = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
"""Speed -> continuous (A, B, C, D)."""


@dataclass(frozen=True)
class ScheduledGains:
    """Discrete model and stationary gains at each speed of ``speeds`` (stacked on axis 0)."""

    speeds: np.ndarray      # (g,)
    Ad: np.ndarray          # (g, nx, nx)
    Bd: np.ndarray          # (g, nx, nu)
    C: np.ndarray           # (g, ny, nx)
    D: np.ndarray           # (g, ny, nu)
    M: np.ndarray           # (g, nx, ny) a posteriori gain
    Qd: np.ndarray          # (g, nx, nx)
    R: np.ndarray           # (ny, ny)

    def at(self, v: np.ndarray) -> tuple[np.ndarray, ...]:
        """Ad, Bd, C, D, M, Qd at every speed of ``v`` (n,), interpolated: each (n, ...)."""
        v = np.clip(np.asarray(v, float), self.speeds[0], self.speeds[-1])
        if self.speeds.size == 1:
            i = np.zeros(v.shape, int)
            w = np.zeros(v.shape)
        else:
            i = np.clip(np.searchsorted(self.speeds, v) - 1, 0, self.speeds.size - 2)
            w = (v - self.speeds[i]) / (self.speeds[i + 1] - self.speeds[i])
        def lerp(X: np.ndarray) -> np.ndarray:
            if self.speeds.size == 1:
                return np.broadcast_to(X[0], v.shape + X.shape[1:])
            ww = w.reshape(w.shape + (1,) * (X.ndim - 1))
            return (1.0 - ww) * X[i] + ww * X[np.minimum(i + 1, self.speeds.size - 1)]
        return tuple(lerp(X) for X in (self.Ad, self.Bd, self.C, self.D, self.M, self.Qd))


def design(plant: Plant, speeds: np.ndarray, Q: np.ndarray, R: np.ndarray, sample_time: float) -> ScheduledGains:
    """Discretise ``plant`` at each of ``speeds`` and design its stationary filter for process-noise
    intensity ``Q`` (continuous, per second: Qd = Q h) and measurement covariance ``R``."""
    out: dict[str, list[np.ndarray]] = {k: [] for k in ("Ad", "Bd", "C", "D", "M", "Qd")}
    Q = np.atleast_2d(Q)
    R = np.atleast_2d(R)
    for v in np.asarray(speeds, float):
        A, B, C, D = plant(float(v))
        sysd = control.c2d(control.ss(A, B, C, D), sample_time, method="zoh")
        Ad, Bd = np.asarray(sysd.A), np.asarray(sysd.B)
        Qd = Q * sample_time
        _, P, _ = control.dlqe(Ad, np.eye(Ad.shape[0]), C, Qd, R)
        P = np.asarray(P)
        M = P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
        for k, X in zip(out, (Ad, Bd, np.asarray(C), np.asarray(D), M, Qd)):
            out[k].append(X)
    return ScheduledGains(speeds=np.asarray(speeds, float), R=R, **{k: np.stack(v) for k, v in out.items()})


def run(gains: ScheduledGains, v: np.ndarray, u: np.ndarray, y: np.ndarray, x0: np.ndarray,
        P0: np.ndarray | None = None, warm_up: int = 0, valid: np.ndarray | None = None) -> np.ndarray:
    """The filtered states x_k|k over a run: ``v`` (n,), ``u`` (n, nu), ``y`` (n, ny); returns (n, nx).

    With ``P0`` the first ``warm_up`` samples use the time-varying gains from that prior.
    ``valid`` (n, ny) bool marks measurements to use: an invalid one is left out of the update (its
    column of the stationary gain is zeroed)."""
    n = v.size
    Ad, Bd, C, D, M, Qd = gains.at(v)
    if valid is not None:
        valid = np.asarray(valid, bool)
        M = M * valid[:, None, :]
    # everything that does not depend on the state, vectorised over the run
    Bu = np.einsum("nij,nj->ni", Bd, u)
    yd = y - np.einsum("nij,nj->ni", D, u)
    x = np.array(x0, float)
    out = np.empty((n, x.size))
    P = None if P0 is None else np.array(P0, float)
    R = gains.R
    nx = x.size
    eye = np.eye(nx)
    start = min(warm_up, n) if P is not None else 0
    for k in range(start):                      # the time-varying start, sample by sample
        Ck = C[k]
        S = Ck @ P @ Ck.T + (R if valid is None else R + np.diag(np.where(valid[k], 0.0, 1e12)))
        Mk = np.linalg.solve(S, Ck @ P).T
        P = (eye - Mk @ Ck) @ P
        P = Ad[k] @ P @ Ad[k].T + Qd[k]
        x = x + Mk @ (yd[k] - Ck @ x)
        out[k] = x
        x = Ad[k] @ x + Bu[k]
    if start < n:                               # the stationary gains: a linear recursion, scanned
        s = slice(start, n)
        IMC = eye - np.einsum("nij,njk->nik", M[s], C[s])
        Myd = np.einsum("nij,nj->ni", M[s], yd[s])
        prior = affine_scan(np.einsum("nij,njk->nik", Ad[s], IMC),
                            np.einsum("nij,nj->ni", Ad[s], Myd) + Bu[s], x)
        out[s] = np.einsum("nij,nj->ni", IMC, prior) + Myd
    return out


def affine_scan(F: np.ndarray, g: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """The states of x_k+1 = F_k x_k + g_k from x_0 = ``x0``: returns x_0 … x_n-1 (n, nx).

    An inclusive prefix scan of the affine maps (Hillis-Steele, log2 n vectorised passes of
    batched products) instead of n Python steps; for a stable filter the composed maps contract,
    so the result equals the step-by-step recursion to rounding."""
    n = F.shape[0]
    Fs, gs = F.copy(), g.copy()
    shift = 1
    while shift < n - 1:
        later_F, later_g = Fs[shift:].copy(), gs[shift:].copy()
        Fs[shift:] = later_F @ Fs[:-shift]
        gs[shift:] = np.einsum("nij,nj->ni", later_F, gs[:-shift]) + later_g
        shift *= 2
    out = np.empty_like(g)
    out[0] = x0
    out[1:] = np.einsum("nij,j->ni", Fs[:-1], x0) + gs[:-1]
    return out
