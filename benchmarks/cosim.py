"""Benchmark of the co-simulation master (vsensor.cosim.master).

Prints, for one system run for --steps macro steps:
- the real-time factor (simulated time / wall time of the stepping loop, and end to end);
- µs per macro step;
- the harness's own cost per FMI call: (loop time - time of the fmi2DoStep calls alone) /
  FMI calls per macro step, and the master's share of it: (loop time - time of the same
  bare ctypes calls) / FMI calls.  The bare calls run on instances of their own, with
  the same preallocated arguments, in a loop that does nothing else;
- the same harness cost of the previous master (the one before the plan / runner split,
  read from git at --previous into a temporary package), and the ratio new / previous;
- the ratio of fmpy.ssp.simulate_ssp's wall time to the harness's on the same .ssp.

The loops compared (new master, previous master, bare calls, doStep only) run side by
side in one process, each on its own instances, taking turns every --chunk macro steps,
so that a change of machine load hits them all alike; over --repeat such runs each chunk
counts with its least time (see Timings), and each figure comes with its jackknife
standard error over the runs.  A cost
that the noise cannot tell from zero is printed as an upper bound, never as a negative.

Systems: ``esp-loop`` (default: VehiclePlant, Driver and EspController in closed loop,
a 6.5 A sine with dwell run to 60 s at 5 ms), ``fi-loop`` (FaultInjectors only: a
three-instance loop feeding a two-instance chain) and ``closed-loop``
(vsensor.cosim.vehicle with the skyhook too, driving straight).

    python benchmarks/cosim.py [--system esp-loop] [--steps 12000] [--step-size 0.005] [--repeat 5]
                               [--chunk 20] [--previous REV | --skip-previous] [--skip-ssp]
"""

from __future__ import annotations

import argparse
import ctypes
import importlib
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np

from fmpy.ssp.simulation import simulate_ssp

from vsensor.cosim.build import build_fmu
from vsensor.cosim.master import _Run, simulate
from vsensor.cosim.plan import make_plan
from vsensor.cosim.ssp import SspError, save_ssp, ssp_parameter_set
from vsensor.cosim.scenarios.manoeuvres import DEG, sine_with_dwell, straight_line
from vsensor.cosim.system import System, resolve
from vsensor.cosim.vehicle import VehicleSetup, vehicle_system

#: The master before it became a plan and a runner (the baseline of --previous).
PREVIOUS = "fb55e4875a935db139b50023e0e5476de5cc976a"


def fi_loop(fmu_dir: Path, step: float, stop: float) -> System:
    fi = build_fmu("FaultInjector", fmu_dir)
    s = System(step_size=step, stop_time=stop, name="fi_loop")
    s.add("A", fi, fault_type=5, magnitude=0.5, signal_in=1.0)   # gain
    s.add("B", fi, fault_type=3, magnitude=1.0)                  # offset
    s.add("C", fi, fault_type=4, magnitude=0.1)                  # drift
    s.add("D", fi, fault_type=3, magnitude=-1.0)
    s.add("E", fi, fault_type=5, magnitude=2.0)
    for a, b in (("A", "B"), ("B", "C"), ("C", "A"), ("C", "D"), ("D", "E")):
        s.connect(f"{a}.signal_out", f"{b}.signal_in")
    return s


def closed_loop(fmu_dir: Path, step: float, stop: float) -> System:
    """The vehicle loop of vsensor.cosim.vehicle (plant, driver, ESP, skyhook), driving straight."""
    for model in ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector"):
        build_fmu(model, fmu_dir)
    return vehicle_system(straight_line(duration=stop), fmu_dir, fmu_dir / "tables",
                          VehicleSetup(step_size=step))


def esp_loop(fmu_dir: Path, step: float, stop: float) -> System:
    """Plant, driver and ESP: a 6.5 A sine with dwell (A = 22.7 deg, the plant's) lasting `stop` s;
    the Driver carries its tables, so fmpy.ssp.simulate_ssp can run the same system."""
    for model in ("VehiclePlant", "Driver", "EspController"):
        build_fmu(model, fmu_dir)
    scenario = sine_with_dwell(22.7 * DEG, 6.5)
    scenario = sine_with_dwell(22.7 * DEG, 6.5, after=stop - scenario.stop_time + 3.0)
    return vehicle_system(scenario, fmu_dir, fmu_dir / "tables",
                          VehicleSetup(step_size=step, with_skyhook=False), embed_tables=True)


SYSTEMS = {"esp-loop": esp_loop, "fi-loop": fi_loop, "closed-loop": closed_loop}

#: Advances a run from macro step k0 to k1.
Stepper = Callable[[int, int], None]


def load_previous(rev: str, dest: Path) -> ModuleType:
    """vsensor.cosim.master as it was at git revision rev, with the cosim modules it
    imports at that revision, written into dest and imported as a package of their own."""
    repo = Path(__file__).resolve().parent.parent
    package = dest / f"previous_cosim_{rev[:10]}"
    package.mkdir()
    (package / "__init__.py").write_text("")
    todo, seen = ["master"], set()
    while todo:
        module = todo.pop()
        if module in seen:
            continue
        seen.add(module)
        text = subprocess.run(["git", "-C", str(repo), "show", f"{rev}:cosim/{module}.py"],
                              check=True, capture_output=True, text=True).stdout
        (package / f"{module}.py").write_text(text)
        todo += re.findall(r"^\s*from \.(\w+) import", text, re.M)
    sys.path.insert(0, str(dest))
    return importlib.import_module(f"{package.name}.master")


def harness_run(system: System) -> tuple[_Run, Stepper]:
    run = _Run(make_plan(resolve(system)), debug_logging=False, log_limit=10)
    run.initialise()
    return run, run.steps


def previous_run(previous: ModuleType, system: System) -> tuple[object, Stepper]:
    run = previous._Run(system, debug_logging=False, log_limit=10)
    run.initialise()
    return run, run.steps


def bare_run(system: System, do_step_only: bool = False) -> tuple[_Run, Stepper]:
    """The master's FMI calls alone, on the same arguments (no gather, no check, no copy).
    With do_step_only, only the fmi2DoStep calls (the FMUs' own stepping work)."""
    run, _ = harness_run(system)
    table = [(i.fn["fmi2DoStep"], i.handle, [c[:4] for c in i.sets] if not do_step_only else [],
              [c[:4] for c in i.gets] if not do_step_only else []) for i in run.stepped]
    t0, h = system.start_time, system.step_size
    tc, hc, true = ctypes.c_double(), ctypes.c_double(h), ctypes.c_int(1)

    def steps(k0: int, k1: int) -> None:
        for k in range(k0, k1):
            tc.value = t0 + k * h
            for do_step, handle, sets, gets in table:
                for fn, vr, m, values in sets:
                    fn(handle, vr, m, values)
                do_step(handle, tc, hc, true)
                for fn, vr, m, values in gets:
                    fn(handle, vr, m, values)
    return run, steps


def side_by_side(makers: dict[str, Callable[[], tuple[object, Stepper]]], n: int,
                 chunk: int) -> dict[str, np.ndarray]:
    """Seconds each run spends in each chunk of macro steps, the runs taking turns every
    chunk (in a rotating order)."""
    runs = {name: make() for name, make in makers.items()}
    starts = range(0, n, chunk)
    spent = {name: np.zeros(len(starts)) for name in runs}
    names = list(runs)
    try:
        for turn, k0 in enumerate(starts):
            k1 = min(n, k0 + chunk)
            for name in names[turn % len(names):] + names[:turn % len(names)]:
                stamp = time.perf_counter()
                runs[name][1](k0, k1)
                spent[name][turn] = time.perf_counter() - stamp
    finally:
        for run, _ in runs.values():
            run.close(terminate=True)
    return spent


class Timings:
    """Chunk times of the loops over the repeated runs.  A loop's time is the sum over its
    chunks of the least time of that chunk over the runs: another process taking the CPU
    only ever adds time, so the least of each chunk drops it.  The uncertainty of a figure
    derived from these times is its jackknife standard error over the runs."""

    def __init__(self, runs: list[dict[str, np.ndarray]]) -> None:
        self.runs = runs

    def _time(self, runs: list[dict[str, np.ndarray]], name: str) -> float:
        return float(np.stack([r[name] for r in runs]).min(axis=0).sum())

    def time(self, name: str) -> float:
        return self._time(self.runs, name)

    def figure(self, f: Callable[[Callable[[str], float]], float]) -> tuple[float, float]:
        """(f of the loop times, its jackknife standard error)."""
        value = f(self.time)
        m = len(self.runs)
        if m < 3:
            return value, float("inf")
        others = [f(lambda name, i=i: self._time(self.runs[:i] + self.runs[i + 1:], name))
                  for i in range(m)]
        return value, float(np.sqrt((m - 1) / m * np.sum((np.array(others) - np.mean(others))**2)))


def cost(label: str, value: float, spread: float, note: str) -> str:
    """A cost in µs with its uncertainty; an upper bound when the noise reaches zero."""
    if value - spread <= 0.0:
        bound = "< " + format(max(value + spread, 0.0), ".3f")
        return f"{label} {bound:>10} µs   {note} (not resolved from the noise)"
    return f"{label} {value:10.3f} µs ± {spread:.3f}   {note}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--system", choices=sorted(SYSTEMS), default="esp-loop")
    parser.add_argument("--steps", type=int, default=12000)
    parser.add_argument("--step-size", type=float, default=5e-3)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--chunk", type=int, default=20,
                        help="macro steps each loop runs before the next takes its turn (short turns "
                             "keep the noise of a loaded machine out of the figures)")
    parser.add_argument("--previous", default=PREVIOUS,
                        help="git revision of the previous master to compare with")
    parser.add_argument("--skip-previous", action="store_true",
                        help="do not compare with the previous master")
    parser.add_argument("--skip-ssp", action="store_true", help="do not run fmpy.ssp.simulate_ssp")
    args = parser.parse_args()
    if args.repeat < 3:
        parser.error("--repeat must be at least 3 (the uncertainty needs three runs)")
    with tempfile.TemporaryDirectory(prefix="vsensor-bench-") as tmp:
        tmp_dir = Path(tmp)
        system = SYSTEMS[args.system](tmp_dir, args.step_size, args.steps * args.step_size)
        sim_time = system.stop_time - system.start_time
        n = args.steps
        previous = None
        if not args.skip_previous:
            try:
                previous = load_previous(args.previous, tmp_dir)
            except (OSError, subprocess.CalledProcessError, ImportError) as e:
                detail = getattr(e, "stderr", "") or e
                print(f"previous master {args.previous[:10]} not available: {str(detail).strip()}")

        def harness() -> tuple[float, float, dict]:
            stamp = time.perf_counter()
            df = simulate(system, progress=False)
            return df.attrs["timing"]["loop_s"], time.perf_counter() - stamp, df.attrs

        loop_s, total_s, attrs = min((harness() for _ in range(args.repeat)), key=lambda r: r[0])
        makers: dict[str, Callable[[], tuple[object, Stepper]]] = {
            "new": lambda: harness_run(system),
            "bare": lambda: bare_run(system),
            "step": lambda: bare_run(system, do_step_only=True)}
        if previous is not None:
            makers["previous"] = lambda: previous_run(previous, system)
        runs = [side_by_side(makers, n, args.chunk) for _ in range(args.repeat)]
        calls = make_plan(resolve(system)).calls_per_step
        per_call = 1e6 / n / calls
        timings = Timings(runs)
        new_s, bare_s, step_s = (timings.time(x) for x in ("new", "bare", "step"))
        delayed = attrs["delayed"]
        shown = ", ".join(delayed[:3]) + (", ..." if len(delayed) > 3 else "")
        print(f"system {system.name}: {len(system.components)} instances, "
              f"{len(system.connections)} connections, {n} steps of {system.step_size} s, "
              f"{calls} FMI calls per step; {len(delayed)} delayed ({shown or 'none'})")
        print(f"best of {args.repeat} runs; the loops below take turns every {args.chunk} steps")
        print(f"real-time factor      {sim_time / loop_s:10.1f} x (loop)  "
              f"{sim_time / total_s:10.1f} x (end to end)")
        print(f"per macro step        {new_s / n * 1e6:10.2f} µs   (bare calls "
              f"{bare_s / n * 1e6:.2f} µs)")
        print(f"per FMI call          {bare_s * per_call:10.3f} µs   bare ctypes call "
              f"(FMU work included)")
        print(f"fmi2DoStep alone      {step_s / n * 1e6:10.2f} µs per macro step")

        def per_call_cost(label: str, of: str, minus: str, note: str) -> None:
            value, error = timings.figure(lambda t: (t(of) - t(minus)) * per_call)
            print(cost(label, value, error, note))

        per_call_cost("harness cost per call", "new", "step",
                      "(harness time - doStep time) / FMI calls, ctypes included (target <= 3)")
        per_call_cost("  of which the master", "new", "bare",
                      "(harness time - bare calls) / FMI calls")
        if previous is not None:
            per_call_cost("previous harness cost", "previous", "step",
                          f"the same, master of {args.previous[:10]}")
            ratio, error = timings.figure(
                lambda t: (t("new") - t("step")) / (t("previous") - t("step")))
            print(f"new / previous        {ratio:10.3f} ± {error:.3f}   harness cost per call "
                  f"(target <= 1.10)")
        if args.skip_ssp:
            return
        ssp = save_ssp(system, tmp_dir / f"{system.name}.ssp")
        try:
            params = ssp_parameter_set(system)
        except SspError as e:
            print(f"fmpy.ssp.simulate_ssp cannot run this system: {e}")
            return
        stamp = time.perf_counter()
        simulate_ssp(str(ssp), start_time=system.start_time,
                     stop_time=system.stop_time - system.step_size / 2,
                     step_size=system.step_size, parameter_set=params)
        ssp_s = time.perf_counter() - stamp
        print(f"fmpy.ssp.simulate_ssp {ssp_s:10.3f} s end to end = "
              f"{ssp_s / total_s:.1f} x the harness ({total_s:.3f} s)")


if __name__ == "__main__":
    main()
