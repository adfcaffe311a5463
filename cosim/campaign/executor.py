"""Running a campaign on Dask distributed: by default a LocalCluster of worker processes, one
per core, made for the campaign and closed after it; with ``scheduler`` an existing cluster
(``tcp://host:port``), which runs the same tasks.

Every worker gets the campaign's FMUs once, through a WorkerPlugin (also on workers that
join or are restarted later), and runs its rows on instances it keeps (fmi2Reset between
runs).  This process writes each outcome as it arrives (see :mod:`.store`) and shows the
progress.  A run whose worker process dies is retried once on another worker (the
scheduler's ``allowed-failures`` = 1 on the local cluster; an existing cluster keeps its own
setting, Dask's default being 3); when it dies again it is recorded as failed, with the
reason, and the campaign goes on."""

from __future__ import annotations

import logging
import os
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import dask
from distributed import Client, LocalCluster, as_completed
from tqdm import tqdm

from .design import RunRow, design
from .spec import CampaignSpec
from .store import Outcome, Store
from .worker import CampaignWorker, bundle_fmus, hung, run_task

#: Scheduler settings of the local cluster: a task whose worker dies is tried once more; a
#: worker holds only the task it runs (so a death blames that one run).
LOCAL_CONFIG = {"distributed.scheduler.allowed-failures": 1,
                "distributed.scheduler.worker-saturation": 1.0}


@dataclass(frozen=True)
class CampaignRun:
    """What a call of :func:`run_campaign` did."""

    out: Path
    total: int
    skipped: int
    ran: int
    failed: int
    wall_s: float
    #: of wall_s, the time to start the local cluster or connect to the scheduler
    start_s: float = 0.0
    #: of wall_s, the time to write the results table, summaries and plots at the end
    results_s: float = 0.0


@contextmanager
def client_for(scheduler: str | None, workers: int | None) -> Iterator[Client]:
    """A client of the cluster at `scheduler`, or of a new LocalCluster of `workers` processes
    (default: one per core) with one thread each."""
    if scheduler:
        with Client(scheduler, set_as_default=False) as client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    with dask.config.set(LOCAL_CONFIG):
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                          silence_logs=logging.ERROR) as cluster, \
                Client(cluster, set_as_default=False) as client:
            yield client


def _failure(row: RunRow, exc: BaseException, client: Client, timeout: float) -> Outcome:
    """The outcome of a run whose task did not return (its worker died, or the task errored)."""
    name = type(exc).__name__
    if name == "KilledWorker":
        reason = (f"hung past the timeout of {timeout:g} s inside an FMU call: its worker process was ended"
                  if hung(client, row.run_id) else "its worker process died while running it, twice (a crash in an FMU, or the "
                  "process was killed)")
    else:
        reason = f"the task failed: {name}: {exc}"
    record = {"run_id": row.run_id, "index": row.index, **row.factors, "scenario": "", "status": "failed",
              "reason": reason}
    return Outcome(row.run_id, record, None, {"worker": "", "wall_s": float("nan")})


def _progress(total: int, done: int, progress: bool | None) -> tqdm:
    show = sys.stderr.isatty() if progress is None else progress
    return tqdm(total=total, initial=done, unit="run", desc="campaign", disable=not show, smoothing=0.1)


def run_rows(client: Client, spec: CampaignSpec, rows: list[RunRow], fmu_dir: Path,
             on_outcome: Callable[[Outcome], None]) -> None:
    """Run the rows on the cluster; call on_outcome(outcome) for each as it finishes."""
    tag = uuid.uuid4().hex[:8]
    plugin = CampaignWorker(bundle_fmus(fmu_dir), tag)
    client.register_plugin(plugin, name=plugin.name)
    try:
        futures = {client.submit(run_task, spec, row, plugin.name, key=f"vsensor-run-{row.run_id}-{tag}",
                                 pure=False): row for row in rows}
        for future in as_completed(futures, loop=client.loop):
            row = futures[future]
            try:
                outcome = future.result()
            except Exception as exc:  # noqa: BLE001  (recorded, the campaign goes on)
                outcome = _failure(row, exc, client, spec.timeout)
            future.release()
            on_outcome(outcome)
    finally:
        try:
            client.unregister_worker_plugin(plugin.name)
        except Exception:  # noqa: BLE001  (a cluster without the workers any more)
            pass


def run_campaign(spec: CampaignSpec, out: Path, fmu_dir: Path, *, scheduler: str | None = None,
                 workers: int | None = None, resume: bool = False, retry_failed: bool = False,
                 progress: bool | None = None, client: Client | None = None,
                 on_outcome: Callable[[Outcome], None] | None = None) -> CampaignRun:
    """Run every row of the spec's design not finished yet in `out` (all of them without
    `resume`), writing each as it finishes; then the results table (see :mod:`.results`).

    client: a Client to use instead of making one from `scheduler` / `workers`."""
    start = time.perf_counter()
    out = Path(out)
    store = Store.open(out, spec, resume)
    rows = design(spec)
    store.write_design(rows)
    finished = store.finished(retry_failed)
    todo = [r for r in rows if r.run_id not in finished]
    failed = 0

    def on_cluster(c: Client) -> None:
        """The runs, the progress bar started once the cluster is up (its rate and time left
        are then those of the runs)."""
        nonlocal failed
        with _progress(len(rows), len(rows) - len(todo), progress) as bar:
            def record(outcome: Outcome) -> None:
                nonlocal failed
                store.record(outcome)
                failed += outcome.failed
                bar.update(1)
                bar.set_postfix(failed=failed, refresh=False)
                if on_outcome is not None:
                    on_outcome(outcome)
            run_rows(c, spec, todo, fmu_dir, record)

    connect = connected = time.perf_counter()
    try:
        if todo and client is not None:
            on_cluster(client)
        elif todo:
            with client_for(scheduler, workers) as c:
                connected = time.perf_counter()
                on_cluster(c)
    finally:
        store.write_index()
    from .results import write_results
    written = time.perf_counter()
    write_results(out)
    end = time.perf_counter()
    return CampaignRun(out, len(rows), len(rows) - len(todo), len(todo), failed, end - start,
                       connected - connect, end - written)
