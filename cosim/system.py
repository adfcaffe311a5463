"""The System specification: components (FMU, instance name, start values),
connections (instance.variable -> instance.variable), the communication step
and the time span; and :func:`resolve`, which checks it against the FMUs'
model descriptions before anything runs.

Build one in Python::

    sys = System(step_size=1e-3, stop_time=10.0)
    sys.add("plant", "VehiclePlant.fmu", mass=1350.0)
    sys.add("esp", "EspController.fmu")
    sys.connect("plant.yaw_rate_sensor", "esp.yaw_rate_sensor")
    sys.connect("esp.brake_torque_fl", "plant.brake_torque_fl", cut=True)

``cut=True`` names a preferred cut: where the connections form a loop, the
master delays these first (see :mod:`vsensor.cosim.schedule`).

A start value must have the variable's type: a Python float or int for a
Real (finite), an int for an Integer or Enumeration, within the range of an
fmi2Integer (a 32-bit C int: -2**31 .. 2**31 - 1; a bool or a float is
refused), a bool for a Boolean, a str for a String.
"""

from __future__ import annotations

import difflib
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from fmpy.model_description import ModelDescription, ScalarVariable

from .fmu_check import check_fmu

#: A start value or parameter value, typed as in the FMU (Real, Integer, Boolean, String).
Value = float | int | bool | str

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
#: Types the master can exchange over a connection.
CONNECTABLE_TYPES = ("Real", "Integer", "Boolean")
#: The range of an fmi2Integer (a C int); Enumeration values too.
INT32_MIN, INT32_MAX = -2**31, 2**31 - 1


class SystemSpecError(ValueError):
    """A System does not fit its FMUs; the message names the component or connection."""


@dataclass(frozen=True)
class Port:
    """One variable of one instance, written ``instance.variable``."""

    instance: str
    variable: str

    @classmethod
    def parse(cls, text: str) -> Port:
        instance, dot, variable = text.partition(".")
        if not dot or not instance or not variable:
            raise SystemSpecError(f'"{text}" is not of the form instance.variable')
        return cls(instance, variable)

    def __str__(self) -> str:
        return f"{self.instance}.{self.variable}"


@dataclass(frozen=True)
class Connection:
    """Data flows from an output (source) to an input (target)."""

    source: Port
    target: Port

    @classmethod
    def of(cls, source: str, target: str) -> Connection:
        return cls(Port.parse(source), Port.parse(target))

    def __str__(self) -> str:
        return f"{self.source} -> {self.target}"


@dataclass
class Component:
    """One FMU instance and the start values (parameters, inputs) set before initialisation."""

    name: str
    fmu: Path
    start_values: dict[str, Value] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.fmu = Path(self.fmu)


@dataclass
class System:
    """Components, connections and the fixed-step experiment."""

    step_size: float
    stop_time: float
    start_time: float = 0.0
    components: list[Component] = field(default_factory=list)
    connections: list[Connection] = field(default_factory=list)
    preferred_cuts: list[Connection] = field(default_factory=list)
    name: str = "System"

    def add(self, name: str, fmu: str | os.PathLike[str], **start_values: Value) -> Component:
        component = Component(name, Path(fmu), dict(start_values))
        self.components.append(component)
        return component

    def connect(self, source: str, target: str, cut: bool = False) -> Connection:
        connection = Connection.of(source, target)
        self.connections.append(connection)
        if cut:
            self.preferred_cuts.append(connection)
        return connection

    def component(self, name: str) -> Component:
        for c in self.components:
            if c.name == name:
                return c
        raise SystemSpecError(f'no component "{name}"{_suggest(name, [c.name for c in self.components])}')


@dataclass(frozen=True)
class ResolvedSystem:
    """A System checked against its FMUs: model descriptions and variables by instance."""

    system: System
    models: dict[str, ModelDescription]
    variables: dict[str, dict[str, ScalarVariable]]
    n_steps: int

    def variable(self, port: Port) -> ScalarVariable:
        return self.variables[port.instance][port.variable]

    def outputs(self, instance: str) -> list[ScalarVariable]:
        return [v for v in self.models[instance].modelVariables if v.causality == "output"]


def variable_type(v: ScalarVariable) -> str:
    """Real, Integer, Boolean or String (an Enumeration is exchanged as an Integer)."""
    return "Integer" if v.type == "Enumeration" else v.type


def variable_unit(v: ScalarVariable) -> str:
    if v.unit:
        return v.unit
    declared = getattr(v, "declaredType", None)
    return (getattr(declared, "unit", None) or "") if declared is not None else ""


def _suggest(name: str, choices: list[str]) -> str:
    close = difflib.get_close_matches(name, choices, n=3)
    return f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""


def _a(word: str) -> str:
    return f"{'an' if word[0].lower() in 'aeiou' else 'a'} {word}"


def _check_times(system: System) -> int:
    h, t0, t1 = system.step_size, system.start_time, system.stop_time
    if not all(math.isfinite(x) for x in (h, t0, t1)):
        raise SystemSpecError(f"step_size {h}, start_time {t0}, stop_time {t1} must be finite")
    if h <= 0.0:
        raise SystemSpecError(f"step_size {h} must be > 0")
    if t1 <= t0:
        raise SystemSpecError(f"stop_time {t1} must be after start_time {t0}")
    steps = (t1 - t0) / h
    n = round(steps)
    if abs(steps - n) > 1e-9 * max(1.0, steps):
        raise SystemSpecError(
            f"stop_time - start_time = {t1 - t0} is not a whole number of steps of {h} "
            f"({steps:.6g} steps)")
    return n


def _finite(value: float | int) -> bool:
    try:
        return math.isfinite(value)
    except OverflowError:  # an int beyond the range of a float
        return False


def _check_value(where: str, v: ScalarVariable, value: Value) -> None:
    kind = variable_type(v)
    ok = {
        "Real": isinstance(value, (int, float)) and not isinstance(value, bool),
        "Integer": isinstance(value, int) and not isinstance(value, bool),
        "Boolean": isinstance(value, bool),
        "String": isinstance(value, str),
    }.get(kind, False)
    if not ok:
        raise SystemSpecError(f"{where}: {value!r} ({type(value).__name__}) is not {_a(kind)} value")
    if kind == "Real" and not _finite(value):
        raise SystemSpecError(f"{where}: start value {value!r} is not finite")
    if kind == "Integer" and not INT32_MIN <= value <= INT32_MAX:
        raise SystemSpecError(f"{where}: {value!r} does not fit an FMI Integer "
                              f"(a 32-bit int, {INT32_MIN} .. {INT32_MAX})")


def _check_start_values(c: Component, variables: dict[str, ScalarVariable]) -> None:
    for name, value in c.start_values.items():
        where = f'component "{c.name}" ({c.fmu.name}), start value "{name}"'
        v = variables.get(name)
        if v is None:
            raise SystemSpecError(f"{where}: no such variable{_suggest(name, list(variables))}")
        if v.causality not in ("parameter", "input") or v.variability == "constant":
            raise SystemSpecError(
                f"{where}: a {v.variability} {v.causality} cannot be set; only inputs and "
                f"non-constant parameters take start values")
        _check_value(where, v, value)


def _port_variable(conn: Connection, port: Port, role: str,
                   variables: dict[str, dict[str, ScalarVariable]],
                   files: dict[str, str]) -> ScalarVariable:
    if port.instance not in variables:
        raise SystemSpecError(f'connection "{conn}": no component "{port.instance}" for the {role}'
                              f"{_suggest(port.instance, list(variables))}")
    own = variables[port.instance]
    v = own.get(port.variable)
    if v is None:
        wanted = "output" if role == "source" else "input"
        same = [n for n, x in own.items() if x.causality == wanted]
        raise SystemSpecError(
            f'connection "{conn}": {port.instance} ({files[port.instance]}) has no variable '
            f'"{port.variable}"{_suggest(port.variable, same or list(own))}')
    return v


def _check_connections(system: System, variables: dict[str, dict[str, ScalarVariable]],
                       files: dict[str, str]) -> None:
    fed: dict[Port, Connection] = {}
    for conn in system.connections:
        src = _port_variable(conn, conn.source, "source", variables, files)
        dst = _port_variable(conn, conn.target, "target", variables, files)
        if src.causality != "output":
            raise SystemSpecError(f'connection "{conn}": the source {conn.source} is '
                                  f"{_a(src.causality)}, not an output")
        if dst.causality != "input":
            raise SystemSpecError(f'connection "{conn}": the target {conn.target} is '
                                  f"{_a(dst.causality)}, not an input")
        ts, td = variable_type(src), variable_type(dst)
        if ts != td:
            raise SystemSpecError(f'connection "{conn}": type mismatch, {conn.source} is {ts} '
                                  f"but {conn.target} is {td}")
        if ts not in CONNECTABLE_TYPES:
            raise SystemSpecError(f'connection "{conn}": {ts} signals cannot be connected '
                                  f"(only {', '.join(CONNECTABLE_TYPES)})")
        if conn.target in fed:
            raise SystemSpecError(f'connection "{conn}": the input {conn.target} already has a '
                                  f'source ("{fed[conn.target]}"); an input takes one source')
        fed[conn.target] = conn
    known = set(system.connections)
    for cut in system.preferred_cuts:
        if cut not in known:
            raise SystemSpecError(f'preferred cut "{cut}" is not one of the connections')


def resolve(system: System, models: Mapping[str, ModelDescription] | None = None) -> ResolvedSystem:
    """Check the System against its FMUs (refusing unsafe ones); raise SystemSpecError.

    models: the components' model descriptions by instance name, already read; then no FMU
    file is opened (a run can be planned, and its plan checked, without the FMUs)."""
    n_steps = _check_times(system)
    if not system.components:
        raise SystemSpecError("the system has no components")
    found: dict[str, ModelDescription] = {}
    variables: dict[str, dict[str, ScalarVariable]] = {}
    for c in system.components:
        if not _IDENT.match(c.name):
            raise SystemSpecError(f'component name "{c.name}" must be an identifier '
                                  "(letters, digits, _; no dots)")
        if c.name in found:
            raise SystemSpecError(f'two components are named "{c.name}"')
        if models is not None:
            if c.name not in models:
                raise SystemSpecError(f'component "{c.name}": no model description given')
            md = models[c.name]
        elif not c.fmu.is_file():
            raise SystemSpecError(f'component "{c.name}": FMU {c.fmu} does not exist')
        else:
            md = check_fmu(c.fmu)
        found[c.name] = md
        variables[c.name] = {v.name: v for v in md.modelVariables}
        _check_start_values(c, variables[c.name])
    _check_connections(system, variables, {c.name: c.fmu.name for c in system.components})
    return ResolvedSystem(system, found, variables, n_steps)
