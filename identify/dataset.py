"""Identification datasets: experiments on disk, split by experiment.

Format (a folder; ``vsensor collect`` writes it, a user's own measurements can be converted to it
with :func:`import_table`):

- ``<name>.parquet`` per experiment: a ``time`` column [s] on a uniform grid of ``sample_time``, and
  one column per signal, named like the VehiclePlant FMU's variables (``steering_wheel_angle_sensor``,
  ``wheel_speed_fl`` ... , ``ay_sensor``, ``yaw_rate_sensor``, ``stroke_fl`` ..., ``damper_current_fl`` ...
  for the commanded currents; the plant's truth such as ``yaw_rate`` where it is known);
- ``<name>.json`` beside it: ``format`` (``vsensor-experiment``), ``version``, ``name``, ``split``
  (``train``, ``validation`` or ``test``), ``sample_time`` [s], ``units`` (column -> unit),
  ``scenario`` (manoeuvre and description), ``parameters`` (plant parameters that differed from the
  defaults), ``seed``, ``tags`` (free labels, e.g. ``impulsive`` or ``straight``);
- ``index.json``: the experiment names, written last and atomically.

Every split is a set of whole experiments: an experiment is never cut into samples of two splits.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

FORMAT = "vsensor-experiment"
VERSION = 1
INDEX = "index.json"
SPLITS: tuple[str, ...] = ("train", "validation", "test")
Split = Literal["train", "validation", "test"]


class DatasetError(ValueError):
    """A dataset or experiment is malformed; the message names the file and the field."""


@dataclass(frozen=True)
class Experiment:
    """One experiment: uniformly sampled signals with their units and where they came from."""

    name: str
    data: pd.DataFrame
    split: Split
    sample_time: float
    units: Mapping[str, str]
    scenario: Mapping[str, Any] = field(default_factory=dict)
    parameters: Mapping[str, float] = field(default_factory=dict)
    seed: int = 0
    tags: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        where = f"experiment {self.name!r}"
        if self.split not in SPLITS:
            raise DatasetError(f"{where}: split {self.split!r} is not one of {', '.join(SPLITS)}")
        if not (self.sample_time > 0 and math.isfinite(self.sample_time)):
            raise DatasetError(f"{where}: sample_time = {self.sample_time!r} must be a positive number of seconds")
        if "time" not in self.data.columns:
            raise DatasetError(f"{where}: no 'time' column")
        t = self.data["time"].to_numpy(float)
        if t.size < 2:
            raise DatasetError(f"{where}: fewer than two samples")
        steps = np.diff(t)
        if np.max(np.abs(steps - self.sample_time)) > 1e-6 * self.sample_time + 1e-9:
            k = int(np.argmax(np.abs(steps - self.sample_time)))
            raise DatasetError(f"{where}: time is not uniform at sample_time {self.sample_time} s "
                               f"(step {steps[k]:.6g} s at t = {t[k]:.6g} s)")
        missing = [c for c in self.data.columns if c not in self.units]
        if missing:
            raise DatasetError(f"{where}: no unit for column(s) {', '.join(missing)}")
        finite = np.isfinite(self.data.to_numpy(float)).all(axis=0)     # one pass, no per-column frames
        bad = [c for c, ok in zip(self.data.columns, finite) if not ok]
        if bad:
            raise DatasetError(f"{where}: non-finite values in column(s) {', '.join(bad)}")

    @property
    def duration(self) -> float:
        return float(self.data["time"].iloc[-1] - self.data["time"].iloc[0])

    def column(self, name: str) -> np.ndarray:
        """The samples of column ``name``; a clear error when the experiment lacks it."""
        if name not in self.data.columns:
            raise DatasetError(f"experiment {self.name!r} has no column {name!r}")
        return self.data[name].to_numpy(float)

    def metadata(self) -> dict[str, Any]:
        return {"format": FORMAT, "version": VERSION, "name": self.name, "split": self.split,
                "sample_time": self.sample_time, "units": dict(self.units), "scenario": dict(self.scenario),
                "parameters": dict(self.parameters), "seed": int(self.seed), "tags": list(self.tags),
                "samples": len(self.data), "columns": list(self.data.columns)}


@dataclass(frozen=True)
class Dataset:
    """A set of experiments (any order); :meth:`split` selects one split."""

    experiments: tuple[Experiment, ...]

    def __post_init__(self) -> None:
        names = [e.name for e in self.experiments]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise DatasetError(f"dataset: experiment name(s) used twice: {', '.join(dup)}")

    def __iter__(self) -> Iterator[Experiment]:
        return iter(self.experiments)

    def __len__(self) -> int:
        return len(self.experiments)

    def split(self, *splits: str) -> Dataset:
        for s in splits:
            if s not in SPLITS:
                raise DatasetError(f"dataset: split {s!r} is not one of {', '.join(SPLITS)}")
        return Dataset(tuple(e for e in self.experiments if e.split in splits))

    def tagged(self, tag: str) -> Dataset:
        return Dataset(tuple(e for e in self.experiments if tag in e.tags))

    def names(self) -> list[str]:
        return [e.name for e in self.experiments]

    def __getitem__(self, name: str) -> Experiment:
        for e in self.experiments:
            if e.name == name:
                return e
        raise KeyError(f"dataset has no experiment {name!r}")

    @property
    def sample_time(self) -> float:
        times = {round(e.sample_time, 12) for e in self.experiments}
        if len(times) != 1:
            raise DatasetError(f"dataset: experiments have different sample times {sorted(times)} s")
        return times.pop()

    def summary(self) -> pd.DataFrame:
        """One row per experiment: split, duration, manoeuvre, tags."""
        rows = [{"name": e.name, "split": e.split, "duration": e.duration,
                 "manoeuvre": e.scenario.get("manoeuvre", ""), "tags": ",".join(e.tags)} for e in self]
        df = pd.DataFrame(rows, columns=["name", "split", "duration", "manoeuvre", "tags"])
        df.attrs["units"] = {"duration": "s"}
        return df


# ---- files ------------------------------------------------------------------------------------------

WHEEL_SPEEDS = ("wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr")


def standstill_mask(experiment: Experiment, standstill: float) -> np.ndarray | None:
    """The samples of ``experiment`` where the car stands still (every wheel speed below
    ``standstill`` [rad/s]); None when it lacks a wheel-speed column."""
    if not set(WHEEL_SPEEDS) <= set(experiment.data.columns):
        return None
    return np.all(np.abs(experiment.data[list(WHEEL_SPEEDS)].to_numpy(float)) < standstill, axis=1)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def save_experiment(experiment: Experiment, directory: str | Path) -> Path:
    """Write ``<name>.parquet`` and ``<name>.json`` into ``directory`` (the JSON last)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    table = d / f"{experiment.name}.parquet"
    tmp = table.with_suffix(".parquet.tmp")
    experiment.data.reset_index(drop=True).to_parquet(tmp, index=False)
    os.replace(tmp, table)
    _write_atomic(d / f"{experiment.name}.json", json.dumps(experiment.metadata(), indent=1))
    return table


def write_index(directory: str | Path, names: Iterable[str]) -> Path:
    path = Path(directory) / INDEX
    _write_atomic(path, json.dumps({"format": "vsensor-dataset", "version": VERSION,
                                    "experiments": sorted(names)}, indent=1))
    return path


def _require(meta: Mapping[str, Any], key: str, where: str) -> Any:
    if key not in meta:
        raise DatasetError(f"{where}: missing field {key!r}")
    return meta[key]


def load_experiment(meta_file: str | Path) -> Experiment:
    """Read one experiment from its JSON metadata and the Parquet table beside it."""
    meta_file = Path(meta_file)
    where = str(meta_file)
    try:
        meta = json.loads(meta_file.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise DatasetError(f"{where}: cannot read the metadata: {exc}") from exc
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise DatasetError(f"{where}: field 'format' must be {FORMAT!r}")
    if meta.get("version") != VERSION:
        raise DatasetError(f"{where}: field 'version' = {meta.get('version')!r}, this vsensor reads {VERSION}")
    name = _require(meta, "name", where)
    table = meta_file.with_name(f"{name}.parquet")
    try:
        data = pd.read_parquet(table)
    except (OSError, ValueError) as exc:
        raise DatasetError(f"{table}: cannot read the table: {exc}") from exc
    units = _require(meta, "units", where)
    if not isinstance(units, dict):
        raise DatasetError(f"{where}: field 'units' must map columns to units")
    data.attrs["units"] = dict(units)
    return Experiment(name=str(name), data=data, split=_require(meta, "split", where),
                      sample_time=float(_require(meta, "sample_time", where)), units=units,
                      scenario=meta.get("scenario", {}), parameters=meta.get("parameters", {}),
                      seed=int(meta.get("seed", 0)), tags=tuple(meta.get("tags", ())))


def load_dataset(directory: str | Path) -> Dataset:
    """Every experiment of a dataset folder (those listed in its index, or every ``*.json`` without one)."""
    d = Path(directory)
    if not d.is_dir():
        raise DatasetError(f"dataset folder {d} does not exist")
    index = d / INDEX
    if index.exists():
        try:
            names = json.loads(index.read_text())["experiments"]
        except (OSError, json.JSONDecodeError, KeyError, TypeError) as exc:
            raise DatasetError(f"{index}: cannot read the experiment list: {exc}") from exc
        files = [d / f"{n}.json" for n in names]
    else:
        files = sorted(p for p in d.glob("*.json") if p.name != INDEX)
    if not files:
        raise DatasetError(f"dataset folder {d} holds no experiment")
    return Dataset(tuple(load_experiment(f) for f in files))


def import_table(path: str | Path, mapping: Mapping[str, str], units: Mapping[str, str], name: str,
                 split: Split, sample_time: float | None = None, time_column: str = "time",
                 scenario: Mapping[str, Any] | None = None, tags: tuple[str, ...] = ()) -> Experiment:
    """An experiment from a user's own CSV or Parquet file.

    ``mapping`` renames the file's columns to dataset columns (``{"SAS_Angle": "steering_wheel_angle_sensor",
    ...}``); columns not in it are dropped. ``units`` gives each dataset column's unit (SI, as the
    dataset holds). Without ``sample_time`` it is the median step of the time column; the signals are
    resampled onto that uniform grid by linear interpolation.
    """
    path = Path(path)
    try:
        raw = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise DatasetError(f"{path}: cannot read the table: {exc}") from exc
    missing = [c for c in [time_column, *mapping] if c not in raw.columns]
    if missing:
        raise DatasetError(f"{path}: no column(s) {', '.join(missing)} (it has {', '.join(map(str, raw.columns))})")
    t = raw[time_column].to_numpy(float)
    if np.any(np.diff(t) <= 0):
        raise DatasetError(f"{path}: column {time_column!r} is not strictly increasing")
    h = float(np.median(np.diff(t))) if sample_time is None else float(sample_time)
    grid = t[0] + h * np.arange(int(np.floor((t[-1] - t[0]) / h + 1e-9)) + 1)
    cols: dict[str, np.ndarray] = {"time": grid - grid[0]}
    for src, dst in mapping.items():
        cols[dst] = np.interp(grid, t, raw[src].to_numpy(float))
    unit_map = {"time": "s", **{dst: units.get(dst, "") for dst in mapping.values()}}
    nounit = [dst for dst in mapping.values() if dst not in units]
    if nounit:
        raise DatasetError(f"{path}: give the unit of column(s) {', '.join(nounit)}")
    data = pd.DataFrame(cols)
    data.attrs["units"] = unit_map
    return Experiment(name=name, data=data, split=split, sample_time=h, units=unit_map,
                      scenario=dict(scenario or {"manoeuvre": "imported", "source": str(path)}), tags=tags)
