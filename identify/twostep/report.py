"""The two-step baselines fitted on a dataset and scored on its test experiments against the plant's
truth (``python -m vsensor.identify.twostep.report --data DIR [--out DIR]``).

Fits the identified and the perfect-model (exact-parameter) single-track Kalman filter and EKF for
the yaw rate, and the ride Kalman filter for the modal velocities; prints the per-experiment figures
(RMS, mean straight-line and peak error, fit) and the comparison tables, and writes them as CSV and
Markdown with ``--out``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pandas as pd

from ..dataset import load_dataset
from ..evaluate import comparison, score_table, to_markdown, write_tables
from ..signals import MODAL, YAW_RATE
from .ride import RideKalman
from .yaw_filters import SingleTrackEKF, SingleTrackKalman

PER_EXPERIMENT = ["estimator", "experiment", "output", "rms", "max", "mean_straight", "peak_error", "fit", "unit"]


def baselines(data: Path, progress: bool = True) -> dict[str, pd.DataFrame]:
    """Fit every two-step filter on ``data`` and score it on the test split (truth and sensor)."""
    ds = load_dataset(data)
    test = ds.split("test")

    def fitted(label: str, est, kind):  # noqa: ANN001, ANN202
        t0 = time.perf_counter()
        est.fit(ds, kind)
        if progress:
            print(f"fitted {label} in {time.perf_counter() - t0:.1f} s: noise {est.noise_}", file=sys.stderr)
        return est.predict

    yaw = {f"{cls.TYPE}[{par}]": fitted(f"{cls.TYPE}[{par}]", cls(parameters=par), YAW_RATE)
           for cls in (SingleTrackKalman, SingleTrackEKF) for par in ("identified", "exact")}
    modal = {f"kf_ride[{par}]": fitted(f"kf_ride[{par}]", RideKalman(parameters=par), MODAL)
             for par in ("identified", "exact")}
    return {"yaw-rate": score_table(yaw, test.tagged("yaw-rate"), YAW_RATE, progress=progress),
            "modal": score_table(modal, test.tagged("modal"), MODAL, progress=progress)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, type=Path, help="dataset folder")
    ap.add_argument("--out", type=Path, help="folder for the CSV and Markdown tables")
    args = ap.parse_args(argv)
    tables = baselines(args.data)
    for name, table in tables.items():
        truth = table[table["reference"] == "truth"]
        print(f"\n## {name}: per test experiment, against the plant's truth\n")
        print(to_markdown(truth[PER_EXPERIMENT]))
        print(f"## {name}: comparison against the truth\n")
        print(to_markdown(comparison(table, "truth")))
        if args.out:
            write_tables(table, args.out / name, stem="scores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
