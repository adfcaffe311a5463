"""Stages of a long job (the demo): each announced with its number, timed, and recorded, so that a
job that fails part-way says in which stage, and its report still lists what ran."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import pandas as pd


@dataclass
class Stages:
    """``with stages("collect"):`` runs one stage; :meth:`table` is the record (name, status, wall time)."""

    names: tuple[str, ...]
    log: object = print
    _rows: list[dict[str, object]] = field(default_factory=list)

    @contextmanager
    def __call__(self, name: str, detail: str = "") -> Iterator[None]:
        if name not in self.names:
            raise ValueError(f"stage {name!r} is not one of {', '.join(self.names)}")
        k = self.names.index(name) + 1
        self.log(f"[{k}/{len(self.names)}] {name}" + (f": {detail}" if detail else ""))  # type: ignore[operator]
        t0 = time.perf_counter()
        try:
            yield
        except BaseException as exc:
            self._rows.append({"stage": name, "status": f"failed: {type(exc).__name__}: {exc}"[:200],
                               "wall_time": time.perf_counter() - t0})
            raise
        dt = time.perf_counter() - t0
        self._rows.append({"stage": name, "status": "done", "wall_time": dt})
        self.log(f"[{k}/{len(self.names)}] {name} done in {dt:.1f} s")  # type: ignore[operator]

    def table(self) -> pd.DataFrame:
        df = pd.DataFrame(self._rows, columns=["stage", "status", "wall_time"])
        df.attrs["units"] = {"wall_time": "s"}
        return df
