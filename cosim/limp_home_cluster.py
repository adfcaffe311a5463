"""The runs of the limp-home campaign (:mod:`.limp_home`) on Dask distributed, so that a campaign
grows beyond one machine: a LocalCluster of worker processes made for it (``workers``), or an
existing cluster (``scheduler``, ``tcp://host:port``), with the same tasks as the plain loop.

Every worker gets the loop's FMUs and the observer FMUs once, through a WorkerPlugin (also on
workers that join or restart later), and writes them into its own folder: the workers need no
shared file system. Each task is :func:`vsensor.cosim.limp_home.run_one` on one run; the rows come
back in the order of the runs, whatever order the workers finish them in, so a campaign gives the
same tables on a cluster as in one process. A run whose worker process died (more often than the
scheduler's ``allowed-failures``: once more on the LocalCluster made here, an existing cluster keeps
its own setting) is a row with ``passed`` False and the reason in ``error``, as a run that stops is in
the plain loop; one stuck inside an FMU call past the runs' timeout (``limp_home.RUN_TIMEOUT``) is
ended by a watchdog and says so. Any other error in a task stops the campaign, as it does in the
plain loop."""

from __future__ import annotations

import shutil
import uuid
from collections.abc import Callable, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from distributed import Client, as_completed, get_worker
from tqdm import tqdm

from .campaign.executor import client_for
from .campaign.worker import HANG_GRACE, FmuFolderPlugin, bundle_fmus, digest_of, hung, watchdog
from .vehicle import Observers

#: one run: its RunSpec and the scenario of a fault-free drive (None: the campaign's manoeuvre)
Job = tuple[Any, Any]
#: (jobs, progress label) -> one row per job, in order
RunJobs = Callable[[Sequence[Job], str], list[dict[str, object]]]


def bundle_observers(observers: Mapping[str, Observers]) -> dict[str, dict[str, bytes]]:
    """The observer FMU files of each observer set, by set name and field (``yaw_rate``, ``modal``)."""
    out: dict[str, dict[str, bytes]] = {}
    for name, obs in observers.items():
        out[name] = {what: Path(p).read_bytes() for what, p in (("yaw_rate", obs.yaw_rate), ("modal", obs.modal))
                     if p is not None}
    return out


class LimpHomeWorker(FmuFolderPlugin):
    """The FMUs of one limp-home campaign in one worker process."""

    TRANSIENT = {"root": None, "observers": {}}

    def __init__(self, fmus: dict[str, bytes], observers: dict[str, dict[str, bytes]], tag: str) -> None:
        self.fmus = fmus
        self.observer_files = observers
        flat = {**fmus, **{f"{n}/{w}": b for n, files in observers.items() for w, b in files.items()}}
        super().__init__(f"vsensor-limp-home-{digest_of(flat)}-{tag}")
        self.observers: dict[str, Observers] = {}

    def setup(self, worker) -> None:  # noqa: ANN001  (a distributed.Worker)
        self.open(Path(worker.local_directory))

    def open(self, parent: Path | None = None) -> Path:
        """Write the FMUs (once) and return the folder of the loop's FMUs."""
        if self.root is None:
            root = self.make_root("vsensor-limp-home-", parent, self.fmus)
            self.observers = {}
            for set_name, files in self.observer_files.items():
                folder = root / "observers" / set_name
                folder.mkdir(parents=True)
                paths = {}
                for what, data in files.items():
                    p = folder / ("YawRateObserver.fmu" if what == "yaw_rate" else "ModalVelocityObserver.fmu")
                    p.write_bytes(data)
                    paths[what] = p
                self.observers[set_name] = Observers(**paths)
        assert self.root is not None
        return self.root / "fmus"

    def close(self) -> None:
        super().close()
        self.observers = {}

    def run(self, spec: Any, scenario: Any, A: float, key: str) -> dict[str, object]:
        from .limp_home import run_one
        with self.lock:
            self.check_open()
            fmus = self.open()
            assert self.root is not None
            work = self.root / "work" / key
            try:
                return run_one(spec, fmus, self.observers, A, work, scenario)
            finally:
                shutil.rmtree(work, ignore_errors=True)


#: the event a worker logs before its watchdog ends it (a run stuck inside an FMU call)
HANG_EVENT = "vsensor-limp-home-hang"


def run_task(spec: Any, scenario: Any, A: float, key: str, plugin: str) -> dict[str, object]:
    """The Dask task of one limp-home run, on the worker's :class:`LimpHomeWorker`. A run still going
    :data:`HANG_GRACE` s past its timeout is stuck inside an FMU call, where the timeout cannot stop
    it: the watchdog ends the worker process (its nanny starts a fresh one)."""
    from .limp_home import RUN_TIMEOUT
    with watchdog(RUN_TIMEOUT + HANG_GRACE, key, HANG_EVENT):
        return get_worker().plugins[plugin].run(spec, scenario, A, key)


def _failed_row(spec: Any, exc: BaseException, hung: bool = False) -> dict[str, object]:
    from .limp_home import RUN_TIMEOUT, row_head
    reason = (f"it hung past the timeout of {RUN_TIMEOUT:g} s inside an FMU call: its worker process was ended"
              if hung else f"its worker process died while running it ({type(exc).__name__}: {exc})")
    return {**row_head(spec), "passed": False, "error": reason}


def run_on(client: Client, plugin: LimpHomeWorker, A: float, progress: bool = True) -> RunJobs:
    """A :data:`RunJobs` that runs each job as a task on ``client``'s cluster, whose workers hold
    ``plugin`` (registered by :func:`cluster_runner`)."""
    def run(jobs: Sequence[Job], label: str) -> list[dict[str, object]]:
        if not jobs:
            return []
        tag = uuid.uuid4().hex[:8]
        rows: list[dict[str, object] | None] = [None] * len(jobs)
        run_ids = [f"{label}{k}-{tag}" for k in range(len(jobs))]
        futures = {client.submit(run_task, spec, scenario, A, run_ids[k], plugin.name,
                                 key=f"vsensor-limp-home-{label}-{k}-{tag}", pure=False): k
                   for k, (spec, scenario) in enumerate(jobs)}
        with tqdm(total=len(jobs), desc=label, unit="run", disable=not progress) as bar:
            for future in as_completed(futures, loop=client.loop):
                k = futures[future]
                try:
                    rows[k] = future.result()
                except Exception as exc:
                    if type(exc).__name__ != "KilledWorker":       # a bug, not a run: stop, as the plain loop does
                        client.cancel(list(futures))
                        raise
                    rows[k] = _failed_row(jobs[k][0], exc, hung(client, run_ids[k], HANG_EVENT))
                future.release()
                bar.update(1)
        return [r for r in rows if r is not None]
    return run


@contextmanager
def cluster_runner(fmu_dir: Path, observers: Mapping[str, Observers], A: float, *, scheduler: str | None = None,
                   workers: int | None = None, progress: bool = True) -> Iterator[RunJobs]:
    """A :data:`RunJobs` on the cluster at ``scheduler``, or on a LocalCluster of ``workers`` processes
    (default: one per core) made for it and closed after; the FMUs reach each worker once."""
    if scheduler and workers is not None:
        raise ValueError("cluster_runner: give scheduler (an existing cluster) or workers (a new one), not both")
    plugin = LimpHomeWorker(bundle_fmus(fmu_dir), bundle_observers(observers), uuid.uuid4().hex[:8])
    with client_for(scheduler, workers) as client:
        client.register_plugin(plugin, name=plugin.name)
        try:
            yield run_on(client, plugin, A, progress)
        finally:
            try:
                client.unregister_worker_plugin(plugin.name)
            except Exception:  # noqa: BLE001  (a cluster without the workers any more)
                pass
