"""The linear direct virtual sensor: ``zhat_t = theta^T w_t + b`` on the standardised lagged
regressor (:mod:`.frontend`), fitted by ridge regression (:mod:`.ridge`) with the regularisation
chosen on the validation experiments.

Structure (``type`` ``"linear"``): the front end (``inputs``, ``columns``, ``features``, ``lags``,
``normalisation``), ``outputs`` (port names), ``coefficients`` (one list of ``width`` numbers per
output, on the standardised regressor), ``intercept`` (one per output) and ``alpha``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from . import ridge
from .dataset import Dataset, Experiment
from .features import FeatureError, FeatureSet, modal_features, raw_features, yaw_features
from .frontend import Frontend, floats
from .regressors import target
from .signals import SensorKind
from .structures import register


def feature_set(kind: SensorKind, features: str | FeatureSet, sample_time: float) -> FeatureSet:
    """``"raw"`` (the ports), ``"yaw"`` (ports and turn kinematics), ``"yaw-bank"`` (those and their
    low-pass bank, :func:`.features.yaw_features`), ``"modal"`` (ports and stroke x
    current per corner), ``"modal-band"`` (the force integrals of :func:`.modal.band_features`) or a
    given :class:`FeatureSet`. The filters of a named set (low-passes, derivatives, integrals) are
    discretised at ``sample_time`` [s], the data's: their time constants are those of the docs at any
    sampling, not only at 5 ms."""
    if isinstance(features, FeatureSet):
        return features
    if features == "raw":
        return raw_features(kind)
    if features == "yaw":
        return yaw_features(kind, sample_time=sample_time)
    if features == "yaw-bank":
        return yaw_features(kind, bank=True, sample_time=sample_time)
    if features == "modal":
        return modal_features(kind, sample_time=sample_time)
    if features == "modal-band":
        from .modal import band_features
        return band_features(kind, sample_time=sample_time)
    raise ValueError(f"features = {features!r}: 'raw', 'yaw', 'yaw-bank', 'modal', 'modal-band' or a FeatureSet")


def fit_split(dataset: Dataset) -> tuple[Dataset, Dataset | None]:
    """Training experiments (the ``train`` split, or all when none is labelled so) and validation ones."""
    train = dataset.split("train")
    val = dataset.split("validation")
    return (train if len(train) else dataset), (val if len(val) else None)


def moments(front: Frontend, dataset: Dataset, kind: SensorKind, stride: int = 1) -> ridge.Moments:
    return ridge.Moments.total((front.raw(e, stride), target(e, kind)[::stride]) for e in dataset)


WHERE = "structure"


def check_outputs(d: Mapping[str, Any], where: str) -> tuple[str, ...]:
    out = d.get("outputs")
    if not isinstance(out, list) or not out or not all(isinstance(o, str) for o in out):
        raise FeatureError(f"{where}.outputs: must be a non-empty list of port names")
    return tuple(out)


class FrontendStructure:
    """What the DVS structures share: a fitted front end, coefficients and intercepts per output."""

    type = ""
    frontend_: Frontend
    coef_: np.ndarray
    intercept_: np.ndarray
    alpha_: np.ndarray
    outputs_: tuple[str, ...]

    def feature_matrix(self, experiment: Experiment | pd.DataFrame) -> np.ndarray:
        """The features (n, k) the validity domain is checked on."""
        return self.frontend_.feature_matrix(experiment)

    @property
    def n_parameters(self) -> int:
        return int(sum(np.size(getattr(self, a)) for a in ("coef_", "intercept_", "ar_") if hasattr(self, a)))

    @classmethod
    def head_from_structure(cls, d: Mapping[str, Any]) -> Any:
        """An estimator of this class with the parts every DVS structure shares read from ``d`` (the
        front end, ``outputs``, ``alpha``); the caller reads its coefficients."""
        front = Frontend.from_dict(d, WHERE)
        outputs = check_outputs(d, WHERE)
        est = cls(features=front.features)  # type: ignore[call-arg]
        est.frontend_ = front
        est.outputs_ = outputs
        est.alpha_ = floats(d.get("alpha", [0.0] * len(outputs)), len(outputs), f"{WHERE}.alpha")
        est.validation_rms_ = np.full(len(outputs), np.nan)
        return est

    def rows_from_structure(self, d: Mapping[str, Any], key: str, width: int | None) -> np.ndarray:
        """``d[key]`` as one row of ``width`` numbers per output (``None``: the first row's length)."""
        v = d.get(key)
        if not isinstance(v, list) or len(v) != len(self.outputs_):
            raise FeatureError(f"{WHERE}.{key}: one list per output ({len(self.outputs_)})")
        if width is None:
            width = len(v[0]) if isinstance(v[0], list) else -1
        return np.vstack([floats(c, width, f"{WHERE}.{key}[{i}]") for i, c in enumerate(v)])

    def intercept_from_structure(self, d: Mapping[str, Any]) -> np.ndarray:
        return floats(d.get("intercept"), len(self.outputs_), f"{WHERE}.intercept")

    def structure_head(self) -> dict[str, Any]:
        return {"type": self.type, "outputs": list(self.outputs_), **self.frontend_.to_dict(),
                "coefficients": self.coef_.tolist(), "intercept": self.intercept_.tolist(),
                "alpha": [float(a) for a in self.alpha_]}


@register("linear")
class LinearDVS(FrontendStructure):
    """Linear DVS; ``nu``/``ny`` lags of the u/y features, ``alphas`` the ridge grid; the fit uses
    every ``stride``-th sample (5 ms samples are strongly correlated)."""

    type = "linear"

    def __init__(self, nu: int = 10, ny: int = 10, features: str | FeatureSet = "raw",
                 alphas: Sequence[float] = ridge.ALPHAS, stride: int = 1) -> None:
        self.nu = nu
        self.ny = ny
        self.features = features
        self.alphas = tuple(alphas)
        self.stride = stride

    def fit(self, dataset: Dataset, kind: SensorKind) -> LinearDVS:
        train, val = fit_split(dataset)
        front = Frontend.for_kind(kind, feature_set(kind, self.features, dataset.sample_time), self.nu, self.ny)
        s = self.stride
        r = ridge.fit(moments(front, train, kind, s), moments(front, val, kind, s) if val else None, self.alphas)
        self.frontend_ = front.with_normalisation(r.mean, r.scale)
        self.coef_ = r.coef.T.copy()          # (nz, p)
        self.intercept_ = np.asarray(r.intercept, float)
        self.alpha_ = r.alpha
        self.validation_rms_ = r.validation_rms
        self.outputs_ = tuple(p.name for p in kind.z)
        return self

    def predict(self, experiment: Experiment | pd.DataFrame) -> np.ndarray:
        return self.frontend_.matrix(experiment) @ self.coef_.T + self.intercept_

    def to_structure(self) -> dict[str, Any]:
        return self.structure_head()

    @classmethod
    def from_structure(cls, d: Mapping[str, Any]) -> LinearDVS:
        est = cls.head_from_structure(d)
        est.coef_ = est.rows_from_structure(d, "coefficients", est.frontend_.width)
        est.intercept_ = est.intercept_from_structure(d)
        return est
