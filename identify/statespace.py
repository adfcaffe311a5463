"""The seed paper's state-space virtual sensor (Borodani, AVEC'08, eqs. 8-9).

During development the test car measures as many outputs as the model has states, so C = I and the
model is identified by plain least squares from the measured states: for the yaw-rate sensor
x = [yaw rate, ay, sideslip, ay front, ay rear] (``SensorKind.states``, the development sensors)

    x(t+1) = A(s) x(t) + B(s) u(t) + c(s)

with u built from steering and wheel speeds (:data:`INPUTS`) and s the scheduling speed (the mean of
the four wheel speeds, rad/s): the lateral dynamics are linear-parameter-varying in speed, so (A, B, c)
are identified at a few speeds at once (linear interpolation weights of s in the regressor) and
interpolated between them.

The model is then turned into an observer that runs on u and the on-line measurement y only:

    x^(t+1) = A x^(t) + B u(t) + c + L (y(t) - C_y x^(t))      (predictor, L from control.dlqe)
    z^(t)   = C_z [x^(t) + M (y(t) - C_y x^(t))]               (filtered, M = P C_y^T (C_y P C_y^T + R)^-1)

that is z~(t+1) = A_T z~(t) + B_T [u; y; 1](t), z^(t) = C_T z~(t) + D_T [u; y; 1](t) with A_T = A - L C_y,
B_T = [B, L, c], C_T = C_z (I - M C_y), D_T = [0, C_z M, 0], per scheduling speed. y = ay for
``YAW_RATE`` (C_y selects the ay state); for ``YAW_RATE_NO_AY`` y = [] and the observer is the model
simulated from u (A_T = A, B_T = [B, c]): the seed's form (9). The process noise covariance of the
Kalman gain is that of the one-step least-squares residuals, the measurement noise that of the
measured y's sample-to-sample differences (half their variance: white noise on a smooth signal).
The observer starts at the model's equilibrium for the first input.

The modal sensor has no states measured during development (its reference is computed off-line
from the accelerometers), so this form does not apply to it and :meth:`fit` refuses it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import control
import numpy as np

from .dataset import Dataset, Experiment
from .linear import fit_split
from .regressors import signal_matrix
from .signals import SensorKind
from .nsm import array_field as _arr
from .nsm import structure_sensor
from .structures import register

TYPE = "statespace"
INPUTS = ("raw", "differences")
"""``raw``: the seed's u = [steering, four wheel speeds]; ``differences``: [steering, front and rear
right-minus-left wheel speed (they carry the yaw rate kinematically), mean wheel speed]."""


def _wheels(kind: SensorKind) -> list[str]:
    return [p.column for p in kind.u if p.column.startswith("wheel_speed_")]


def schedule_signal(experiment: Experiment, kind: SensorKind) -> np.ndarray:
    """The scheduling speed s: the mean of the four wheel speeds [rad/s]."""
    return signal_matrix(experiment, _wheels(kind)).mean(axis=1)


def input_matrix(experiment: Experiment, kind: SensorKind, inputs: str) -> np.ndarray:
    """u(t) of the model, (n, m) (see :data:`INPUTS`)."""
    u = signal_matrix(experiment, [p.column for p in kind.u])
    if inputs == "raw":
        return u
    if inputs != "differences":
        raise ValueError(f"inputs = {inputs!r} must be one of {', '.join(INPUTS)}")
    cols = [p.column for p in kind.u]
    w = {c: u[:, cols.index(c)] for c in _wheels(kind)}
    others = [u[:, i] for i, c in enumerate(cols) if c not in w]
    return np.column_stack(others + [w["wheel_speed_fr"] - w["wheel_speed_fl"],
                                     w["wheel_speed_rr"] - w["wheel_speed_rl"],
                                     np.mean(list(w.values()), axis=0)])


def hat_weights(s: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Linear interpolation weights (n, p) of s between the grid ``points`` (clipped at the ends)."""
    s = np.clip(np.asarray(s, float), points[0], points[-1])
    if len(points) == 1:
        return np.ones((len(s), 1))
    k = np.clip(np.searchsorted(points, s, side="right") - 1, 0, len(points) - 2)
    frac = (s - points[k]) / (points[k + 1] - points[k])
    w = np.zeros((len(s), len(points)))
    w[np.arange(len(s)), k] = 1.0 - frac
    w[np.arange(len(s)), k + 1] = frac
    return w


def fit_lpv(x: np.ndarray, u: np.ndarray, lam: np.ndarray, segments: np.ndarray,
            alpha: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Least squares x(t+1) = sum_i lam_i(t) (A_i x(t) + B_i u(t) + c_i) over the samples whose
    successor is in the same experiment (``segments`` labels them), by SVD least squares on the
    regressor scaled to unit RMS (ridge penalty ``alpha`` when > 0). Returns A (p, nx, nx), B (p, nx, m), c (p, nx) and the residual covariance."""
    same = segments[1:] == segments[:-1]
    phi0 = np.hstack([x, u, np.ones((len(x), 1))])[:-1][same]
    target = x[1:][same]
    lam = lam[:-1][same]
    phi = (lam[:, :, None] * phi0[:, None, :]).reshape(len(phi0), -1)
    scale = np.sqrt(np.mean(phi ** 2, axis=0))
    scale = np.where(scale > 0, scale, 1.0)
    ps, rhs = phi / scale, target
    if alpha > 0:
        ps = np.vstack([ps, np.sqrt(alpha * len(ps)) * np.eye(ps.shape[1])])
        rhs = np.vstack([rhs, np.zeros((ps.shape[1], rhs.shape[1]))])
    theta = np.linalg.lstsq(ps, rhs, rcond=None)[0] / scale[:, None]    # (p*(nx+m+1), nx)
    resid = target - phi @ theta
    nx, m, p = x.shape[1], u.shape[1], lam.shape[1]
    th = theta.T.reshape(nx, p, nx + m + 1).transpose(1, 0, 2)       # (p, nx, nx+m+1)
    return th[:, :, :nx], th[:, :, nx:nx + m], th[:, :, -1], np.cov(resid, rowvar=False)


@register(TYPE)
class StateSpaceEstimator:
    """The seed's state-space virtual sensor, speed-scheduled (see the module docstring).

    ``speeds``: number of scheduling points (quantiles of the training speed; 1 = one LTI model);
    ``inputs``: see :data:`INPUTS`; ``alpha``: ridge penalty of the least squares.
    """

    def __init__(self, speeds: int = 4, inputs: str = "raw", alpha: float = 0.0) -> None:
        self.speeds, self.inputs, self.alpha = speeds, inputs, alpha

    # -- fit --------------------------------------------------------------------------------------------
    def fit(self, dataset: Dataset, kind: SensorKind) -> StateSpaceEstimator:
        """Identify on the dataset's ``train`` experiments (all of them when none is labelled so)."""
        if not kind.states:
            raise ValueError(f"the state-space form needs states measured during development; sensor "
                             f"{kind.name!r} has none (its reference is computed off-line), use a DVS structure")
        if len(dataset) == 0:
            raise ValueError("StateSpaceEstimator.fit: the dataset holds no experiment")
        if self.inputs not in INPUTS:
            raise ValueError(f"inputs = {self.inputs!r} must be one of {', '.join(INPUTS)}")
        if not (isinstance(self.speeds, int) and self.speeds >= 1):
            raise ValueError(f"speeds = {self.speeds!r} must be an integer >= 1")
        z_col = kind.z[0].column
        if z_col not in kind.states:
            raise ValueError(f"sensor {kind.name!r}: z column {z_col!r} is not one of its states")
        self.kind_, self.inputs_ = kind, self.inputs
        exps = list(fit_split(dataset)[0])   # validation experiments stay out of the fit (they score it)
        x = np.vstack([signal_matrix(e, list(kind.states)) for e in exps])
        u = np.vstack([input_matrix(e, kind, self.inputs_) for e in exps])
        s = np.concatenate([schedule_signal(e, kind) for e in exps])
        seg = np.concatenate([np.full(len(e.data), i) for i, e in enumerate(exps)])
        q = np.linspace(0.05, 0.95, self.speeds) if self.speeds > 1 else np.array([0.5])
        self.speeds_ = np.unique(np.quantile(s, q))
        lam = hat_weights(s, self.speeds_)
        self.A_, self.B_, self.c_, self.process_cov_ = fit_lpv(x, u, lam, seg, self.alpha)
        nx = x.shape[1]
        states = list(kind.states)
        y_cols = [p.column for p in kind.y]
        missing = [c for c in y_cols if c not in states]
        if missing:
            raise ValueError(f"sensor {kind.name!r}: measured output(s) {', '.join(missing)} are not states")
        self.Cy_ = np.eye(nx)[[states.index(c) for c in y_cols]]
        self.Cz_ = np.eye(nx)[[states.index(z_col)]]
        if y_cols:
            yv = np.vstack([signal_matrix(e, y_cols) for e in exps])
            dy = np.diff(yv, axis=0)[seg[1:] == seg[:-1]]
            self.measurement_cov_ = np.atleast_2d(0.5 * np.cov(dy, rowvar=False))
        else:
            self.measurement_cov_ = np.zeros((0, 0))
        self._observer()
        return self

    def _observer(self) -> None:
        """(A_T, B_T, C_T, D_T) per scheduling point from the model, with python-control's Kalman gain."""
        p, nx, m = self.B_.shape
        ny = self.Cy_.shape[0]
        mats = []
        for i in range(p):
            a, b, c = self.A_[i], self.B_[i], self.c_[i][:, None]
            if ny:
                qn = self.process_cov_ + 1e-12 * np.eye(nx)
                rn = self.measurement_cov_ + 1e-12 * np.eye(ny)
                gain, cov, _ = control.dlqe(a, np.eye(nx), self.Cy_, qn, rn)
                mg = cov @ self.Cy_.T @ np.linalg.inv(self.Cy_ @ cov @ self.Cy_.T + rn)
            else:
                gain, mg = np.zeros((nx, 0)), np.zeros((nx, 0))
            sys = control.ss(a - gain @ self.Cy_, np.hstack([b, gain, c]),
                             self.Cz_ @ (np.eye(nx) - mg @ self.Cy_),
                             np.hstack([np.zeros((1, m)), self.Cz_ @ mg, np.zeros((1, 1))]), True)
            mats.append(sys)
        self.observers_ = mats
        for i, o in enumerate(mats):     # an unstable observer diverges: refuse it rather than select on it
            radius = float(np.max(np.abs(np.linalg.eigvals(np.asarray(o.A)))))
            if not radius < 1.0:
                raise ValueError(f"state-space observer unstable at the scheduling point {self.speeds_[i]:.4g} "
                                 f"rad/s (spectral radius {radius:.6g}): fewer scheduling points (speeds)")
        self.AT_ = np.array([np.asarray(o.A) for o in mats])
        self.BT_ = np.array([np.asarray(o.B) for o in mats])
        self.CT_ = np.array([np.asarray(o.C) for o in mats])
        self.DT_ = np.array([np.asarray(o.D) for o in mats])

    @property
    def n_parameters(self) -> int:
        """The identified model's numbers: A, B and c at each scheduling point."""
        return int(sum(np.size(getattr(self, a)) for a in ("A_", "B_", "c_") if hasattr(self, a)))

    def __getstate__(self) -> dict[str, Any]:
        """Pickled (to come back from a worker process) without the python-control systems, whose
        closures do not pickle: their matrices are kept in ``AT_`` .. ``DT_``."""
        return {k: v for k, v in self.__dict__.items() if k != "observers_"}

    # -- predict ----------------------------------------------------------------------------------------
    def observer_inputs(self, experiment: Experiment) -> np.ndarray:
        """[u; y; 1](t) of the observer, (n, m + ny + 1)."""
        u = input_matrix(experiment, self.kind_, self.inputs_)
        y = signal_matrix(experiment, [p.column for p in self.kind_.y])
        return np.hstack([u, y, np.ones((len(u), 1))])

    def predict(self, experiment: Experiment) -> np.ndarray:
        v = self.observer_inputs(experiment)
        lam = hat_weights(schedule_signal(experiment, self.kind_), self.speeds_)
        at = np.einsum("tp,pij->tij", lam, self.AT_)
        bt = np.einsum("tp,pij->tij", lam, self.BT_)
        ct = np.einsum("tp,pij->tij", lam, self.CT_)
        dt = np.einsum("tp,pij->tij", lam, self.DT_)
        nx = self.AT_.shape[1]
        m = self.B_.shape[2]
        # start at the model's equilibrium for the first input
        x = np.linalg.solve(np.eye(nx) - np.einsum("p,pij->ij", lam[0], self.A_),
                            np.einsum("p,pij->ij", lam[0], self.B_) @ v[0, :m] + lam[0] @ self.c_)
        bv = np.einsum("tij,tj->ti", bt, v)
        dv = np.einsum("tij,tj->ti", dt, v)
        out = np.empty((len(v), 1))
        for t in range(len(v)):
            out[t] = ct[t] @ x + dv[t]
            x = at[t] @ x + bv[t]
        return out

    # -- structure --------------------------------------------------------------------------------------
    def to_structure(self) -> dict[str, Any]:
        return {"type": TYPE, "sensor": self.kind_.name, "inputs": self.inputs_,
                "states": list(self.kind_.states),
                "schedule": {"signal": "mean wheel speed", "unit": "rad/s", "points": self.speeds_.tolist()},
                "model": {"A": self.A_.tolist(), "B": self.B_.tolist(), "c": self.c_.tolist()},
                "observer": {"A": self.AT_.tolist(), "B": self.BT_.tolist(), "C": self.CT_.tolist(),
                             "D": self.DT_.tolist()}}

    @classmethod
    def from_structure(cls, d: Mapping[str, Any]) -> StateSpaceEstimator:
        where = "structure"
        kind = structure_sensor(d, TYPE)
        inputs = d.get("inputs")
        if inputs not in INPUTS:
            raise ValueError(f"{where}.inputs = {inputs!r} must be one of {', '.join(INPUTS)}")
        est = cls(inputs=inputs)
        est.kind_, est.inputs_ = kind, inputs
        sched = d.get("schedule")
        if not isinstance(sched, Mapping):
            raise ValueError(f"{where}.schedule: missing or not an object")
        est.speeds_ = _arr(sched, "points", f"{where}.schedule", 1)
        if len(est.speeds_) == 0 or np.any(np.diff(est.speeds_) <= 0):
            raise ValueError(f"{where}.schedule.points: must be increasing and not empty")
        p, nx, ny = len(est.speeds_), len(kind.states), len(kind.y)
        m = len(kind.u) if inputs == "raw" else len(kind.u) - 1
        model, obs = d.get("model"), d.get("observer")
        if not isinstance(model, Mapping) or not isinstance(obs, Mapping):
            raise ValueError(f"{where}.model and {where}.observer must be objects")
        est.A_, est.B_, est.c_ = (_arr(model, k, f"{where}.model", n) for k, n in (("A", 3), ("B", 3), ("c", 2)))
        est.AT_, est.BT_, est.CT_, est.DT_ = (_arr(obs, k, f"{where}.observer", 3) for k in "ABCD")
        shapes = {"model.A": (est.A_, (p, nx, nx)), "model.B": (est.B_, (p, nx, m)), "model.c": (est.c_, (p, nx)),
                  "observer.A": (est.AT_, (p, nx, nx)), "observer.B": (est.BT_, (p, nx, m + ny + 1)),
                  "observer.C": (est.CT_, (p, 1, nx)), "observer.D": (est.DT_, (p, 1, m + ny + 1))}
        for name, (a, shape) in shapes.items():
            if a.shape != shape:
                raise ValueError(f"{where}.{name}: expected shape {shape}, got {a.shape}")
        return est

