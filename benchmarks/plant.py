"""VehiclePlant speed through fmpy: 60 s of driving with a 5 ms communication step.

The drive: 80 km/h on an ISO 8608 class C random road (rear wheels one wheelbase behind the front),
a sine with dwell (0.7 Hz, 500 ms dwell) of 60 deg steering-wheel amplitude every 6 s, and a constant
drive torque. Every step sets all 18 inputs and reads every output through raw fmi2SetReal /
fmi2GetReal calls on preallocated ctypes arrays (what a lean master does).

Printed: wall time of the loop, the real-time factor (simulated time / wall time, the ratio against
real time; target >= 200), the time inside fmi2DoStep and per internal RK4 step (4 derivative
evaluations), and the fmpy-loop overhead measured in the same process by the same loop with the
doStep call replaced by a no-op ctypes call (fmi2GetTypesPlatform).

    python benchmarks/plant.py [--fmu PATH] [--stop 60] [--step 0.005]
"""

from __future__ import annotations

import argparse
import ctypes
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

CORNERS = ("fl", "fr", "rl", "rr")
INPUTS = (["steering_wheel_angle", "drive_torque"] + [f"brake_torque_{c}" for c in CORNERS]
          + [f"damper_current_{c}" for c in CORNERS] + [f"road_height_{c}" for c in CORNERS]
          + [f"friction_{c}" for c in CORNERS])


def random_road(length: float, dx: float, gd_n0: float, seed: int) -> np.ndarray:
    """ISO 8608 profile (waviness 2) by harmonic superposition on a grid of step dx."""
    rng = np.random.default_rng(seed)
    n = np.arange(1, int(length / 5.0)) / length * 5.0     # 0.2 ... 1/(5 dx) cycle/m is plenty
    n = n[(n >= 0.011) & (n <= 2.83)]
    dn = n[1] - n[0]
    amp = np.sqrt(2.0 * gd_n0 * (n / 0.1) ** -2 * dn)
    x = np.arange(0.0, length, dx)
    phase = rng.uniform(0, 2 * np.pi, n.size)
    return (amp[None, :] * np.cos(2 * np.pi * n[None, :] * x[:, None] + phase[None, :])).sum(axis=1)


def sine_with_dwell(t: np.ndarray, amplitude: float, period: float) -> np.ndarray:
    """Repeated FMVSS 126 sine with dwell (0.7 Hz, 500 ms dwell at the second peak), one per period."""
    f, dwell = 0.7, 0.5
    tau = np.mod(t, period) - 1.0                          # each manoeuvre starts 1 s into its period
    out = np.zeros_like(t)
    t_dwell = 0.75 / f
    a = (tau >= 0) & (tau < t_dwell)
    out[a] = amplitude * np.sin(2 * np.pi * f * tau[a])
    b = (tau >= t_dwell) & (tau < t_dwell + dwell)
    out[b] = -amplitude
    c = (tau >= t_dwell + dwell) & (tau < t_dwell + dwell + 0.25 / f)
    out[c] = amplitude * np.sin(2 * np.pi * f * (tau[c] - dwell))
    return out


def build_inputs(n_steps: int, h: float, speed: float, wheelbase: float) -> np.ndarray:
    t = np.arange(n_steps) * h
    u = np.zeros((n_steps, len(INPUTS)))
    u[:, 0] = sine_with_dwell(t, np.radians(60.0), 6.0)
    u[:, 1] = 110.0                                        # about the drag and rolling resistance
    u[:, 6:10] = 1.0                                       # damper current, mid map
    dx = 0.05
    length = speed * t[-1] + wheelbase + 10.0
    left = random_road(length, dx, 256e-6, 1)
    right = 0.6 * left + 0.8 * random_road(length, dx, 256e-6, 2)
    grid = np.arange(left.size) * dx
    s_front = wheelbase + speed * t
    s_rear = speed * t
    u[:, 10] = np.interp(s_front, grid, left)
    u[:, 11] = np.interp(s_front, grid, right)
    u[:, 12] = np.interp(s_rear, grid, left)
    u[:, 13] = np.interp(s_rear, grid, right)
    u[:, 14:18] = 1.0
    return u


def default_fmu(tmp: Path) -> Path:
    from vsensor.cosim.build import build_fmu
    return build_fmu("VehiclePlant", tmp)


def run(fmu: Path, stop: float, h: float) -> dict[str, float]:
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    var = {v.name: v for v in md.modelVariables}
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    unzip = extract(str(fmu))
    try:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        slave.instantiate()
        n_steps = int(round(stop / h))
        speed = float(var["vx_start"].start)
        u = build_inputs(n_steps, h, speed, float(var["wheelbase"].start))
        in_vr = (ctypes.c_uint * len(INPUTS))(*[vr[n] for n in INPUTS])
        out_vr = (ctypes.c_uint * len(outputs))(*[vr[n] for n in outputs])
        in_val = (ctypes.c_double * len(INPUTS))()
        out_val = (ctypes.c_double * len(outputs))()
        in_np = np.ctypeslib.as_array(in_val)
        results = np.empty((n_steps, len(outputs)))
        out_np = np.ctypeslib.as_array(out_val)
        comp = slave.component
        set_real, get_real = slave.fmi2SetReal, slave.fmi2GetReal
        n_in, n_out = len(INPUTS), len(outputs)

        def loop(step_fn) -> float:
            t = 0.0
            t0 = time.perf_counter()
            for k in range(n_steps):
                in_np[:] = u[k]
                set_real(comp, in_vr, n_in, in_val)
                step_fn(t)
                t += h
                get_real(comp, out_vr, n_out, out_val)
                results[k] = out_np
            return time.perf_counter() - t0

        def fresh() -> None:
            slave.reset()
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            slave.exitInitializationMode()

        do_step = slave.fmi2DoStep
        fresh()
        wall = loop(lambda t: do_step(comp, t, h, 1))
        vx_end = results[-1, outputs.index("vx")]
        # the same loop with a no-op C call in place of doStep: fmpy / Python overhead
        noop = slave.fmi2GetTypesPlatform
        fresh()
        wall_noop = loop(lambda t: noop())
        # doStep alone
        fresh()
        t, t0 = 0.0, time.perf_counter()
        for _ in range(n_steps):
            do_step(comp, t, h, 1)
            t += h
        wall_step = time.perf_counter() - t0
        slave.terminate()
        slave.freeInstance()
    finally:
        shutil.rmtree(unzip, ignore_errors=True)
    internal = float(var["internal_step"].start)
    n_internal = n_steps * int(round(h / internal))
    return {"stop": stop, "h": h, "wall": wall, "rt": stop / wall, "wall_noop": wall_noop,
            "wall_step": wall_step, "us_internal": wall_step / n_internal * 1e6,
            "n_outputs": len(outputs), "vx_end": vx_end}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", type=Path, help="a built VehiclePlant.fmu (default: build one)")
    ap.add_argument("--stop", type=float, default=60.0)
    ap.add_argument("--step", type=float, default=0.005)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu = args.fmu or default_fmu(Path(tmp))
        r = run(fmu, args.stop, args.step)
    print(f"VehiclePlant: {r['stop']:.0f} s simulated, communication step {r['h'] * 1e3:g} ms, "
          f"{len(INPUTS)} inputs set and {r['n_outputs']} outputs read per step (final vx {r['vx_end']:.1f} m/s)")
    print(f"  wall time of the fmpy loop   {r['wall']:.3f} s")
    print(f"  real-time factor             {r['rt']:.0f}x   (target >= 200x)")
    print(f"  inside fmi2DoStep            {r['wall_step']:.3f} s = {r['stop'] / r['wall_step']:.0f}x real time, "
          f"{r['us_internal']:.2f} us per internal RK4 step")
    print(f"  baseline: same loop, no-op   {r['wall_noop']:.3f} s (fmpy/Python overhead); "
          f"plant loop / baseline = {r['wall'] / r['wall_noop']:.2f}")


if __name__ == "__main__":
    main()
