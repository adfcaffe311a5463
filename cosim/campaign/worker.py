"""Where campaign runs execute: :class:`CampaignWorker` holds the FMUs of a campaign (written
once into the worker's folder) and a :class:`vsensor.cosim.runner.Runner` (each instance
instantiated once, fmi2Reset between runs).  As a Dask WorkerPlugin it is set up on every
worker of the cluster, those that join or restart later included; :func:`run_task` is the
task that runs one row there.  In a plain process (no Dask) it runs rows the same way."""

from __future__ import annotations

import hashlib
import os
import shutil
import socket
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from collections.abc import Iterator

from distributed import Client, WorkerPlugin, get_worker

from ..master import FMUError, RunTimeout
from ..runner import Runner
from ..vehicle import vehicle_system
from .build import run_parts
from .design import RunRow
from .evaluate import evaluate
from .spec import CampaignSpec
from .store import Outcome

#: After the timeout, how long a run stuck inside an FMU call gets before its worker
#: process is ended (the nanny starts a fresh one; the scheduler records the death).
HANG_GRACE = 10.0
HANG_EVENT = "vsensor-campaign-hang"


def plugin_name(digest: str) -> str:
    return f"vsensor-campaign-{digest}"


def bundle_fmus(fmu_dir: Path) -> dict[str, bytes]:
    """The FMU files of a folder, by name."""
    files = {p.name: p.read_bytes() for p in sorted(Path(fmu_dir).glob("*.fmu"))}
    if not files:
        raise FileNotFoundError(f"{fmu_dir}: no .fmu file")
    return files


def digest_of(files: dict[str, bytes]) -> str:
    h = hashlib.sha256()
    for name, data in sorted(files.items()):
        h.update(name.encode() + b"\0" + hashlib.sha256(data).digest())
    return h.hexdigest()[:16]


class FmuFolderPlugin(WorkerPlugin):
    """What every vsensor WorkerPlugin shares: a folder of its own per process (``root``, made by
    :meth:`make_root`, removed by :meth:`close`), a lock held by a run and by the teardown (the plugin
    may be removed while a task still runs), and a ``removed`` flag after which it runs nothing.
    ``TRANSIENT``: the attributes that stay in their process (reset when the plugin is pickled)."""

    TRANSIENT: dict[str, object] = {"root": None}

    def __init__(self, name: str) -> None:
        self.name = name
        self.root: Path | None = None
        self.removed = False
        self._lock: threading.Lock | None = None

    @property
    def lock(self) -> threading.Lock:
        if self._lock is None:
            self._lock = threading.Lock()
        return self._lock

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_lock": None, **self.TRANSIENT}

    def teardown(self, worker) -> None:  # noqa: ANN001  (a distributed.Worker)
        with self.lock:
            self.removed = True
            self.close()

    def check_open(self) -> None:
        """Raise once the plugin has been removed from this worker (call with the lock held)."""
        if self.removed:
            raise RuntimeError(f"{self.name} was removed from this worker: its campaign is over")

    def make_root(self, prefix: str, parent: Path | None, fmus: dict[str, bytes]) -> Path:
        """A new ``root`` (under ``parent``) holding the FMU files ``fmus`` in ``root/fmus``."""
        self.root = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
        (self.root / "fmus").mkdir()
        for name, data in fmus.items():
            (self.root / "fmus" / name).write_bytes(data)
        return self.root

    def close(self) -> None:
        if self.root is not None:
            shutil.rmtree(self.root, ignore_errors=True)
            self.root = None


class CampaignWorker(FmuFolderPlugin):
    """The FMUs and the Runner of one process."""

    TRANSIENT = {"root": None, "runner": None}

    def __init__(self, files: dict[str, bytes], tag: str = "") -> None:
        self.files = files
        self.digest = digest_of(files)
        #: one name per campaign: campaigns sharing a cluster do not remove each other's plugin
        super().__init__(plugin_name(self.digest + (f"-{tag}" if tag else "")))
        self.runner: Runner | None = None
        self.label = f"{socket.gethostname()}:{os.getpid()}"

    # -- WorkerPlugin ------------------------------------------------------------------------
    def setup(self, worker) -> None:  # noqa: ANN001  (a distributed.Worker)
        self.open(Path(worker.local_directory))
        self.label = f"{worker.address} pid {os.getpid()}"

    # -- in any process ----------------------------------------------------------------------
    def open(self, parent: Path | None = None) -> CampaignWorker:
        if self.runner is None:
            root = self.make_root("vsensor-campaign-", parent, self.files)
            self.runner = Runner(root / "extracted")
        return self

    def close(self) -> None:
        if self.runner is not None:
            self.runner.close()
            self.runner = None
        super().close()

    def run(self, spec: CampaignSpec, row: RunRow) -> Outcome:
        """Run one row; any failure is the outcome's reason, never an exception."""
        with self.lock:
            self.check_open()
            return self._run(spec, row)

    def _run(self, spec: CampaignSpec, row: RunRow) -> Outcome:
        self.open()
        assert self.runner is not None and self.root is not None
        start = time.perf_counter()
        tables = self.root / "tables" / row.run_id
        record = {"run_id": row.run_id, "index": row.index, **row.factors, "scenario": "",
                  "status": "failed", "reason": ""}
        traces = None
        try:
            parts = run_parts(spec, row.factors)
            record["scenario"] = parts.scenario.name
            system = vehicle_system(parts.scenario, self.root / "fmus", tables, parts.setup)
            df = self.runner.simulate(system, timeout=spec.timeout)
            traces = _traces(df, spec)
            record.update(evaluate(spec, row.factors, parts, df))
            record["status"] = "done"
        except RunTimeout as exc:
            record["reason"] = f"timeout: {exc}"
            traces = _traces(exc.results, spec)
        except FMUError as exc:
            record["reason"] = f"FMU error: {exc}"
            traces = _traces(exc.results, spec) if exc.results is not None and len(exc.results) else None
        except Exception as exc:  # noqa: BLE001  (a run that cannot be built or evaluated)
            record["reason"] = f"{type(exc).__name__}: {exc}"
        finally:
            shutil.rmtree(tables, ignore_errors=True)
        return Outcome(row.run_id, record, traces,
                       {"worker": self.label, "wall_s": time.perf_counter() - start,
                        "extractions": self.runner.extractions, "instantiations": self.runner.instantiations})


def _traces(df, spec: CampaignSpec):  # noqa: ANN001, ANN202  (DataFrame in, DataFrame out)
    if not spec.traces:
        return df.copy()
    cols = ["time", *[c for c in spec.traces if c in df.columns]]
    out = df[cols].copy()
    out.attrs = {"units": {c: df.attrs.get("units", {}).get(c, "") for c in cols}}
    return out


@contextmanager
def watchdog(seconds: float, run_id: str, event: str = HANG_EVENT) -> Iterator[None]:
    """End this worker process if the run is still going after `seconds` (stuck in C), after
    logging `event` with the run's id to the scheduler."""
    def fire() -> None:
        try:
            get_worker().log_event(event, {"run_id": run_id, "after_s": seconds})
            time.sleep(1.0)                     # let the event reach the scheduler
        finally:
            os._exit(70)
    timer = threading.Timer(seconds, fire)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


def hung(client: Client, run_id: str, event: str = HANG_EVENT) -> bool:
    """Whether a worker's :func:`watchdog` logged ``event`` for the run ``run_id`` before it ended
    its process."""
    return any(e.get("run_id") == run_id for _, e in client.get_events(event))


def run_task(spec: CampaignSpec, row: RunRow, plugin: str) -> Outcome:
    """The Dask task of one run, on the worker's CampaignWorker plugin."""
    worker = get_worker().plugins[plugin]
    with watchdog(spec.timeout + HANG_GRACE, row.run_id):
        return worker.run(spec, row)
