"""`vsensor identify` and `vsensor evaluate` on a small dataset collected from the real plant."""

from __future__ import annotations

import json
import shutil

import pandas as pd
import pytest

from vsensor.cli import main
from vsensor.identify.collect import collect
from vsensor.identify.design import ExperimentSpec, Variant
from vsensor.identify.spec import ObserverSpec

KMH = 1 / 3.6


def _rs(name: str, split: str, seed: int, speed: float, tags: tuple[str, ...] = ()) -> ExperimentSpec:
    return ExperimentSpec(name, "random_steer", (("ay_rms", 1.5), ("duration", 6.0), ("friction", 1.0),
                                                 ("seed", seed), ("speed", speed)), split, ("yaw-rate",), tags,
                          Variant(radius_factor=(1.0, 1.0, 1.0 + 0.001 * seed, 1.0)))


@pytest.fixture(scope="module")
def data(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli_data")
    design = [_rs("a", "train", 1, 20.0), _rs("b", "train", 2, 30.0), _rs("c", "validation", 3, 25.0),
              ExperimentSpec("t", "step_steer", (("angle", 0.4), ("speed", 22.0)), "test", ("yaw-rate",),
                             ("impulsive", "step"))]
    collect(out, fmu_dir, design, progress=False)
    return out


def test_identify_then_evaluate(data, tmp_path, capsys):
    spec = tmp_path / "yaw.json"
    assert main(["identify", "yaw-rate", "--data", str(data), "--out", str(spec)]) == 0
    printed = capsys.readouterr().out
    loaded = ObserverSpec.from_json(spec.read_text())
    assert loaded.sensor == "yaw-rate" and "selected" in printed
    assert [p.name for p in loaded.inputs][-1] == "ay"
    out = tmp_path / "eval"
    assert main(["evaluate", str(spec), "--data", str(data), "--out", str(out)]) == 0
    table = pd.read_csv(out / "scores.csv")
    assert set(table["experiment"]) == {"t"} and set(table["reference"]) == {"truth", "sensor"}
    comp = pd.read_csv(out / "comparison_truth.csv")
    print(comp.to_string())
    assert comp["rms"].iloc[0] < 3.0                  # deg/s: an estimate, not noise
    assert (out / "t.png").stat().st_size > 10_000
    assert "| estimator |" in (out / "comparison_truth.md").read_text()
    # the best spec of each other structure type beside it, scored with --structures after the selected one
    others = sorted((tmp_path / "yaw.structures").glob("*.json"))
    types = {r["structure"] for r in loaded.selection["candidates"] if r["score"] is not None}
    assert {p.stem for p in others} == types - {loaded.structure["type"]} and len(others) >= 3
    assert main(["evaluate", str(spec), "--data", str(data), "--out", str(tmp_path / "all"), "--structures",
                 "--no-plots"]) == 0
    comp = pd.read_csv(tmp_path / "all" / "comparison_truth.csv")
    print(comp.to_string())
    assert comp["estimator"].iloc[0].startswith(f"DVS {loaded.selection['selected']}")
    assert len(comp) == 1 + len(others) and comp["estimator"].is_unique
    # two specs with alternatives of the same names: every row kept, each named with its folder
    twin = tmp_path / "twin.json"
    shutil.copy(spec, twin)
    shutil.copytree(tmp_path / "yaw.structures", tmp_path / "twin.structures")
    assert main(["evaluate", str(spec), str(twin), "--data", str(data), "--out", str(tmp_path / "both"),
                 "--structures", "--no-plots"]) == 0
    both = pd.read_csv(tmp_path / "both" / "comparison_truth.csv")["estimator"]
    print(both.to_string())
    assert len(both) == 2 * (1 + len(others)) and both.is_unique
    assert any("[twin.structures/" in label for label in both)
    # a spec changed since its alternatives were written no longer has them
    twin.write_text(json.dumps(json.loads(twin.read_text()), indent=2))
    capsys.readouterr()
    assert main(["evaluate", str(twin), "--data", str(data), "--out", str(tmp_path / "stale"), "--structures"]) == 2
    assert "no spec of another structure identified with" in capsys.readouterr().err


def test_identify_refuses_bad_requests(data, tmp_path, capsys):
    assert main(["identify", "modal", "--no-ay", "--data", str(data), "--out", str(tmp_path / "m.json")]) == 2
    assert "--no-ay applies to the yaw-rate sensor only" in capsys.readouterr().err
    assert main(["identify", "yaw-rate", "--data", str(tmp_path / "none"), "--out", str(tmp_path / "m.json")]) == 2
    assert "does not exist" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "vsensor-observer", "version": 1}))
    assert main(["evaluate", str(bad), "--data", str(data), "--out", str(tmp_path / "e")]) == 2
    err = capsys.readouterr().err
    assert f"spec {bad}: format" in err
    assert main(["evaluate", str(tmp_path / "missing.json"), "--data", str(data), "--out", str(tmp_path / "e")]) == 2
    assert "missing.json: cannot read it" in capsys.readouterr().err
    alone = tmp_path / "alone.json"
    (tmp_path / "alone.structures").mkdir()
    (tmp_path / "alone.structures" / "nsm.json").write_text("{}")      # an older identification's
    assert main(["identify", "yaw-rate", "--data", str(data), "--out", str(alone), "--no-structures"]) == 0
    assert not (tmp_path / "alone.structures").exists()
    capsys.readouterr()
    assert main(["evaluate", str(alone), "--data", str(data), "--out", str(tmp_path / "e"), "--structures"]) == 2
    assert "--structures: no spec of another structure identified with" in capsys.readouterr().err
