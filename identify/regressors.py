"""Lagged regressors of a virtual sensor: w_t = [y_t ... y_{t-ny}, u_t ... u_{t-nu}] per experiment,
built with numpy strides (no Python loop over samples)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .dataset import Dataset, Experiment
from .signals import SensorKind


def signal_matrix(experiment: Experiment, columns: Sequence[str]) -> np.ndarray:
    """The experiment's ``columns`` as an (n, len(columns)) float array."""
    return np.column_stack([experiment.column(c) for c in columns]) if columns else np.zeros((len(experiment.data), 0))


def lagged(x: np.ndarray, order: int) -> np.ndarray:
    """[x_t, x_{t-1}, ..., x_{t-order}] for every t, grouped by signal: (n, m) -> (n, m * (order + 1)); samples before the
    start repeat the first one (the signals at rest), so every sample has a regressor."""
    x = np.asarray(x, float)
    if order < 0:
        raise ValueError(f"order = {order} must be >= 0")
    pad = np.concatenate([np.repeat(x[:1], order, axis=0), x], axis=0)
    win = np.lib.stride_tricks.sliding_window_view(pad, order + 1, axis=0)  # (n, m, order+1), oldest first
    return win[:, :, ::-1].reshape(x.shape[0], -1)


def regressor(experiment: Experiment, kind: SensorKind, nu: int, ny: int) -> np.ndarray:
    """The DVS regressor of ``kind``: u lagged ``nu`` samples, y lagged ``ny`` samples."""
    u = lagged(signal_matrix(experiment, [p.column for p in kind.u]), nu)
    if not kind.y:
        return u
    return np.hstack([lagged(signal_matrix(experiment, [p.column for p in kind.y]), ny), u])


def target(experiment: Experiment, kind: SensorKind) -> np.ndarray:
    """z measured during the experiment (n, nz)."""
    return signal_matrix(experiment, [p.column for p in kind.z])


def truth(experiment: Experiment, kind: SensorKind) -> np.ndarray:
    """The plant's true value of z (n, nz), for scoring."""
    return signal_matrix(experiment, list(kind.truth))


def stack(dataset: Dataset, kind: SensorKind, nu: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """Regressors and targets of every experiment of ``dataset``, stacked."""
    ws, zs = zip(*[(regressor(e, kind, nu, ny), target(e, kind)) for e in dataset]) if len(dataset) else ((), ())
    if not ws:
        raise ValueError("stack: the dataset holds no experiment")
    return np.vstack(ws), np.vstack(zs)
