"""The Scenario specification and its tables, as the Driver FMU reads them.

A scenario is three tables plus a few scalars:

- ``controls`` -> ``scenario.csv``: ``time`` [s], ``steering_wheel_angle`` [rad] (used in open-loop
  steering), ``vx_target`` [m/s], ``speed_control`` [1: the speed controller holds ``vx_target``,
  0: coast, drive torque zero], ``brake_demand`` [N.m, total driver brake torque]. Time strictly
  increasing from 0, linear interpolation between rows, held after the last row.
- ``path`` -> ``path.csv`` (path-following scenarios only): ``x``, ``y`` [m] of the reference path in
  the ground frame; the car starts at x = 0, y = 0, heading +x.
- ``road`` -> ``road.csv``: ``distance`` [m] travelled, ``height_left``, ``height_right`` [m],
  ``friction_left``, ``friction_right`` [-], ``bank_angle`` [rad] (the road's cross-slope, positive
  when its left edge is higher, within +-0.5 rad; 0 by default, and a road table given without the
  column is level). The front wheels see the road at their distance, the rear wheels what the front
  ones saw one wheelbase earlier (the Driver does that); the car's bank is the mean under its two
  axles.

Every table carries its units in ``df.attrs["units"]`` (column -> unit). CSV files hold a header
line of column names and plain numbers; the units and scalars go to ``scenario.json`` with
:meth:`Scenario.save`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Literal

import numpy as np
import pandas as pd

SteeringMode = Literal["open_loop", "path"]
STEERING_MODES: tuple[str, ...] = ("open_loop", "path")

CONTROLS_UNITS: Mapping[str, str] = MappingProxyType(
    {"time": "s", "steering_wheel_angle": "rad", "vx_target": "m/s", "speed_control": "1", "brake_demand": "N.m"}
)
PATH_UNITS: Mapping[str, str] = MappingProxyType({"x": "m", "y": "m"})
ROAD_UNITS: Mapping[str, str] = MappingProxyType(
    {"distance": "m", "height_left": "m", "height_right": "m", "friction_left": "1", "friction_right": "1",
     "bank_angle": "rad"}
)
#: Road columns a table may leave out, with the value they then take.
ROAD_DEFAULTS: Mapping[str, float] = MappingProxyType({"bank_angle": 0.0})
MAX_BANK_ANGLE = 0.5
"""Largest |bank_angle| [rad] of a road table (as the Driver FMU checks it)."""
FILE_NAMES: Mapping[str, str] = MappingProxyType({"controls": "scenario.csv", "path": "path.csv", "road": "road.csv"})
META_FILE = "scenario.json"
CSV_FLOAT_FORMAT = "%.10g"

MetaValue = float | int | str | bool


class ScenarioError(ValueError):
    """A scenario field is malformed; the message names the field and the problem."""


def _table(columns: Mapping[str, object], units: Mapping[str, str]) -> pd.DataFrame:
    """A DataFrame with the columns of ``units`` in order, scalars broadcast, units attached."""
    arrays = {name: np.asarray(columns[name], dtype=float) for name in units}
    n = max((a.size for a in arrays.values() if a.ndim > 0), default=1)
    df = pd.DataFrame({name: np.broadcast_to(a, (n,)).copy() for name, a in arrays.items()})
    df.attrs["units"] = dict(units)
    return df


def controls_table(
    time: np.ndarray,
    steering_wheel_angle: np.ndarray | float = 0.0,
    vx_target: np.ndarray | float = 0.0,
    speed_control: np.ndarray | float = 1.0,
    brake_demand: np.ndarray | float = 0.0,
) -> pd.DataFrame:
    """The ``scenario.csv`` table; scalars are broadcast to the length of ``time`` [s].

    Units: steering_wheel_angle [rad], vx_target [m/s], speed_control [1 or 0], brake_demand [N.m].
    """
    return _table(
        {
            "time": time,
            "steering_wheel_angle": steering_wheel_angle,
            "vx_target": vx_target,
            "speed_control": speed_control,
            "brake_demand": brake_demand,
        },
        CONTROLS_UNITS,
    )


def path_table(x: np.ndarray, y: np.ndarray) -> pd.DataFrame:
    """The ``path.csv`` table: reference path points x, y [m] in the ground frame."""
    return _table({"x": x, "y": y}, PATH_UNITS)


def road_table(
    distance: np.ndarray,
    height_left: np.ndarray | float = 0.0,
    height_right: np.ndarray | float = 0.0,
    friction_left: np.ndarray | float = 1.0,
    friction_right: np.ndarray | float = 1.0,
    bank_angle: np.ndarray | float = 0.0,
) -> pd.DataFrame:
    """The ``road.csv`` table: by distance travelled [m], heights [m] and friction [-] per track,
    and the cross-slope ``bank_angle`` [rad, left edge higher positive]."""
    return _table(
        {
            "distance": distance,
            "height_left": height_left,
            "height_right": height_right,
            "friction_left": friction_left,
            "friction_right": friction_right,
            "bank_angle": bank_angle,
        },
        ROAD_UNITS,
    )


def flat_road(length: float, friction_left: float = 1.0, friction_right: float = 1.0,
              bank_angle: float = 0.0) -> pd.DataFrame:
    """A plane road of ``length`` [m] with constant friction [-] on each track and a constant
    cross-slope ``bank_angle`` [rad] (level by default; two rows)."""
    return road_table(np.array([0.0, max(float(length), 1.0)]), 0.0, 0.0, friction_left, friction_right,
                      bank_angle)


Bank = float | tuple[Sequence[float], Sequence[float]]
"""A road bank profile: a constant angle [rad], or breakpoints (distances [m], angles [rad])
interpolated linearly and held beyond the ends."""


def banked_road(road: pd.DataFrame, bank: Bank) -> pd.DataFrame:
    """``road`` with its ``bank_angle`` set to ``bank`` (see :data:`Bank`); the table gains the
    breakpoints of the profile, its other columns interpolated there as the Driver would, so the
    road under the car is unchanged."""
    if isinstance(bank, tuple):
        where, angle = (np.asarray(b, dtype=float) for b in bank)
        if where.ndim != 1 or where.shape != angle.shape or where.size < 1:
            raise ScenarioError(f"bank: distances and angles must be two sequences of one length, got {bank!r}")
        _check_increasing("bank distances", where)
    else:
        where, angle = np.array([0.0]), np.array([float(bank)])
    _check_range("bank angles", angle, -MAX_BANK_ANGLE, MAX_BANK_ANGLE)
    table = road.loc[:, [c for c in ROAD_UNITS if c in road.columns]]
    distance = table["distance"].to_numpy(dtype=float)
    inside = where[(where > distance[0]) & (where < distance[-1])]
    grid = np.unique(np.concatenate([distance, inside]))
    columns = {c: np.interp(grid, distance, table[c].to_numpy(dtype=float))
               for c in table.columns if c not in ("distance", "bank_angle")}
    return road_table(grid, **columns, bank_angle=np.interp(grid, where, angle))


def _check_table(where: str, df: object, units: Mapping[str, str]) -> pd.DataFrame:
    """Validate a table's columns, values and units; return a copy with the units attached."""
    if not isinstance(df, pd.DataFrame):
        raise ScenarioError(f"{where}: expected a pandas DataFrame, got {type(df).__name__}")
    missing = [c for c in units if c not in df.columns]
    extra = [c for c in df.columns if c not in units]
    if missing or extra:
        raise ScenarioError(f"{where}: columns must be {list(units)}; missing {missing}, unexpected {extra}")
    if len(df) < 1:
        raise ScenarioError(f"{where}: the table is empty")
    out = df.loc[:, list(units)].astype(float).reset_index(drop=True)
    values = out.to_numpy()
    bad = ~np.isfinite(values)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise ScenarioError(f"{where}.{out.columns[col]}: non-finite value {float(values[row, col])!r} at row {row}")
    given = dict(df.attrs.get("units", {}))
    for column, unit in given.items():
        if column in units and unit != units[column]:
            raise ScenarioError(f"{where}.{column}: unit must be {units[column]!r}, got {unit!r}")
    out.attrs["units"] = dict(units)
    return out


def _check_increasing(where: str, values: np.ndarray) -> None:
    step = np.diff(values)
    if (step <= 0).any():
        i = int(np.flatnonzero(step <= 0)[0])
        raise ScenarioError(
            f"{where}: must be strictly increasing; row {i + 1} ({float(values[i + 1])!r}) "
            f"follows {float(values[i])!r}"
        )


def _check_range(where: str, values: np.ndarray, low: float, high: float = math.inf) -> None:
    bad = (values < low) | (values > high)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        bound = f"below {low}" if values[i] < low else f"above {high}"
        raise ScenarioError(f"{where}: value {float(values[i])!r} at row {i} is {bound}")


@dataclass(frozen=True, eq=False)
class Scenario:
    """One manoeuvre for the Driver FMU: controls, optional path, road, and metadata for metrics.

    Attributes:
        name: short identifier (also a folder name when written).
        description: one sentence for people.
        stop_time: simulation end [s].
        initial_speed: speed of the car at time 0 [m/s].
        steering_mode: ``"open_loop"`` (steering from ``controls``) or ``"path"`` (follow ``path``).
        controls: the ``scenario.csv`` table (see the module docstring).
        road: the ``road.csv`` table.
        path: the ``path.csv`` table, required iff ``steering_mode == "path"``.
        metadata: scalars the metrics need (e.g. ``A`` [rad], ``amplitude`` [rad], ``steer_start`` [s]).
    """

    name: str
    description: str
    stop_time: float
    initial_speed: float
    steering_mode: SteeringMode
    controls: pd.DataFrame
    road: pd.DataFrame
    path: pd.DataFrame | None = None
    metadata: Mapping[str, MetaValue] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ScenarioError("name: must be a non-empty string")
        if any(c in self.name for c in '/\\:*?"<>|'):
            raise ScenarioError(f"name: {self.name!r} must be usable as a file name")
        if not isinstance(self.description, str):
            raise ScenarioError("description: must be a string")
        if not (isinstance(self.stop_time, (int, float)) and math.isfinite(self.stop_time) and self.stop_time > 0):
            raise ScenarioError(f"stop_time: must be a finite number > 0 s, got {self.stop_time!r}")
        if not (
            isinstance(self.initial_speed, (int, float))
            and math.isfinite(self.initial_speed)
            and self.initial_speed >= 0
        ):
            raise ScenarioError(f"initial_speed: must be a finite number >= 0 m/s, got {self.initial_speed!r}")
        if self.steering_mode not in STEERING_MODES:
            raise ScenarioError(f"steering_mode: must be one of {STEERING_MODES}, got {self.steering_mode!r}")

        controls = _check_table("controls", self.controls, CONTROLS_UNITS)
        time = controls["time"].to_numpy()
        if time[0] != 0.0:
            raise ScenarioError(f"controls.time: must start at 0 s, starts at {time[0]!r}")
        _check_increasing("controls.time", time)
        _check_range("controls.vx_target", controls["vx_target"].to_numpy(), 0.0)
        _check_range("controls.speed_control", controls["speed_control"].to_numpy(), 0.0, 1.0)
        _check_range("controls.brake_demand", controls["brake_demand"].to_numpy(), 0.0)

        road = self.road
        if isinstance(road, pd.DataFrame) and any(c not in road.columns for c in ROAD_DEFAULTS):
            road = road.assign(**{c: v for c, v in ROAD_DEFAULTS.items() if c not in road.columns})
        road = _check_table("road", road, ROAD_UNITS)
        distance = road["distance"].to_numpy()
        if distance[0] > 0.0:
            raise ScenarioError(f"road.distance: must start at or before 0 m, starts at {distance[0]!r}")
        _check_increasing("road.distance", distance)
        for column in ("friction_left", "friction_right"):
            _check_range(f"road.{column}", road[column].to_numpy(), 0.0)
        _check_range("road.bank_angle", road["bank_angle"].to_numpy(), -MAX_BANK_ANGLE, MAX_BANK_ANGLE)

        path = None
        if self.steering_mode == "path":
            if self.path is None:
                raise ScenarioError("path: steering_mode 'path' needs a path table")
            path = _check_table("path", self.path, PATH_UNITS)
            if len(path) < 2:
                raise ScenarioError("path: needs at least two points")
            seg = np.hypot(np.diff(path["x"].to_numpy()), np.diff(path["y"].to_numpy()))
            if (seg <= 0).any():
                i = int(np.flatnonzero(seg <= 0)[0])
                raise ScenarioError(f"path: points {i} and {i + 1} coincide (zero-length segment)")
        elif self.path is not None:
            raise ScenarioError("path: given, but steering_mode is 'open_loop' (set steering_mode='path')")

        meta = dict(self.metadata)
        for key, value in meta.items():
            if not isinstance(key, str) or not isinstance(value, (int, float, str, bool)):
                raise ScenarioError(f"metadata[{key!r}]: must map a string to a scalar, got {value!r}")
        object.__setattr__(self, "controls", controls)
        object.__setattr__(self, "road", road)
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "stop_time", float(self.stop_time))
        object.__setattr__(self, "initial_speed", float(self.initial_speed))
        object.__setattr__(self, "metadata", MappingProxyType(meta))

    def tables(self) -> dict[str, pd.DataFrame]:
        """The tables to write, by role (``controls``, ``road`` and ``path`` when following a path)."""
        out = {"controls": self.controls, "road": self.road}
        if self.path is not None:
            out["path"] = self.path
        return out

    def write_tables(self, directory: str | Path) -> dict[str, Path]:
        """Write ``scenario.csv``, ``road.csv`` (and ``path.csv``) to ``directory``; return role -> path."""
        folder = Path(directory)
        folder.mkdir(parents=True, exist_ok=True)
        written: dict[str, Path] = {}
        for role, df in self.tables().items():
            target = folder / FILE_NAMES[role]
            df.to_csv(target, index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n")
            written[role] = target
        return written

    def save(self, directory: str | Path) -> dict[str, Path]:
        """Write the tables and ``scenario.json`` (scalars, metadata, units); return role -> path."""
        written = self.write_tables(directory)
        meta = {
            "name": self.name,
            "description": self.description,
            "stop_time": self.stop_time,
            "initial_speed": self.initial_speed,
            "steering_mode": self.steering_mode,
            "metadata": dict(self.metadata),
            "units": {role: df.attrs["units"] for role, df in self.tables().items()},
        }
        target = Path(directory) / META_FILE
        target.write_text(json.dumps(meta, indent=2) + "\n")
        written["meta"] = target
        return written

    @classmethod
    def load(cls, directory: str | Path) -> Scenario:
        """Read a scenario written by :meth:`save` (validated again)."""
        folder = Path(directory)
        meta = json.loads((folder / META_FILE).read_text())
        tables: dict[str, pd.DataFrame | None] = {"path": None}
        for role in ("controls", "road", "path"):
            source = folder / FILE_NAMES[role]
            if role == "path" and meta["steering_mode"] != "path":
                continue
            df = pd.read_csv(source)
            df.attrs["units"] = dict(meta["units"][role])
            tables[role] = df
        return cls(
            name=meta["name"],
            description=meta["description"],
            stop_time=meta["stop_time"],
            initial_speed=meta["initial_speed"],
            steering_mode=meta["steering_mode"],
            controls=tables["controls"],
            road=tables["road"],
            path=tables["path"],
            metadata=meta["metadata"],
        )
