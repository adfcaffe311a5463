"""Benchmark of campaigns on Dask distributed: closed-loop runs of 10 s simulated time per
second, in this process without Dask (the baseline), on the default local executor with 1 and
with 2 worker processes, and on an existing LocalCluster of 2 workers reached by its address
(the --scheduler path).  Each campaign writes every run's row, traces and the index as in
`vsensor campaign`.  Printed: runs per second, the ratio to 1 worker, the time of the whole
campaign (cluster start included), and the scheduler's overhead per run (wall time per run on
1 worker minus the baseline's), and per campaign how busy its workers were (the runs' time in
the workers over the time of the runs: what the executor achieves whatever the machine's load)
and how long a run took in its worker (which grows when the cores are shared with other work).
The machine's load (uptime) is printed before and after.

Targets: >= 1.8x with 2 workers on a 2-core machine; 1000 runs in <= 10 minutes.

    python benchmarks/campaign.py [--runs 1000] [--fmus DIR] [--modes serial,1,2,cluster]

The runs: a Latin hypercube (seed 1) over fault type, onset, magnitude, road friction, mass,
wheel radius and tyre wear, on the straight line of 10 s, the ESP in auto mode on an ideal
virtual sensor.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

import dask
from distributed import Client, LocalCluster, as_completed

from vsensor.cosim.build import build_or_reuse
from vsensor.cosim.campaign import run_campaign
from vsensor.cosim.campaign.design import design
from vsensor.cosim.campaign.executor import LOCAL_CONFIG
from vsensor.cosim.campaign.spec import CampaignSpec, parse_spec
from vsensor.cosim.campaign.store import Store
from vsensor.cosim.campaign.worker import CampaignWorker, bundle_fmus


def bench_spec(runs: int) -> CampaignSpec:
    return parse_spec({
        "name": "benchmark", "duration": 10.0,
        "design": {"kind": "lhs", "samples": runs, "seed": 1},
        "factors": {"fault_type": ["none", "stuck-value", "stuck-last", "offset", "drift", "gain", "noise",
                                   "dropout"],
                    "fault_onset": {"min": 0.5, "max": 8.0}, "fault_magnitude": {"min": 0.02, "max": 0.2},
                    "mu": {"min": 0.3, "max": 1.0}, "mass": {"min": 1200.0, "max": 1700.0},
                    "wheel_radius": {"min": 0.29, "max": 0.31}, "tyre_friction": {"min": 0.8, "max": 1.0},
                    "manoeuvre": ["straight"], "yaw_rate_source": ["auto"], "virtual_sensor": ["truth"]}})


def uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def serial(spec: CampaignSpec, fmus: Path, out: Path) -> tuple[float, float]:
    """Seconds for every run in this process, on one CampaignWorker, writing as a campaign does;
    and of those, the seconds spent writing (what the client does per run in a campaign)."""
    rows = design(spec)
    store = Store.open(out, spec, resume=False)
    store.write_design(rows)
    worker = CampaignWorker(bundle_fmus(fmus)).open()
    writing = 0.0
    try:
        start = time.perf_counter()
        for row in rows:
            outcome = worker.run(spec, row)
            t = time.perf_counter()
            store.record(outcome)
            writing += time.perf_counter() - t
        return time.perf_counter() - start, writing
    finally:
        worker.close()


def noop(x: int) -> int:
    return x


def task_overhead(address: str, n: int = 400) -> float:
    """Seconds per no-op task round trip (submit, run, result) on the cluster at address."""
    with Client(address, set_as_default=False) as client:
        client.gather(client.map(noop, range(20), pure=False))
        start = time.perf_counter()
        for f in as_completed(client.map(noop, range(n), pure=False), loop=client.loop):
            f.result()
        return (time.perf_counter() - start) / n


def on_dask(spec: CampaignSpec, fmus: Path, out: Path, workers: int | None = None,
            scheduler: str | None = None) -> tuple[float, float]:
    """(wall seconds of the campaign, of which starting the cluster / connecting and writing the
    results table and plots at the end)."""
    start = time.perf_counter()
    done = run_campaign(spec, out, fmus, workers=workers, scheduler=scheduler, progress=True)
    wall = time.perf_counter() - start
    if done.failed:
        print(f"  {done.failed} runs failed")
    # how busy the workers were: the runs' own time in the workers over the time of the runs
    busy = [e["wall_s"] for e in json.loads((out / "index.json").read_text())["runs"].values()]
    running = wall - done.start_s - done.results_s
    print(f"  {out.name}: workers busy {sum(busy) / running:.2f} of the time of the runs (summed over workers); "
          f"a run took {1000 * sum(busy) / len(busy):.0f} ms in its worker")
    return wall, done.start_s + done.results_s


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=1000)
    p.add_argument("--fmus", type=Path, help="built FMUs (default: built into a temporary folder)")
    p.add_argument("--modes", default="serial,1,2,cluster")
    args = p.parse_args()
    modes = args.modes.split(",")
    spec = bench_spec(args.runs)
    n = len(design(spec))
    print(f"load before: {uptime()}  ({os.cpu_count()} cores)")
    with tempfile.TemporaryDirectory(prefix="vsensor-bench-campaign-") as tmp:
        work = Path(tmp)
        fmus = args.fmus
        if fmus is None:
            fmus = work / "fmus"
            build_or_reuse(fmus)
        wall: dict[str, tuple[float, float]] = {}
        writing = None
        if "serial" in modes:
            t, writing = serial(spec, fmus, work / "serial")
            wall["serial"] = t, 0.0
        if "1" in modes:
            wall["1"] = on_dask(spec, fmus, work / "local1", workers=1)
        if "2" in modes:
            wall["2"] = on_dask(spec, fmus, work / "local2", workers=2)
        if "cluster" in modes:
            with dask.config.set(LOCAL_CONFIG):
                t = time.perf_counter()
                with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
                    started = time.perf_counter() - t
                    wall["cluster"] = on_dask(spec, fmus, work / "cluster", scheduler=cluster.scheduler_address)
                    per_task = task_overhead(cluster.scheduler_address)
            print(f"  (the existing LocalCluster took {started:.1f} s to start, not counted)")
    print(f"load after:  {uptime()}")
    print(f"\n{n} closed-loop runs of {spec.duration:g} s simulated time each")
    print(f"{'executor':<34} {'wall [s]':>9} {'start+end [s]':>14} {'runs/s':>8} {'ratio to 1 worker':>18}")
    label = {"serial": "this process, no Dask (baseline)", "1": "local, 1 worker process",
             "2": "local, 2 worker processes", "cluster": "existing LocalCluster, 2 workers"}
    # runs per second once the cluster is up, before the results table and plots are written
    # (both in the wall time, printed apart)
    rate = {k: n / (w - s) for k, (w, s) in wall.items()}
    for k, (w, s) in wall.items():
        ratio = f"{rate[k] / rate['1']:.2f}x" if "1" in rate else "-"
        print(f"{label[k]:<34} {w:9.1f} {s:14.1f} {rate[k]:8.2f} {ratio:>18}")
    if "1" in rate and "serial" in rate:
        print(f"scheduler overhead per run (1 worker minus the baseline, cluster start and results excluded): "
              f"{1000 * (1 / rate['1'] - 1 / rate['serial']):.1f} ms")
    if writing is not None:
        print(f"  of which writing each run's row, traces and the index (this process, per run): "
              f"{1000 * writing / n:.1f} ms")
    if "cluster" in wall:
        print(f"Dask's own round trip per task (no-op tasks on the 2-worker cluster): {1000 * per_task:.1f} ms")
    best = max((r for k, r in rate.items() if k in ("2", "cluster")), default=None)
    if best is not None:
        print(f"1000 runs at the 2-worker rate: {1000 / best / 60:.1f} min (target <= 10 min); "
              "target for 2 workers / 1 worker: >= 1.8x")


if __name__ == "__main__":
    main()
