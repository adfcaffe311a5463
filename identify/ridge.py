"""Ridge regression on standardised regressors from accumulated moments, with the regularisation
chosen on validation data.

The data enter only through their moments (:class:`Moments`: ``sum [w 1]^T [w 1]``, ``sum [w 1]^T z``,
``sum z^2``), accumulated experiment by experiment, so a long campaign never needs its whole regressor
matrix in memory. With ``mu``/``s`` the training mean and standard deviation of each regressor column,
the fit solves ``(C + alpha I) theta = c`` per output, ``C`` the correlation matrix of the standardised
regressors and ``c`` their covariance with z, and the estimate is ``zhat = ((w - mu) / s) theta + zbar``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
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
        acc: Moments | None = None
        for w, z in parts:
            m = cls.of(w[::stride], z[::stride])
            acc = m if acc is None else Moments(acc.aa + m.aa, acc.az + m.az, acc.zz + m.zz)
        if acc is None:
            raise ValueError("ridge: no data to fit")
        return acc

    @property
    def n(self) -> float:
        return float(self.aa[-1, -1])

    def sse(self, gamma: np.ndarray) -> np.ndarray:
        """Sum of squared errors of ``zhat = [w, 1] gamma`` per output."""
        return self.zz - 2 * np.sum(gamma * self.az, axis=0) + np.sum(gamma * (self.aa @ gamma), axis=0)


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


def fit(train: Moments, validation: Moments | None = None, alphas: Sequence[float] = ALPHAS) -> RidgeFit:
    """Ridge fit on ``train``; each output's alpha is the one with the least validation error
    (the smallest alpha of the grid without validation data)."""
    n = train.n
    mean, scale = standardisation(train)
    zbar = train.az[-1] / n
    cov = train.aa[:-1, :-1] / n - np.outer(mean, mean)
    corr = cov / np.outer(scale, scale)
    c = (train.az[:-1] / n - np.outer(mean, zbar)) / scale[:, None]
    nz = c.shape[1]
    best = np.full(nz, np.inf)
    coef = np.zeros_like(c)
    alpha = np.full(nz, float(alphas[0]))
    eye = np.eye(len(corr))
    for a in alphas:
        theta = linalg.solve(corr + a * eye, c, assume_a="pos")
        if validation is None:
            coef, alpha = theta, np.full(nz, float(a))
            break
        cand = RidgeFit(mean, scale, theta, zbar, np.full(nz, a), np.full(nz, np.nan))
        sse = validation.sse(cand.augmented())
        better = sse < best
        best = np.where(better, sse, best)
        coef[:, better] = theta[:, better]
        alpha[better] = a
    vrms = np.sqrt(np.maximum(best, 0) / validation.n) if validation is not None else np.full(nz, np.nan)
    return RidgeFit(mean, scale, coef, zbar, alpha, vrms)
