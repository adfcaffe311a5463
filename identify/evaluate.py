"""Scoring virtual sensors on held-out experiments: one row per estimator, experiment, output and
reference (the plant's truth, and the development sensor as the paper does), and the comparison
table of every structure against the two-step filters.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from vsensor.cosim.units import RAD_TO_DEG

from .dataset import Dataset, Experiment
from .regressors import signal_matrix
from .scores import score
from .signals import MODAL, SensorKind

Predictor = Callable[[Experiment], np.ndarray]
"""Runs one estimator over an experiment: (n, nz) estimates of the kind's z."""

STEERING = "steering_wheel_angle_sensor"
#: columns of the per-experiment table and their units ("1" where a ratio; rates in SI)
SCORE_UNITS = {"rms": "", "max": "", "mean_straight": "", "peak_error": "1", "delay": "samples", "fit": "%"}
YAW_FIT_SPREAD = np.deg2rad(1.0)
"""The yaw-rate fit is left out (nan) on runs whose yaw rate varies less than this [rad/s]."""


def _display(kind: SensorKind, output: int) -> tuple[float, str]:
    """Factor and unit in which a person reads output ``output`` of ``kind``."""
    unit = kind.z[output].unit
    return (RAD_TO_DEG, "deg/s") if unit == "rad/s" else (1.0, unit)


def score_table(predictors: Mapping[str, Predictor], dataset: Dataset, kind: SensorKind,
                progress: bool = False) -> pd.DataFrame:
    """Every predictor on every experiment of ``dataset``: rows (estimator, experiment, output,
    reference) with rms, max, mean_straight [display unit], peak_error [%], delay [samples], fit [%]."""
    rows = []
    modal = kind is MODAL or kind.name == MODAL.name
    jobs = [(n, p, e) for n, p in predictors.items() for e in dataset]
    for name, predict, exp in tqdm(jobs, desc="evaluate", unit="run", disable=not progress):
        est = np.asarray(predict(exp), float).reshape(len(exp.data), -1)
        refs = {"truth": signal_matrix(exp, list(kind.truth)),
                "sensor": signal_matrix(exp, [p.column for p in kind.z])}
        steering = exp.column(STEERING) if STEERING in exp.data.columns else None
        for k, port in enumerate(kind.z):
            factor, unit = _display(kind, k)
            for ref_name, ref in refs.items():
                s = score(est[:, k], ref[:, k], exp.sample_time, steering=steering,
                          impulsive="impulsive" in exp.tags, modal=modal,
                          min_spread=0.0 if modal else YAW_FIT_SPREAD).as_dict()
                rows.append({"estimator": name, "experiment": exp.name, "output": port.name,
                             "reference": ref_name, "samples": len(exp.data),
                             "rms": s["rms"] * factor, "max": s["max"] * factor,
                             "mean_straight": s["mean_straight"] * factor, "peak_error": 100 * s["peak_error"],
                             "delay": s["delay"], "fit": s["fit"], "unit": unit})
    df = pd.DataFrame(rows)
    df.attrs["units"] = {"rms": "display unit", "max": "display unit", "mean_straight": "display unit",
                         "peak_error": "%", "delay": "samples", "fit": "%"}
    return df


def comparison(table: pd.DataFrame, reference: str = "truth") -> pd.DataFrame:
    """One row per estimator and output: RMS over all samples, largest max error, largest peak error
    of the impulsive manoeuvres, largest mean straight-line error, median delay, smallest fit."""
    t = table[table["reference"] == reference]
    out = []
    for (est, output), g in t.groupby(["estimator", "output"], sort=False):
        w = g["samples"].to_numpy(float)
        out.append({"estimator": est, "output": output, "unit": g["unit"].iloc[0],
                    "rms": float(np.sqrt(np.sum(w * g["rms"] ** 2) / np.sum(w))),
                    "max": float(g["max"].max()),
                    "peak_error": float(g["peak_error"].max()) if g["peak_error"].notna().any() else np.nan,
                    "mean_straight": float(g["mean_straight"].max()) if g["mean_straight"].notna().any() else np.nan,
                    "delay": float(g["delay"].median()), "fit_min": float(g["fit"].min()),
                    "fit_mean": float(g["fit"].mean())})
    df = pd.DataFrame(out)
    df.attrs["units"] = {"rms": "unit column", "max": "unit column", "peak_error": "%",
                         "mean_straight": "unit column", "delay": "samples", "fit_min": "%", "fit_mean": "%"}
    return df


def to_markdown(df: pd.DataFrame, digits: int = 3) -> str:
    """A Markdown table of ``df`` (no extra dependency)."""
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        cells = [f"{v:.{digits}g}" if isinstance(v, float) else str(v) for v in r.to_list()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_tables(table: pd.DataFrame, out: Path, stem: str = "scores") -> dict[str, Path]:
    """The per-experiment table and the comparison (truth and sensor) as CSV and Markdown."""
    out.mkdir(parents=True, exist_ok=True)
    files = {f"{stem}": out / f"{stem}.csv"}
    table.to_csv(files[stem], index=False)
    for ref in ("truth", "sensor"):
        comp = comparison(table, ref)
        files[f"comparison_{ref}"] = out / f"comparison_{ref}.csv"
        comp.to_csv(files[f"comparison_{ref}"], index=False)
        md = out / f"comparison_{ref}.md"
        md.write_text(f"Against the {'plant truth' if ref == 'truth' else 'development sensor'}\n\n" + to_markdown(comp))
        files[f"comparison_{ref}_md"] = md
    return files
