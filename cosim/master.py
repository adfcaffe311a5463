"""The fixed-step co-simulation master: runs a System of FMI 2.0 co-simulation
FMUs through fmpy's FMU2Slave and returns every output at every communication
point as a DataFrame.

What a run does is decided before any FMU is loaded, by :func:`vsensor.cosim.plan.make_plan`
(a pure function of the resolved System: the calls, their arguments, the order); the
runner here binds that plan to ctypes and only loads, instantiates, initialises, steps
and frees.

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
import math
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

from .fmu_check import check_extracted_binary, safe_extract
from .plan import InstancePlan, Plan, SetCall, StartValues, make_plan
from .results import Block, make_frame
from .schedule import Coupling, check_coupling
from .system import System, resolve

STATUS = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")
#: Log messages of an instance quoted in an FMUError.
QUOTED_MESSAGES = 8
#: Gathers of more inputs than this use numpy.take instead of element copies.
TAKE_THRESHOLD = 8

_C = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}
#: The FMI functions the runner calls.
_FUNCTIONS = ("fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
              "fmi2DoStep", "fmi2Terminate", "fmi2FreeInstance",
              *(f"fmi2Set{k}" for k in ("Real", "Integer", "Boolean", "String")),
              *(f"fmi2Get{k}" for k in _C))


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


def instantiate_check(directory: str | Path, model_identifier: str, guid: str) -> None:
    """Instantiate the FMU unpacked in ``directory`` once and free it again: what a tool does first. A
    binary that does not load, or a failed ``fmi2Instantiate`` (an observer's resource beyond what its
    engine holds, a missing resource), raises :class:`RuntimeError` quoting fmpy's error or the
    messages the FMU logged."""
    book = _LogBook(QUOTED_MESSAGES)
    callbacks = _callbacks(book)
    try:
        slave = FMU2Slave(guid=guid, unzipDirectory=str(directory), modelIdentifier=model_identifier,
                          instanceName=model_identifier)
    except Exception as exc:     # fmpy raises a bare Exception (or OSError) for a library it cannot load
        raise RuntimeError(f"{model_identifier}: its binary does not load: {exc}") from None
    try:
        slave.instantiate(callbacks=callbacks, loggingOn=False)
    except Exception:
        lines = [f"  {r.message}" for r in book.records] or ["  (it logged no message)"]
        raise RuntimeError("\n".join([f"{model_identifier}: fmi2Instantiate failed:", *lines])) from None
    finally:
        if getattr(slave, "component", None) is not None:
            slave.fmi2FreeInstance(slave.component)
        slave.freeLibrary()       # once (fmpy's freeInstance would close the library too)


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


def _gather(dst: ctypes.Array, src: _Buffers, slots: list[int]) -> Callable[[], None]:
    """A function copying src slots into dst: dst[i] = src[slots[i]]."""
    if len(slots) > TAKE_THRESHOLD:
        idx = np.array(slots, dtype=np.intp)
        out = np.frombuffer(dst, dtype=src.np.dtype)
        buf = src.np
        return lambda: np.take(buf, idx, out=out, mode="clip")
    table = tuple(enumerate(slots))
    c = src.c

    def copy() -> None:
        for i, j in table:
            dst[i] = c[j]
    return copy


#: A bound fmi2Set* of connected inputs: (function, vrs, n, values, gather, call name).
_BoundSet = tuple[Callable[..., int], ctypes.Array, ctypes.c_size_t, ctypes.Array,
                  Callable[[], None], str]
#: A bound fmi2Get*: (function, vrs, n, values written in place in the buffer, call name).
_BoundGet = tuple[Callable[..., int], ctypes.Array, ctypes.c_size_t, ctypes.Array, str]


@dataclass
class _Instance:
    """An instance as loaded: its handle and its plan's calls bound to ctypes arguments."""

    name: str
    slave: FMU2Slave
    handle: ctypes.c_void_p
    fn: dict[str, Callable[..., int]]
    sets: tuple[_BoundSet, ...] = ()
    init_sets: tuple[_BoundSet, ...] = ()
    gets: tuple[_BoundGet, ...] = ()
    gets_in_init: bool = False
    instantiated: bool = False


def _check(inst: str, call: str, t: float, status: int) -> None:
    if status > 1:
        raise _Failed(inst, call, t, status)


def _vrs(vrs: tuple[int, ...]) -> ctypes.Array:
    return (ctypes.c_uint * len(vrs))(*vrs)


def _set_start_values(inst: _Instance, batch: StartValues, t0: float) -> None:
    n = len(batch.vrs)
    if batch.kind == "String":
        values = (ctypes.c_char_p * n)(*(str(x).encode("utf-8") for x in batch.values))
    else:
        values = (_C[batch.kind] * n)(*batch.values)
    _check(inst.name, batch.function, t0,
           inst.fn[batch.function](inst.handle, _vrs(batch.vrs), ctypes.c_size_t(n), values))


class _Run:
    """One run of a Plan: load, initialise, step, free."""

    def __init__(self, plan: Plan, debug_logging: bool, log_limit: int) -> None:
        self.plan = plan
        self.book = _LogBook(log_limit)
        self.callbacks = _callbacks(self.book)
        self.debug_logging = debug_logging
        self.real = _Buffers(plan.layout.n_real, ctypes.c_double, np.float64)
        self.ints = _Buffers(plan.layout.n_int, ctypes.c_int, np.int32)
        n = plan.n_steps
        self.time = plan.start_time + np.arange(n + 1) * plan.step_size
        self.res_real = np.zeros((n + 1, plan.layout.n_real))
        self.res_int = np.zeros((n + 1, plan.layout.n_int), dtype=np.int32)
        self.rows = 0
        self.instances: dict[str, _Instance] = {}
        self.stepped: tuple[_Instance, ...] = ()
        #: per instance in step order: (name, fmi2DoStep, handle, sets, gets)
        self.table: tuple = ()
        delayed = plan.delayed_buffers()
        #: whether the buffers are copied after each step (a delayed input reads them)
        self.snapshots = (self.real.n > 0 and "real" in delayed,
                          self.ints.n > 0 and "int" in delayed)
        #: where the FMUs are extracted: made by the first load (a reused instance needs none)
        self.workdir: Path | None = None

    # -- set-up ---------------------------------------------------------------------------
    def _load(self, ip: InstancePlan) -> _Instance:
        if self.workdir is None:
            self.workdir = Path(tempfile.mkdtemp(prefix="vsensor-cosim-"))
        unzipdir = safe_extract(ip.fmu, self.workdir / ip.name)
        check_extracted_binary(ip.fmu, unzipdir, ip.model_identifier)
        slave = FMU2Slave(guid=ip.guid, unzipDirectory=str(unzipdir),
                          modelIdentifier=ip.model_identifier, instanceName=ip.name)
        inst = _Instance(ip.name, slave, ctypes.c_void_p(), {n: _raw(slave, n) for n in _FUNCTIONS})
        self.instances[ip.name] = inst
        try:
            slave.instantiate(callbacks=self.callbacks, loggingOn=self.debug_logging)
        except Exception:
            raise _Failed(ip.name, "fmi2Instantiate", self.plan.start_time, 3) from None
        inst.instantiated = True
        inst.handle = ctypes.c_void_p(slave.component)
        return inst

    def _buffer(self, kind: str) -> _Buffers:
        return self.real if kind == "Real" else self.ints

    def _bind_set(self, inst: _Instance, call: SetCall) -> _BoundSet:
        buf = self._buffer(call.kind)
        n = len(call.inputs)
        values = (_C[call.kind] * n)()
        slots = [i.slot + buf.n if i.delayed else i.slot for i in call.inputs]
        return (inst.fn[call.function], _vrs(call.vrs), ctypes.c_size_t(n), values,
                _gather(values, buf, slots), call.function)

    def _bind_get(self, inst: _Instance, block: Block) -> _BoundGet:
        n = len(block.vrs)
        window = self._buffer(block.kind).window(block.start, n, _C[block.kind])
        return (inst.fn[block.function], _vrs(block.vrs), ctypes.c_size_t(n), window,
                block.function)

    def _bind(self, inst: _Instance, ip: InstancePlan) -> None:
        inst.sets = tuple(self._bind_set(inst, c) for c in ip.sets)
        inst.init_sets = tuple(self._bind_set(inst, c) for c in ip.init_sets)
        inst.gets = tuple(self._bind_get(inst, b) for b in ip.gets)
        inst.gets_in_init = ip.gets_in_init

    def initialise(self) -> None:
        plan = self.plan
        t0, t1 = plan.start_time, plan.stop_time
        for ip in plan.instances:
            inst = self._load(ip)
            _check(ip.name, "fmi2SetupExperiment", t0, inst.fn["fmi2SetupExperiment"](
                inst.handle, 0, ctypes.c_double(0.0), ctypes.c_double(t0), 1, ctypes.c_double(t1)))
            for batch in ip.start_values:
                _set_start_values(inst, batch, t0)
            self._bind(inst, ip)
        self.stepped = order = tuple(self.instances[n] for n in plan.order)
        self.table = tuple((i.name, i.fn["fmi2DoStep"], i.handle, i.sets, i.gets) for i in order)
        for inst in order:
            _check(inst.name, "fmi2EnterInitializationMode", t0,
                   inst.fn["fmi2EnterInitializationMode"](inst.handle))
        for inst in order:
            for fn, vr, n, values, gather, call in inst.init_sets:
                gather()
                _check(inst.name, f"{call} (initialization mode)", t0, fn(inst.handle, vr, n, values))
            if inst.gets_in_init:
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
        if plan.delayed_start_from_outputs:
            self.real.prev[:] = self.real.now
            self.ints.prev[:] = self.ints.now

    # -- the loop -------------------------------------------------------------------------
    def steps(self, k0: int, k1: int) -> None:
        """Macro steps k0 .. k1-1 (from t_k to t_k+1); rows k0+1 .. k1 are recorded."""
        t0, h = self.plan.start_time, self.plan.step_size
        table, (snap_real, snap_int) = self.table, self.snapshots
        real_now, real_prev = self.real.now, self.real.prev
        int_now, int_prev = self.ints.now, self.ints.prev
        res_real, res_int = self.res_real, self.res_int
        tc, hc, true = ctypes.c_double(), ctypes.c_double(h), ctypes.c_int(1)
        for k in range(k0, k1):
            t = t0 + k * h
            tc.value = t
            for name, do_step, handle, sets, gets in table:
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
        self.stepped, self.table = (), ()
        if self.workdir is not None:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def frame(self) -> pd.DataFrame:
        df = make_frame(self.plan.layout, self.time, self.res_real, self.res_int, self.rows)
        df.attrs["coupling"] = self.plan.coupling
        df.attrs["order"] = list(self.plan.order)
        df.attrs["delayed"] = [str(c) for c in self.plan.delayed]
        df.attrs["log"] = [str(r) for r in self.book.records]
        return df


def _use_progress(progress: bool | None) -> bool:
    return sys.stderr.isatty() if progress is None else progress


class RunTimeout(RuntimeError):
    """A run went on past its wall-clock deadline; ``results`` holds the rows computed before."""

    def __init__(self, name: str, time: float, budget: float, results: pd.DataFrame) -> None:
        super().__init__(f"{name}: stopped at t = {time:.6g} s, past its time budget of {budget:g} s "
                         "of wall-clock time")
        self.time, self.budget, self.results = time, budget, results


def simulate(system: System, *, progress: bool | None = None, debug_logging: bool = False,
             log_limit: int = 200, coupling: Coupling = "gauss-seidel",
             timeout: float | None = None) -> pd.DataFrame:
    """Run the System; return every output at every communication point.

    coupling: "gauss-seidel" (the default: loops cut at the fewest connections, the rest
    undelayed) or "jacobi" (every connection delayed, 0 over the first step, as
    fmpy.ssp.simulate_ssp; see the module docstring).
    progress: a tqdm bar (shown after 2 s); None shows it when stderr is a terminal.
    debug_logging: instantiate the FMUs with loggingOn (their debug categories).
    timeout: seconds of wall-clock time the run may take (checked between groups of steps);
    past it the run stops with :class:`RunTimeout`.
    ``df.attrs`` holds ``units``, the ``coupling``, the step ``order``, the ``delayed``
    connections, the last ``log`` messages and ``timing`` (seconds, FMI calls per macro step).
    """
    stamp = _time.perf_counter()
    check_coupling(coupling)
    run = _Run(make_plan(resolve(system), coupling), debug_logging, log_limit)
    return execute(run, system.name, stamp, progress, timeout)


def execute(run: _Run, name: str, stamp: float, progress: bool | None,
            timeout: float | None = None) -> pd.DataFrame:
    """Initialise, step and close a prepared run (see :func:`simulate`); stamp: when it began."""
    timing = {"setup_s": 0.0, "loop_s": 0.0, "teardown_s": 0.0}
    deadline = math.inf if timeout is None else stamp + timeout
    terminate = False
    try:
        try:
            run.initialise()
            timing["setup_s"] = _time.perf_counter() - stamp
            loop_start = _time.perf_counter()
            n = run.plan.n_steps
            chunk = max(1, min(5000, n // 200))
            with tqdm(total=n, unit="step", disable=not _use_progress(progress), delay=2.0,
                      desc=name, leave=False) as bar:
                for k0 in range(0, n, chunk):
                    if _time.perf_counter() > deadline:
                        raise RunTimeout(name, run.time[k0], float(timeout or 0.0), run.frame())
                    k1 = min(n, k0 + chunk)
                    run.steps(k0, k1)
                    bar.update(k1 - k0)
            timing["loop_s"] = _time.perf_counter() - loop_start
            terminate = True
        except _Failed as failure:
            raise FMUError(failure.instance, failure.call, failure.t, failure.status,
                           tuple(run.book.records), run.frame()) from None
        timing["calls_per_step"] = run.plan.calls_per_step
    finally:
        stamp = _time.perf_counter()
        run.close(terminate)
        timing["teardown_s"] = _time.perf_counter() - stamp
    df = run.frame()
    df.attrs["timing"] = timing
    return df
