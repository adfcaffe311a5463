"""Running an observer FMU through fmpy's raw calls over port samples, as a co-simulation master
would (used by the tests and benchmarks/observer.py)."""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class Observer:
    """An instance of an observer FMU (extracted once), stepped by hand."""

    def __init__(self, fmu: str | Path, name: str = "obs", unzip: str | None = None) -> None:
        self.dir = unzip or extract(str(fmu))
        self._own = unzip is None
        self.md = read_model_description(self.dir)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.reals = [v.name for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()

    def start(self, x0: Sequence[float], t0: float = 0.0) -> None:
        self.fmu.setupExperiment(startTime=t0)
        self.fmu.enterInitializationMode()
        self.set(x0)
        self.fmu.exitInitializationMode()

    def set(self, x: Sequence[float]) -> None:
        self.fmu.setReal([self.vr[n] for n in self.inputs], [float(v) for v in x])

    def outputs(self) -> np.ndarray:
        return np.array(self.fmu.getReal([self.vr[n] for n in self.reals]))

    def valid(self) -> bool:
        return bool(self.fmu.getBoolean([self.vr["valid"]])[0])

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        if self._own:
            shutil.rmtree(self.dir, ignore_errors=True)


def run(fmu: str | Path, x: np.ndarray, sample_time: float, step_samples: float = 1.0,
        unzip: str | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the FMU over the port samples ``x`` (n, m) with communication steps of ``step_samples``
    sample times; return (the communication times, the Real outputs (k, nout), valid (k,)) at every
    communication point. The inputs set before a step are the samples at the step's end (a
    Gauss-Seidel master); between samples the last sample's inputs."""
    obs = Observer(fmu, unzip=unzip)
    try:
        obs.start(x[0])
        h = step_samples * sample_time
        n_steps = int(round((len(x) - 1) / step_samples))
        times, outs, valid = [0.0], [obs.outputs()], [obs.valid()]
        t = 0.0
        for k in range(1, n_steps + 1):
            t_next = k * h
            obs.set(x[min(len(x) - 1, int(np.floor(k * step_samples + 1e-9)))])
            obs.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t = t_next
            times.append(t)
            outs.append(obs.outputs())
            valid.append(obs.valid())
        return np.array(times), np.array(outs), np.array(valid)
    finally:
        obs.close()
