"""Ridge regression on standardised regressors from accumulated moments, with the regularisation
chosen on validation data.

The data enter only through their moments (:class:`Moments`: ``sum [w 1]^T [w 1]``, ``sum [w 1]^T z``,
``sum z^2``), accumulated experiment by experiment, so a long campaign never needs its whole regressor
matrix in memory. With ``mu``/``s`` the training mean and standard deviation of each regressor column,
the fit solves ``(C + alpha I) theta = c`` per output, ``C`` the correlation matrix of the standardised
regressors and ``c`` their covariance with z, and the estimate is ``zhat = ((w - mu) / s) theta + zbar``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import linalg

ALPHAS: tuple[float, ...] = (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1)
"""Default ridge grid (relative to the unit variance of each standardised regressor)."""


@dataclass
class Moments:
    """Sums over samples of the augmented regressor ``a = [w, 1]`` and the targets z."""

    aa: np.ndarray
    az: np.ndarray
    zz: np.ndarray

    @classmethod
    def of(cls, w: np.ndarray, z: np.ndarray) -> Moments:
        a = np.hstack([w, np.ones((len(w), 1))])
        return cls(a.T @ a, a.T @ z, np.sum(z * z, axis=0))

    @classmethod
    def total(cls, parts: Iterable[tuple[np.ndarray, np.ndarray]], stride: int = 1) -> Moments:
        """The moments of every (w, z) part, using every ``stride``-th sample."""
        return cls.sum(cls.of(w[::stride], z[::stride]) for w, z in parts)

    @classmethod
    def sum(cls, parts: Iterable[Moments]) -> Moments:
        acc: Moments | None = None
        for m in parts:
            acc = m if acc is None else Moments(acc.aa + m.aa, acc.az + m.az, acc.zz + m.zz)
        if acc is None:
            raise ValueError("ridge: no data to fit")
        return acc

    @property
    def n(self) -> float:
        return float(self.aa[-1, -1])

    def sse(self, gamma: np.ndarray) -> np.ndarray:
        """Sum of squared errors of ``zhat = [w, 1] gamma`` per output (``gamma`` may hold several
        candidates side by side: r times as many columns as outputs)."""
        r = gamma.shape[1] // self.az.shape[1]
        return (np.tile(self.zz, r) - 2 * np.sum(gamma * np.tile(self.az, r), axis=0)
                + np.sum(gamma * (self.aa @ gamma), axis=0))


@dataclass(frozen=True)
class RidgeFit:
    """Standardisation, coefficients on the standardised regressors and the chosen alphas."""

    mean: np.ndarray
    scale: np.ndarray
    coef: np.ndarray        # (p, nz), on standardised regressors
    intercept: np.ndarray   # (nz,)
    alpha: np.ndarray       # (nz,)
    validation_rms: np.ndarray  # (nz,) nan without validation data

    def augmented(self) -> np.ndarray:
        """gamma with ``zhat = [w, 1] gamma`` on the raw regressor."""
        beta = self.coef / self.scale[:, None]
        return np.vstack([beta, self.intercept - self.mean @ beta])


def standardisation(m: Moments) -> tuple[np.ndarray, np.ndarray]:
    n = m.n
    mean = m.aa[:-1, -1] / n
    var = np.diag(m.aa)[:-1] / n - mean ** 2
    scale = np.sqrt(np.maximum(var, 0.0))
    return mean, np.where(scale > 1e-12 * (1.0 + np.abs(mean)), scale, 1.0)


class Samples:
    """Validation data as the samples themselves: ``parts()`` yields each experiment's (w, z) again
    (cheaper than their moments when the regressor is wide: the errors of every candidate cost one
    product per experiment instead of a Gram matrix)."""

    def __init__(self, parts: Callable[[], Iterable[tuple[np.ndarray, np.ndarray]]]) -> None:
        self.parts = parts
        self._n: float | None = None

    def sse(self, gamma: np.ndarray) -> np.ndarray:
        total, n = 0.0, 0
        for w, z in self.parts():
            e = w @ gamma[:-1] + gamma[-1] - np.tile(z, gamma.shape[1] // z.shape[1])
            total = total + np.sum(e * e, axis=0)
            n += len(w)
        self._n = float(n)
        return np.asarray(total)

    @property
    def n(self) -> float:
        if self._n is None:
            self._n = float(sum(len(w) for w, _ in self.parts()))
        return self._n


def column_standardisation(parts: Iterable[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`standardisation` of the stacked ``parts`` from their sums and sums of squares only."""
    n, s1, s2 = 0, 0.0, 0.0
    for w in parts:
        n, s1, s2 = n + len(w), s1 + w.sum(axis=0), s2 + np.einsum("ij,ij->j", w, w)
    if n == 0:
        raise ValueError("ridge: no data to fit")
    aa = np.zeros((np.size(s1) + 1, np.size(s1) + 1))
    aa[:-1, -1], aa[-1, -1] = s1, n
    aa[np.arange(np.size(s1)), np.arange(np.size(s1))] = s2
    return standardisation(Moments(aa, np.zeros((len(aa), 1)), np.zeros(1)))


def fit(train: Moments, validation: Moments | Samples | None = None, alphas: Sequence[float] = ALPHAS) -> RidgeFit:
    """Ridge fit on ``train``; each output's alpha is the one with the least validation error
    (the smallest alpha of the grid without validation data)."""
    n = train.n
    mean, scale = standardisation(train)
    zbar = train.az[-1] / n
    cov = train.aa[:-1, :-1] / n - np.outer(mean, mean)
    corr = cov / np.outer(scale, scale)
    c = (train.az[:-1] / n - np.outer(mean, zbar)) / scale[:, None]
    nz = c.shape[1]
    if validation is None:
        a = float(alphas[0])
        theta = linalg.solve(corr + a * np.eye(len(corr)), c, assume_a="pos")
        return RidgeFit(mean, scale, theta, zbar, np.full(nz, a), np.full(nz, np.nan))
    # every alpha of the grid (a Cholesky factor each: cheaper than one eigendecomposition for a grid
    # of this size), then the validation errors of all of them at once
    eye = np.eye(len(corr))
    thetas = [linalg.cho_solve(linalg.cho_factor(corr + a * eye, check_finite=False), c, check_finite=False)
              for a in alphas]                                                   # each (p, nz)
    cand = RidgeFit(mean, scale, np.hstack(thetas), np.tile(zbar, len(alphas)), np.zeros(0), np.zeros(0))
    sse = validation.sse(cand.augmented()).reshape(len(alphas), nz)
    best = np.argmin(sse, axis=0)
    coef = np.column_stack([thetas[b][:, k] for k, b in enumerate(best)])
    alpha = np.asarray([float(alphas[b]) for b in best])
    vrms = np.sqrt(np.maximum(sse[best, np.arange(nz)], 0) / validation.n)
    return RidgeFit(mean, scale, coef, zbar, alpha, vrms)
