"""Views of a run's results for the metrics and for metrics.json: the plant's log in the form the
metrics read (:func:`plant_log`), a metric result as plain data with its units (:func:`as_dict`)
and that data as JSON can hold it (:func:`json_safe`)."""

from __future__ import annotations

import math
from dataclasses import asdict, is_dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..vehicle import DRIVER, PLANT


def plant_log(df: pd.DataFrame, instance: str = PLANT) -> pd.DataFrame:
    """The plant's columns without the instance prefix, with ``time`` and the
    steering-wheel angle the driver applied: the form the metrics read."""
    prefix = instance + "."
    cols = {c: c[len(prefix):] for c in df.columns if c.startswith(prefix)}
    steer = f"{DRIVER}.steering_wheel_angle"
    if steer in df.columns:
        cols[steer] = "steering_wheel_angle"
    out = df[list(cols)].rename(columns=cols)
    time = df["time"] if "time" in df.columns else pd.Series(df.index, index=df.index)
    out.insert(0, "time", time.to_numpy())
    out = out.reset_index(drop=True)
    units = df.attrs.get("units", {})
    out.attrs["units"] = {"time": "s", **{v: units.get(k, "") for k, v in cols.items()}}
    return out


def as_dict(result: Any) -> dict[str, Any]:
    """A metrics dataclass as plain JSON-able data, with its units."""
    if hasattr(result, "to_dict"):          # a result's own view (e.g. with derived verdicts)
        data = result.to_dict()
    else:
        data = asdict(result) if is_dataclass(result) else dict(result)
    units = getattr(result, "UNITS", None)
    if units:
        data["units"] = dict(units)
    return data


def json_safe(value: Any) -> Any:
    """Metrics as JSON can hold them: numpy scalars as Python numbers, NaN and infinities as None."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return None if not math.isfinite(float(value)) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def verdict(result: dict[str, Any]) -> bool | None:
    """A scenario's pass/fail from its metrics: its own ``passed``, or (ISO 3888-2) through every
    gate without a cone; None where the scenario has no criterion."""
    if "passed" in result:
        return bool(result["passed"])
    if "hit" in result and "completed" in result:         # ISO 3888-2: through every gate, no cone
        return bool(result["completed"]) and not result["hit"]
    return None
