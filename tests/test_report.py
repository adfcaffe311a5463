"""The demo's HTML report: self-contained (figures embedded, nothing fetched), a CSV per table,
claims first, bad names refused."""

from __future__ import annotations

import base64
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from vsensor.report import Claim, Report  # noqa: E402
from vsensor.stages import Stages  # noqa: E402


def _png(path):
    fig, ax = plt.subplots(figsize=(2, 1.5))
    ax.plot([0, 1], [0, 1])
    fig.savefig(path, dpi=50)
    plt.close(fig)
    return path


def test_report_is_self_contained_with_csv_tables(tmp_path):
    r = Report(tmp_path, "a <test> report")
    r.heading("Section & one")
    r.paragraph("Some `code` & text")
    df = pd.DataFrame({"estimator": ["DVS <lpv>", "KF"], "rms": [0.123456, 12345.6], "n": [1, 2]})
    csv = r.table("scores", df, "Scores of <all>")
    png = _png(tmp_path / "f.png")
    r.figure(png, "a figure")
    r.claim(Claim("claim one", "<= 1", "0.5", True, "Section"))
    r.claim(Claim("claim two", "<= 1", "2", False))
    stages = Stages(("a",), log=lambda s: None)
    with stages("a"):
        pass
    page = r.write(stages.table()).read_text()
    assert pd.read_csv(csv).equals(df)                           # the CSV keeps full precision
    assert (tmp_path / "tables" / "claims.csv").is_file() and (tmp_path / "tables" / "stages.csv").is_file()
    assert "a &lt;test&gt; report" in page and "DVS &lt;lpv&gt;" in page and "<code>code</code>" in page
    assert "<caption>Scores of &lt;all&gt;</caption>" in page
    embedded = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(embedded) == 1 and base64.b64decode(embedded[0]) == png.read_bytes()
    assert not re.search(r"<script|<link|src=\"(?!data:)|href=", page)   # nothing to fetch, nothing to run
    assert page.index("claims, as measured here") < page.index("Section &amp; one")
    assert page.count('class="met"') == 1 and page.count('class="notmet"') == 1


def test_report_refuses_bad_input(tmp_path):
    r = Report(tmp_path)
    with pytest.raises(ValueError, match="table name 'Bad Name'"):
        r.table("Bad Name", pd.DataFrame({"a": [1]}), "x")
    r.table("ok", pd.DataFrame({"a": [1]}), "x")
    with pytest.raises(ValueError, match="'ok' is used twice"):
        r.table("ok", pd.DataFrame({"a": [1]}), "x")
    (tmp_path / "not.png").write_text("text")
    with pytest.raises(ValueError, match="not a PNG"):
        r.figure(tmp_path / "not.png", "x")
    with pytest.raises(FileNotFoundError):
        r.figure(tmp_path / "missing.png", "x")
    with pytest.raises(ValueError, match="level 5"):
        r.heading("x", 5)


def test_stage_failure_is_recorded_and_raised():
    seen: list[str] = []
    stages = Stages(("one", "two"), log=seen.append)
    with stages("one"):
        pass
    with pytest.raises(RuntimeError, match="boom"):
        with stages("two"):
            raise RuntimeError("boom")
    t = stages.table()
    assert list(t["stage"]) == ["one", "two"] and t["status"].iloc[1].startswith("failed: RuntimeError: boom")
    assert seen[0] == "[1/2] one" and seen[2] == "[2/2] two"
    with pytest.raises(ValueError, match="stage 'three'"):
        with stages("three"):
            pass
