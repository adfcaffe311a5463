"""A master that keeps its FMU instances between runs: :class:`Runner` runs one System after
another, each FMU extracted once and each instance instantiated once, reset with fmi2Reset
before it is used again instead of being freed and loaded anew.

A run on reused instances gives the same results as :func:`vsensor.cosim.master.simulate` on
fresh ones (fmi2Reset returns an instance to its start values; the run then sets its own).
An instance that fails a run, or whose reset fails, is freed and instantiated again from the
extracted files the next time it is needed.  Instances are keyed by their name and their FMU
file, so Systems of different shapes share whatever instances they have in common.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
import time as _time
from pathlib import Path
from types import TracebackType

import pandas as pd
from fmpy.fmi2 import FMU2Slave
from fmpy.model_description import ModelDescription

from .fmu_check import check_extracted_binary, check_fmu, safe_extract
from .master import _FUNCTIONS, _callbacks, _Failed, _Instance, _LogBook, _raw, _Run, execute
from .plan import InstancePlan, make_plan
from .schedule import Coupling, check_coupling
from .system import System, resolve

#: Key of a kept instance: (instance name, FMU file resolved, guid).
_Key = tuple[str, str, str]


class _Kept:
    """An instance kept between runs, and whether it is fresh (no reset needed)."""

    def __init__(self, inst: _Instance) -> None:
        self.inst = inst
        self.fresh = True
        self.reset = _raw(inst.slave, "fmi2Reset")


class _ReusedRun(_Run):
    """A run whose instances come from (and go back to) a :class:`Runner`."""

    def __init__(self, plan, runner: Runner) -> None:  # noqa: ANN001  (a Plan)
        super().__init__(plan, runner.debug_logging, runner.log_limit)
        self.runner = runner
        self.book = runner.book            # the logger the kept instances were instantiated with
        self.book.records.clear()
        self.used: list[_Key] = []

    def _load(self, ip: InstancePlan) -> _Instance:
        key = self.runner.key(ip)
        self.used.append(key)
        kept = self.runner.instance(ip, key)
        inst = kept.inst
        if not kept.fresh and kept.reset(inst.handle) > 1:
            self.runner.discard(key)
            raise _Failed(ip.name, "fmi2Reset", self.plan.start_time, 3)
        kept.fresh = False
        self.instances[ip.name] = inst
        return inst

    def close(self, terminate: bool) -> None:
        for key in self.used:
            kept = self.runner.kept.get(key)
            if kept is None:
                continue
            if not terminate:                       # a failed run: start that instance afresh
                self.runner.discard(key)
            else:
                kept.inst.fn["fmi2Terminate"](kept.inst.handle)
        self.instances.clear()
        self.stepped, self.table = (), ()


class Runner:
    """Runs Systems on FMU instances kept from one run to the next (see the module docstring).

    Use it as a context manager, or call :meth:`close` to free the instances and remove the
    extracted FMUs."""

    def __init__(self, workdir: Path | None = None, *, debug_logging: bool = False,
                 log_limit: int = 200) -> None:
        self._own_workdir = workdir is None
        self.workdir = Path(tempfile.mkdtemp(prefix="vsensor-runner-")) if workdir is None else Path(workdir)
        self.debug_logging = debug_logging
        self.log_limit = log_limit
        self.book = _LogBook(log_limit)
        self.callbacks = _callbacks(self.book)
        self.kept: dict[_Key, _Kept] = {}
        self.unzipped: dict[str, Path] = {}
        #: how many times an FMU was extracted and an instance instantiated (for the tests)
        self.extractions = 0
        self.instantiations = 0

    @staticmethod
    def key(ip: InstancePlan) -> _Key:
        return ip.name, str(Path(ip.fmu).resolve()), ip.guid

    def _unzip(self, ip: InstancePlan) -> Path:
        fmu = str(Path(ip.fmu).resolve())
        done = self.unzipped.get(fmu)
        if done is None:
            done = safe_extract(ip.fmu, self.workdir / f"fmu{len(self.unzipped)}_{Path(fmu).stem}")
            check_extracted_binary(ip.fmu, done, ip.model_identifier)
            self.unzipped[fmu] = done
            self.extractions += 1
        return done

    def instance(self, ip: InstancePlan, key: _Key) -> _Kept:
        """The kept instance for this plan entry, instantiated on first use."""
        kept = self.kept.get(key)
        if kept is not None:
            return kept
        slave = FMU2Slave(guid=ip.guid, unzipDirectory=str(self._unzip(ip)),
                          modelIdentifier=ip.model_identifier, instanceName=ip.name)
        inst = _Instance(ip.name, slave, ctypes.c_void_p(), {n: _raw(slave, n) for n in _FUNCTIONS})
        try:
            slave.instantiate(callbacks=self.callbacks, loggingOn=self.debug_logging)
        except Exception:
            slave.freeLibrary()
            raise _Failed(ip.name, "fmi2Instantiate", 0.0, 3) from None
        inst.instantiated = True
        inst.handle = ctypes.c_void_p(slave.component)
        self.instantiations += 1
        kept = self.kept[key] = _Kept(inst)
        return kept

    def discard(self, key: _Key) -> None:
        """Free a kept instance (it is instantiated again when next needed)."""
        kept = self.kept.pop(key, None)
        if kept is not None:
            kept.inst.fn["fmi2FreeInstance"](kept.inst.handle)
            kept.inst.slave.freeLibrary()

    def models(self, system: System) -> dict[str, ModelDescription]:
        return {c.name: check_fmu(c.fmu) for c in system.components}

    def simulate(self, system: System, *, coupling: Coupling = "gauss-seidel",
                 timeout: float | None = None, progress: bool | None = False) -> pd.DataFrame:
        """As :func:`vsensor.cosim.master.simulate`, on the kept instances."""
        stamp = _time.perf_counter()
        check_coupling(coupling)
        run = _ReusedRun(make_plan(resolve(system, self.models(system)), coupling), self)
        return execute(run, system.name, stamp, progress, timeout)

    def close(self) -> None:
        for key in list(self.kept):
            self.discard(key)
        self.unzipped.clear()
        if self._own_workdir:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
