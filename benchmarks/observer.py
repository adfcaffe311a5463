"""Benchmark of the observer FMUs: µs per observer step through fmpy's raw calls.

Each observer (example specs of every structure the engine runs, or the specs given with
--spec) and a no-op baseline (FaultInjector without a fault: its step copies one input to one
output) are stepped side by side in one process at 5 ms, each step being fmi2SetReal of every
input, fmi2DoStep and fmi2GetReal of every Real output (the baseline's one input and output set
and read as many times, so the calls cost the same), in turns of --chunk steps; each chunk
counts with its least time over --repeat runs. Printed per observer: µs per step, the ratio to
the baseline, and the model time per step (observer minus baseline: the engine's own cost; the
issue's targets are <= 1 µs for the linear forms, <= 50 µs for NSM; the example NSM specs have
NSMEstimator's default reduced set of 2000 points).

    python benchmarks/observer.py [--steps 20000] [--chunk 500] [--repeat 5] [--clock wall|cpu] [--spec SPEC.json ...]
"""

from __future__ import annotations

import argparse
import ctypes
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from vsensor.cosim.build import build_fmu
from vsensor.cosim.observer_fmu import example_spec, package
from vsensor.identify.spec import ObserverSpec

H = 0.005


class Stepper:
    """One instance with preallocated ctypes arguments: a step is set inputs, doStep, get outputs."""

    def __init__(self, fmu: Path, shape: tuple[int, int] | None = None,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.clock = clock
        d = extract(str(fmu))
        md = read_model_description(d)
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName="bench")
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        ins = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
        outs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        if shape:     # the baseline: its one input and output set and read as often as the observer's
            ins, outs = ins[:1] * shape[0], outs[:1] * shape[1]
        self.vin = (ctypes.c_uint * len(ins))(*[v.valueReference for v in ins])
        self.vout = (ctypes.c_uint * len(outs))(*[v.valueReference for v in outs])
        self.xin = (ctypes.c_double * len(ins))(*[0.0] * len(ins))
        self.xout = (ctypes.c_double * len(outs))()
        self.nin, self.nout = len(ins), len(outs)
        self.t = 0.0
        self.inputs = np.zeros(len(ins))

    def run(self, n: int, x: np.ndarray) -> float:
        s, c = self.slave, self.slave.component
        setr, dostep, getr = s.fmi2SetReal, s.fmi2DoStep, s.fmi2GetReal
        xin, vin, vout, xout, nin, nout = self.xin, self.vin, self.vout, self.xout, self.nin, self.nout
        t = self.t
        start = self.clock()
        for k in range(n):
            row = x[k % len(x)]
            for j in range(nin):
                xin[j] = row[j]
            setr(c, vin, nin, xin)
            dostep(c, t, H, 1)
            getr(c, vout, nout, xout)
            t += H
        self.t = t
        return self.clock() - start


def inputs_for(spec: ObserverSpec | None, n: int) -> np.ndarray:
    """Driving-like inputs: 20 m/s straight with a slow steering sine (yaw rate), strokes and currents
    around their middle (modal)."""
    t = H * np.arange(n)
    if spec is None:
        return np.sin(t)[:, None]
    cols = []
    for p in spec.inputs:
        if p.name.startswith("wheel_speed"):
            cols.append(20.0 / 0.3 + 0.5 * np.sin(0.7 * t))
        elif p.name == "steering_wheel_angle":
            cols.append(0.3 * np.sin(0.5 * t))
        elif p.name == "ay":
            cols.append(1.5 * np.sin(0.5 * t))
        elif p.name.startswith("stroke"):
            cols.append(0.01 * np.sin(9.0 * t))
        else:
            cols.append(1.0 + 0.3 * np.sin(3.0 * t))
    return np.column_stack(cols)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--chunk", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--spec", nargs="*", default=[], help="observer specs to benchmark (default: example specs)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall time (perf_counter), or this process's CPU time (process_time: on a shared, "
                         "loaded machine the time the process was not running is left out)")
    args = ap.parse_args()
    clock = time.perf_counter if args.clock == "wall" else time.process_time
    with tempfile.TemporaryDirectory(prefix="vsensor-bench-") as tmp:
        root = Path(tmp)
        if args.spec:
            stems = [Path(s).stem for s in args.spec]
            specs = {(Path(s).stem if stems.count(Path(s).stem) == 1 else f"{Path(s).parent.name}/{Path(s).stem}"):
                     ObserverSpec.load(s) for s in args.spec}
        else:
            specs = {"linear yaw nu=10": example_spec("yaw-rate", "linear", 10),
                     "linear yaw nu=30": example_spec("yaw-rate", "linear", 30),
                     "recursive modal nu=10": example_spec("modal", "recursive", 10),
                     "lpv yaw x3 nu=20": example_spec("yaw-rate", "lpv", 20),
                     "statespace yaw x4": example_spec("yaw-rate", "statespace"),
                     "nsm yaw 2000 points": example_spec("yaw-rate", "nsm", 20),
                     "nsm modal 2000 points": example_spec("modal", "nsm", 20)}
        base_fmu = build_fmu("FaultInjector", root / "base")
        steppers: dict[str, tuple[Stepper, ObserverSpec | None]] = {}
        baseline: dict[str, str] = {}
        for label, spec in specs.items():
            fmu = package(spec, root / label.replace(" ", "_") / f"{spec.model_name}.fmu")
            shape = (len(spec.inputs), 2 * len(spec.outputs))
            base = f"no-op {shape[0]} in {shape[1]} out"
            if base not in steppers:
                steppers[base] = (Stepper(base_fmu, shape, clock), None)
            steppers[label] = (Stepper(fmu, clock=clock), spec)
            baseline[label] = base
        xs = {k: inputs_for(spec, 4000) if spec else np.sin(H * np.arange(4000))[:, None].repeat(st.nin, 1)
              for k, (st, spec) in steppers.items()}
        chunks = args.steps // args.chunk
        best = {k: np.full(chunks, np.inf) for k in steppers}
        for _ in range(args.repeat):
            for c in range(chunks):
                for k, (st, _) in steppers.items():
                    best[k][c] = min(best[k][c], st.run(args.chunk, xs[k]))
        per_step = {k: best[k].sum() / (chunks * args.chunk) * 1e6 for k in steppers}
        print(f"{'FMU':<24} {'us/step':>9} {'ratio':>7} {'model us/step':>14}   "
              f"({args.steps} steps of 5 ms, set inputs + doStep + get outputs, best of {args.repeat}, "
              f"{args.clock} time)")
        for k, (_, spec) in steppers.items():
            if spec is None:
                print(f"{k:<24} {per_step[k]:9.3f} {1.0:7.2f} {0.0:14.3f}")
                continue
            base = per_step[baseline[k]]
            print(f"{k:<24} {per_step[k]:9.3f} {per_step[k] / base:7.2f} {per_step[k] - base:14.3f}"
                  f"  width {_width(spec)}, against {baseline[k]}")


def _width(spec: ObserverSpec) -> str:
    s = spec.structure
    if s.get("type") == "nsm":
        return f"{len(s['points'])} points x {len(s['points'][0])}"
    if s.get("type") == "statespace":
        return f"{len(s['states'])} states"
    return str(int(sum(int(L) + 1 for L in s.get("lags", []))))


if __name__ == "__main__":
    main()
