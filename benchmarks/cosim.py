"""Benchmark of the co-simulation master (vsensor.cosim.master).

Prints, for one system run for --steps macro steps:
- the real-time factor (simulated time / wall time of the stepping loop, and end to end);
- µs per macro step;
- the harness's own cost: (loop time - time of the same bare ctypes calls) / FMI calls
  per macro step, in µs per call; the bare calls are timed in the same process on the
  same instances, with the same preallocated arguments, in a loop that does nothing else;
- the ratio of fmpy.ssp.simulate_ssp's wall time to the harness's on the same .ssp.

Systems: ``esp-loop`` (default: VehiclePlant, Driver and EspController in closed loop,
a 6.5 A sine with dwell run to 60 s at 5 ms), ``fi-loop`` (FaultInjectors only: a
three-instance loop feeding a two-instance chain) and ``closed-loop``
(vsensor.cosim.vehicle with the skyhook too, driving straight).

    python benchmarks/cosim.py [--system esp-loop] [--steps 12000] [--step-size 0.005] [--repeat 3]
"""

from __future__ import annotations

import argparse
import ctypes
import tempfile
import time
from pathlib import Path

from fmpy.ssp.simulation import simulate_ssp

from vsensor.cosim.build import build_fmu
from vsensor.cosim.master import _Run, simulate
from vsensor.cosim.ssp import SspError, save_ssp, ssp_parameter_set
from vsensor.cosim.scenarios import DEG, sine_with_dwell, straight_line
from vsensor.cosim.system import System
from vsensor.cosim.vehicle import VehicleSetup, vehicle_system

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


def bare_calls(system: System, do_step_only: bool = False) -> tuple[float, int]:
    """Seconds of the master's FMI calls alone over the run, and calls per macro step.
    With do_step_only, only the fmi2DoStep calls (the FMUs' own stepping work)."""
    run = _Run(system, debug_logging=False, log_limit=10)
    try:
        run.initialise()
        table = [(i.fn["fmi2DoStep"], i.handle, [c[:4] for c in i.sets], [c[:4] for c in i.gets])
                 for i in (run.instances[n] for n in run.schedule.order)]
        t0, h, n = system.start_time, system.step_size, run.rs.n_steps
        tc, hc, true = ctypes.c_double(), ctypes.c_double(h), ctypes.c_int(1)
        stamp = time.perf_counter()
        for k in range(n):
            tc.value = t0 + k * h
            for do_step, handle, sets, gets in table:
                if not do_step_only:
                    for fn, vr, m, values in sets:
                        fn(handle, vr, m, values)
                do_step(handle, tc, hc, true)
                if not do_step_only:
                    for fn, vr, m, values in gets:
                        fn(handle, vr, m, values)
        elapsed = time.perf_counter() - stamp
        return elapsed, run.calls_per_step
    finally:
        run.close(terminate=True)


def best(fn, repeat: int):
    results = [fn() for _ in range(repeat)]
    return min(results, key=lambda r: r[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--system", choices=sorted(SYSTEMS), default="esp-loop")
    parser.add_argument("--steps", type=int, default=12000)
    parser.add_argument("--step-size", type=float, default=5e-3)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--skip-ssp", action="store_true", help="do not run fmpy.ssp.simulate_ssp")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="vsensor-bench-") as tmp:
        tmp_dir = Path(tmp)
        system = SYSTEMS[args.system](tmp_dir, args.step_size, args.steps * args.step_size)
        sim_time = system.stop_time - system.start_time

        def harness() -> tuple[float, float, dict]:
            stamp = time.perf_counter()
            df = simulate(system, progress=False)
            return df.attrs["timing"]["loop_s"], time.perf_counter() - stamp, df.attrs

        loop_s, total_s, attrs = best(harness, args.repeat)
        bare_s, calls = best(lambda: bare_calls(system), args.repeat)
        step_s, _ = best(lambda: bare_calls(system, do_step_only=True), args.repeat)
        n = args.steps
        delayed = attrs["delayed"]
        shown = ", ".join(delayed[:3]) + (", ..." if len(delayed) > 3 else "")
        print(f"system {system.name}: {len(system.components)} instances, "
              f"{len(system.connections)} connections, {n} steps of {system.step_size} s, "
              f"{calls} FMI calls per step; {len(delayed)} delayed ({shown or 'none'})")
        print(f"real-time factor      {sim_time / loop_s:10.1f} x (loop)  "
              f"{sim_time / total_s:10.1f} x (end to end)")
        print(f"per macro step        {loop_s / n * 1e6:10.2f} µs   (bare calls "
              f"{bare_s / n * 1e6:.2f} µs)")
        print(f"per FMI call          {bare_s / n / calls * 1e6:10.3f} µs   bare ctypes call "
              f"(FMU work included)")
        print(f"fmi2DoStep alone      {step_s / n * 1e6:10.2f} µs per macro step")
        print(f"harness cost per call {(loop_s - step_s) / n / calls * 1e6:10.3f} µs   "
              f"(harness time - doStep time) / FMI calls, ctypes included (target <= 3)")
        print(f"  of which the master {(loop_s - bare_s) / n / calls * 1e6:10.3f} µs   "
              f"(harness time - bare calls) / FMI calls")
        if args.skip_ssp:
            return
        ssp = save_ssp(system, tmp_dir / f"{system.name}.ssp")
        try:
            params = ssp_parameter_set(system)
        except SspError as e:
            print(f"fmpy.ssp.simulate_ssp cannot run this system: {e}")
            return

        def fmpy_ssp() -> tuple[float]:
            stamp = time.perf_counter()
            simulate_ssp(str(ssp), start_time=system.start_time,
                         stop_time=system.stop_time - system.step_size / 2,
                         step_size=system.step_size, parameter_set=params)
            return (time.perf_counter() - stamp,)

        (ssp_s,) = best(fmpy_ssp, 1)
        print(f"fmpy.ssp.simulate_ssp {ssp_s:10.3f} s end to end = "
              f"{ssp_s / total_s:.1f} x the harness ({total_s:.3f} s)")


if __name__ == "__main__":
    main()
