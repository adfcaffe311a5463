"""A campaign's results: the table of all runs, a summary per factor, the plots, and
:func:`summarise_campaign`, which a report calls for all of it."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .spec import FACTORS
from .store import SPEC, load_table, replace_atomically

#: Numeric factors with more distinct values than this are summarised in quantile bins.
MAX_LEVELS = 8
BINS = 5


@dataclass(frozen=True)
class CampaignSummary:
    """What a report shows of a campaign."""

    name: str
    table: pd.DataFrame
    overall: dict[str, float]
    by_factor: pd.DataFrame
    by_fault_type: pd.DataFrame
    plots: dict[str, Path] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)

    def headline(self) -> str:
        """The campaign in one sentence: runs, failures, pass rate, detection, false alarms."""
        o = self.overall
        return (f"{o['runs']:.0f} runs: {o['done']:.0f} done, {o['failed']:.0f} failed; "
                f"{100 * o['pass_rate']:.1f} % of the done runs pass every criterion; "
                f"faults detected in {100 * o['detection_rate']:.1f} % of the faulty runs "
                f"(median {1000 * o['detection_time_median']:.0f} ms after onset); "
                f"{o['false_alarms']:.0f} false alarms in {o['fault_free_runs']:.0f} fault-free runs.")

    def markdown(self) -> list[str]:
        """The summary as Markdown lines: the figures, the table per fault type, the plots."""
        lines = [f"## Campaign {self.name}", "", self.headline(), ""]
        lines += _markdown_table(self.by_fault_type)
        lines += [""] + [f"![{k}]({p.name})" for k, p in self.plots.items()]
        return lines

    def html(self) -> str:
        """The summary as a self-contained HTML section (the plots embedded as PNG data)."""
        import base64
        import html
        text = self.headline()
        parts = [f"<section><h2>Campaign {html.escape(self.name)}</h2><p>{html.escape(text)}</p>",
                 self.by_fault_type.to_html(index=False, float_format=lambda v: f"{v:.3g}", na_rep=""),
                 "<h3>Per factor</h3>",
                 self.by_factor.to_html(index=False, float_format=lambda v: f"{v:.3g}", na_rep="")]
        for name, path in self.plots.items():
            data = base64.b64encode(Path(path).read_bytes()).decode()
            parts.append(f'<figure><img alt="{name}" src="data:image/png;base64,{data}"></figure>')
        return "\n".join(parts) + "</section>"


def _markdown_table(df: pd.DataFrame) -> list[str]:
    def cell(v: object) -> str:
        return f"{v:.3g}" if isinstance(v, float) else str(v)
    head = "| " + " | ".join(df.columns) + " |"
    return [head, "|" + "---|" * len(df.columns)] + ["| " + " | ".join(cell(v) for v in r) + " |"
                                                       for r in df.itertuples(index=False)]


def _group_stats(g: pd.DataFrame) -> dict[str, float]:
    done = g[g["status"] == "done"]
    faulty = done[done["fault_type"] != "none"]
    free = done[done["fault_type"] == "none"]
    det = faulty["detection_time"].astype(float) if "detection_time" in faulty else pd.Series(dtype=float)
    return {"runs": len(g), "done": len(done), "failed": len(g) - len(done),
            "pass_rate": float(done["passed"].astype(float).mean()) if len(done) else np.nan,
            "detection_rate": float(faulty["detected"].astype(float).mean()) if len(faulty) else np.nan,
            "detection_time_median": float(det.median()) if det.notna().any() else np.nan,
            "detection_time_p95": float(det.quantile(0.95)) if det.notna().any() else np.nan,
            "false_alarms": float(done["false_alarm"].astype(float).sum()) if len(done) else 0.0,
            "fault_free_runs": float(len(free))}


def _levels(table: pd.DataFrame, factor: str) -> pd.Series:
    col = table[factor]
    if FACTORS[factor].kind == "number" and col.nunique() > MAX_LEVELS:
        return pd.qcut(col.astype(float), BINS, duplicates="drop").astype(str)
    return col.astype(str)


def varied_factors(table: pd.DataFrame) -> list[str]:
    return [k for k in FACTORS if k in table and table[k].astype(str).nunique() > 1]


def summary_by_factor(table: pd.DataFrame) -> pd.DataFrame:
    """One row per level of every factor the campaign varies: runs, failures, pass rate,
    detection rate and time [s], false alarms."""
    rows = []
    for factor in varied_factors(table):
        for level, g in table.groupby(_levels(table, factor), sort=True):
            rows.append({"factor": factor, "level": level, **_group_stats(g)})
    return pd.DataFrame(rows)


def summary_by_fault_type(table: pd.DataFrame) -> pd.DataFrame:
    rows = [{"fault_type": k, **_group_stats(g)} for k, g in table.groupby("fault_type", sort=False)]
    return pd.DataFrame(rows)


def _csv(df: pd.DataFrame, path: Path) -> Path:
    return replace_atomically(path, lambda p: df.to_csv(p, index=False))


def write_results(out: Path, plots: bool = True) -> CampaignSummary:
    """Write results.parquet / .csv, the summaries (CSV) and the plots into `out`."""
    from .plots import detection_time_plot, pass_rate_plot
    out = Path(out)
    table = load_table(out)
    replace_atomically(out / "results.parquet", lambda p: table.to_parquet(p, index=False))
    files = {"results": out / "results.parquet", "results_csv": _csv(table, out / "results.csv")}
    by_factor, by_type = summary_by_factor(table), summary_by_fault_type(table)
    files["summary_by_factor"] = _csv(by_factor, out / "summary_by_factor.csv")
    files["summary_by_fault_type"] = _csv(by_type, out / "summary_by_fault_type.csv")
    figures: dict[str, Path] = {}
    if plots:
        figures["pass_rate"] = pass_rate_plot(table, out / "pass_rate.png")
        figures["detection_time"] = detection_time_plot(table, out / "detection_time.png")
    name = json.loads((out / SPEC).read_text()).get("name", out.name)
    return CampaignSummary(name, table, _group_stats(table), by_factor, by_type, figures, files)


def summarise_campaign(out: Path, plots: bool = True) -> CampaignSummary:
    """The summary of the campaign in `out` (finished or not): the tables and plots, rewritten
    from the runs finished so far."""
    return write_results(out, plots)
