"""The estimator protocol shared by every structure (DVS forms and the two-step filters), and the
registry that turns a spec's ``structure`` section back into an estimator.

Every estimator follows the scikit-learn convention: configuration in the constructor, ``fit``
returning ``self``, fitted attributes with a trailing underscore, and:

- ``fit(dataset, kind)``: identify from the dataset's experiments (:class:`.dataset.Dataset`) for the
  sensor ``kind`` (:class:`.signals.SensorKind`);
- ``predict(experiment) -> ndarray (n, nz)``: run the estimator causally over one experiment, sample by
  sample as the on-line observer would (z is never read);
- ``to_structure() -> dict``: the JSON-ready description of the fitted estimator (``type`` plus
  coefficients as lists), exactly what the observer FMU needs to reproduce ``predict``;
- ``from_structure(d)`` (classmethod): the inverse; ``from_structure(e.to_structure()).predict`` equals
  ``e.predict`` to rounding.

Structures register under their ``type`` name with :func:`register`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol, TypeVar, runtime_checkable

import numpy as np

from .dataset import Dataset, Experiment
from .signals import SensorKind


@runtime_checkable
class Estimator(Protocol):
    def fit(self, dataset: Dataset, kind: SensorKind) -> Estimator: ...

    def predict(self, experiment: Experiment) -> np.ndarray: ...

    def to_structure(self) -> dict[str, Any]: ...


_REGISTRY: dict[str, type] = {}
T = TypeVar("T", bound=type)


def register(name: str) -> Callable[[T], T]:
    """Class decorator: the estimator class for structures of ``type`` ``name``."""
    def deco(cls: T) -> T:
        if name in _REGISTRY and _REGISTRY[name] is not cls:
            raise ValueError(f"structure type {name!r} registered twice")
        _REGISTRY[name] = cls
        return cls
    return deco


def structure_types() -> list[str]:
    return sorted(_REGISTRY)


def from_structure(structure: Mapping[str, Any]) -> Estimator:
    """The estimator described by a spec's ``structure`` section."""
    kind = structure.get("type") if isinstance(structure, Mapping) else None
    if kind not in _REGISTRY:
        raise ValueError(f"structure.type = {kind!r} is not one of {', '.join(structure_types()) or '(none)'}")
    return _REGISTRY[kind].from_structure(structure)  # type: ignore[attr-defined]
