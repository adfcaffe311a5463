"""The runs of a campaign: every combination of the factors' levels (a full factorial) or a
Latin hypercube sample (scipy.stats.qmc) with the spec's seed.  Each run is one row that
holds every factor's value (defaults filled in): all that is needed to run it again."""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass

import pandas as pd
from scipy.stats import qmc

from .spec import FACTORS, CampaignSpec, Level, Range

#: The factors of a fault; a fault-free run ("none") has them at 0.
FAULT_FACTORS = ("fault_onset", "fault_duration", "fault_magnitude")


@dataclass(frozen=True)
class RunRow:
    """One run of the design."""

    index: int
    run_id: str
    factors: dict[str, Level | None]


def _defaults() -> dict[str, Level | None]:
    return {k: f.default for k, f in FACTORS.items()}


def _normalise(values: dict[str, Level | None]) -> dict[str, Level | None]:
    """A fault-free run does not depend on the fault's onset, duration or magnitude."""
    if values["fault_type"] == "none":
        return {**values, **{k: 0.0 for k in FAULT_FACTORS}}
    return values


def _magnitudes(spec: CampaignSpec, fault_type: str) -> tuple[Level, ...]:
    if fault_type in spec.fault_magnitudes:
        return spec.fault_magnitudes[fault_type]
    levels = spec.factors.get("fault_magnitude", (FACTORS["fault_magnitude"].default,))
    assert not isinstance(levels, Range)
    return levels


def _full(spec: CampaignSpec) -> list[dict[str, Level | None]]:
    names = [k for k in FACTORS if k in spec.factors and k not in ("fault_type", "fault_magnitude")]
    levels = [spec.factors[k] for k in names]
    types = spec.factors.get("fault_type", (FACTORS["fault_type"].default,))
    faults = [(t, m) for t in types for m in _magnitudes(spec, str(t))]
    rows = []
    for (kind, magnitude), combo in itertools.product(faults, itertools.product(*levels)):
        rows.append({**_defaults(), "fault_type": kind, "fault_magnitude": magnitude, **dict(zip(names, combo))})
    return rows


def _pick(levels: tuple[Level, ...] | Range, u: float) -> Level:
    if isinstance(levels, Range):
        return float(levels.low + u * (levels.high - levels.low))
    return levels[min(int(u * len(levels)), len(levels) - 1)]


def _lhs(spec: CampaignSpec) -> list[dict[str, Level | None]]:
    names = [k for k in FACTORS if k in spec.factors or (k == "fault_magnitude" and spec.fault_magnitudes)]
    sample = qmc.LatinHypercube(d=max(1, len(names)), seed=spec.design.seed).random(spec.design.samples)
    rows = []
    for u in sample:
        values = _defaults()
        for k, x in zip(names, u):
            if k != "fault_magnitude":
                values[k] = _pick(spec.factors[k], float(x))
        if "fault_magnitude" in names:
            own = spec.fault_magnitudes.get(str(values["fault_type"]))
            values["fault_magnitude"] = _pick(own if own is not None else
                                              spec.factors.get("fault_magnitude", (0.0,)),
                                              float(u[names.index("fault_magnitude")]))
        rows.append(values)
    return rows


def run_id(index: int, factors: dict[str, Level | None]) -> str:
    """The run's position in the design and a digest of its factors."""
    digest = hashlib.sha1(json.dumps(factors, sort_keys=True).encode()).hexdigest()[:8]
    return f"run{index:05d}_{digest}"


def design(spec: CampaignSpec) -> list[RunRow]:
    """The campaign's runs in order (a full factorial has no two equal rows)."""
    raw = _full(spec) if spec.design.kind == "full" else _lhs(spec)
    seen: set[str] = set()
    rows: list[RunRow] = []
    for values in map(_normalise, raw):
        key = json.dumps(values, sort_keys=True)
        if spec.design.kind == "full" and key in seen:
            continue
        seen.add(key)
        rows.append(RunRow(len(rows), run_id(len(rows), values), values))
    return rows


def design_table(rows: list[RunRow]) -> pd.DataFrame:
    """The design as a table: run_id and one column per factor."""
    df = pd.DataFrame([{"run_id": r.run_id, **r.factors} for r in rows])
    for k, f in FACTORS.items():
        if f.kind == "number":
            df[k] = df[k].astype(float)
    df.attrs["units"] = {k: f.unit for k, f in FACTORS.items()}
    return df
