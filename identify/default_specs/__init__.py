"""The observer specs that ship with vsensor, identified by the default campaign (``vsensor collect``
with the default design on the current plant, then ``vsensor identify``), so that ``vsensor build``
makes working YawRateObserver and ModalVelocityObserver FMUs without any data.

Regenerate them (after a change to the plant or to the identification) with one command, from a
source checkout:

    python -m vsensor.identify.default_specs --data DIR      # DIR: a `vsensor collect` dataset (collected there if empty)

``tests/test_default_specs.py`` checks on a few freshly collected test manoeuvres of the current
plant that the shipped specs still meet the identification targets (with the margin it states).
"""

from __future__ import annotations

from pathlib import Path

from ..signals import MODAL, YAW_RATE, YAW_RATE_NO_AY, SensorKind
from ..spec import ObserverSpec

FOLDER = Path(__file__).parent
#: the shipped specs: sensor kind -> file name (``<kind.name>.json``, as the demo's chain names them)
SENSORS: tuple[SensorKind, ...] = (YAW_RATE, YAW_RATE_NO_AY, MODAL)
#: the FMU each default spec becomes in ``vsensor build`` (the names of the interface contract)
FMUS: dict[str, SensorKind] = {"YawRateObserver": YAW_RATE, "ModalVelocityObserver": MODAL}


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
