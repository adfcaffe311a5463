"""The regressor of the DVS structures: features of the input ports, each lagged, standardised.

For feature ``f`` with ``lags[f] = L`` (-1: computed, not in the regressor) the regressor holds ``f_t, f_{t-1}, ..., f_{t-L}`` (feature by
feature, newest first; before the first sample the first sample repeats: the signals at rest), and
each regressor column ``j`` is standardised as ``(w_j - mean[j]) / scale[j]``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from .dataset import Experiment
from .features import FeatureError, FeatureSet
from .signals import SensorKind


def port_matrix(data: Experiment | pd.DataFrame, ports: Sequence[str], columns: Sequence[str]) -> np.ndarray:
    """The samples (n, len(ports)) of each port: the dataset column it reads, else the column named
    like the port; a clear error naming the port when neither is there. The dataset column comes
    first: an experiment also holds the plant's truth, whose names can be a port's (the port ``ay``
    reads ``ay_sensor``; ``ay`` is the true lateral acceleration)."""
    df = data.data if isinstance(data, Experiment) else data
    where = f"experiment {data.name!r}" if isinstance(data, Experiment) else "data"
    names = []
    for port, column in zip(ports, columns):
        if column in df.columns:
            names.append(column)
        elif port in df.columns:
            names.append(port)
        else:
            raise ValueError(f"{where}: no column for input {port!r} (looked for {port!r} and {column!r})")
    return df[names].to_numpy(float) if names else np.zeros((len(df), 0))


def lag_features(f: np.ndarray, lags: Sequence[int], stride: int = 1) -> np.ndarray:
    """Each feature column lagged its own number of samples, concatenated (as :func:`.regressors.lagged`
    of each column); only every ``stride``-th sample's row."""
    n = f.shape[0]
    width = int(sum(int(L) + 1 for L in lags if L >= 0))
    out = np.empty((len(range(0, n, stride)), width))
    col = 0
    for i, L in enumerate(int(L) for L in lags):
        if L < 0:
            continue
        pad = np.concatenate([np.repeat(f[:1, i], L), f[:, i]])
        out[:, col:col + L + 1] = np.lib.stride_tricks.sliding_window_view(pad, L + 1)[::stride, ::-1]
        col += L + 1
    return out


@dataclass(frozen=True)
class Frontend:
    """Ports -> features -> lagged regressor -> standardised regressor."""

    features: FeatureSet
    columns: tuple[str, ...]
    lags: tuple[int, ...]
    mean: np.ndarray | None = None
    scale: np.ndarray | None = None

    def __post_init__(self) -> None:
        if len(self.lags) != len(self.features.features):
            raise FeatureError(f"lags: {len(self.lags)} given for {len(self.features.features)} features")
        if any(int(L) < -1 for L in self.lags):
            raise FeatureError("lags: must be >= 0 (or -1: not in the regressor)")
        if len(self.columns) != len(self.features.ports):
            raise FeatureError("columns: one dataset column per input port")

    @classmethod
    def for_kind(cls, kind: SensorKind, features: FeatureSet, nu: int, ny: int) -> Frontend:
        col = {p.name: p.column for p in kind.inputs}
        return cls(features, tuple(col[p] for p in features.ports), features.lags(nu, ny))

    @property
    def width(self) -> int:
        return int(sum(int(L) + 1 for L in self.lags))

    def names(self) -> list[str]:
        return [f"{n}[t-{k}]" for n, L in zip(self.features.names, self.lags) for k in range(int(L) + 1)]

    def feature_matrix(self, data: Experiment | pd.DataFrame) -> np.ndarray:
        return self.features.evaluate(port_matrix(data, self.features.ports, self.columns))

    def raw(self, data: Experiment | pd.DataFrame, stride: int = 1, features: np.ndarray | None = None) -> np.ndarray:
        """The lagged regressor before standardisation (n, width), every ``stride``-th row (from the
        ``features`` already computed when given)."""
        return lag_features(self.feature_matrix(data) if features is None else features, self.lags, stride)

    def standardise(self, w: np.ndarray) -> np.ndarray:
        if self.mean is None or self.scale is None:
            raise RuntimeError("Frontend: not fitted (no normalisation)")
        return (w - self.mean) / self.scale

    def matrix(self, data: Experiment | pd.DataFrame, stride: int = 1, features: np.ndarray | None = None) -> np.ndarray:
        return self.standardise(self.raw(data, stride, features))

    def with_normalisation(self, mean: np.ndarray, scale: np.ndarray) -> Frontend:
        scale = np.where(np.asarray(scale) > 1e-12 * (1 + np.abs(mean)), scale, 1.0)
        return Frontend(self.features, self.columns, self.lags, np.asarray(mean, float), np.asarray(scale, float))

    def to_dict(self) -> dict[str, Any]:
        return {"inputs": list(self.features.ports), "columns": list(self.columns),
                "features": self.features.to_list(), "lags": [int(L) for L in self.lags],
                "normalisation": {"mean": _list(self.mean), "scale": _list(self.scale)}}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "structure") -> Frontend:
        for key in ("inputs", "columns", "features", "lags", "normalisation"):
            if key not in d:
                raise FeatureError(f"{where}: missing field {key!r}")
        feats = FeatureSet.from_list(list(d["inputs"]), d["features"], f"{where}.features")
        lags = ints(d["lags"], f"{where}.lags")
        norm = d["normalisation"]
        if not isinstance(norm, Mapping):
            raise FeatureError(f"{where}.normalisation: must be an object")
        front = cls(feats, tuple(str(c) for c in d["columns"]), lags)
        mean = floats(norm.get("mean"), front.width, f"{where}.normalisation.mean")
        scale = floats(norm.get("scale"), front.width, f"{where}.normalisation.scale")
        if np.any(scale <= 0):
            raise FeatureError(f"{where}.normalisation.scale: must be > 0")
        return Frontend(feats, front.columns, lags, mean, scale)


def _list(a: np.ndarray | None) -> list[float] | None:
    return None if a is None else [float(v) for v in np.ravel(a)]


def ints(v: Any, where: str) -> tuple[int, ...]:
    if not isinstance(v, list) or not all(isinstance(x, int) and not isinstance(x, bool) for x in v):
        raise FeatureError(f"{where}: must be a list of integers")
    return tuple(v)


def floats(v: Any, n: int | None, where: str) -> np.ndarray:
    """A list of ``n`` finite numbers (any length when ``n`` is None)."""
    if not isinstance(v, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise FeatureError(f"{where}: must be a list of numbers")
    a = np.asarray(v, float)
    if n is not None and a.size != n:
        raise FeatureError(f"{where}: {a.size} values, expected {n}")
    if not np.all(np.isfinite(a)):
        raise FeatureError(f"{where}: values must be finite")
    return a
