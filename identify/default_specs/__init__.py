"""The observer specs that ship with vsensor, identified by the default campaign (``vsensor collect``
with the default design on the current plant, then ``vsensor identify``), so that ``vsensor build``
makes working YawRateObserver and ModalVelocityObserver FMUs without any data.

Regenerate them (after a change to the plant or to the identification) with one command, from a
source checkout:

    python -m vsensor.identify.default_specs --data DIR      # DIR: a `vsensor collect` dataset (collected there if empty)

Beside each spec, ``<sensor>.scores.csv`` records its comparison figures on the held-out test
manoeuvres of :data:`TESTS` at the time it was identified. ``tests/test_default_specs.py`` collects
those manoeuvres afresh from the current plant and checks that the shipped specs have not gone
stale against that record, and scores them against the identify issue's targets.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..dataset import Dataset
from ..signals import MODAL, YAW_RATE, YAW_RATE_NO_AY, SensorKind
from ..spec import ObserverSpec

FOLDER = Path(__file__).parent
#: the shipped specs: sensor kind -> file name (``<kind.name>.json``, as the demo's chain names them)
SENSORS: tuple[SensorKind, ...] = (YAW_RATE, YAW_RATE_NO_AY, MODAL)
#: the FMU each default spec becomes in ``vsensor build`` (the names of the interface contract)
FMUS: dict[str, SensorKind] = {"YawRateObserver": YAW_RATE, "ModalVelocityObserver": MODAL}


#: the held-out test manoeuvres of the default design the shipped specs are checked on
TESTS: dict[str, tuple[str, ...]] = {
    YAW_RATE.name: ("test_step_80_4", "test_reversal_80_4", "test_swd_80_5A", "test_random_120_0.8",
                    "test_straight_120", "test_straight_120_rr+0.2%"),
    MODAL.name: ("test_ride_C_60", "test_bump_60", "test_pothole_left_90")}


def test_names(sensor: SensorKind | str) -> tuple[str, ...]:
    name = sensor if isinstance(sensor, str) else sensor.name
    return TESTS[MODAL.name if name == MODAL.name else YAW_RATE.name]


def score(spec: ObserverSpec, dataset: Dataset) -> pd.DataFrame:
    """The comparison (against the plant's truth) of ``spec`` on the :data:`TESTS` experiments of ``dataset``."""
    from ..evaluate import comparison, score_table
    from ..spec import predict
    names = set(test_names(spec.sensor))
    tests = Dataset(tuple(e for e in dataset if e.name in names))
    if {e.name for e in tests} != names:
        raise ValueError(f"default specs: the dataset lacks the test experiments {sorted(names - {e.name for e in tests})}")
    kind = {k.name: k for k in SENSORS}[spec.sensor]
    outputs = [p.name for p in spec.outputs]
    est = spec.estimator()
    table = score_table({"shipped": lambda e: predict(spec, e, est)[outputs].to_numpy()}, tests, kind)
    return comparison(table, "truth")


def scores_path(sensor: SensorKind | str) -> Path:
    name = sensor if isinstance(sensor, str) else sensor.name
    return FOLDER / f"{name}.scores.csv"


def recorded_scores(sensor: SensorKind | str) -> pd.DataFrame:
    """The figures recorded when the shipped spec of ``sensor`` was identified."""
    p = scores_path(sensor)
    if not p.is_file():
        raise FileNotFoundError(f"no recorded scores {p.name} in {FOLDER} "
                                f"(regenerate: python -m vsensor.identify.default_specs --data DIR)")
    return pd.read_csv(p)


def path(sensor: SensorKind | str) -> Path:
    name = sensor if isinstance(sensor, str) else sensor.name
    return FOLDER / f"{name}.json"


def load(sensor: SensorKind | str) -> ObserverSpec:
    """The shipped spec of ``sensor`` (a kind or its name: ``yaw-rate``, ``yaw-rate-no-ay``, ``modal``)."""
    p = path(sensor)
    if not p.is_file():
        raise FileNotFoundError(f"no default spec {p.name} shipped in {FOLDER} "
                                f"(regenerate: python -m vsensor.identify.default_specs --data DIR)")
    return ObserverSpec.load(p)


def for_fmu(model_name: str) -> ObserverSpec:
    """The default spec of the observer FMU ``model_name`` (YawRateObserver, ModalVelocityObserver)."""
    if model_name not in FMUS:
        raise KeyError(f"{model_name!r} is not an observer FMU ({', '.join(FMUS)})")
    return load(FMUS[model_name])
