"""The campaign's figures: pass rate over the fault's magnitude and onset (one line per fault
type), and the distribution of detection times per fault type."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .results import BINS, MAX_LEVELS  # noqa: E402


def _x(col: pd.Series) -> pd.Series:
    """The factor's values, or its bin centres when it has many."""
    col = col.astype(float)
    if col.nunique() <= MAX_LEVELS:
        return col
    bins = pd.qcut(col, BINS, duplicates="drop")
    return bins.map(lambda b: b.mid).astype(float)


def pass_rate_plot(table: pd.DataFrame, path: Path) -> Path:
    done = table[(table["status"] == "done") & (table["fault_type"] != "none")]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, factor, label in ((axes[0], "fault_magnitude", "fault magnitude [signal unit]"),
                              (axes[1], "fault_onset", "fault onset [s]")):
        if len(done):
            x = _x(done[factor])
            for kind, g in done.groupby("fault_type"):
                rate = g["passed"].astype(float).groupby(x[g.index]).mean()
                ax.plot(rate.index, 100 * rate.to_numpy(), "o-", label=str(kind))
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("runs passing every criterion [%]")
    axes[0].set_ylim(-5, 105)
    if len(done):
        axes[1].legend(fontsize=8, loc="best")
    fig.suptitle("Pass rate of the faulty runs")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def detection_time_plot(table: pd.DataFrame, path: Path) -> Path:
    done = table[(table["status"] == "done") & (table["fault_type"] != "none")]
    fig, ax = plt.subplots(figsize=(8, 4))
    kinds = sorted(done["fault_type"].unique()) if len(done) else []
    data = [1000 * done.loc[(done["fault_type"] == k), "detection_time"].astype(float).dropna().to_numpy()
            for k in kinds]
    shown = [(k, d) for k, d in zip(kinds, data) if d.size]
    if shown:
        ax.boxplot([d for _, d in shown], showfliers=True)
        ax.set_xticks(range(1, len(shown) + 1), [k for k, _ in shown])
        for i, (_, d) in enumerate(shown, start=1):
            ax.plot(np.full(d.size, i) + 0.08 * (np.random.default_rng(i).random(d.size) - 0.5), d, ".",
                    alpha=0.4, color="C1")
    missed = {k: int((~done.loc[done["fault_type"] == k, "detected"].astype(bool)).sum()) for k in kinds}
    ax.set_title("Detection time after the fault's onset (undetected: "
                 + ", ".join(f"{k} {n}" for k, n in missed.items() if n) + ")" if any(missed.values())
                 else "Detection time after the fault's onset")
    ax.set_ylabel("detection time [ms]")
    ax.tick_params(axis="x", labelrotation=30)
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
