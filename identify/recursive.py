"""The recursive (observer) form of the direct virtual sensor: past estimates in the regressor,

    zhat_t[k] = theta_k . ws_t + c_k + sum_{j=1..nz} a_kj zhat_{t-j}[k],

``ws_t`` the standardised lagged regressor of :mod:`.frontend`. Since z is not available on-line, the
coefficients are fitted by output error (simulation error): first by equation error (ridge with the
measured z_{t-1..t-nz} in place of the estimates, :mod:`.ridge`), then by minimising the simulation
error over the training experiments with :func:`scipy.optimize.least_squares` (analytic Jacobian:
each derivative is the regressor filtered by 1/A). The autoregressive part must stay stable: every
root of ``1 - a_1 q^-1 - ... - a_nz q^-nz`` inside the circle of radius ``max_pole``.

Initial state: the observer starts at rest, ``zhat_{-j} = (theta . ws_0 + c) / (1 - sum_j a_j)``
(the steady state for the first regressor).

Structure (``type`` ``"recursive"``): the front end, ``outputs``, ``coefficients``, ``intercept``
(as ``linear``) and ``ar`` (per output, ``nz`` numbers ``a_1 ... a_nz``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
from scipy import optimize, signal

from . import ridge
from .dataset import Dataset, Experiment
from .features import FeatureError, FeatureSet
from .frontend import Frontend, floats
from .linear import FrontendStructure, feature_set, fit_split
from .regressors import lagged, target
from .signals import SensorKind
from .structures import register

MAX_POLE = 0.9995


def simulate(x: np.ndarray, ar: np.ndarray) -> np.ndarray:
    """zhat with ``zhat_t = x_t + sum_j ar[j-1] zhat_{t-j}``, starting at the steady state of x_0."""
    den = np.r_[1.0, -np.asarray(ar, float)]
    if den.size == 1:
        return np.asarray(x, float).copy()
    zi = signal.lfilter_zi([1.0], den)
    return signal.lfilter([1.0], den, x, axis=0, zi=zi[:, None] * x[:1] if x.ndim == 2 else zi * x[0])[0]


def stable(ar: np.ndarray, max_pole: float = MAX_POLE) -> bool:
    ar = np.asarray(ar, float)
    return ar.size == 0 or bool(np.all(np.abs(np.roots(np.r_[1.0, -ar])) < max_pole))


@register("recursive")
class RecursiveDVS(FrontendStructure):
    """Recursive DVS: ``nu``/``ny`` lags of the u/y features, ``nz`` past estimates; output error
    over at most ``max_nfev`` evaluations, residuals every ``stride`` samples."""

    type = "recursive"

    def __init__(self, nu: int = 10, ny: int = 10, nz: int = 2, features: str | FeatureSet = "raw",
                 alphas: Sequence[float] = ridge.ALPHAS, stride: int = 4, max_nfev: int = 20,
                 output_error: bool = True, max_pole: float = MAX_POLE) -> None:
        self.nu = nu
        self.ny = ny
        self.nz = nz
        self.features = features
        self.alphas = tuple(alphas)
        self.stride = stride
        self.max_nfev = max_nfev
        self.output_error = output_error
        self.max_pole = max_pole

    # ---- fitting ---------------------------------------------------------------------------------
    def fit(self, dataset: Dataset, kind: SensorKind) -> RecursiveDVS:
        if self.nz < 1:
            raise ValueError(f"RecursiveDVS: nz = {self.nz} must be >= 1 (nz = 0 is the linear form)")
        train, val = fit_split(dataset)
        front = Frontend.for_kind(kind, feature_set(kind, self.features, dataset.sample_time), self.nu, self.ny)
        w = [front.raw(e) for e in train]
        z = [target(e, kind) for e in train]
        mean, scale = ridge.column_standardisation(w)
        self.frontend_ = front = front.with_normalisation(mean, scale)
        ws = [front.standardise(wi) for wi in w]
        wv = [front.matrix(e) for e in val] if val else []
        zv = [target(e, kind) for e in val] if val else []
        nout = z[0].shape[1]
        p = front.width
        self.coef_ = np.zeros((nout, p))
        self.intercept_ = np.zeros(nout)
        self.ar_ = np.zeros((nout, self.nz))
        self.alpha_ = np.zeros(nout)
        self.equation_error_ = np.zeros(nout, bool)
        for k in range(nout):
            theta, c, ar, alpha = self._equation_error(ws, [zi[:, k] for zi in z], wv, [zi[:, k] for zi in zv])
            if self.output_error:
                theta, c, ar = self._output_error(ws, [zi[:, k] for zi in z], theta, c, ar, alpha)
            self.coef_[k], self.intercept_[k], self.ar_[k], self.alpha_[k] = theta, c, ar, alpha
        self.outputs_ = tuple(p.name for p in kind.z)
        return self

    def _equation_error(self, ws: list[np.ndarray], z: list[np.ndarray], wv: list[np.ndarray],
                        zv: list[np.ndarray]) -> tuple[np.ndarray, float, np.ndarray, float]:
        """Ridge on [ws_t, z_{t-1..t-nz}] (measured z); the AR part shrunk into the stable region."""
        def parts(wl: list[np.ndarray], zl: list[np.ndarray]):
            for wi, zi in zip(wl, zl):
                past = lagged(zi[:, None], self.nz)[:, 1:]
                yield np.hstack([wi, past]), zi[:, None]
        tr = ridge.Moments.total(parts(ws, z))
        va = ridge.Moments.total(parts(wv, zv)) if wv else None
        r = ridge.fit(tr, va, self.alphas)
        g = r.augmented()[:, 0]
        p = ws[0].shape[1]
        theta, ar, c = g[:p], g[p:-1], float(g[-1])
        while not stable(ar, self.max_pole):
            ar = 0.98 * ar
        return theta, c, ar, float(r.alpha[0])

    def _output_error(self, ws: list[np.ndarray], z: list[np.ndarray], theta: np.ndarray, c: float,
                      ar: np.ndarray, alpha: float) -> tuple[np.ndarray, float, np.ndarray]:
        p, s = len(theta), self.stride
        nrow = sum(len(zi[::s]) for zi in z)
        reg = np.sqrt(alpha * nrow)

        def unpack(q: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
            return q[:p], float(q[p]), q[p + 1:]

        def sims(q: np.ndarray) -> list[np.ndarray]:
            th, cc, a = unpack(q)
            return [simulate(wi @ th + cc, a) for wi in ws]

        def residuals(q: np.ndarray) -> np.ndarray:
            th, _, a = unpack(q)
            if not stable(a, self.max_pole):
                return np.full(nrow + p, 1e3)
            return np.concatenate([(zh - zi)[::s] for zh, zi in zip(sims(q), z)] + [reg * th])

        def jacobian(q: np.ndarray) -> np.ndarray:
            _, _, a = unpack(q)
            blocks = []
            for wi, zh in zip(ws, sims(q)):
                past = lagged(zh[:, None], self.nz)[:, 1:]
                raw = np.hstack([wi, np.ones((len(wi), 1)), past])
                blocks.append(simulate(raw, a)[::s])
            pen = np.hstack([reg * np.eye(p), np.zeros((p, 1 + self.nz))])
            return np.vstack(blocks + [pen])

        q0 = np.r_[theta, c, ar]
        sol = optimize.least_squares(residuals, q0, jac=jacobian, method="trf", x_scale="jac",
                                     max_nfev=self.max_nfev)
        q = sol.x if stable(unpack(sol.x)[2], self.max_pole) and sol.cost <= 0.5 * np.sum(residuals(q0) ** 2) else q0
        self.cost_ = float(sol.cost)
        return unpack(q)

    # ---- running ---------------------------------------------------------------------------------
    def predict(self, experiment: Experiment | pd.DataFrame) -> np.ndarray:
        x = self.frontend_.matrix(experiment) @ self.coef_.T + self.intercept_
        return np.column_stack([simulate(x[:, k], self.ar_[k]) for k in range(x.shape[1])])

    def poles(self) -> list[np.ndarray]:
        return [np.roots(np.r_[1.0, -a]) for a in self.ar_]

    def to_structure(self) -> dict[str, Any]:
        return {**self.structure_head(), "ar": self.ar_.tolist()}

    @classmethod
    def from_structure(cls, d: Mapping[str, Any]) -> RecursiveDVS:
        est = cls.head_from_structure(d)
        est.coef_ = est.rows_from_structure(d, "coefficients", est.frontend_.width)
        est.ar_ = est.rows_from_structure(d, "ar", None)
        for i, a in enumerate(est.ar_):
            if not stable(a, 1.0):
                raise FeatureError(f"structure.ar[{i}]: the autoregressive part is unstable")
        est.nz = est.ar_.shape[1]
        est.intercept_ = est.intercept_from_structure(d)
        return est
