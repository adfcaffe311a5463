"""The `vsensor` command line on the real FMUs: runs write what they say, and
bad options or files get a clear error that names them."""

from __future__ import annotations

import html
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from vsensor.cli import main
from vsensor.cosim.build import BUILD_NAMES, FMU_NAMES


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
    error = (out / "error.txt").read_text()
    assert "mass" in error and "stopped before writing any results" in error
    assert not (out / "results.parquet").exists()


def test_run_prints_the_verdict_first_then_the_headline(fmu_dir, fmu_path, tmp_path, capsys):
    fmu_path("VehiclePlant")
    assert main(["run", "sine-with-dwell", "--A", "22.7", "--esp", "off", "--fmus", str(fmu_dir),
                 "--out", str(tmp_path), "--no-plots"]) == 0
    lines = capsys.readouterr().out.splitlines()
    metrics = json.loads((tmp_path / "metrics.json").read_text())["result"]
    assert metrics["passed"] is False and metrics["spin"] is True       # no ESP at 6.5 A: it spins
    assert lines[0].startswith("sine-with-dwell: FAILED (") and "spin" in lines[0]
    figures = dict(line.split(None, 1) for line in lines[1:6])
    assert figures["ratio_1750"].split()[0] == f"{metrics['ratio_1750']:.4g}"
    assert figures["lateral_displacement"] == f"{metrics['lateral_displacement']:.4g} m"
    assert figures["spin"] == "True"


def test_run_reuses_fmus_whose_sources_are_unchanged(fmu_path, tmp_path, capsys):
    """The first run builds into OUT/fmus; the second reuses them; an FMU that changed on disk,
    or whose recorded sources differ, is built again."""
    fmu_path("VehiclePlant")
    out = tmp_path / "run"
    argv = ["run", "straight", "--duration", "0.5", "--out", str(out), "--no-plots"]
    assert main(argv) == 0
    assert capsys.readouterr().out.startswith("built VehiclePlant, Driver, EspController, SkyhookController")
    stamps = {f.name: f.stat().st_mtime_ns for f in (out / "fmus").glob("*.fmu")}
    assert main(argv) == 0
    assert capsys.readouterr().out.startswith("reused VehiclePlant, Driver, EspController, SkyhookController")
    assert stamps == {f.name: f.stat().st_mtime_ns for f in (out / "fmus").glob("*.fmu")}
    (out / "fmus" / "Driver.fmu").write_bytes(b"damaged")                     # the FMU changed
    record = out / "fmus" / "EspController.fmu.build.json"                    # its sources changed
    record.write_text(record.read_text().replace('"inputs": "', '"inputs": "0'))
    assert main(argv) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first == f"built Driver, EspController into {out / 'fmus'}"


def test_a_refused_run_writes_error_txt_and_no_stale_outputs(fmu_dir, fmu_path, tmp_path, capsys):
    """A good run, then a refused one in the same folder: error.txt says why, and the earlier
    run's tables are gone instead of standing beside it; a good run again removes error.txt."""
    fmu_path("VehiclePlant")
    argv = ["run", "straight", "--duration", "0.5", "--fmus", str(fmu_dir), "--out", str(tmp_path), "--no-plots"]
    assert main(argv) == 0 and (tmp_path / "results.parquet").is_file()
    assert main([*argv, "--set", "plant.masss=1"]) == 2
    assert "masss" in capsys.readouterr().err
    assert "masss" in (tmp_path / "error.txt").read_text()
    assert not (tmp_path / "results.parquet").exists() and not (tmp_path / "metrics.json").exists()
    assert main(argv) == 0 and not (tmp_path / "error.txt").exists()


def test_export_ssp(fmu_dir, fmu_path, tmp_path):
    fmu_path("VehiclePlant")
    target = tmp_path / "lane.ssp"
    assert main(["export-ssp", "lane-change", "--fmus", str(fmu_dir), "--out", str(target)]) == 0
    from vsensor.cosim.ssp import load_ssp
    system = load_ssp(target, tmp_path / "x")
    assert {c.name for c in system.components} == {"plant", "driver", "esp", "skyhook"}


@pytest.mark.parametrize("argv,needle", [
    (["run", "nonsense", "--out", "X"], "scenario 'nonsense'"),
    (["run", "straight", "--out", "X", "--speed", "-3"], "--speed must be in (0, 250] km/h (got -3)"),
    (["run", "straight", "--out", "X", "--duration", "-5"], "--duration must be > 0 s (got -5)"),
    (["run", "straight", "--out", "X", "--duration", "nan"], "--duration must be > 0 s (got nan)"),
    (["run", "straight", "--out", "X", "--step", "0"], "--step must be > 0 s (got 0)"),
    (["run", "straight", "--out", "X", "--friction", "2"], "--friction must be in (0, 1.5] (got 2)"),
    (["run", "straight", "--out", "X", "--A", "0"], "--A must be in (0, 300) deg (got 0)"),
    (["run", "straight", "--out", "X", "--seed", "-1"], "--seed must be >= 0 (got -1)"),
    (["run", "straight", "--out", "AFILE"], "--out AFILE is a file, not a folder"),
    (["demo", "--out", "AFILE"], "--out AFILE is a file, not a folder"),
    (["esp-compare", "--out", "X", "--friction", "0"], "--friction must be in (0, 1.5] (got 0)"),
    (["limp-home", "--out", "X", "--workers", "0"], "--workers must be >= 1 (got 0)"),
    (["limp-home", "--out", "X", "--workers", "2", "--scheduler", "tcp://h:1"], "exclude each other"),
    (["build", "--out", "AFILE"], "--out AFILE is a file, not a folder"),
    (["export-ssp", "straight", "--out", "."], "--out . is a folder, not a .ssp file"),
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
    (tmp_path / "AFILE").write_text("not a folder")
    argv = [str(fmu_dir) if a == "FMUS" else a for a in argv]
    assert main(argv) == 2
    assert needle in capsys.readouterr().err
    assert not (tmp_path / "X").exists()          # refused before anything was written


def test_version(capsys):
    from vsensor import __version__
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"vsensor {__version__}"
    from importlib.metadata import version
    assert version("vsensor") == __version__       # one version: the package's


def test_every_option_has_help_naming_its_choices():
    import argparse
    from vsensor.cli import build_parser
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in [("vsensor", parser), *sub.choices.items()]:
        for action in p._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            text = action.help and p._get_formatter()._expand_help(action)
            assert text, f"{name} {action.option_strings or action.dest} has no help"
            for choice in action.choices or ():
                assert str(choice) in text, f"{name} {action.option_strings}: {choice} missing in {text!r}"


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
    error = (out / "error.txt").read_text()
    assert "rolling over" in error
    assert f"the {len(df)} rows computed, up to t = {df['time'].iloc[-1]:.3f} s: not a complete run" in error


@pytest.mark.parametrize("argv,needle", [
    (["--yaw-source", "auto"], "needs a virtual yaw-rate sensor"),
    (["--yaw-source", "virtual"], "needs a virtual yaw-rate sensor"),
    (["--skyhook", "external"], "needs modal velocities"),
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


@pytest.mark.parametrize("kind", ["nan", "invalid"])
def test_a_lost_yaw_rate_signal_is_detected_instead_of_stopping_the_run(kind, fmu_dir, fmu_path, tmp_path):
    """The FaultInjector carries the last valid value flagged invalid; the ESP goes to limp-home at
    the sample that sees the qualifier (the ESP steps after the FaultInjector)."""
    fmu_path("VehiclePlant")
    assert main(["run", "step-steer", "--A", "22.7", "--yaw-source", "auto", "--virtual-sensors", "truth",
                 "--fault", f"esp.yaw_rate_sensor:{kind}:1.2", "--fmus", str(fmu_dir),
                 "--out", str(tmp_path), "--no-plots"]) == 0
    df = pd.read_parquet(tmp_path / "results.parquet")
    assert df["time"].iloc[-1] > 5.0 and np.isfinite(df["esp.yaw_rate_used"]).all()
    invalid = ~df["fault_esp_yaw_rate_sensor.signal_valid"]
    assert df["time"][invalid].min() == pytest.approx(1.2, abs=0.0051)     # the first step from 1.2 s
    assert df["esp.limp_home"][invalid].all() and not df["esp.limp_home"][~invalid].any()


def test_vsensor_demo(tmp_path):
    """The README's main job through the installed command: every FMU, A, the sine with dwell
    with the ESP off (spins: fails) and on (passes), the ride passive and skyhook; the summary
    agrees with each run's own metrics; the identification chain on the short campaign leaves its
    dataset, three specs and their scores; a second demo reuses the FMUs and the specs."""
    exe = Path(sys.executable).parent / "vsensor"
    out = tmp_path / "out"
    proc = subprocess.run([str(exe), "demo", "--out", str(out), "--quick"], capture_output=True, text=True,
                          cwd=tmp_path, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(p.name for p in (out / "fmus").glob("*.fmu")) == sorted(f"{n}.fmu" for n in BUILD_NAMES)
    assert (out / "fmus" / "no_ay" / "YawRateObserver.fmu").is_file()
    page = (out / "report.html").read_text()
    claims = pd.read_csv(out / "tables" / "claims.csv")
    assert len(claims) >= 10 and set(claims["met"].dropna().astype(str)) <= {"True", "False"}
    for claim in claims["claim"]:
        assert html.escape(claim) in page
    stages = pd.read_csv(out / "tables" / "stages.csv")
    assert list(stages["status"]) == ["done"] * len(stages) and len(stages) >= 8
    assert "<script" not in page and page.count("data:image/png;base64,") >= 5
    summary = json.loads((out / "summary.json").read_text())
    print(f"demo: A = {summary['A_deg']:.2f} deg, ride a_w passive {summary['ride_passive']['a_w_mean']:.3f}, "
          f"skyhook {summary['ride_accelerometers']['a_w_mean']:.3f} m/s2")
    assert 10.0 < summary["A_deg"] < 40.0
    for esp, passed in (("off", False), ("on", True)):
        run = json.loads((out / f"sine_with_dwell_esp_{esp}" / "metrics.json").read_text())["result"]
        assert run == summary[f"sine_with_dwell_esp_{esp}"]
        assert run["passed"] is passed and run["spin"] is not passed
        assert run["amplitude"] == pytest.approx(6.5 * summary["A_deg"] * math.pi / 180, rel=1e-9)
        assert f"| {esp} | {run['ratio_1000']:.3f} | {run['ratio_1750']:.3f} |" in (out / "summary.md").read_text()
    passive, skyhook = summary["ride_passive"], summary["ride_accelerometers"]
    for mode, got in (("passive", passive), ("accelerometers", skyhook)):
        run = json.loads((out / f"ride_C_80_{mode}" / "metrics.json").read_text())["result"]
        assert got["a_w_mean"] == pytest.approx(sum(run["a_w"].values()) / len(run["a_w"]), rel=1e-12)
    assert skyhook["a_w_mean"] < 0.9 * passive["a_w_mean"]         # the skyhook must earn its place
    ident = summary["identification"]
    assert set(ident) == {"yaw-rate", "yaw-rate-no-ay", "modal"}
    for name, rows in ident.items():
        assert (out / "specs" / f"{name}.json").is_file()
        assert (out / "identify" / name / "comparison_truth.csv").is_file()
        assert rows and all(r["rms"] >= 0 for r in rows)
    yaw = ident["yaw-rate"][0]
    print(f"demo: identified yaw rate on the test experiments: RMS {yaw['rms']:.2f} deg/s, "
          f"peak error {yaw['peak_error']:.1f} %")
    assert yaw["rms"] < 2.0                                         # deg/s: an estimate, not noise
    assert "## Virtual sensors identified from the data" in (out / "summary.md").read_text()
    again = subprocess.run([str(exe), "demo", "--out", str(out), "--quick"], capture_output=True, text=True,
                           cwd=tmp_path, timeout=1800)
    assert again.returncode == 0, again.stderr[-3000:]
    lines = again.stdout.splitlines()
    assert sum(line.startswith("reused ") for line in lines) == len(FMU_NAMES)   # the observers: its own specs
    assert sum(": reused " in line and line.startswith("identify ") for line in lines) == 3
