"""What one campaign run measured: the manoeuvre's metrics and verdict, the ESP monitor's
detection of the fault (time of the first rise of ``sensor_fault`` and of ``limp_home`` at
or after the onset), false alarms (``sensor_fault`` before the onset; over the whole run when
there is no fault) and pass/fail per criterion."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ..metrics.views import plant_log, verdict
from ..vehicle import ESP
from .build import RunParts
from .spec import CampaignSpec, Level

#: The criteria columns of the results table, and what each says.
CRITERIA = {
    "manoeuvre_ok": "the manoeuvre's own criterion (FMVSS 126, ISO 3888-2; empty where it has none)",
    "detection_ok": f"{ESP}.sensor_fault rose within criteria.detection_time_max of the onset (faulty runs)",
    "no_false_alarm": f"{ESP}.sensor_fault stayed low before the onset (the whole run without a fault)",
}


def first_rise(time: np.ndarray, flag: np.ndarray, after: float) -> float:
    """Time of the first sample at or after ``after`` where flag is true (NaN if none)."""
    hit = np.flatnonzero(flag & (time >= after - 1e-9))
    return float(time[hit[0]]) if hit.size else math.nan


def detection(df: pd.DataFrame, onset: float, faulty: bool) -> dict[str, Any]:
    """Detection time of the monitor (s after onset), the limp-home latch, false alarms."""
    t = df["time"].to_numpy()
    fault = df[f"{ESP}.sensor_fault"].to_numpy(dtype=bool)
    limp = df[f"{ESP}.limp_home"].to_numpy(dtype=bool)
    start = onset if faulty else t[-1] + 1.0
    alarm = bool(fault[t < start - 1e-9].any())
    rise = first_rise(t, fault, onset) if faulty else math.nan
    limp_rise = first_rise(t, limp, onset) if faulty else math.nan
    return {"detected": bool(np.isfinite(rise)), "detection_time": rise - onset,
            "limp_home_time": limp_rise - onset, "false_alarm": alarm}


def _flat(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            if k != "units":
                _flat(f"{prefix}.{k}", v, out)
    elif isinstance(value, (bool, np.bool_)):
        out[prefix] = bool(value)
    elif isinstance(value, (int, float, np.integer, np.floating)):
        out[prefix] = float(value)


def evaluate(spec: CampaignSpec, factors: dict[str, Level | None], parts: RunParts,
             df: pd.DataFrame) -> dict[str, Any]:
    """The metrics and criteria columns of one finished run."""
    faulty = factors["fault_type"] != "none"
    found = detection(df, float(factors["fault_onset"]), faulty)
    result = parts.entry.evaluate(plant_log(df), parts.scenario, parts.options)
    row: dict[str, Any] = {**found}
    ok = verdict(result)
    row["manoeuvre_ok"] = ok
    row["detection_ok"] = (bool(found["detected"] and found["detection_time"] <= spec.criteria.detection_time_max)
                           if faulty else None)
    row["no_false_alarm"] = not found["false_alarm"]
    judged = [v for v in (row[k] for k in CRITERIA) if v is not None]
    row["passed"] = all(judged)
    metrics: dict[str, Any] = {}
    _flat("metric", result, metrics)
    return {**row, **metrics}
