"""Nonlinear set membership (NSM) virtual sensor, Milanese & Novara (Automatica 40, 2004).

Prior: every output j of the unknown map f from the normalised regressor w to z is Lipschitz,
``|f_j(w1) - f_j(w2)| <= gamma_j ||w1 - w2||`` (Euclidean norm), and the data are z_k = f(w_k) + d_k with
``|d_kj| <= epsilon_j``. The functions consistent with prior and data lie between

    upper_j(w) = min_k [z_kj + epsilon_j + gamma_j ||w - w_k||]
    lower_j(w) = max_k [z_kj - epsilon_j - gamma_j ||w - w_k||]

The central estimate (upper + lower) / 2 has the smallest worst-case error of every estimate
(and any estimate consistent with the data is within twice it); (upper - lower) / 2 is its
pointwise worst-case error bound.

In practice (:class:`NSMEstimator`):

- a **linear prior** carries the (mostly linear) kinematics and NSM identifies only its residual:
  either ridge least squares on a lagged regressor fitted inside, or a given base estimator of the
  structure registry whose prediction is subtracted;
- the NSM regressor ``[y_t .. y_t-ny, u_t .. u_t-nu]`` is normalised, ``(w - mean) @ transform``, both
  stored in the structure: column by column (standard deviations) or whitened (:func:`normalisation`);
- **epsilon and gamma from the data** (:func:`estimate_gamma_epsilon`): for each output, gamma(eps) =
  max over pairs (|z_i - z_j| - 2 eps) / ||w_i - w_j||, the pairs being every sample of a random
  subsample with its ``neighbours`` nearest neighbours in the whole training set (scipy cKDTree:
  close pairs resolve the noise) and as many random partners (they see the slope at every scale,
  so gamma(eps) has a long shallow part once eps covers the noise), on a grid of eps; eps is the
  knee of that decreasing curve (the grid point farthest below the chord between its ends, both axes
  scaled to [0, 1]): below it gamma explodes to explain the noise (slope -2 / distance of the closest
  pairs), above it eps only loosens the bound (noise-free data give a curve without a knee: eps = 0);
- a **reduced data set** (:func:`reduce_points`) keeps one evaluation cheap: at most ``max_points``
  samples, the first quarter by farthest-point (k-centres) sampling so that the regressor domain is
  covered, the rest greedily where the current central estimate errs most. The bounds computed from
  a subset of the data stay valid (every sample satisfies the same prior), only looser.

One evaluation is a linear scan over the reduced set: N * (dim + 2) multiply-adds and N square
roots per output. The observer FMU's C engine does exactly that scan (no tree), so ``max_points``
times the regressor dimension is what sizes its cost (2000 points x 30 dimensions is 60 000
multiply-adds, a few tens of microseconds). :meth:`NSMEstimator.predict` is the same scan,
vectorised over samples in chunks.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from .dataset import Dataset, Experiment
from .linear import fit_split
from .regressors import regressor, target
from .signals import SensorKind, kind as sensor_kind
from .structures import from_structure as structure_from_dict
from .structures import register

TYPE = "nsm"
CHUNK = 256


# ---- the set-membership bounds -----------------------------------------------------------------------

def _distances(w: np.ndarray, points: np.ndarray) -> np.ndarray:
    """||w_i - p_k|| for every row i of w and k of points: (n, N) (a C loop, no BLAS threads)."""
    return cdist(w, points)


def bounds(w: np.ndarray, points: np.ndarray, z: np.ndarray, gamma: np.ndarray, epsilon: np.ndarray,
           chunk: int = CHUNK) -> tuple[np.ndarray, np.ndarray]:
    """The optimal bounds (lower, upper), each (n, nz), of every function consistent with the data
    (``points`` (N, d), ``z`` (N, nz)) and the prior (``gamma``, ``epsilon`` per output) at the rows of ``w``."""
    w, points, z = np.atleast_2d(w), np.atleast_2d(points), np.asarray(z, float).reshape(len(points), -1)
    gamma, epsilon = np.asarray(gamma, float).ravel(), np.asarray(epsilon, float).ravel()
    lo = np.empty((len(w), z.shape[1]))
    up = np.empty_like(lo)
    for s in range(0, len(w), chunk):
        d = _distances(w[s:s + chunk], points)                         # (c, N)
        buf = np.empty_like(d)
        for j in range(z.shape[1]):
            np.multiply(d, gamma[j], out=buf)
            np.add(buf, z[:, j], out=buf)
            up[s:s + chunk, j] = buf.min(axis=1) + epsilon[j]
            np.multiply(d, -gamma[j], out=buf)
            np.add(buf, z[:, j], out=buf)
            lo[s:s + chunk, j] = buf.max(axis=1) - epsilon[j]
    return lo, up


def central(w: np.ndarray, points: np.ndarray, z: np.ndarray, gamma: np.ndarray, epsilon: np.ndarray,
            chunk: int = CHUNK) -> tuple[np.ndarray, np.ndarray]:
    """The central estimate (upper + lower) / 2 and its worst-case error bound (upper - lower) / 2."""
    lo, up = bounds(w, points, z, gamma, epsilon, chunk)
    return 0.5 * (up + lo), 0.5 * (up - lo)


# ---- gamma and epsilon from the data --------------------------------------------------------------------

def neighbour_pairs(w: np.ndarray, samples: int = 5000, neighbours: int = 10,
                    seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs (i, j, ||w_i - w_j||): ``samples`` random points, each with its ``neighbours`` nearest
    neighbours in all of ``w`` (they resolve the noise, epsilon) and as many random partners (they
    see the function's slope at every scale, gamma); coincident points left out."""
    rng = np.random.default_rng(seed)
    n = len(w)
    q = rng.choice(n, size=min(samples, n), replace=False)
    k = min(neighbours + 1, n)
    dist, idx = cKDTree(w).query(w[q], k=k)
    dist, idx = np.atleast_2d(dist.reshape(len(q), -1)), np.atleast_2d(idx.reshape(len(q), -1))
    far = rng.integers(0, n, (len(q), neighbours))
    i = np.concatenate([np.repeat(q, k), np.repeat(q, neighbours)])
    j = np.concatenate([idx.ravel(), far.ravel()])
    d = np.concatenate([dist.ravel(), np.linalg.norm(w[np.repeat(q, neighbours)] - w[far.ravel()], axis=1)])
    keep = (d > 1e-12) & (j != i)
    return i[keep], j[keep], d[keep]


def gamma_curve(dz: np.ndarray, d: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """gamma(eps) = max over pairs of (|dz| - 2 eps)/d, at least 0, for every eps of the grid."""
    ratio = (np.abs(dz)[None, :] - 2.0 * np.asarray(eps)[:, None]) / d[None, :]
    return np.maximum(np.max(ratio, axis=1), 0.0)


KNEE_DEPTH = 0.5
"""A knee must lie at least this far below the chord (scaled units); a shallower curve has none."""


def knee(x: np.ndarray, y: np.ndarray) -> int:
    """Index of the knee of a decreasing curve: the point farthest below the chord from its first
    to its last point, both axes scaled to [0, 1]; 0 when no point is ``KNEE_DEPTH`` below it (a
    curve with no steep start: gamma(eps) of noise-free data)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    xs = (x - x[0]) / (x[-1] - x[0]) if x[-1] != x[0] else np.zeros_like(x)
    span = y[0] - y[-1]
    ys = (y - y[-1]) / span if span > 0 else np.zeros_like(y)
    depth = 1.0 - xs - ys
    k = int(np.argmax(depth))
    return k if depth[k] >= KNEE_DEPTH else 0


def estimate_gamma_epsilon(w: np.ndarray, z: np.ndarray, samples: int = 5000, neighbours: int = 10,
                           grid: int = 200, seed: int = 0) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """gamma and epsilon per output of z (see the module docstring), and the curves they came from."""
    z = np.asarray(z, float).reshape(len(w), -1)
    i, j, d = neighbour_pairs(w, samples, neighbours, seed)
    if d.size == 0:
        raise ValueError("estimate_gamma_epsilon: every regressor sample is the same point")
    gammas, epss, curves = [], [], []
    for c in range(z.shape[1]):
        dz = z[i, c] - z[j, c]
        top = 0.5 * float(np.max(np.abs(dz)))
        eps = np.linspace(0.0, top, grid)
        g = gamma_curve(dz, d, eps)
        k = knee(eps, g)
        gammas.append(float(g[k]))
        epss.append(float(eps[k]))
        curves.append({"epsilon": eps.tolist(), "gamma": g.tolist()})
    return np.array(gammas), np.array(epss), {"pairs": int(d.size), "curves": curves}


# ---- the reduced data set ------------------------------------------------------------------------------

def reduce_points(w: np.ndarray, z: np.ndarray, gamma: np.ndarray, epsilon: np.ndarray, max_points: int,
                  pool: int = 40000, seed: int = 0, farthest: float = 0.25) -> np.ndarray:
    """Indices of at most ``max_points`` samples of (w, z): from a random pool, the fraction ``farthest``
    by farthest-point sampling (each new point the one farthest from those chosen), then greedily the
    pool sample where the central estimate of the chosen set errs most (in units of epsilon)."""
    n = len(w)
    z = np.asarray(z, float).reshape(n, -1)
    rng = np.random.default_rng(seed)
    cand = rng.choice(n, size=min(pool, n), replace=False) if n > pool else np.arange(n)
    wc, zc = w[cand], z[cand]
    m = min(max_points, len(cand))
    gamma = np.asarray(gamma, float)
    scale = np.maximum(np.asarray(epsilon, float), 1e-12 + 1e-9 * np.std(zc, axis=0))
    chosen = np.empty(m, dtype=int)
    mind = np.full(len(cand), np.inf)
    up = np.full(zc.shape, np.inf)
    lo = np.full(zc.shape, -np.inf)
    first = int(np.argmin(np.sum((wc - wc.mean(axis=0)) ** 2, axis=1)))
    n_far = max(1, int(round(farthest * m)))
    nxt = first
    for k in range(m):
        chosen[k] = nxt
        d = np.sqrt(np.sum((wc - wc[nxt]) ** 2, axis=1))
        mind = np.minimum(mind, d)
        g = d[:, None] * gamma[None, :]
        up = np.minimum(up, zc[nxt] + g)
        lo = np.maximum(lo, zc[nxt] - g)
        if k + 1 < n_far:
            nxt = int(np.argmax(mind))
        else:
            err = np.max(np.abs(zc - 0.5 * (up + lo)) / scale, axis=1)
            err[chosen[:k + 1]] = -1.0
            nxt = int(np.argmax(err))
    return cand[np.unique(chosen)]


# ---- the estimator ----------------------------------------------------------------------------------------

def strided_regressor(experiment: Experiment, kind: SensorKind, nu: int, ny: int, stride: int) -> np.ndarray:
    """[y_t, y_t-s .. y_t-ny*s, u_t, u_t-s .. u_t-nu*s] (s = ``stride``): the lagged regressor of
    :func:`.regressors.regressor` keeping every ``stride``-th lag, so few columns span a longer memory."""
    w = regressor(experiment, kind, nu * stride, ny * stride)
    if stride == 1:
        return w
    groups = [(ny, len(kind.y))] if kind.y else []
    cols, start = [], 0
    for order, count in groups + [(nu, len(kind.u))]:
        for _ in range(count):
            cols.extend(start + stride * np.arange(order + 1))
            start += order * stride + 1
    return w[:, cols]


def normalisation(w: np.ndarray, method: str) -> tuple[np.ndarray, np.ndarray]:
    """(mean, transform) so that (w - mean) @ transform is the normalised regressor: ``"std"`` divides
    each column by its standard deviation; ``"whiten"`` scales every principal direction of the training
    regressor to unit variance (small differences of large, correlated signals, such as the left/right
    wheel speeds, then count as much as their common part)."""
    mean = w.mean(axis=0)
    if method == "std":
        std = w.std(axis=0)
        return mean, np.diag(1.0 / np.where(std > 0, std, 1.0))
    if method == "whiten":
        val, vec = np.linalg.eigh(np.cov(w - mean, rowvar=False).reshape(w.shape[1], w.shape[1]))
        val = np.maximum(val, 1e-12 * max(float(val.max()), 1e-300))
        return mean, vec / np.sqrt(val)
    raise ValueError(f"normalise = {method!r} must be 'std' or 'whiten'")


def _ridge(w: np.ndarray, z: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Ridge least squares z ~ w coef^T + intercept on standardised columns (penalty alpha per sample),
    returned in raw units: coef (nz, d), intercept (nz,)."""
    mean, scale = w.mean(axis=0), w.std(axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    x = (w - mean) / scale
    zm = z.mean(axis=0)
    a = x.T @ x + alpha * len(x) * np.eye(x.shape[1])
    theta = np.linalg.solve(a, x.T @ (z - zm))                       # (d, nz)
    coef = (theta / scale[:, None]).T
    return coef, zm - coef @ mean


def structure_sensor(d: Any, type_name: str) -> SensorKind:
    """The sensor kind of a structure section of type ``type_name``; errors name the field."""
    if not isinstance(d, Mapping) or d.get("type") != type_name:
        raise ValueError(f"structure.type must be {type_name!r}")
    try:
        return sensor_kind(d.get("sensor"))
    except ValueError as exc:
        raise ValueError(f"structure.sensor: {exc}") from None


def array_field(d: Mapping[str, Any], key: str, where: str, ndim: int) -> np.ndarray:
    """Field ``key`` of a structure section as a finite ``ndim``-D float array; errors name ``where.key``."""
    if key not in d:
        raise ValueError(f"{where}: missing field {key!r}")
    try:
        a = np.asarray(d[key], dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{where}.{key}: not an array of numbers") from None
    if a.ndim != ndim or not np.all(np.isfinite(a)):
        raise ValueError(f"{where}.{key}: expected a finite {ndim}-D array, got shape {a.shape}")
    return a


def _order(d: Mapping[str, Any], key: str, where: str) -> int:
    v = d.get(key)
    if not isinstance(v, int) or isinstance(v, bool) or v < 0:
        raise ValueError(f"{where}.{key} = {v!r} must be an integer >= 0")
    return v


@register(TYPE)
class NSMEstimator:
    """NSM virtual sensor on the residual of a linear prior (see the module docstring).

    ``prior``: ``"ridge"`` (fitted inside on the regressor of orders ``prior_nu``, ``prior_ny``, penalty
    ``alpha``), ``"none"``, or a fitted estimator of the structure registry (its prediction is the prior).
    ``gamma``/``epsilon`` given (per output, or one number) skip their estimation.
    """

    def __init__(self, nu: int = 2, ny: int = 2, stride: int = 10, prior: str | Any = "ridge", prior_nu: int = 10,
                 prior_ny: int = 10, prior_stride: int = 2, alpha: float = 1e-6, max_points: int = 2000,
                 pool: int = 40000, gamma: float | Sequence[float] | None = None,
                 epsilon: float | Sequence[float] | None = None, pair_samples: int = 5000, neighbours: int = 10,
                 normalise: str = "std", farthest: float = 1.0, seed: int = 0) -> None:
        self.nu, self.ny = nu, ny
        self.prior = prior
        self.prior_nu, self.prior_ny, self.alpha = prior_nu, prior_ny, alpha
        self.max_points, self.pool = max_points, pool
        self.gamma, self.epsilon = gamma, epsilon
        self.pair_samples, self.neighbours, self.seed = pair_samples, neighbours, seed
        self.normalise, self.farthest = normalise, farthest
        self.stride, self.prior_stride = stride, prior_stride

    # -- the pieces of predict ------------------------------------------------------------------------
    def _prior(self, experiment: Experiment) -> np.ndarray:
        n = len(experiment.data)
        if self.prior_kind_ == "none":
            return np.zeros((n, len(self.kind_.z)))
        if self.prior_kind_ == "ridge":
            w = strided_regressor(experiment, self.kind_, self.prior_nu_, self.prior_ny_, self.prior_stride_)
            return w @ self.prior_coef_.T + self.prior_intercept_
        return np.asarray(self.base_.predict(experiment), float).reshape(n, -1)

    def _normalised(self, experiment: Experiment) -> np.ndarray:
        w = strided_regressor(experiment, self.kind_, self.nu_, self.ny_, self.stride_)
        return (w - self.mean_) @ self.transform_

    @property
    def n_parameters(self) -> int:
        """The numbers the estimate is made of: the reduced set's points and values, gamma and epsilon,
        and the ridge prior's coefficients (a nested estimator's own are not counted)."""
        parts = ("points_", "values_", "gamma_", "epsilon_", "prior_coef_", "prior_intercept_")
        return int(sum(np.size(getattr(self, a)) for a in parts if hasattr(self, a)))

    def predict_bounds(self, experiment: Experiment) -> tuple[np.ndarray, np.ndarray]:
        """The central estimate (n, nz) and its pointwise worst-case error bound (n, nz)."""
        zc, half = central(self._normalised(experiment), self.points_, self.values_, self.gamma_, self.epsilon_)
        return self._prior(experiment) + zc, half

    def predict(self, experiment: Experiment) -> np.ndarray:
        return self.predict_bounds(experiment)[0]

    def predict_bound(self, experiment: Experiment) -> np.ndarray:
        """The pointwise worst-case error bound (n, nz) of :meth:`predict` (the spec's ``structure`` bound)."""
        return self.predict_bounds(experiment)[1]

    # -- fit --------------------------------------------------------------------------------------------
    def fit(self, dataset: Dataset, kind: SensorKind) -> NSMEstimator:
        """Identify on the dataset's ``train`` experiments (all of them when none is labelled so)."""
        if len(dataset) == 0:
            raise ValueError("NSMEstimator.fit: the dataset holds no experiment")
        self.kind_ = kind
        dataset = fit_split(dataset)[0]      # validation experiments stay out of the fit (they score it)
        self.nu_, self.ny_ = int(self.nu), int(self.ny) if kind.y else 0
        self.stride_, self.prior_stride_ = int(self.stride), int(self.prior_stride)
        if self.stride_ < 1 or self.prior_stride_ < 1:
            raise ValueError(f"NSMEstimator: stride = {self.stride} and prior_stride = {self.prior_stride} must be >= 1")
        experiments = list(dataset)
        z = np.vstack([target(e, kind) for e in experiments])
        if isinstance(self.prior, str):
            if self.prior not in ("ridge", "none"):
                raise ValueError(f"NSMEstimator: prior = {self.prior!r} must be 'ridge', 'none' or an estimator")
            self.prior_kind_ = self.prior
            if self.prior == "ridge":
                self.prior_nu_, self.prior_ny_ = int(self.prior_nu), int(self.prior_ny) if kind.y else 0
                wp = np.vstack([strided_regressor(e, kind, self.prior_nu_, self.prior_ny_, self.prior_stride_)
                                for e in experiments])
                self.prior_coef_, self.prior_intercept_ = _ridge(wp, z, self.alpha)
        else:
            self.prior_kind_, self.base_ = "structure", self.prior
        residual = z - np.vstack([self._prior(e) for e in experiments])
        w = np.vstack([strided_regressor(e, kind, self.nu_, self.ny_, self.stride_) for e in experiments])
        self.mean_, self.transform_ = normalisation(w, self.normalise)
        w = (w - self.mean_) @ self.transform_
        nz = residual.shape[1]
        if self.gamma is None or self.epsilon is None:
            g, e, self.curves_ = estimate_gamma_epsilon(w, residual, self.pair_samples, self.neighbours,
                                                        seed=self.seed)
        self.gamma_ = np.broadcast_to(np.asarray(self.gamma, float), (nz,)).copy() if self.gamma is not None else g
        self.epsilon_ = (np.broadcast_to(np.asarray(self.epsilon, float), (nz,)).copy()
                         if self.epsilon is not None else e)
        keep = reduce_points(w, residual, self.gamma_, self.epsilon_, self.max_points, self.pool, self.seed,
                             self.farthest)
        self.points_, self.values_ = w[keep], residual[keep]
        return self

    # -- structure --------------------------------------------------------------------------------------
    def to_structure(self) -> dict[str, Any]:
        if self.prior_kind_ == "ridge":
            prior: dict[str, Any] = {"type": "linear", "nu": self.prior_nu_, "ny": self.prior_ny_,
                                     "stride": self.prior_stride_,
                                     "coef": self.prior_coef_.tolist(), "intercept": self.prior_intercept_.tolist()}
        elif self.prior_kind_ == "none":
            prior = {"type": "none"}
        else:
            prior = {"type": "structure", "structure": self.base_.to_structure()}
        return {"type": TYPE, "sensor": self.kind_.name, "nu": self.nu_, "ny": self.ny_, "stride": self.stride_,
                "norm": "euclidean", "normalisation": {"mean": self.mean_.tolist(), "transform": self.transform_.tolist()},
                "prior": prior, "gamma": self.gamma_.tolist(), "epsilon": self.epsilon_.tolist(),
                "points": self.points_.tolist(), "values": self.values_.tolist()}

    @classmethod
    def from_structure(cls, d: Mapping[str, Any]) -> NSMEstimator:
        where = "structure"
        kind = structure_sensor(d, TYPE)
        if d.get("norm", "euclidean") != "euclidean":
            raise ValueError(f"{where}.norm = {d.get('norm')!r}: only 'euclidean' is supported")
        est = cls(nu=_order(d, "nu", where), ny=_order(d, "ny", where))
        est.kind_, est.nu_, est.ny_ = kind, est.nu, est.ny
        est.stride_ = _order(d, "stride", where)
        if est.stride_ < 1:
            raise ValueError(f"{where}.stride = {est.stride_} must be >= 1")
        dim = (len(kind.u) * (est.nu_ + 1) + len(kind.y) * (est.ny_ + 1))
        norm = d.get("normalisation")
        if not isinstance(norm, Mapping):
            raise ValueError(f"{where}.normalisation: missing or not an object")
        est.mean_ = array_field(norm, "mean", f"{where}.normalisation", 1)
        est.transform_ = array_field(norm, "transform", f"{where}.normalisation", 2)
        if est.mean_.shape != (dim,) or est.transform_.shape != (dim, dim):
            raise ValueError(f"{where}.normalisation: mean must be {dim} numbers and transform ({dim}, {dim}), "
                             f"got {est.mean_.shape} and {est.transform_.shape}")
        nz = len(kind.z)
        est.gamma_, est.epsilon_ = array_field(d, "gamma", where, 1), array_field(d, "epsilon", where, 1)
        for key, v in (("gamma", est.gamma_), ("epsilon", est.epsilon_)):
            if v.shape != (nz,) or np.any(v < 0):
                raise ValueError(f"{where}.{key}: expected {nz} numbers >= 0")
        est.points_, est.values_ = array_field(d, "points", where, 2), array_field(d, "values", where, 2)
        if est.points_.shape[1] != dim or est.values_.shape != (len(est.points_), nz) or len(est.points_) == 0:
            raise ValueError(f"{where}.points/values: expected (N, {dim}) and (N, {nz}) with N >= 1, got "
                             f"{est.points_.shape} and {est.values_.shape}")
        prior = d.get("prior")
        if not isinstance(prior, Mapping):
            raise ValueError(f"{where}.prior: missing or not an object")
        ptype = prior.get("type")
        if ptype == "linear":
            est.prior_kind_ = "ridge"
            est.prior_nu_, est.prior_ny_ = _order(prior, "nu", f"{where}.prior"), _order(prior, "ny", f"{where}.prior")
            est.prior_stride_ = _order(prior, "stride", f"{where}.prior")
            if est.prior_stride_ < 1:
                raise ValueError(f"{where}.prior.stride = {est.prior_stride_} must be >= 1")
            pdim = len(kind.u) * (est.prior_nu_ + 1) + len(kind.y) * (est.prior_ny_ + 1)
            est.prior_coef_ = array_field(prior, "coef", f"{where}.prior", 2)
            est.prior_intercept_ = array_field(prior, "intercept", f"{where}.prior", 1)
            if est.prior_coef_.shape != (nz, pdim) or est.prior_intercept_.shape != (nz,):
                raise ValueError(f"{where}.prior: coef must be ({nz}, {pdim}) and intercept {nz} numbers")
        elif ptype == "none":
            est.prior_kind_ = "none"
        elif ptype == "structure":
            est.prior_kind_ = "structure"
            est.base_ = structure_from_dict(prior.get("structure"))  # type: ignore[arg-type]
        else:
            raise ValueError(f"{where}.prior.type = {ptype!r} must be 'linear', 'none' or 'structure'")
        est.prior = est.prior_kind_ if est.prior_kind_ != "structure" else est.base_
        return est
