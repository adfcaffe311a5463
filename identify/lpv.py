"""The scheduled (LPV) direct virtual sensor: coefficients piecewise linear in one or more
scheduling features (the vehicle speed ``speed = 0.3 m x (w_rl + w_rr) / 2``; the wheel-slip indicator
``slip`` of :func:`.features.with_slip`; each added to the features when missing),

    zhat_t[k] = sum_j phi_j(rho_t) (theta_jk . ws_t + c_jk).

For one schedule with knots rho_1 < ... < rho_K, ``phi_j`` are the hat functions of linear
interpolation between them (clamped outside: below rho_1 only phi_1 = 1, above rho_K only phi_K = 1);
two knots make the coefficients affine in the speed between them. With several schedules the
vertices j are the tensor grid of their knots (the first schedule varies slowest) and
``phi_j = prod_s phi_{j_s}(rho_s)`` (multilinear interpolation). Fitted by ridge regression on
``[phi_j ws_t, phi_j]`` with the regularisation chosen on validation (:mod:`.ridge`).

Structure (``type`` ``"lpv"``): the front end, ``outputs``, ``schedule`` (a list of ``{feature,
knots}``), ``coefficients`` (per output, per vertex, ``len(ws)`` numbers) and ``intercept`` (per
output, per vertex).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from . import ridge
from .dataset import Dataset, Experiment
from .features import NOMINAL_RADIUS, Feature, FeatureError, FeatureSet, with_slip
from .frontend import Frontend, floats
from .linear import FrontendStructure, feature_set, fit_split
from .regressors import target
from .signals import SensorKind
from .structures import register

SPEED = "speed"


def with_speed(features: FeatureSet) -> FeatureSet:
    """``features`` with the ``speed`` feature (nominal radius x mean rear wheel speed) if it lacks it."""
    if SPEED in features.names:
        return features
    if not {"wheel_speed_rl", "wheel_speed_rr"} <= set(features.ports):
        raise FeatureError("lpv: the speed schedule needs the inputs wheel_speed_rl and wheel_speed_rr")
    r = NOMINAL_RADIUS / 2
    speed = Feature(SPEED, "linear", ("wheel_speed_rl", "wheel_speed_rr"), (r, r), unit="m/s",
                    description=f"{NOMINAL_RADIUS:g} m x (wheel_speed_rl + wheel_speed_rr) / 2")
    return FeatureSet(features.ports, features.features + (speed,))


def hat(rho: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """phi (n, K): linear-interpolation weights of ``rho`` between ``knots`` (clamped outside)."""
    return np.column_stack([np.interp(rho, knots, np.eye(len(knots))[j]) for j in range(len(knots))])


def weights(rhos: np.ndarray, knots: Sequence[np.ndarray]) -> np.ndarray:
    """phi (n, prod K_s): the tensor product of each schedule's hat weights (first schedule slowest)."""
    phi = np.ones((len(rhos), 1))
    for s, k in enumerate(knots):
        phi = (phi[:, :, None] * hat(rhos[:, s], k)[:, None, :]).reshape(len(rhos), -1)
    return phi


SIGNED_SLIP = "axle_slip"


def with_axle_slip(features: FeatureSet) -> FeatureSet:
    """``features`` with ``axle_slip = (w_fl + w_fr - w_rl - w_rr) / max(w_fl + w_fr + w_rl + w_rr, 4 rad/s)``:
    the sign of the axles' mismatch says which axle's wheels run slower (a front wheel braked: negative;
    a rear wheel braked: positive), and so which axle's speed difference still gives the yaw rate."""
    if SIGNED_SLIP in features.names:
        return features
    feats = with_slip(features)
    extra = (Feature(SIGNED_SLIP, "ratio", ("axle_mismatch", "wheel_sum"), (4.0,), group="s", unit="1",
                     description="axle_mismatch / max(wheel_sum, 4 rad/s)"),)
    return FeatureSet(feats.ports, feats.features + extra)


SCHEDULES = {SPEED: with_speed, "slip": with_slip, SIGNED_SLIP: with_axle_slip}


def scheduled_moments(ws: np.ndarray, phi: np.ndarray, z: np.ndarray) -> ridge.Moments:
    """The moments of ``scheduled(ws, phi)`` against ``z`` without forming it: each block
    ``sum phi_j phi_k [ws 1]' [ws 1]`` over the samples where both weights are non-zero (hat weights
    are non-zero at two knots per schedule at most, so most pairs touch few samples or none)."""
    n, K = phi.shape
    b = np.hstack([ws, np.ones((n, 1))])
    q = b.shape[1]
    aa = np.zeros((K * q + 1, K * q + 1))
    nonzero = phi != 0
    for j in range(K):
        for k in range(j, K):
            rows = np.flatnonzero(nonzero[:, j] & nonzero[:, k])
            if rows.size == 0:
                continue
            br = b[rows]
            g = (br * (phi[rows, j] * phi[rows, k])[:, None]).T @ br
            aa[j * q:(j + 1) * q, k * q:(k + 1) * q] = g
            if k != j:
                aa[k * q:(k + 1) * q, j * q:(j + 1) * q] = g.T
    first = (phi.T @ b).ravel()
    aa[:-1, -1] = aa[-1, :-1] = first
    aa[-1, -1] = n
    az = np.vstack([np.einsum("n,nq,nz->qz", phi[:, j], b, z) for j in range(K)] + [z.sum(axis=0)[None, :]])
    return ridge.Moments(aa, az, np.sum(z * z, axis=0))


def scheduled(ws: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """[phi_1 ws, phi_1, ..., phi_K ws, phi_K] (n, K (p + 1))."""
    a = np.hstack([ws, np.ones((len(ws), 1))])
    return (phi[:, :, None] * a[:, None, :]).reshape(len(ws), -1)


@register("lpv")
class LpvDVS(FrontendStructure):
    """Scheduled DVS; ``schedules``: (feature, knots) pairs, ``knots`` a number of knots spread over the
    2nd to 98th percentile of the training values, or the knots themselves; the fit uses every
    ``stride``-th sample.

    ``standstill``: after the fit, the speed schedule gets a knot at 0 m/s whose vertices are zero
    (coefficients and intercepts). A car at rest reads no yaw rate, and below the lowest fitted knot
    ``k1`` (when ``knots`` is a count: the 2nd percentile of the training speeds, where the data hardly
    reaches) the estimate is ``v / k1`` times the one at ``k1`` (interpolated on the other schedules):
    it fades with the speed, as a yaw rate from the steering does (``r = v delta / l``), instead of
    keeping that knot's coefficients down to rest; 0 at or below 0 m/s. Above ``k1`` the estimator is
    the one fitted; the ridge fit, its regularisation and ``validation_rms_`` are those of the fitted
    estimator (the samples below ``k1`` fitted on the clamped lowest knot), and ``n_parameters``
    counts the zero vertices too."""

    type = "lpv"

    def __init__(self, nu: int = 10, ny: int = 10, schedules: Sequence[tuple[str, int | Sequence[float]]] = ((SPEED, 3),),
                 features: str | FeatureSet = "raw", alphas: Sequence[float] = ridge.ALPHAS,
                 stride: int = 1, standstill: bool = False) -> None:
        self.nu = nu
        self.ny = ny
        self.schedules = tuple(schedules)
        self.features = features
        self.alphas = tuple(alphas)
        self.stride = stride
        self.standstill = standstill
        if standstill and SPEED not in [name for name, _ in self.schedules]:
            raise ValueError("lpv: standstill needs the speed schedule")

    def fit(self, dataset: Dataset, kind: SensorKind) -> LpvDVS:
        train, val = fit_split(dataset)
        feats = feature_set(kind, self.features, dataset.sample_time)
        for name, _ in self.schedules:
            if name not in SCHEDULES and name not in feats.names:
                raise ValueError(f"lpv: schedule {name!r} is not one of {', '.join(SCHEDULES)} nor a feature")
            feats = SCHEDULES[name](feats) if name in SCHEDULES else feats
        front = Frontend.for_kind(kind, feats, self.nu, self.ny)
        s = self.stride
        f = [front.feature_matrix(e) for e in train]
        w = [front.raw(e, s, fi) for e, fi in zip(train, f)]
        mean, scale = ridge.column_standardisation(w)
        self.frontend_ = front = front.with_normalisation(mean, scale)
        self.schedule_index_ = [front.features.names.index(name) for name, _ in self.schedules]
        rho = np.vstack([fi[::s, self.schedule_index_] for fi in f])
        self.knots_ = []
        for i, (name, knots) in enumerate(self.schedules):
            k = (np.linspace(*np.percentile(rho[:, i], [2, 98]), knots) if isinstance(knots, int)
                 else np.asarray(knots, float))
            if len(k) < 1 or np.any(np.diff(k) <= 0):
                raise ValueError(f"lpv: knots {k} of {name!r} must be increasing")
            if self.standstill and name == SPEED and k[0] <= 0.0:
                raise ValueError(f"lpv: with standstill the lowest fitted speed knot must be > 0 m/s, not {k[0]:g} "
                                 "(the 2nd percentile of the training speeds: give the knots)")
            self.knots_.append(k)

        phi = weights(np.vstack([fi[::s, self.schedule_index_] for fi in f]), self.knots_)
        moments = scheduled_moments(front.standardise(np.vstack(w)), phi,
                                    np.vstack([target(e, kind)[::s] for e in train]))
        del w

        def parts():
            for e in val:
                fe = front.feature_matrix(e)
                yield self._regressor(front.matrix(e, s, fe), fe[::s]), target(e, kind)[::s]
        r = ridge.fit(moments, ridge.Samples(parts) if val else None, self.alphas)
        g = r.augmented()                                   # (K (p+1) + 1, nz)
        K, p = int(np.prod([len(k) for k in self.knots_])), front.width
        blocks = g[:-1].T.reshape(-1, K, p + 1)             # (nz, K, p+1)
        self.coef_ = blocks[:, :, :p].copy()
        self.intercept_ = blocks[:, :, p] + g[-1][:, None]   # sum phi = 1: the global intercept joins each knot
        if self.standstill:
            self._add_standstill()
        self.alpha_ = r.alpha
        self.validation_rms_ = r.validation_rms
        self.outputs_ = tuple(p.name for p in kind.z)
        return self

    def _add_standstill(self) -> None:
        """Prepend the knot 0 m/s to the speed schedule, its vertices zero (see the class docstring)."""
        i = [name for name, _ in self.schedules].index(SPEED)     # its fitted knots are > 0 (fit checks)
        sizes = [len(k) for k in self.knots_]
        nz, _, p = self.coef_.shape
        coef = np.insert(self.coef_.reshape(nz, *sizes, p), 0, 0.0, axis=1 + i)
        icpt = np.insert(self.intercept_.reshape(nz, *sizes), 0, 0.0, axis=1 + i)
        self.knots_[i] = np.concatenate([[0.0], self.knots_[i]])
        self.coef_ = coef.reshape(nz, -1, p)
        self.intercept_ = icpt.reshape(nz, -1)

    def _regressor(self, ws: np.ndarray, feats: np.ndarray) -> np.ndarray:
        return scheduled(ws, weights(feats[:, self.schedule_index_], self.knots_))

    def predict(self, experiment: Experiment | pd.DataFrame) -> np.ndarray:
        f = self.frontend_.feature_matrix(experiment)
        ws = self.frontend_.matrix(experiment)
        phi = weights(f[:, self.schedule_index_], self.knots_)
        per_knot = np.einsum("np,zkp->nzk", ws, self.coef_) + self.intercept_[None]
        return np.einsum("nzk,nk->nz", per_knot, phi)

    def to_structure(self) -> dict[str, Any]:
        return {**self.structure_head(),
                "schedule": [{"feature": self.frontend_.features.names[i], "knots": [float(v) for v in k]}
                             for i, k in zip(self.schedule_index_, self.knots_)]}

    @classmethod
    def from_structure(cls, d: Mapping[str, Any]) -> LpvDVS:
        where = "structure"
        est = cls.head_from_structure(d)
        front, outputs = est.frontend_, est.outputs_
        sched = d.get("schedule")
        if not isinstance(sched, list) or not sched:
            raise FeatureError(f"{where}.schedule: must be a non-empty list of {{feature, knots}}")
        index, all_knots = [], []
        for i, sc in enumerate(sched):
            if not isinstance(sc, Mapping) or sc.get("feature") not in front.features.names:
                raise FeatureError(f"{where}.schedule[{i}].feature: must name one of the features")
            k = floats(sc.get("knots"), None, f"{where}.schedule[{i}].knots")
            if k.size < 1 or np.any(np.diff(k) <= 0):
                raise FeatureError(f"{where}.schedule[{i}].knots: must be increasing")
            index.append(front.features.names.index(sc["feature"]))
            all_knots.append(k)
        K = int(np.prod([k.size for k in all_knots]))
        coef, icpt = d.get("coefficients"), d.get("intercept")
        for key, v in (("coefficients", coef), ("intercept", icpt)):
            if not isinstance(v, list) or len(v) != len(outputs) or not all(isinstance(b, list) and len(b) == K
                                                                           for b in v):
                raise FeatureError(f"{where}.{key}: per output ({len(outputs)}) one entry per vertex ({K})")
        est.schedule_index_ = index
        est.knots_ = all_knots
        est.coef_ = np.stack([np.vstack([floats(c, front.width, f"{where}.coefficients[{i}][{j}]")
                                         for j, c in enumerate(per)]) for i, per in enumerate(coef)])
        est.intercept_ = np.vstack([floats(b, K, f"{where}.intercept[{i}]") for i, b in enumerate(icpt)])
        return est
