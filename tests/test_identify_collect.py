"""The identification campaign on the real plant FMU: a small design collected through the
harness, its files, the reuse on a rerun, and the off-line modal reference against the truth."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from vsensor.identify.collect import collect
from vsensor.identify.dataset import load_dataset
from vsensor.identify.design import Dampers, ExperimentSpec, Variant, default_design
from vsensor.identify.scores import fit_percent, highpass

KMH = 1 / 3.6


def _design() -> list[ExperimentSpec]:
    return [
        ExperimentSpec("rs", "random_steer", (("ay_rms", 1.5), ("duration", 4.0), ("friction", 0.8),
                                              ("seed", 3), ("speed", 25.0)), "train", ("yaw-rate",),
                       variant=Variant(radius_factor=(1.004, 1.0, 0.997, 1.0), payload=120.0)),
        ExperimentSpec("road", "ride", (("duration", 5.0), ("road_class", "C"), ("seed", 5), ("speed", 20.0)),
                       "test", ("modal",), dampers=Dampers("random", 0.9, 0.4, 4)),
    ]


@pytest.fixture(scope="module")
def collected(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("data")
    return out, collect(out, fmu_dir, _design(), progress=False)


def test_files_and_metadata(collected):
    out, result = collected
    assert result.ran == ("rs", "road") and not result.failed
    meta = json.loads((out / "rs.json").read_text())
    assert meta["split"] == "train" and meta["sample_time"] == 0.005
    assert meta["units"]["wheel_speed_fl"] == "rad/s" and meta["units"]["damper_current_fl"] == "A"
    # the variant's parameters are recorded: radius factors and payload on the plant's defaults
    assert meta["parameters"]["mass"] > 1300 and "rolling_radius_fl" in meta["parameters"]
    assert json.loads((out / "index.json").read_text())["experiments"] == ["road", "rs"]


def test_rerun_reuses_and_a_changed_spec_reruns(collected, fmu_dir):
    out, _ = collected
    again = collect(out, fmu_dir, _design(), progress=False)
    assert again.reused == ("rs", "road") and again.ran == ()
    changed = _design()
    changed[0] = ExperimentSpec(**{**changed[0].__dict__, "args": (("ay_rms", 1.0), *changed[0].args[1:])})
    assert collect(out, fmu_dir, changed, progress=False).ran == ("rs",)


def test_random_currents_vary_and_modal_reference_matches_truth(collected):
    out, _ = collected
    e = load_dataset(out)["road"]
    i = e.column("damper_current_fl")
    assert np.std(i) > 0.2 and np.ptp(i) > 0.8        # white noise of 0.4 A around 0.9 A
    k = int(1.0 / e.sample_time)
    for ref, true in (("heave_velocity_reference", "heave_velocity"), ("roll_rate_reference", "roll_rate"),
                      ("pitch_rate_reference", "pitch_rate")):
        fit = fit_percent(highpass(e.column(ref), 0.005)[k:], highpass(e.column(true), 0.005)[k:])
        print(f"off-line reference {ref}: fit {fit:.1f} % against the truth")
        assert fit > 85.0


def test_default_design_size():
    full, quick = default_design(), default_design(quick=True)
    assert len(quick) < len(full) / 2
    assert {s.split for s in quick} == {"train", "validation", "test"}


def test_cli_collect_refuses_a_file(tmp_path):
    f = tmp_path / "x"
    f.write_text("")
    r = subprocess.run([sys.executable, "-m", "vsensor", "collect", "--out", str(f), "--quick"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "is a file, not a folder" in r.stderr
