"""`vsensor evaluate`: observer specs (and, on request, the two-step baselines fitted on the same
training data) scored on a dataset's test experiments, with the tables and the figures."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import forked
from .dataset import Dataset, Experiment
from .evaluate import Predictor, score_table, write_tables
from .plots import estimate_plot
from .select import for_sensor
from .signals import MODAL, SensorKind, kind as sensor_kind
from .spec import ObserverSpec, predict

#: test experiments drawn like the seed's figures 3 to 5, by tag
FIGURE_TAGS = {"yaw-rate": ("step", "reversal", "sine_with_dwell", "radius_mismatch", "bank"),
               "modal": ("road", "bump")}


def spec_predictor(spec: ObserverSpec) -> Predictor:
    est = spec.estimator()
    names = [p.name for p in spec.outputs]

    def run(e: Experiment) -> np.ndarray:
        return predict(spec, e, est)[names].to_numpy(float)
    return run


def spec_label(spec: ObserverSpec, path: Path | None = None) -> str:
    selected = spec.selection.get("selected") if isinstance(spec.selection, dict) else None
    return f"DVS {selected or spec.structure.get('type', '?')}" + (f" [{path.stem}]" if path else "")


def two_step_estimators(kind: SensorKind) -> dict[str, object]:
    """The two-step baselines (model + Kalman filter) for ``kind``: identified, and with the plant's
    exact parameters (the perfect-model filter)."""
    from .twostep.ride import RideKalman
    from .twostep.yaw_filters import SingleTrackEKF, SingleTrackKalman
    if kind is MODAL or kind.name == MODAL.name:
        return {"two-step ride KF (data sheet)": RideKalman("identified"),
                "perfect-model ride KF (exact)": RideKalman("exact")}
    return {"two-step KF (identified)": SingleTrackKalman("identified"),
            "perfect-model KF (exact)": SingleTrackKalman("exact"),
            "two-step EKF (identified)": SingleTrackEKF("identified"),
            "perfect-model EKF (exact)": SingleTrackEKF("exact")}


@dataclass
class FittedBaseline:
    """A fitted two-step baseline as a predictor, with its estimates of the experiments it was asked
    for computed where it was fitted (the extended filters run them together). The estimates are
    looked up by experiment name (and length): they hold for the dataset it was fitted on; any other
    experiment is estimated when asked."""

    estimator: Any
    estimates: dict[str, np.ndarray] = field(default_factory=dict)
    fitted_in: int = 0
    """The process it was fitted and ran in."""

    def __call__(self, experiment: Experiment) -> np.ndarray:
        z = self.estimates.get(experiment.name)
        if z is not None and len(z) == len(experiment.data):
            return z
        return np.asarray(self.estimator.predict(experiment), float)


def _fit(est: Any, data: Dataset, kind: SensorKind, then: Dataset) -> FittedBaseline:
    est.fit(data, kind)
    experiments = list(then)
    many = getattr(est, "predict_many", None)
    z = many(experiments) if many is not None else [est.predict(e) for e in experiments]
    return FittedBaseline(est, {e.name: np.asarray(x, float) for e, x in zip(experiments, z)}, os.getpid())


def _fit_one(est: Any) -> FittedBaseline:
    """Fit one baseline on the data its worker was forked with (:mod:`.forked`) and estimate the
    experiments it was given."""
    return _fit(est, *forked.data())


def two_step_predictors(kind: SensorKind, dataset: Dataset, workers: int = forked.WORKERS) -> dict[str, FittedBaseline]:
    """The two-step baselines fitted on the dataset's training (and validation, for tuning) split, in
    up to ``workers`` processes forked with the data (:mod:`.forked`), the slowest first, or here one
    after another where :func:`.forked.pool` says so; each estimates the test split where it was
    fitted. A fit that fails cancels the fits not started yet."""
    data = for_sensor(dataset, kind)
    test = data.split("test")
    ests = two_step_estimators(kind)
    pool = forked.pool(workers, len(ests), data, kind, test)
    if pool is None:
        return {label: _fit(est, data, kind, test) for label, est in ests.items()}
    # the extended filters first (they take longest), then the exact-model KF (longer than the identified one)
    order = sorted(ests, key=lambda label: ("EKF" not in label, "exact" not in label))
    with forked.running(pool):
        fitted = dict(zip(order, pool.map(_fit_one, [ests[label] for label in order])))
    return {label: fitted[label] for label in ests}


def evaluate_specs(paths: Sequence[Path], dataset: Dataset, out: Path, two_step: bool = False,
                   plots: bool = True, alternatives: Sequence[Path] = ()) -> tuple[pd.DataFrame, dict[str, Path]]:
    """Score the specs at ``paths`` (and the two-step baselines on request) on the test experiments of
    ``dataset`` into ``out`` (tables, and plots of the tagged manoeuvres). ``alternatives``: further
    specs of the same sensor (the best of each other structure type) that are scored in the tables,
    after those of ``paths``, but not drawn in the plots."""
    specs = [(p, ObserverSpec.load(p)) for p in paths]
    extra = [(p, ObserverSpec.load(p)) for p in alternatives]
    kinds = {s.sensor for _, s in specs + extra}
    if len(kinds) != 1:
        raise ValueError(f"evaluate: the specs are of different sensors ({', '.join(sorted(kinds))})")
    kind = sensor_kind(kinds.pop())
    test = for_sensor(dataset, kind).split("test")
    if not len(test):
        raise ValueError(f"evaluate: the dataset holds no test experiment for the {kind.name} sensor")
    predictors: dict[str, Predictor] = {}

    def add(label: str, spec: ObserverSpec) -> str:
        if label in predictors:
            raise ValueError(f"evaluate: two specs would be scored as {label!r}")
        predictors[label] = spec_predictor(spec)
        return label
    # an alternative is named with the folder it came from (<stem>.structures/<structure>)
    drawn = [add(spec_label(spec, path if len(paths) > 1 else None), spec) for path, spec in specs]
    for path, spec in extra:
        add(f"{spec_label(spec)} [{path.parent.name}/{path.stem}]" if len(paths) > 1 else spec_label(spec), spec)
    if two_step:
        baselines = two_step_predictors(kind, dataset)
        predictors.update(baselines)
        drawn += list(baselines)
    table = score_table(predictors, test, kind, progress=True)
    files = write_tables(table, out)
    if plots:
        tags = FIGURE_TAGS["modal" if kind is MODAL else "yaw-rate"]
        for e in test:
            if any(t in e.tags for t in tags):
                est = {name: predictors[name](e) for name in drawn}
                files[f"plot_{e.name}"] = estimate_plot(e, kind, est, out / f"{e.name}.png", modal=kind is MODAL)
    return table, files
