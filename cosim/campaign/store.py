"""A campaign's folder, written as the runs finish so that nothing done is lost:

- ``spec.json``: the spec the runs belong to (a resumed campaign must have the same);
- ``design.parquet``: every run's factors, in order;
- ``runs/<run_id>.parquet``: the run's row of the results table (written when it finishes);
- ``traces/<run_id>.parquet``: its traces (the rows computed, for a failed run);
- ``index.json``: every finished run's status, reason, worker and wall time (rewritten at
  most every second while runs finish, and at the end).

Every file is written to a temporary name and renamed over the target (os.replace), so an
interruption leaves the previous version or the new one, never half a file.  A run counts as
finished when its ``runs/`` file exists; the index is rebuilt from those files on resume."""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .design import RunRow, design_table
from .spec import CampaignSpec

INDEX, SPEC, DESIGN = "index.json", "spec.json", "design.parquet"
#: The index is rewritten at most this often [s] while runs finish, and once at the end; the
#: runs/ files are the record (a run they hold and the index lacks is added back on resume).
INDEX_INTERVAL = 1.0


class StoreError(ValueError):
    """The output folder does not fit the campaign (another spec, or runs without --resume)."""


def replace_atomically(target: Path, write: Callable[[Path], Any]) -> Path:
    """write(temporary path), then os.replace it onto target."""
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
    return target


@dataclass
class Outcome:
    """A finished run: its row of the results table, its traces, how it ran."""

    run_id: str
    row: dict[str, Any]
    traces: pd.DataFrame | None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def failed(self) -> bool:
        return self.row.get("status") != "done"


@dataclass
class Store:
    out: Path
    spec: CampaignSpec
    index: dict[str, dict[str, Any]] = field(default_factory=dict)
    index_written: float = -math.inf

    @classmethod
    def open(cls, out: Path, spec: CampaignSpec, resume: bool) -> Store:
        out = Path(out)
        if out.exists() and not out.is_dir():
            raise StoreError(f"{out} is a file, not a folder")
        store = cls(out, spec)
        previous = out / SPEC
        if previous.is_file():
            old = json.loads(previous.read_text())
            if not resume:
                raise StoreError(f"{out} holds a campaign already ({old.get('name')!r}): pass --resume to go on "
                                 "with it, or choose another --out")
            if old.get("digest") != spec.digest():
                raise StoreError(f"{out} holds the campaign {old.get('name')!r} of another spec (digest "
                                 f"{old.get('digest')} against {spec.digest()}): resume it with its own spec, "
                                 "or choose another --out")
        for sub in ("runs", "traces"):
            (out / sub).mkdir(parents=True, exist_ok=True)
        text = json.dumps({"name": spec.name, "digest": spec.digest(), "spec": json.loads(spec.to_json())},
                          indent=1)
        replace_atomically(previous, lambda p: p.write_text(text))
        store.index = store._rebuild_index()
        return store

    def _rebuild_index(self) -> dict[str, dict[str, Any]]:
        old: dict[str, dict[str, Any]] = {}
        if (self.out / INDEX).is_file():
            try:
                old = json.loads((self.out / INDEX).read_text()).get("runs", {})
            except json.JSONDecodeError:
                old = {}
        index = {}
        for f in sorted((self.out / "runs").glob("*.parquet")):
            run_id = f.stem
            entry = old.get(run_id)
            if entry is None:       # finished, but the index was not written after it
                row = pd.read_parquet(f).iloc[0]
                entry = {"status": str(row["status"]), "reason": str(row["reason"])}
            index[run_id] = entry
        return index

    def write_design(self, rows: list[RunRow]) -> None:
        df = design_table(rows)
        replace_atomically(self.out / DESIGN, lambda p: df.to_parquet(p, index=False))

    def finished(self, retry_failed: bool = False) -> set[str]:
        """The runs that need not run again."""
        return {k for k, v in self.index.items() if not (retry_failed and v.get("status") != "done")}

    def record(self, outcome: Outcome) -> None:
        """Write the run's traces and row, then (at most every INDEX_INTERVAL s) the index."""
        if outcome.traces is not None:
            traces = pa.Table.from_pandas(outcome.traces, preserve_index=False)
            replace_atomically(self.out / "traces" / f"{outcome.run_id}.parquet",
                               lambda p: pq.write_table(traces, p))
        row = pa.Table.from_pylist([outcome.row])
        replace_atomically(self.out / "runs" / f"{outcome.run_id}.parquet", lambda p: pq.write_table(row, p))
        self.index[outcome.run_id] = {"status": outcome.row["status"], "reason": outcome.row["reason"],
                                      **outcome.info, "finished": time.time()}
        if time.monotonic() - self.index_written >= INDEX_INTERVAL:
            self.write_index()

    def write_index(self) -> None:
        text = json.dumps({"name": self.spec.name, "digest": self.spec.digest(), "runs": self.index}, indent=0)
        replace_atomically(self.out / INDEX, lambda p: p.write_text(text))
        self.index_written = time.monotonic()


def load_table(out: Path) -> pd.DataFrame:
    """The results table of a campaign folder: one row per finished run, in design order."""
    out = Path(out)
    order = pd.read_parquet(out / DESIGN, columns=["run_id"])["run_id"].tolist()
    files = {f.stem: f for f in (out / "runs").glob("*.parquet")}
    frames = [pd.read_parquet(files[k]) for k in order if k in files]
    if not frames:
        raise StoreError(f"{out}: no finished run yet")
    table = pd.concat(frames, ignore_index=True)
    for k in ("manoeuvre_ok", "detection_ok", "no_false_alarm", "passed", "detected", "false_alarm"):
        if k in table:
            table[k] = table[k].astype("boolean")
    return table


def load_spec_of(out: Path) -> CampaignSpec:
    """The spec of the campaign in `out` (as its runs ran)."""
    return CampaignSpec.from_json(json.dumps(json.loads((Path(out) / SPEC).read_text())["spec"]))
