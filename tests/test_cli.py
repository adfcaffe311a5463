"""The `vsensor` command line on the real FMUs: runs write what they say, and
bad options or files get a clear error that names them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from vsensor.cli import main


def test_build_writes_every_fmu(tmp_path, capsys):
    assert main(["build", "--out", str(tmp_path), "--fmu", "FaultInjector"]) == 0
    assert (tmp_path / "FaultInjector.fmu").is_file()
    assert "FaultInjector" in capsys.readouterr().out


def test_the_installed_command_runs(tmp_path):
    exe = Path(sys.executable).parent / "vsensor"
    for cmd in ([str(exe), "--help"], [sys.executable, "-m", "vsensor", "--help"]):
        out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=tmp_path)
        assert "export-ssp" in out.stdout


def test_run_writes_results_metrics_and_plot(fmu_dir, fmu_path, tmp_path):
    fmu_path("VehiclePlant")
    out = tmp_path / "run"
    assert main(["run", "straight", "--duration", "2", "--fmus", str(fmu_dir), "--out", str(out),
                 "--format", "csv"]) == 0
    df = pd.read_csv(out / "results.csv")
    units = json.loads((out / "units.json").read_text())
    assert len(df) == 401 and units["plant.yaw_rate"] == "rad/s" and units["time"] == "s"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["result"]["final_vx"] == pytest.approx(80 / 3.6, rel=0.02)
    assert (out / "straight.png").stat().st_size > 10_000


def test_a_failed_run_keeps_its_rows(fmu_dir, fmu_path, tmp_path, capsys):
    """A parameter the plant refuses at initialisation: the error names the instance and the parameter."""
    fmu_path("VehiclePlant")
    out = tmp_path / "bad"
    assert main(["run", "straight", "--duration", "1", "--fmus", str(fmu_dir), "--out", str(out),
                 "--set", "plant.mass=-5"]) == 1
    err = capsys.readouterr().err
    assert "plant" in err and "mass" in err
    assert (out / "error.txt").is_file()


def test_export_ssp(fmu_dir, fmu_path, tmp_path):
    fmu_path("VehiclePlant")
    target = tmp_path / "lane.ssp"
    assert main(["export-ssp", "lane-change", "--fmus", str(fmu_dir), "--out", str(target)]) == 0
    from vsensor.cosim.ssp import load_ssp
    system = load_ssp(target, tmp_path / "x")
    assert {c.name for c in system.components} == {"plant", "driver", "esp", "skyhook"}


@pytest.mark.parametrize("argv,needle", [
    (["run", "nonsense", "--out", "X"], "scenario 'nonsense'"),
    (["run", "straight", "--out", "X", "--speed", "-3"], "speed = -3"),
    (["run", "straight", "--out", "X", "--fault", "esp.yaw_rate_sensor:melted"], "type 'melted'"),
    (["run", "straight", "--out", "X", "--fault", "esp.yaw_rate_sensor:offset:abc"], "must be numbers"),
    (["run", "straight", "--out", "X", "--set", "plant.mass"], "--set 'plant.mass'"),
    (["run", "straight", "--out", "X", "--set", "engine.power=3"], "--set 'engine.power=3'"),
    (["run", "straight", "--out", "X", "--fmus", "/nonexistent/fmus"], "--fmus /nonexistent/fmus"),
    (["run", "straight", "--out", "X", "--road-class", "Q"], "road class 'Q'"),
    (["export-ssp", "straight", "--out", "x.zip"], "must end in .ssp"),
    (["export-ssp", "sine-with-dwell", "--out", "x.ssp", "--fmus", "FMUS"], "needs --A"),
    (["build", "--out", "X", "--fmu", "Nope"], "--fmu 'Nope'"),
])
def test_bad_options_are_named(argv, needle, tmp_path, capsys, monkeypatch, fmu_dir):
    monkeypatch.chdir(tmp_path)
    argv = [str(fmu_dir) if a == "FMUS" else a for a in argv]
    assert main(argv) == 2
    assert needle in capsys.readouterr().err


def test_unknown_variable_in_set_is_named(fmu_dir, fmu_path, tmp_path, capsys):
    fmu_path("VehiclePlant")
    assert main(["run", "straight", "--out", str(tmp_path), "--fmus", str(fmu_dir),
                 "--set", "plant.masss=1"]) == 2
    assert "masss" in capsys.readouterr().err


def test_fault_on_a_connection_that_does_not_exist(fmu_dir, fmu_path, tmp_path, capsys):
    fmu_path("VehiclePlant")
    assert main(["run", "straight", "--out", str(tmp_path), "--fmus", str(fmu_dir),
                 "--fault", "esp.nothing:offset:1:0:1"]) == 2
    assert "esp.nothing" in capsys.readouterr().err


def test_a_run_failing_midway_keeps_the_rows_it_computed(fmu_dir, fmu_path, tmp_path, capsys):
    """A high-CoG car on high friction rolls over in the sine with dwell without ESP: the plant
    stops with an error, and the Parquet results hold every row up to that step."""
    fmu_path("VehiclePlant")
    out = tmp_path / "rollover"
    assert main(["run", "sine-with-dwell", "--A", "22.7", "--esp", "off", "--friction", "1.5",
                 "--set", "plant.cog_height=0.9", "--fmus", str(fmu_dir), "--out", str(out), "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert "plant" in err and "fmi2DoStep" in err and "rolling over" in err
    df = pd.read_parquet(out / "results.parquet")
    assert 1.0 < df["time"].iloc[-1] < 3.0 and (df["time"].diff().dropna() > 0).all()
    assert "rolling over" in (out / "error.txt").read_text()


@pytest.mark.parametrize("argv,needle", [
    (["--yaw-source", "auto"], "needs a virtual yaw-rate sensor"),
    (["--yaw-source", "virtual"], "needs a virtual yaw-rate sensor"),
    (["--skyhook", "external"], "needs modal velocities"),
    (["--fault", "esp.yaw_rate_sensor:nan:1"], "NaN fault cannot reach"),
])
def test_modes_without_what_they_need_are_refused(argv, needle, fmu_dir, fmu_path, tmp_path, capsys):
    fmu_path("VehiclePlant")
    assert main(["run", "straight", "--out", str(tmp_path), "--fmus", str(fmu_dir), *argv]) == 2
    assert needle in capsys.readouterr().err


def test_limp_home_with_an_ideal_virtual_sensor(fmu_dir, fmu_path, tmp_path):
    fmu_path("VehiclePlant")
    assert main(["run", "step-steer", "--A", "22.7", "--yaw-source", "auto", "--virtual-sensors", "truth",
                 "--fault", "esp.yaw_rate_sensor:stuck-value:1.2:0:0", "--fmus", str(fmu_dir),
                 "--out", str(tmp_path), "--no-plots"]) == 0
    df = pd.read_parquet(tmp_path / "results.parquet")
    latched = df["time"][df["esp.limp_home"]]
    assert 1.2 < latched.min() < 1.7
    late = df["time"] > latched.min() + 0.05
    assert (df["esp.yaw_rate_used"][late] - df["plant.yaw_rate"][late]).abs().max() < 1e-12
