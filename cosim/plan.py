"""The plan of a co-simulation run: every FMI call the master makes, decided from the
resolved System before any FMU is loaded.

:func:`make_plan` is a pure function of a :class:`ResolvedSystem` and the coupling; the
frozen :class:`Plan` it returns names, per instance, the start-value batches set after
fmi2SetupExperiment, the connected inputs set in initialisation mode and at every step
(each read from a signal-buffer slot, now or one step back), the output blocks read, and
the step order and the delayed connections of :func:`vsensor.cosim.schedule.plan_system`.
The runner (:mod:`vsensor.cosim.master`) binds this to ctypes and does nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .results import Block, OutputLayout, buffer_of, layout_outputs
from .schedule import Coupling, plan_system
from .system import Connection, ResolvedSystem, variable_type

#: A start value as it is passed to fmi2Set*: float (Real), int (Integer, Boolean), str (String).
CValue = float | int | str


@dataclass(frozen=True)
class StartValues:
    """One fmi2Set<kind> call of one instance's start values (after fmi2SetupExperiment)."""

    kind: str
    names: tuple[str, ...]
    vrs: tuple[int, ...]
    values: tuple[CValue, ...]

    @property
    def function(self) -> str:
        return f"fmi2Set{self.kind}"


@dataclass(frozen=True)
class Input:
    """A connected input and where its value comes from: the source output's slot in the
    buffer of its type, read as it is now or, when delayed, as it was one step back."""

    name: str
    vr: int
    source: str
    slot: int
    delayed: bool


@dataclass(frozen=True)
class SetCall:
    """One fmi2Set<kind> call of one instance's connected inputs."""

    kind: str
    inputs: tuple[Input, ...]

    @property
    def function(self) -> str:
        return f"fmi2Set{self.kind}"

    @property
    def buffer(self) -> str:
        return buffer_of(self.kind)

    @property
    def vrs(self) -> tuple[int, ...]:
        return tuple(i.vr for i in self.inputs)


@dataclass(frozen=True)
class InstancePlan:
    """What the master does with one instance."""

    name: str
    fmu: Path
    guid: str
    model_identifier: str
    #: set after fmi2SetupExperiment, before fmi2EnterInitializationMode
    start_values: tuple[StartValues, ...]
    #: set in initialisation mode, in step order: the Gauss-Seidel inputs (none in Jacobi)
    init_sets: tuple[SetCall, ...]
    #: set before every fmi2DoStep: every connected input
    sets: tuple[SetCall, ...]
    #: read after every fmi2DoStep and after fmi2ExitInitializationMode
    gets: tuple[Block, ...]
    #: the outputs are also read in initialisation mode (they feed a Gauss-Seidel input)
    gets_in_init: bool

    @property
    def calls_per_step(self) -> int:
        return len(self.sets) + 1 + len(self.gets)


@dataclass(frozen=True)
class Plan:
    """A fixed-step run of a System (see the module docstring of vsensor.cosim.master)."""

    name: str
    coupling: Coupling
    start_time: float
    stop_time: float
    step_size: float
    n_steps: int
    #: in declaration order: loaded, set up and freed in this order
    instances: tuple[InstancePlan, ...]
    #: initialised and stepped in this order
    order: tuple[str, ...]
    delayed: tuple[Connection, ...]
    layout: OutputLayout
    #: the delayed inputs of the first step are the initial outputs (Gauss-Seidel), else 0
    delayed_start_from_outputs: bool

    def stepped(self) -> tuple[InstancePlan, ...]:
        """The instances in step order."""
        by_name = {i.name: i for i in self.instances}
        return tuple(by_name[n] for n in self.order)

    def delayed_buffers(self) -> frozenset[str]:
        """The buffers ("real", "int") that a delayed input reads one step back."""
        return frozenset(s.buffer for i in self.instances for s in i.sets
                         if any(x.delayed for x in s.inputs))

    @property
    def calls_per_step(self) -> int:
        return sum(i.calls_per_step for i in self.instances)

    def describe(self) -> str:
        """One line per instance in step order: the calls of one macro step; a delayed
        input reads its source as it was at the start of the step (marked "(t_k)")."""
        lines = [f"{self.name}: {self.coupling}, {self.n_steps} steps of {self.step_size} s"]
        for i in self.stepped():
            sets = [f"{c.function}(" + ", ".join(
                f"{x.name} <- {x.source}{' (t_k)' if x.delayed else ''}" for x in c.inputs) + ")"
                for c in i.sets]
            gets = [f"{b.function}({', '.join(b.names)})" for b in i.gets]
            lines.append(f"{i.name}: " + "; ".join([*sets, "fmi2DoStep", *gets]))
        return "\n".join(lines)


def _start_values(rs: ResolvedSystem, name: str, values: dict) -> tuple[StartValues, ...]:
    by_kind: dict[str, list[tuple[str, int, CValue]]] = {}
    for var, value in values.items():
        v = rs.variables[name][var]
        kind = variable_type(v)
        c_value = (str(value) if kind == "String" else float(value) if kind == "Real"
                   else int(value))
        by_kind.setdefault(kind, []).append((var, v.valueReference, c_value))
    return tuple(StartValues(kind, *map(tuple, zip(*items))) for kind, items in by_kind.items())


def _set_calls(rs: ResolvedSystem, connections: list[Connection], slots: dict[str, int],
               delayed: set[Connection]) -> tuple[SetCall, ...]:
    by_kind: dict[str, list[Input]] = {}
    for conn in connections:
        v = rs.variable(conn.target)
        by_kind.setdefault(variable_type(v), []).append(
            Input(conn.target.variable, v.valueReference, str(conn.source),
                  slots[str(conn.source)], conn in delayed))
    return tuple(SetCall(kind, tuple(inputs)) for kind, inputs in by_kind.items())


def make_plan(rs: ResolvedSystem, coupling: Coupling = "gauss-seidel") -> Plan:
    """The plan of a run of the resolved System (nothing is loaded; see the module docstring)."""
    system = rs.system
    schedule = plan_system(system, coupling)
    layout = layout_outputs(rs)
    slots = layout.slots()
    delayed = set(schedule.delayed)
    feeding = {c.source.instance for c in schedule.gauss_seidel}
    inputs: dict[str, list[Connection]] = {}
    for conn in system.connections:
        inputs.setdefault(conn.target.instance, []).append(conn)
    instances = []
    for c in system.components:
        md = rs.models[c.name]
        own = inputs.get(c.name, [])
        instances.append(InstancePlan(
            name=c.name, fmu=c.fmu, guid=md.guid,
            model_identifier=md.coSimulation.modelIdentifier,
            start_values=_start_values(rs, c.name, c.start_values),
            init_sets=_set_calls(rs, [x for x in own if x not in delayed], slots, delayed),
            sets=_set_calls(rs, own, slots, delayed),
            gets=layout.blocks[c.name],
            gets_in_init=c.name in feeding))
    return Plan(system.name, coupling, system.start_time, system.stop_time, system.step_size,
                rs.n_steps, tuple(instances), schedule.order, schedule.delayed, layout,
                delayed_start_from_outputs=coupling == "gauss-seidel")
