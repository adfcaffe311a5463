"""The fixed-step co-simulation master: runs a System of FMI 2.0 co-simulation
FMUs through fmpy's FMU2Slave and returns every output at every communication
point as a DataFrame.

Semantics (t_k = start_time + k h), by default (``coupling="gauss-seidel"``):

- Order: components are stepped in the order of :func:`vsensor.cosim.schedule.plan`.
  A Gauss-Seidel connection (source stepped first) gives the target, over
  [t_k, t_k+1], the source's output at t_k+1, set right after the source's
  doStep; a chain A -> B -> C therefore has no delay.  Where connections form
  a loop, the cut connections (reported in ``df.attrs["delayed"]``) give the
  target the source's output at t_k: a one-step delay.
- Initialisation: start values are set after fmi2SetupExperiment, then in
  initialisation mode the instances are visited in step order, their
  Gauss-Seidel inputs set from the sources' initial outputs; delayed inputs
  keep their start values.  After fmi2ExitInitializationMode the outputs are
  read: the row at t = start_time.
- Each macro step, per instance: gather its connected inputs, fmi2Set*,
  fmi2DoStep(t_k, h), fmi2Get* of all its outputs straight into the signal
  buffer, then the row is copied into a preallocated array.
- A call returning anything but fmi2OK / fmi2Warning (fmi2Discard included:
  a fixed-step master cannot retry a step) raises :class:`FMUError`, naming the
  instance, the call and the time, with the FMUs' last log messages and the
  rows computed so far.

Jacobi coupling (``simulate(system, coupling="jacobi")``) exists to compare with
tools that couple that way, fmpy.ssp.simulate_ssp in particular, whose
semantics it reproduces:

- every connection is delayed by one step: over [t_k, t_k+1] every connected
  input holds its source's output at t_k, whatever the order; the components
  are stepped in declaration order and ``df.attrs["delayed"]`` lists every
  connection;
- over the first step [t_0, t_1] every connected input holds 0 (0.0, 0 or
  False for its type), not its start value nor its source's initial output;
- initialisation sets the start values only: no connected input is set in
  initialisation mode (a connected input keeps its start value until the
  first fmi2DoStep, where it is set to 0).

simulate_ssp labels its rows with the time at the start of the step, holding
the values at its end, and has no row for t_0: its row k is this master's row
k + 1 (t_k+1).  A loop-free chain of d connections thus lags by d steps in
Jacobi against none in Gauss-Seidel; Gauss-Seidel is the more accurate scheme.

The hot loop calls the FMU's C functions through ctypes function pointers
with no argtypes, on arguments built once (value-reference and value arrays,
handles, sizes), so the harness adds little to the cost of the calls
themselves (benchmarks/cosim.py measures it).
"""

from __future__ import annotations

import ctypes
import shutil
import sys
import tempfile
import time as _time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from fmpy import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from tqdm import tqdm

from .fmu_check import safe_extract
from .results import OutputLayout, layout_outputs, make_frame
from .schedule import COUPLINGS, Coupling, Schedule, plan_system
from .system import Connection, ResolvedSystem, System, resolve, variable_type

STATUS = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")
#: Log messages of an instance quoted in an FMUError.
QUOTED_MESSAGES = 8
#: Gathers of more inputs than this use numpy.take instead of element copies.
TAKE_THRESHOLD = 8

_C = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}
_SET = {"Real": "fmi2SetReal", "Integer": "fmi2SetInteger", "Boolean": "fmi2SetBoolean",
        "String": "fmi2SetString"}
_GET = {"Real": "fmi2GetReal", "Integer": "fmi2GetInteger", "Boolean": "fmi2GetBoolean"}


@dataclass(frozen=True)
class LogRecord:
    instance: str
    status: str
    category: str
    message: str

    def __str__(self) -> str:
        return f"[{self.status}] {self.instance} {self.category}: {self.message}"


class FMUError(RuntimeError):
    """An FMI call failed; ``results`` holds the complete rows computed before it."""

    def __init__(self, instance: str, call: str, time: float, status: int,
                 log: tuple[LogRecord, ...], results: pd.DataFrame) -> None:
        label = STATUS[status] if 0 <= status < len(STATUS) else f"status {status}"
        own = [r for r in log if r.instance == instance][-QUOTED_MESSAGES:]
        lines = [f"{instance}: {call} returned {label} at t = {time:.9g} s"]
        lines += ([f"last messages of {instance}:"] + [f"  {r}" for r in own]
                  if own else [f"{instance} logged no message"])
        super().__init__("\n".join(lines))
        self.instance, self.call, self.time, self.status = instance, call, time, status
        self.log = log
        self.results = results


class _Failed(Exception):
    def __init__(self, instance: str, call: str, t: float, status: int) -> None:
        super().__init__(instance, call, t, status)
        self.instance, self.call, self.t, self.status = instance, call, t, status


class _LogBook:
    """The fmi2CallbackLogger of every instance: keeps the last messages."""

    def __init__(self, limit: int) -> None:
        self.records: deque[LogRecord] = deque(maxlen=limit)

    def __call__(self, env: object, instance: bytes | None, status: int, category: bytes | None,
                 message: bytes | None) -> None:
        def text(b: bytes | None) -> str:
            return b.decode("utf-8", "replace") if b else ""
        label = STATUS[status].removeprefix("fmi2").upper() if 0 <= status < 6 else str(status)
        # The message is passed as a printf format (no varargs are read here): undo %% escapes.
        self.records.append(LogRecord(text(instance), label, text(category),
                                      text(message).replace("%%", "%")))


def _callbacks(book: _LogBook) -> fmi2CallbackFunctions:
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(book)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return cb


def _raw(slave: FMU2Slave, name: str) -> Callable[..., int]:
    """A fresh ctypes pointer to an FMI function, no argtypes, int result."""
    fn = slave.dll[name]
    fn.argtypes = None
    fn.restype = ctypes.c_int
    return fn


class _Buffers:
    """Signal buffers: slots [0, n) hold the outputs now, [n, 2n) a copy from t_k."""

    def __init__(self, n: int, ctype: type, dtype: type) -> None:
        self.n = n
        self.c = (ctype * max(1, 2 * n))()
        self.np = np.frombuffer(self.c, dtype=dtype)
        self.now = self.np[:n]
        self.prev = self.np[n:2 * n]

    def window(self, start: int, count: int, ctype: type) -> ctypes.Array:
        return (ctype * count).from_buffer(self.c, start * ctypes.sizeof(ctype))


def _gather(dst: ctypes.Array, src: _Buffers, pairs: list[tuple[int, int]]) -> Callable[[], None]:
    """A function copying src slots into dst positions: [(dst_index, src_slot)]."""
    if len(pairs) > TAKE_THRESHOLD:
        idx = np.array([j for _, j in sorted(pairs)], dtype=np.intp)
        out = np.frombuffer(dst, dtype=src.np.dtype)
        buf = src.np
        return lambda: np.take(buf, idx, out=out, mode="clip")
    table = tuple(pairs)
    c = src.c

    def copy() -> None:
        for i, j in table:
            dst[i] = c[j]
    return copy


@dataclass
class _Instance:
    name: str
    slave: FMU2Slave
    handle: ctypes.c_void_p
    fn: dict[str, Callable[..., int]]
    sets: tuple = ()        # (fn, vr, n, values, gather, call) for connected inputs
    init_sets: tuple = ()   # the same for Gauss-Seidel inputs only
    gets: tuple = ()        # (fn, vr, n, values, call)
    feeds_gauss_seidel: bool = False
    instantiated: bool = False


def _check(inst: str, call: str, t: float, status: int) -> None:
    if status > 1:
        raise _Failed(inst, call, t, status)


def _set_start_values(rs: ResolvedSystem, inst: _Instance, t0: float) -> None:
    component = rs.system.component(inst.name)
    by_kind: dict[str, list[tuple[int, object]]] = {}
    for name, value in component.start_values.items():
        v = rs.variables[inst.name][name]
        by_kind.setdefault(variable_type(v), []).append((v.valueReference, value))
    for kind, items in by_kind.items():
        n = len(items)
        vr = (ctypes.c_uint * n)(*(r for r, _ in items))
        if kind == "String":
            values = (ctypes.c_char_p * n)(*(str(x).encode("utf-8") for _, x in items))
        else:
            values = (_C[kind] * n)(*(int(x) if kind != "Real" else float(x) for _, x in items))
        _check(inst.name, _SET[kind], t0, inst.fn[_SET[kind]](inst.handle, vr, ctypes.c_size_t(n),
                                                            values))


class _Run:
    """One simulation: set-up, loop, tear-down."""

    def __init__(self, system: System, debug_logging: bool, log_limit: int,
                 coupling: Coupling = "gauss-seidel") -> None:
        if coupling not in COUPLINGS:
            raise ValueError(f"coupling {coupling!r} is not one of {', '.join(COUPLINGS)}")
        self.rs = resolve(system)
        self.coupling = coupling
        self.schedule: Schedule = plan_system(system, coupling)
        self.layout: OutputLayout = layout_outputs(self.rs)
        self.book = _LogBook(log_limit)
        self.callbacks = _callbacks(self.book)
        self.debug_logging = debug_logging
        self.real = _Buffers(self.layout.n_real, ctypes.c_double, np.float64)
        self.ints = _Buffers(self.layout.n_int, ctypes.c_int, np.int32)
        n = self.rs.n_steps
        self.time = system.start_time + np.arange(n + 1) * system.step_size
        self.res_real = np.zeros((n + 1, self.layout.n_real))
        self.res_int = np.zeros((n + 1, self.layout.n_int), dtype=np.int32)
        self.rows = 0
        self.instances: dict[str, _Instance] = {}
        self.workdir = Path(tempfile.mkdtemp(prefix="vsensor-cosim-"))

    # -- set-up ---------------------------------------------------------------------------
    def _load(self, name: str) -> _Instance:
        component = self.rs.system.component(name)
        md = self.rs.models[name]
        unzipdir = safe_extract(component.fmu, self.workdir / name)
        slave = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        names = ["fmi2SetupExperiment", "fmi2EnterInitializationMode",
                 "fmi2ExitInitializationMode", "fmi2DoStep", "fmi2Terminate", "fmi2FreeInstance",
                 *_SET.values(), *_GET.values()]
        inst = _Instance(name, slave, ctypes.c_void_p(), {n: _raw(slave, n) for n in names})
        self.instances[name] = inst
        t0 = self.rs.system.start_time
        try:
            slave.instantiate(callbacks=self.callbacks, loggingOn=self.debug_logging)
        except Exception:
            raise _Failed(name, "fmi2Instantiate", t0, 3) from None
        inst.instantiated = True
        inst.handle = ctypes.c_void_p(slave.component)
        return inst

    def _wire(self) -> None:
        """Build the per-instance call tables from the connections and the layout."""
        delayed = set(self.schedule.delayed)
        inputs: dict[str, dict[str, list[tuple[int, Connection]]]] = {}
        for conn in self.rs.system.connections:
            v = self.rs.variable(conn.target)
            inputs.setdefault(conn.target.instance, {}).setdefault(variable_type(v), []).append(
                (v.valueReference, conn))
        for name, inst in self.instances.items():
            sets, init_sets = [], []
            for kind, items in inputs.get(name, {}).items():
                sets.append(self._set_call(inst, kind, items, delayed, use_prev=True))
                gs = [(vr, c) for vr, c in items if c not in delayed]
                if gs:
                    init_sets.append(self._set_call(inst, kind, gs, delayed, use_prev=False))
            inst.sets, inst.init_sets = tuple(sets), tuple(init_sets)
            gets = []
            for block in self.layout.blocks[name]:
                buf = self.real if block.kind == "Real" else self.ints
                n = len(block.vrs)
                gets.append((inst.fn[_GET[block.kind]], (ctypes.c_uint * n)(*block.vrs),
                             ctypes.c_size_t(n), buf.window(block.start, n, _C[block.kind]),
                             _GET[block.kind]))
            inst.gets = tuple(gets)
        for conn in self.schedule.gauss_seidel:
            self.instances[conn.source.instance].feeds_gauss_seidel = True

    def _set_call(self, inst: _Instance, kind: str, items: list[tuple[int, Connection]],
                  delayed: set[Connection], use_prev: bool) -> tuple:
        buf = self.real if kind == "Real" else self.ints
        n = len(items)
        values = (_C[kind] * n)()
        pairs = []
        for i, (_, conn) in enumerate(items):
            _, slot = self.layout.slot(conn.source.instance, conn.source.variable)
            pairs.append((i, slot + buf.n if use_prev and conn in delayed else slot))
        return (inst.fn[_SET[kind]], (ctypes.c_uint * n)(*(vr for vr, _ in items)),
                ctypes.c_size_t(n), values, _gather(values, buf, pairs), _SET[kind])

    def initialise(self) -> None:
        system = self.rs.system
        t0, t1 = system.start_time, system.stop_time
        for c in system.components:
            inst = self._load(c.name)
            _check(c.name, "fmi2SetupExperiment", t0, inst.fn["fmi2SetupExperiment"](
                inst.handle, 0, ctypes.c_double(0.0), ctypes.c_double(t0), 1, ctypes.c_double(t1)))
            _set_start_values(self.rs, inst, t0)
        self._wire()
        order = [self.instances[n] for n in self.schedule.order]
        for inst in order:
            _check(inst.name, "fmi2EnterInitializationMode", t0,
                   inst.fn["fmi2EnterInitializationMode"](inst.handle))
        for inst in order:
            for fn, vr, n, values, gather, call in inst.init_sets:
                gather()
                _check(inst.name, f"{call} (initialization mode)", t0, fn(inst.handle, vr, n, values))
            if inst.feeds_gauss_seidel:
                for fn, vr, n, values, call in inst.gets:
                    _check(inst.name, f"{call} (initialization mode)", t0,
                           fn(inst.handle, vr, n, values))
        for inst in order:
            _check(inst.name, "fmi2ExitInitializationMode", t0,
                   inst.fn["fmi2ExitInitializationMode"](inst.handle))
        for inst in order:
            for fn, vr, n, values, call in inst.gets:
                _check(inst.name, call, t0, fn(inst.handle, vr, n, values))
        self.res_real[0] = self.real.now
        self.res_int[0] = self.ints.now
        self.rows = 1
        # The delayed inputs of the first step: the initial outputs, or 0 in Jacobi mode
        # (the buffers start zeroed).  steps() takes this copy at the end of each step.
        if self.coupling == "gauss-seidel":
            self.real.prev[:] = self.real.now
            self.ints.prev[:] = self.ints.now

    # -- the loop -------------------------------------------------------------------------
    def steps(self, k0: int, k1: int) -> None:
        """Macro steps k0 .. k1-1 (from t_k to t_k+1); rows k0+1 .. k1 are recorded."""
        t0, h = self.rs.system.start_time, self.rs.system.step_size
        plan_ = tuple((i.name, i.fn["fmi2DoStep"], i.handle, i.sets, i.gets)
                      for i in (self.instances[n] for n in self.schedule.order))
        kinds = {self.rs.variable(c.source).type for c in self.schedule.delayed}
        snap_real = self.layout.n_real > 0 and "Real" in kinds
        snap_int = self.layout.n_int > 0 and bool(kinds - {"Real"})
        real_now, real_prev = self.real.now, self.real.prev
        int_now, int_prev = self.ints.now, self.ints.prev
        res_real, res_int = self.res_real, self.res_int
        tc, hc, true = ctypes.c_double(), ctypes.c_double(h), ctypes.c_int(1)
        for k in range(k0, k1):
            t = t0 + k * h
            tc.value = t
            for name, do_step, handle, sets, gets in plan_:
                for fn, vr, n, values, gather, call in sets:
                    gather()
                    s = fn(handle, vr, n, values)
                    if s > 1:
                        raise _Failed(name, call, t, s)
                s = do_step(handle, tc, hc, true)
                if s > 1:
                    raise _Failed(name, "fmi2DoStep", t, s)
                for fn, vr, n, values, call in gets:
                    s = fn(handle, vr, n, values)
                    if s > 1:
                        raise _Failed(name, call, t, s)
            res_real[k + 1] = real_now
            res_int[k + 1] = int_now
            self.rows = k + 2
            if snap_real:
                real_prev[:] = real_now
            if snap_int:
                int_prev[:] = int_now

    # -- tear-down ------------------------------------------------------------------------
    def close(self, terminate: bool) -> None:
        for inst in self.instances.values():
            if inst.instantiated:
                if terminate:
                    inst.fn["fmi2Terminate"](inst.handle)
                inst.fn["fmi2FreeInstance"](inst.handle)
            inst.slave.freeLibrary()
        self.instances.clear()
        shutil.rmtree(self.workdir, ignore_errors=True)

    def frame(self) -> pd.DataFrame:
        df = make_frame(self.layout, self.time, self.res_real, self.res_int, self.rows)
        df.attrs["coupling"] = self.coupling
        df.attrs["order"] = list(self.schedule.order)
        df.attrs["delayed"] = [str(c) for c in self.schedule.delayed]
        df.attrs["log"] = [str(r) for r in self.book.records]
        return df

    @property
    def calls_per_step(self) -> int:
        return sum(len(i.sets) + 1 + len(i.gets) for i in self.instances.values())


def _use_progress(progress: bool | None) -> bool:
    return sys.stderr.isatty() if progress is None else progress


def simulate(system: System, *, progress: bool | None = None, debug_logging: bool = False,
             log_limit: int = 200, coupling: Coupling = "gauss-seidel") -> pd.DataFrame:
    """Run the System; return every output at every communication point.

    coupling: "gauss-seidel" (the default: loops cut at the fewest connections, the rest
    undelayed) or "jacobi" (every connection delayed, 0 over the first step, as
    fmpy.ssp.simulate_ssp; see the module docstring).
    progress: a tqdm bar (shown after 2 s); None shows it when stderr is a terminal.
    debug_logging: instantiate the FMUs with loggingOn (their debug categories).
    ``df.attrs`` holds ``units``, the ``coupling``, the step ``order``, the ``delayed``
    connections, the last ``log`` messages and ``timing`` (seconds, FMI calls per macro step).
    """
    stamp = _time.perf_counter()
    run = _Run(system, debug_logging, log_limit, coupling)
    timing = {"setup_s": 0.0, "loop_s": 0.0, "teardown_s": 0.0}
    terminate = False
    try:
        try:
            run.initialise()
            timing["setup_s"] = _time.perf_counter() - stamp
            stamp = _time.perf_counter()
            n = run.rs.n_steps
            chunk = max(1, min(5000, n // 200))
            with tqdm(total=n, unit="step", disable=not _use_progress(progress), delay=2.0,
                      desc=system.name, leave=False) as bar:
                for k0 in range(0, n, chunk):
                    k1 = min(n, k0 + chunk)
                    run.steps(k0, k1)
                    bar.update(k1 - k0)
            timing["loop_s"] = _time.perf_counter() - stamp
            terminate = True
        except _Failed as failure:
            raise FMUError(failure.instance, failure.call, failure.t, failure.status,
                           tuple(run.book.records), run.frame()) from None
        timing["calls_per_step"] = run.calls_per_step
    finally:
        stamp = _time.perf_counter()
        run.close(terminate)
        timing["teardown_s"] = _time.perf_counter() - stamp
    df = run.frame()
    df.attrs["timing"] = timing
    return df
