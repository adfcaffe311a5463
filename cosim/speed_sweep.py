"""The ISO 3888-2 lane change at a range of entry speeds: which ones the driver passes without a cone.

    python -m vsensor.cosim.speed_sweep --fmus out/fmus --from 50 --to 70 --step 1
"""

from __future__ import annotations

import argparse
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from .run_scenario import run_scenario
from .scenarios.catalog import RunOptions
from .vehicle import VehicleSetup


def lane_change_sweep(fmu_dir: Path, speeds_kmh: Sequence[float], setup: VehicleSetup = VehicleSetup(),
                      work: Path | None = None, progress: bool = True) -> pd.DataFrame:
    """One lane change per entry speed [km/h]: speed_kmh, clean (no cone touched and the course
    completed), max_violation [m] and the cone hits (samples) per lane."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(work) if work is not None else Path(tmp)
        for v in tqdm(list(speeds_kmh), desc="lane change", unit="run", disable=not progress):
            m = run_scenario("lane-change", RunOptions(speed_kmh=float(v)), setup, fmu_dir, base / f"{v:g}kmh",
                             plots=False).metrics["result"]
            rows.append({"speed_kmh": float(v), "clean": bool(m["completed"] and not m["hit"]),
                         "max_violation": float(m["max_violation"]), **{f"hits {k}": int(n) for k, n in m["hits"].items()}})
    df = pd.DataFrame(rows)
    df.attrs["units"] = {"speed_kmh": "km/h", "max_violation": "m"}
    return df


def highest_clean_speed(sweep: pd.DataFrame) -> float:
    """The highest entry speed [km/h] of ``sweep`` below which every run was clean (nan if the slowest was not)."""
    clean = sweep.sort_values("speed_kmh")["clean"].to_numpy()
    speeds = sweep.sort_values("speed_kmh")["speed_kmh"].to_numpy()
    if not clean.size or not clean[0]:
        return float("nan")
    first_fail = int(np.argmin(clean)) if not clean.all() else clean.size
    return float(speeds[first_fail - 1])


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m vsensor.cosim.speed_sweep", description=__doc__.splitlines()[0])
    p.add_argument("--fmus", required=True, help="folder with the built FMUs (vsensor build --out DIR)")
    p.add_argument("--from", dest="lo", type=float, default=50.0, help="lowest entry speed [km/h] (default 50)")
    p.add_argument("--to", dest="hi", type=float, default=70.0, help="highest entry speed [km/h] (default 70)")
    p.add_argument("--step", type=float, default=1.0, help="speed step [km/h] (default 1)")
    p.add_argument("--esp", choices=("on", "off"), default="on", help="ESP on or off (default on)")
    a = p.parse_args(argv)
    if not (a.step > 0 and a.hi >= a.lo > 0):
        p.error("need --from > 0, --to >= --from and --step > 0 (km/h)")
    speeds = np.arange(a.lo, a.hi + a.step / 2, a.step)
    sweep = lane_change_sweep(Path(a.fmus), speeds, VehicleSetup(esp_enabled=a.esp == "on"))
    print(sweep.to_string(index=False))
    print(f"highest entry speed passed without touching a cone (ESP {a.esp}): {highest_clean_speed(sweep):g} km/h")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
