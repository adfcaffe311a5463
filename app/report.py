"""The demo's report: one self-contained HTML file (figures embedded as data URIs, no scripts, no
external style sheet), readable in any browser without Python, with a CSV beside it for every table.

A :class:`Report` is filled in the order it is read (headings, paragraphs, tables, figures, the
claims table) and written once with :meth:`Report.write`; tables go to ``OUT/tables/<name>.csv``
as they are added, so a run that fails half-way still leaves the tables it produced.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import pandas as pd

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 72rem; margin: 2rem auto; padding: 0 1rem;
       color: #1b1b1b; line-height: 1.45; }
h1 { border-bottom: 2px solid #444; } h2 { border-bottom: 1px solid #bbb; margin-top: 2.2rem; }
table { border-collapse: collapse; margin: 0.6rem 0 1.2rem; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.2rem 0.5rem; text-align: right; }
th { background: #f0f0f0; } td:first-child, th:first-child { text-align: left; }
caption { caption-side: top; text-align: left; font-weight: 600; padding-bottom: 0.3rem; }
figure { margin: 1rem 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9rem; color: #444; }
.met { color: #0a6b22; font-weight: 600; } .notmet { color: #a31515; font-weight: 600; }
.csv { font-size: 0.8rem; } code { background: #f4f4f4; padding: 0 0.2rem; }
"""

_NAME = re.compile(r"^[a-z0-9][a-z0-9_\-]*$")


@dataclass(frozen=True)
class Claim:
    """A claim of the seed paper, what was measured here, and whether the target was met
    (``None``: a figure without a pass/fail target)."""

    claim: str
    target: str
    measured: str
    met: bool | None
    where: str = ""


@dataclass
class Report:
    """The report of one demo run into ``out`` (``out/report.html``, ``out/tables/*.csv``)."""

    out: Path
    title: str = "vsensor demo"
    _parts: list[str] = field(default_factory=list)
    _claims: list[Claim] = field(default_factory=list)
    tables: dict[str, Path] = field(default_factory=dict)

    def heading(self, text: str, level: int = 2) -> None:
        if level not in (2, 3, 4):
            raise ValueError(f"report heading {text!r}: level {level} is not 2, 3 or 4")
        self._parts.append(f"<h{level}>{html.escape(text)}</h{level}>")

    def paragraph(self, text: str) -> None:
        """Plain text; `code` spans in backticks are kept as code."""
        escaped = html.escape(text)
        self._parts.append("<p>" + re.sub(r"`([^`]+)`", r"<code>\1</code>", escaped) + "</p>")

    def table(self, name: str, df: pd.DataFrame, caption: str, digits: int = 3, index: bool = False) -> Path:
        """Add ``df`` under ``caption`` and write it as ``tables/<name>.csv`` (full precision)."""
        if not _NAME.match(name):
            raise ValueError(f"report table name {name!r}: use lower-case letters, digits, '_' and '-'")
        if name in self.tables:
            raise ValueError(f"report table name {name!r} is used twice")
        path = self.out / "tables" / f"{name}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        df.to_csv(path, index=index)
        self.tables[name] = path
        shown = df.copy()
        for col in shown.columns:
            if pd.api.types.is_float_dtype(shown[col]):
                shown[col] = shown[col].map(lambda x: "" if pd.isna(x) else f"{x:.{digits}g}"
                                            if abs(x) >= 10 ** digits else f"{x:.{digits}f}".rstrip("0").rstrip("."))
        body = _with_caption(shown.to_html(index=index, escape=True, border=0), caption)
        self._parts.append(body + f'<p class="csv">CSV: <code>tables/{name}.csv</code></p>')
        return path

    def figure(self, png: Path, caption: str) -> None:
        """Embed the PNG ``png`` (a missing file is an error: a report never links to nothing)."""
        data = Path(png).read_bytes()
        if not data.startswith(b"\x89PNG"):
            raise ValueError(f"report figure {png}: not a PNG file")
        uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
        self._parts.append(f'<figure><img src="{uri}" alt="{html.escape(caption)}">'
                           f"<figcaption>{html.escape(caption)}</figcaption></figure>")

    def claim(self, claim: Claim) -> None:
        self._claims.append(claim)

    def write(self, stages: pd.DataFrame | None = None) -> Path:
        """Write ``report.html`` (the claims first, then the sections) and ``tables/claims.csv``."""
        head = [f"<h1>{html.escape(self.title)}</h1>",
                f"<p>Written {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC into "
                f"<code>{html.escape(str(self.out))}</code>.</p>"]
        if self._claims:
            df = pd.DataFrame([c.__dict__ for c in self._claims])
            path = self.out / "tables" / "claims.csv"
            path.parent.mkdir(parents=True, exist_ok=True)
            df.to_csv(path, index=False)
            self.tables["claims"] = path
            rows = "".join(
                f"<tr><td>{html.escape(c.claim)}</td><td>{html.escape(c.target)}</td>"
                f"<td>{html.escape(c.measured)}</td><td class=\"{_verdict_class(c.met)}\">{_verdict(c.met)}</td>"
                f"<td>{html.escape(c.where)}</td></tr>" for c in self._claims)
            head += ["<h2>The seed's claims, as measured here</h2>",
                     "<table><caption>Each claim, its target, the figure measured in this run</caption>"
                     "<tr><th>claim</th><th>target</th><th>measured</th><th>verdict</th><th>section</th></tr>"
                     f"{rows}</table>", '<p class="csv">CSV: <code>tables/claims.csv</code></p>']
        tail: list[str] = []
        if stages is not None:
            stages.to_csv(self.out / "tables" / "stages.csv", index=False)
            tail = ["<h2>Stages of this run</h2>", _with_caption(
                stages.to_html(index=False, border=0, float_format=lambda x: f"{x:.1f}"), "Wall time per stage [s]")]
        page = ("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
                f"<title>{html.escape(self.title)}</title><style>{_STYLE}</style></head><body>"
                + "\n".join(head + self._parts + tail) + "</body></html>\n")
        path = self.out / "report.html"
        tmp = path.with_suffix(".html.tmp")
        tmp.write_text(page, encoding="utf-8")
        tmp.replace(path)
        return path


def _with_caption(table_html: str, caption: str) -> str:
    """pandas' ``<table ...>`` with ``caption`` as its first child."""
    return re.sub(r"(<table[^>]*>)", lambda m: m.group(1) + f"<caption>{html.escape(caption)}</caption>",
                  table_html, count=1)


def _verdict(met: bool | None) -> str:
    return "met" if met else ("not met" if met is False else "figure")


def _verdict_class(met: bool | None) -> str:
    return "met" if met else ("notmet" if met is False else "")
