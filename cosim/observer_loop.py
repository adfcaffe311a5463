"""An observer FMU in the vehicle harness, open loop: fed live by the plant FMU's sensor outputs
(and the commanded damper currents) in the fmpy master, its estimates going nowhere, so the ESP
and the skyhook run exactly as in the identification campaign.

:func:`run_open_loop` runs one experiment of an identification design (:mod:`vsensor.identify.design`)
with the observer added as an extra component of the campaign's own loop
(:func:`vsensor.identify.collect.experiment_setup`), and returns the logged experiment (the dataset
columns, as ``vsensor collect`` stores them), the observer FMU's outputs at every communication
point and ``predict`` of the spec on the same logged signals.

Coupling: the observer reads the plant (and the skyhook or the current noise) through
non-delayed connections, so the Gauss-Seidel master steps it after them: the inputs it samples at
t_k are the outputs logged at t_k, the same samples ``predict`` reads, and the two agree to
rounding with no delay (a cut connection, or ``coupling="jacobi"``, would feed it the samples of
t_(k-1) instead: a one-step delay, which :func:`one_step_delay` shows).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from vsensor.identify.collect import (CURRENT_NOISE, PLANT_COLUMNS, experiment_setup, plant_defaults,
                                      to_experiment)
from vsensor.identify.dataset import Experiment
from vsensor.identify.design import ExperimentSpec
from vsensor.identify.spec import ObserverSpec, predict

from .master import simulate
from .vehicle import PLANT, SKYHOOK, VehicleSetup, vehicle_system

OBSERVER = "observer"


@dataclass(frozen=True)
class OpenLoopRun:
    """One experiment with the observer in the loop."""

    experiment: Experiment       # the logged signals, as a dataset experiment
    fmu: pd.DataFrame            # the observer FMU's outputs (spec output names, bounds, valid)
    reference: pd.DataFrame      # predict(spec, experiment): the same columns


def observer_connections(spec: ObserverSpec, setup: VehicleSetup, name: str = OBSERVER) -> tuple[tuple[str, str], ...]:
    """(source, target) feeding each observer input from the loop: a plant sensor output, or the
    commanded damper current (the current-noise injector's output, else the skyhook's)."""
    conns = []
    for p in spec.inputs:
        if p.column in PLANT_COLUMNS:
            source = f"{PLANT}.{p.column}"
        elif p.column.startswith("damper_current_"):
            corner = p.column.rsplit("_", 1)[1]
            noise = f"{CURRENT_NOISE}{corner}"
            if noise in setup.extra:
                source = f"{noise}.signal_out"
            elif setup.with_skyhook:
                source = f"{SKYHOOK}.damper_current_{corner}"
            else:
                raise ValueError(f"observer input {p.name}: nothing in the loop commands the damper currents")
        else:
            raise ValueError(f"observer input {p.name}: column {p.column!r} is not a signal of the vehicle loop")
        conns.append((source, f"{name}.{p.name}"))
    return tuple(conns)


def with_observer(setup: VehicleSetup, spec: ObserverSpec, fmu: Path, name: str = OBSERVER) -> VehicleSetup:
    """``setup`` plus the observer FMU, fed from the loop and feeding nothing (open loop)."""
    if name in setup.extra:
        raise ValueError(f"the setup already has a component {name!r}")
    return dataclasses.replace(setup, extra={**setup.extra, name: (Path(fmu), {})},
                               extra_connections=setup.extra_connections + observer_connections(spec, setup, name))


def _outputs(spec: ObserverSpec) -> list[str]:
    return [p.name for p in spec.outputs] + list(spec.bound_names) + ["valid"]


def run_open_loop(experiment: ExperimentSpec, spec: ObserverSpec, observer_fmu: Path, fmu_dir: Path,
                  tables_dir: Path, coupling: str = "gauss-seidel") -> OpenLoopRun:
    """Run ``experiment`` in the campaign's loop with the observer FMU attached (see the module docstring)."""
    fmu_dir = Path(fmu_dir)
    defaults = plant_defaults(fmu_dir)
    scenario = experiment.scenario()
    setup = with_observer(experiment_setup(experiment, defaults, fmu_dir, scenario.metadata), spec, observer_fmu)
    system = vehicle_system(scenario, fmu_dir, Path(tables_dir), setup)
    df = simulate(system, progress=False, coupling=coupling)
    exp = to_experiment(df, experiment, setup.step_size, defaults, df.attrs.get("units", {}))
    fmu = pd.DataFrame({c: df[f"{OBSERVER}.{c}"].to_numpy() for c in _outputs(spec)})
    fmu.insert(0, "time", exp.data["time"].to_numpy())
    ref = predict(spec, exp)
    return OpenLoopRun(exp, fmu, ref[["time"] + _outputs(spec)])


def max_relative_error(run: OpenLoopRun, spec: ObserverSpec, shift: int = 0, skip: int = 0) -> dict[str, float]:
    """Per output and bound: max |FMU - predict| over max |predict|, the FMU's samples moved ``shift``
    communication steps earlier (1 compares a one-step-delayed coupling with predict) and the first
    ``skip`` samples left out."""
    out = {}
    for c in _outputs(spec)[:-1]:
        a, r = run.fmu[c].to_numpy(float), run.reference[c].to_numpy(float)
        if shift:
            a, r = a[shift:], r[:-shift]
        a, r = a[skip:], r[skip:]
        scale = float(np.max(np.abs(r))) or 1.0
        out[c] = float(np.max(np.abs(a - r)) / scale)
    return out


def one_step_delay(run: OpenLoopRun, spec: ObserverSpec, skip: int = 0) -> tuple[float, float]:
    """(max relative error as run, max relative error with the FMU moved one step earlier) over the
    estimates after ``skip`` samples: with a delayed coupling the second is the small one (a Jacobi
    master feeds 0 over the first step, a start the observer then forgets: ``skip`` past its memory)."""
    names: Sequence[str] = [p.name for p in spec.outputs]
    now = max(v for k, v in max_relative_error(run, spec, 0, skip).items() if k in names)
    early = max(v for k, v in max_relative_error(run, spec, 1, skip).items() if k in names)
    return now, early
