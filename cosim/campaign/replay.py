"""One run of a campaign again, from its row and the campaign's spec alone, on fresh FMU
instances through :func:`vsensor.cosim.master.simulate`: every output of every instance at
every step, and the row as the campaign would record it."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import pandas as pd

from ..master import simulate
from ..vehicle import vehicle_system
from .build import run_parts
from .evaluate import evaluate
from .spec import FACTORS, CampaignSpec
from .store import load_spec_of, load_table


def replay(spec: CampaignSpec, factors: dict[str, Any], fmu_dir: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """(the run's full results, its metrics and criteria) for a row's factor values."""
    parts = run_parts(spec, factors)
    with tempfile.TemporaryDirectory(prefix="vsensor-replay-") as tables:
        df = simulate(vehicle_system(parts.scenario, Path(fmu_dir), Path(tables), parts.setup), progress=False)
    return df, evaluate(spec, factors, parts, df)


def replay_run(out: Path, run_id: str, fmu_dir: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Run `run_id` of the campaign in `out` again (see :func:`replay`)."""
    table = load_table(out).set_index("run_id")
    if run_id not in table.index:
        raise KeyError(f"{out}: no finished run {run_id!r}")
    row = table.loc[run_id]
    factors = {k: (None if pd.isna(row[k]) else row[k].item() if hasattr(row[k], "item") else row[k])
               for k in FACTORS}
    return replay(load_spec_of(out), factors, fmu_dir)
