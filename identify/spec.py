"""The observer spec: everything an observer FMU needs to reproduce an identified virtual sensor,
as a versioned JSON document (schema in ``identify/SPEC.md``), and :func:`predict`, the reference
implementation that the FMU must match.

Loading reads JSON only: the structure is rebuilt through the registry of known structure types
(:mod:`.structures`), nothing named in the file is imported or executed. A malformed spec raises
:class:`SpecError` naming the field.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import corrections as corr
from . import linear as _linear  # noqa: F401  (registers the DVS structure types)
from . import lpv as _lpv  # noqa: F401
from . import nsm as _nsm  # noqa: F401
from . import recursive as _recursive  # noqa: F401
from . import statespace as _statespace  # noqa: F401
from .twostep import yaw_filters as _yaw_filters  # noqa: F401  (the two-step filters load from specs too)
from .dataset import Experiment
from .features import FeatureError
from .frontend import port_matrix
from .output_filter import OutputFilter, OutputFilterError
from .signals import SensorKind
from .structures import Estimator, from_structure

FORMAT = "vsensor-observer-spec"
VERSION = 1
SAMPLE_TIME = 0.005
PLAUSIBLE: dict[str, tuple[float, float]] = {
    "steering_wheel_angle": (-13.7, 13.7),       # rad, +-785 deg (sensor range)
    "wheel_speed": (-5.0, 300.0),                # rad/s, up to about 320 km/h
    "ay": (-20.0, 20.0),                         # m/s2
    "stroke": (-0.2, 0.2),                       # m
    "damper_current": (0.0, 3.0),                # A
}
"""Physically plausible range of each input port (by name prefix): outside it the input is broken."""


class SpecError(ValueError):
    """A spec is malformed; the message names the field."""


# ---- parts ------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PortSpec:
    """An input or output port: name (INTERFACES.md), dataset column, unit; inputs carry their
    plausible range [min, max]."""

    name: str
    column: str
    unit: str
    description: str = ""
    min: float | None = None
    max: float | None = None

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"name": self.name, "column": self.column, "unit": self.unit,
                             "description": self.description}
        if self.min is not None:
            d["min"], d["max"] = self.min, self.max
        return d

    @classmethod
    def from_dict(cls, d: Any, where: str) -> PortSpec:
        d = _object(d, where)
        lo, hi = d.get("min"), d.get("max")
        for key, v in (("min", lo), ("max", hi)):
            if v is not None and not _number(v):
                raise SpecError(f"{where}.{key}: must be a number")
        if (lo is None) != (hi is None) or (lo is not None and lo > hi):
            raise SpecError(f"{where}: min and max must both be given, min <= max")
        return cls(_str(d, "name", where), _str(d, "column", where), _str(d, "unit", where),
                   str(d.get("description", "")), None if lo is None else float(lo), None if hi is None else float(hi))


@dataclass(frozen=True)
class Domain:
    """Validity domain: the box [min, max] of each named quantity over the training data, widened by
    ``margin`` times its span on each side. ``of`` is ``features`` (the structure's features) or
    ``inputs`` (the corrected input ports)."""

    of: str
    names: tuple[str, ...]
    min: tuple[float, ...]
    max: tuple[float, ...]
    margin: float = 0.1

    def to_dict(self) -> dict[str, Any]:
        return {"of": self.of, "names": list(self.names), "min": list(self.min), "max": list(self.max),
                "margin": self.margin}

    @classmethod
    def from_dict(cls, d: Any, where: str = "domain") -> Domain:
        d = _object(d, where)
        of = d.get("of")
        if of not in ("features", "inputs"):
            raise SpecError(f"{where}.of = {of!r}: 'features' or 'inputs'")
        names = d.get("names")
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise SpecError(f"{where}.names: must be a list of names")
        lo, hi = _numbers(d.get("min"), len(names), f"{where}.min"), _numbers(d.get("max"), len(names), f"{where}.max")
        if any(a > b for a, b in zip(lo, hi)):
            raise SpecError(f"{where}: min must not exceed max")
        margin = d.get("margin", 0.1)
        if not _number(margin) or margin < 0:
            raise SpecError(f"{where}.margin: must be a number >= 0")
        return cls(of, tuple(names), lo, hi, float(margin))

    @classmethod
    def of_values(cls, of: str, names: Sequence[str], values: np.ndarray, margin: float = 0.1) -> Domain:
        lo, hi = values.min(axis=0), values.max(axis=0)
        pad = margin * (hi - lo)
        return cls(of, tuple(names), tuple(float(v) for v in lo - pad), tuple(float(v) for v in hi + pad), margin)

    def contains(self, values: np.ndarray) -> np.ndarray:
        """Per sample: every quantity within [min, max]."""
        return np.all((values >= np.asarray(self.min)) & (values <= np.asarray(self.max)), axis=1)


@dataclass(frozen=True)
class ErrorBound:
    """The error bound per output. ``constant``: ``bound_t = value`` (the largest |z - zhat| over the
    validation experiments after their first ``settle`` seconds); ``structure``: the structure's own
    pointwise bound (NSM), ``value`` then its validation maximum for reference."""

    type: str
    value: tuple[float, ...]
    rms: tuple[float, ...] = ()
    settle: float = 0.5
    formula: str = "bound = max over validation samples of |z - zhat| (after settle)"

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.type, "value": list(self.value), "rms": list(self.rms), "settle": self.settle,
                "formula": self.formula}

    @classmethod
    def from_dict(cls, d: Any, n: int, where: str = "bound") -> ErrorBound:
        d = _object(d, where)
        t = d.get("type")
        if t not in ("constant", "structure"):
            raise SpecError(f"{where}.type = {t!r}: 'constant' or 'structure'")
        val = _numbers(d.get("value"), n, f"{where}.value")
        if any(v < 0 for v in val):
            raise SpecError(f"{where}.value: must be >= 0")
        rms = _numbers(d.get("rms", []), None, f"{where}.rms")
        settle = d.get("settle", 0.5)
        if not _number(settle) or settle < 0:
            raise SpecError(f"{where}.settle: must be a number >= 0")
        return cls(t, val, rms, float(settle), str(d.get("formula", "")))


# ---- the spec ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ObserverSpec:
    """An identified observer (see ``identify/SPEC.md`` for every field)."""

    sensor: str
    model_name: str
    sample_time: float
    inputs: tuple[PortSpec, ...]
    outputs: tuple[PortSpec, ...]
    structure: Mapping[str, Any]
    corrections: tuple[corr.WheelRadiusCorrection, ...] = ()
    domain: Domain | None = None
    bound: ErrorBound | None = None
    training: Mapping[str, Any] = field(default_factory=dict)
    selection: Mapping[str, Any] = field(default_factory=dict)
    #: the causal output stage on every estimate (``None``: the structure's estimate as it is)
    output_filter: OutputFilter | None = None

    def __post_init__(self) -> None:
        if not (_number(self.sample_time) and self.sample_time > 0):
            raise SpecError(f"sample_time = {self.sample_time!r}: must be a positive number of seconds")
        if not self.outputs:
            raise SpecError("outputs: at least one output")
        names = [p.name for p in self.inputs]
        for i, c in enumerate(self.corrections):
            try:
                c.check_ports(names)
            except corr.CorrectionError as exc:
                raise SpecError(f"corrections[{i}]: {exc}") from None
        if self.bound is not None and len(self.bound.value) != len(self.outputs):
            raise SpecError("bound.value: one value per output")
        if self.output_filter is not None:
            try:
                self.output_filter.sections(self.sample_time)
            except OutputFilterError as exc:
                raise SpecError(str(exc)) from None

    # JSON
    def to_dict(self) -> dict[str, Any]:
        return {"format": FORMAT, "version": VERSION, "sensor": self.sensor, "model_name": self.model_name,
                "sample_time": self.sample_time, "inputs": [p.to_dict() for p in self.inputs],
                "outputs": [p.to_dict() for p in self.outputs],
                "corrections": [c.to_dict() for c in self.corrections], "structure": dict(self.structure),
                "output_filter": self.output_filter.to_dict() if self.output_filter else None,
                "domain": self.domain.to_dict() if self.domain else None,
                "bound": self.bound.to_dict() if self.bound else None,
                "training": dict(self.training), "selection": dict(self.selection)}

    def to_json(self, indent: int | None = 1) -> str:
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False, default=_jsonable)

    @classmethod
    def from_dict(cls, d: Any) -> ObserverSpec:
        d = _object(d, "spec")
        if d.get("format") != FORMAT:
            raise SpecError(f"format = {d.get('format')!r}: must be {FORMAT!r}")
        if d.get("version") != VERSION:
            raise SpecError(f"version = {d.get('version')!r}: this vsensor reads version {VERSION}")
        for key in ("sensor", "model_name", "sample_time", "inputs", "outputs", "structure"):
            if key not in d:
                raise SpecError(f"missing field {key!r}")
        if not _number(d["sample_time"]):
            raise SpecError("sample_time: must be a number")
        inputs = tuple(PortSpec.from_dict(p, f"inputs[{i}]") for i, p in enumerate(_list(d["inputs"], "inputs")))
        outputs = tuple(PortSpec.from_dict(p, f"outputs[{i}]") for i, p in enumerate(_list(d["outputs"], "outputs")))
        if not outputs:
            raise SpecError("outputs: at least one output")
        try:
            corrections = tuple(corr.from_dict(c, f"corrections[{i}]")
                                for i, c in enumerate(_list(d.get("corrections", []), "corrections")))
        except corr.CorrectionError as exc:
            raise SpecError(str(exc)) from None
        structure = _object(d["structure"], "structure")
        domain = None if d.get("domain") is None else Domain.from_dict(d["domain"])
        bound = None if d.get("bound") is None else ErrorBound.from_dict(d["bound"], len(outputs))
        try:
            out_filter = None if d.get("output_filter") is None else OutputFilter.from_dict(d["output_filter"])
        except OutputFilterError as exc:
            raise SpecError(str(exc)) from None
        spec = cls(str(d["sensor"]), str(d["model_name"]), float(d["sample_time"]), inputs, outputs, structure,
                   corrections, domain, bound, _object(d.get("training", {}), "training"),
                   _object(d.get("selection", {}), "selection"), out_filter)
        spec.estimator()   # the structure must load
        if domain is not None and domain.of == "features":
            names = {f.get("name") for f in structure.get("features", []) if isinstance(f, Mapping)}
            unknown = [n for n in domain.names if n not in names]
            if unknown:
                raise SpecError(f"domain.names: {', '.join(map(repr, unknown))} are not features of the structure")
        return spec

    @classmethod
    def from_json(cls, text: str) -> ObserverSpec:
        try:
            d = json.loads(text, parse_constant=_no_constant)
        except (json.JSONDecodeError, ValueError) as exc:
            raise SpecError(f"not valid JSON: {exc}") from None
        return cls.from_dict(d)

    def save(self, path: str | Path) -> Path:
        p = Path(path)
        p.write_text(self.to_json())
        return p

    @classmethod
    def load(cls, path: str | Path) -> ObserverSpec:
        """The spec in the file ``path``; errors name the file (and the spec's field)."""
        try:
            text = Path(path).read_text()
        except OSError as exc:
            raise SpecError(f"spec {path}: cannot read it ({exc.strerror or exc})") from None
        try:
            return cls.from_json(text)
        except SpecError as exc:
            raise SpecError(f"spec {path}: {exc}") from None

    # the observer
    def estimator(self) -> Estimator:
        """The structure as an estimator (rebuilt through the registry)."""
        try:
            return from_structure(self.structure)
        except (FeatureError, ValueError, TypeError, KeyError) as exc:
            msg = str(exc)
            raise SpecError(msg if msg.startswith("structure") else f"structure: {msg}") from None

    @property
    def bound_names(self) -> tuple[str, ...]:
        return tuple(bound_name(p.name) for p in self.outputs)


def bound_name(output: str) -> str:
    """``yaw_rate_virtual`` -> ``yaw_rate_bound`` (INTERFACES.md)."""
    return output[: -len("_virtual")] + "_bound" if output.endswith("_virtual") else output + "_bound"


def ports_of(kind: SensorKind) -> tuple[tuple[PortSpec, ...], tuple[PortSpec, ...]]:
    """The input (with plausible ranges) and output ports of a sensor kind."""
    def plausible(name: str) -> tuple[float, float]:
        for prefix, rng in PLAUSIBLE.items():
            if name.startswith(prefix):
                return rng
        return (-1e9, 1e9)
    inputs = tuple(PortSpec(p.name, p.column, p.unit, p.description, *plausible(p.name)) for p in kind.inputs)
    outputs = tuple(PortSpec(p.name, p.column, p.unit, p.description) for p in kind.z)
    return inputs, outputs


# ---- the reference implementation -------------------------------------------------------------------

def corrected_inputs(spec: ObserverSpec, data: Experiment | pd.DataFrame) -> np.ndarray:
    """The input ports (n, m) after the on-line corrections, in the order of ``spec.inputs``."""
    names = [p.name for p in spec.inputs]
    x = port_matrix(data, names, [p.column for p in spec.inputs])
    for c in spec.corrections:
        x = c.apply(x, names, spec.sample_time)
    return x


def as_experiment(spec: ObserverSpec, x: np.ndarray, name: str = "observer") -> Experiment:
    """Corrected inputs as an experiment with the dataset's column names, which every structure reads."""
    h = spec.sample_time
    df = pd.DataFrame({"time": h * np.arange(len(x)), **{p.column: x[:, i] for i, p in enumerate(spec.inputs)}})
    units = {"time": "s", **{p.column: p.unit for p in spec.inputs}}
    return Experiment(name=name, data=df, split="test", sample_time=h, units=units)


def predict(spec: ObserverSpec, data: Experiment | pd.DataFrame, estimator: Estimator | None = None) -> pd.DataFrame:
    """Run the observer over ``data`` (an experiment, or a DataFrame with a column per input port,
    named like the port or its dataset column, sampled at ``spec.sample_time``): one column per
    output, its bound (``*_bound``) and ``valid``; units in ``df.attrs["units"]``."""
    if isinstance(data, Experiment) and abs(data.sample_time - spec.sample_time) > 1e-9 * spec.sample_time:
        raise SpecError(f"sample_time: the spec runs at {spec.sample_time} s, experiment {data.name!r} "
                        f"at {data.sample_time} s")
    raw = port_matrix(data, [p.name for p in spec.inputs], [p.column for p in spec.inputs])
    if not np.all(np.isfinite(raw)):
        raise ValueError("predict: the inputs hold non-finite values")
    x = corrected_inputs(spec, data)
    exp = as_experiment(spec, x, data.name if isinstance(data, Experiment) else "data")
    est = estimator if estimator is not None else spec.estimator()
    z = np.asarray(est.predict(exp), float).reshape(len(x), -1)
    if spec.output_filter is not None:
        z = spec.output_filter.apply(z, spec.sample_time)
    valid = np.ones(len(x), bool)
    for i, p in enumerate(spec.inputs):
        if p.min is not None:
            valid &= (raw[:, i] >= p.min) & (raw[:, i] <= p.max)
    if spec.domain is not None:
        values = x
        if spec.domain.of == "features":   # the named features (all but group b, or those the estimator chose)
            names = [f["name"] for f in spec.structure["features"]]
            values = est.feature_matrix(exp)[:, [names.index(n) for n in spec.domain.names]]  # type: ignore[attr-defined]
        valid &= spec.domain.contains(values)
    if spec.bound is not None and spec.bound.type == "structure":
        bound = np.asarray(est.predict_bound(exp), float).reshape(len(x), -1)  # type: ignore[attr-defined]
    elif spec.bound is not None:
        bound = np.tile(np.asarray(spec.bound.value, float), (len(x), 1))
    else:
        bound = np.full_like(z, np.nan)
    cols: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    if isinstance(data, Experiment) or "time" in (data.columns if isinstance(data, pd.DataFrame) else ()):
        df_in = data.data if isinstance(data, Experiment) else data
        cols["time"], units["time"] = df_in["time"].to_numpy(float), "s"
    for k, p in enumerate(spec.outputs):
        cols[p.name], units[p.name] = z[:, k], p.unit
        cols[bound_name(p.name)], units[bound_name(p.name)] = bound[:, k], p.unit
    cols["valid"], units["valid"] = valid, "1"
    out = pd.DataFrame(cols)
    out.attrs["units"] = units
    return out


# ---- validation helpers -----------------------------------------------------------------------------

def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and bool(np.isfinite(v))


def _numbers(v: Any, n: int | None, where: str) -> tuple[float, ...]:
    if not isinstance(v, list) or not all(_number(x) for x in v):
        raise SpecError(f"{where}: must be a list of finite numbers")
    if n is not None and len(v) != n:
        raise SpecError(f"{where}: {len(v)} values, expected {n}")
    return tuple(float(x) for x in v)


def _object(v: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(v, Mapping):
        raise SpecError(f"{where}: must be an object")
    return v


def _list(v: Any, where: str) -> list[Any]:
    if not isinstance(v, list):
        raise SpecError(f"{where}: must be a list")
    return v


def _str(d: Mapping[str, Any], key: str, where: str) -> str:
    v = d.get(key)
    if not isinstance(v, str) or not v:
        raise SpecError(f"{where}.{key}: must be a non-empty string")
    return v


def _no_constant(name: str) -> Any:
    raise SpecError(f"JSON constant {name} is not allowed in a spec")


def _jsonable(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")
