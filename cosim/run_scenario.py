"""One named scenario in the closed vehicle loop: build the System, simulate
it, evaluate the metrics and write results (Parquet or CSV, with units),
metrics (JSON) and plots (PNG) to a folder.  A run that fails keeps what it
produced: the rows computed so far and the error go to the folder too, and
error.txt says which files are there and that they are incomplete.  A run
replaces the outputs of an earlier run in the same folder."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import pandas as pd

from .master import FMUError, simulate
from .metrics import fmvss126
from .metrics.iso3888 import iso3888_2_course
from .metrics.views import json_safe, plant_log
from .plots import PlotContext, handling_plot, ride_plot, run_conditions, sine_with_dwell_marks
from .scenarios.catalog import DEG, RunOptions, entry
from .scenarios.manoeuvres import slowly_increasing_steer
from .scenarios.spec import Scenario
from .system import System
from .vehicle import VehicleSetup, vehicle_system

Format = Literal["parquet", "csv"]
RIDE_SCENARIOS = ("ride", "bump")


@dataclass(frozen=True)
class RunResult:
    scenario: Scenario
    results: pd.DataFrame
    metrics: dict[str, Any]
    files: dict[str, Path]


def _replace_atomically(target: Path, write: Any) -> Path:
    """write(tmp) then rename onto target: an interrupted write leaves no half-written file."""
    partial = target.with_name(f".{target.name}.part")
    try:
        write(partial)
        partial.replace(target)
    finally:
        partial.unlink(missing_ok=True)
    return target


def write_results(df: pd.DataFrame, out: Path, fmt: Format) -> dict[str, Path]:
    """The results table and its units (units.json beside it; Parquet also keeps them in attrs)."""
    if fmt == "parquet":
        results = _replace_atomically(out / "results.parquet", lambda p: df.to_parquet(p, index=False))
    elif fmt == "csv":
        results = _replace_atomically(out / "results.csv", lambda p: df.to_csv(p, index=False))
    else:
        raise ValueError(f"format {fmt!r} is not parquet or csv")
    units = json.dumps(df.attrs.get("units", {}), indent=1)
    return {"results": results, "units": _replace_atomically(out / "units.json", lambda p: p.write_text(units))}


class RunError(RuntimeError):
    """A run failed after it started; the message says in which stage, and the
    output folder keeps what was produced (error.txt says what happened)."""


class RunRefused(ValueError):
    """A run was refused before its first step (an unusable FMU, parameter or
    connection); error.txt in the output folder says why."""


#: What a run writes into its folder besides the plot (removed when a new run starts there).
RUN_OUTPUTS = ("error.txt", "results.parquet", "results.csv", "units.json", "metrics.json")


def characteristic_amplitude(setup: VehicleSetup, options: RunOptions, fmu_dir: Path, work: Path) -> float:
    """A [rad] from slowly increasing steer runs to each side on this setup (FMVSS 126)."""
    logs = []
    for direction in (1, -1):
        sc = slowly_increasing_steer(options.speed(80.0), direction=direction, friction=options.friction)
        try:
            df = simulate(vehicle_system(sc, fmu_dir, work / f"sis_{direction:+d}", setup), progress=None)
        except FMUError as exc:
            raise RunError(f"finding A: the slowly increasing steer to the "
                           f"{'left' if direction > 0 else 'right'} failed: {exc}") from exc
        logs.append(plant_log(df))
    return fmvss126.characteristic_amplitude(logs).A


def _contents(out: Path, files: dict[str, Path], rows: pd.DataFrame | None) -> str:
    """What a failed run leaves in its folder, in words."""
    held = []
    if "results" in files:
        if rows is not None:
            held.append(f"{files['results'].name}: the {len(rows)} rows computed, up to "
                        f"t = {rows['time'].iloc[-1]:.3f} s: not a complete run")
        else:
            held.append(f"{files['results'].name}: the results of the complete simulation")
        held.append(f"{files['units'].name}: the units of those columns")
    if "metrics" in files:
        held.append(f"{files['metrics'].name}: the metrics of the complete run")
    tables = out / "tables"
    if tables.is_dir() and any(tables.iterdir()):
        held.append("tables/: the Driver's input tables for this scenario")
    head = ("The run did not complete." if "results" in files
            else "The run stopped before writing any results.")
    return head + "".join(f"\n- {h}" for h in held)


def _write_error(out: Path, files: dict[str, Path], message: str, rows: pd.DataFrame | None) -> None:
    files["error"] = out / "error.txt"
    files["error"].write_text(f"{message}\n\n{_contents(out, files, rows)}\n")


def _fail(out: Path, files: dict[str, Path], message: str, rows: pd.DataFrame | None = None) -> RunError:
    _write_error(out, files, message, rows)
    return RunError(f"{message} (what the run produced is in {out}; error.txt lists it)")


def _refuse(out: Path, files: dict[str, Path], message: str) -> RunRefused:
    _write_error(out, files, message, None)
    return RunRefused(f"{message} (the run was refused before its first step; see {files['error']})")


def prepare_folder(out: Path, name: str) -> None:
    """Create the run folder, refusing a file in its place, and remove an earlier run's outputs."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out} is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    for f in (*RUN_OUTPUTS, f"{name}.png"):
        (out / f).unlink(missing_ok=True)


def run_scenario(name: str, options: RunOptions, setup: VehicleSetup, fmu_dir: Path, out: Path,
                 fmt: Format = "parquet", plots: bool = True) -> RunResult:
    """Run the catalogue scenario `name` and write everything into `out`.

    Raises RunError when a stage fails after the run started (finding A, the
    simulation, the evaluation or the plot), after writing error.txt and the
    rows computed so far; RunRefused (a ValueError) when the scenario, the
    system or an FMU is refused before the first step, after writing error.txt."""
    spec = entry(name)
    prepare_folder(out, name)
    work = out / "tables"
    files: dict[str, Path] = {}

    def A() -> float:
        if options.A_deg is not None:
            return options.A_deg * DEG
        return characteristic_amplitude(setup, options, fmu_dir, work)

    try:
        scenario = spec.build(options, A)
    except RunError as exc:
        raise _fail(out, files, str(exc)) from exc
    except ValueError as exc:
        raise _refuse(out, files, f"the {name} scenario cannot be built: {exc}") from exc
    try:
        df = simulate(vehicle_system(scenario, fmu_dir, work, setup), progress=None)
    except FMUError as exc:
        rows = exc.results if exc.results is not None and len(exc.results) else None
        if rows is not None:
            files.update(write_results(rows, out, fmt))
        raise _fail(out, files, f"the simulation failed: {exc}", rows) from exc
    except ValueError as exc:      # the system or one of its FMUs refused before the first step
        raise _refuse(out, files, str(exc)) from exc
    files.update(write_results(df, out, fmt))
    metrics: dict[str, Any] = {
        "scenario": scenario.name, "description": scenario.description, "metadata": dict(scenario.metadata),
        "setup": {"esp_enabled": setup.esp_enabled, "yaw_rate_source": int(setup.yaw_rate_source),
                  "skyhook_mode": int(setup.skyhook_mode), "virtual_sensors": setup.virtual_sensors,
                  "observers": {k: str(v) for k, v in setup.observers.__dict__.items() if v is not None},
                  "step_size": setup.step_size,
                  "faults": [f.__dict__ | {"fault_type": int(f.fault_type)} for f in setup.faults]},
        "delayed_connections": list(df.attrs.get("delayed", []))}
    try:
        metrics["result"] = spec.evaluate(plant_log(df), scenario, options)
    except Exception as exc:  # noqa: BLE001  (any failure of a metric: keep the results, say so)
        raise _fail(out, files, f"evaluating the {name} metrics failed: {type(exc).__name__}: {exc}") from exc
    files["metrics"] = out / "metrics.json"
    files["metrics"].write_text(json.dumps(json_safe(metrics), indent=1))
    if plots:
        plot = ride_plot if name in RIDE_SCENARIOS else handling_plot
        try:
            files["plot"] = plot(df, out / f"{name}.png", plot_context(scenario, setup, metrics["result"]))
        except Exception as exc:  # noqa: BLE001
            raise _fail(out, files, f"plotting failed: {type(exc).__name__}: {exc}") from exc
    return RunResult(scenario, df, metrics, files)


def plot_context(scenario: Scenario, setup: VehicleSetup, result: dict[str, Any]) -> PlotContext:
    """What the plot of a run says besides its traces: conditions, FMVSS 126 marks, the cones."""
    marks, points, note, course = (), (), "", None
    manoeuvre = scenario.metadata.get("manoeuvre")
    if manoeuvre == "sine_with_dwell":
        marks, points, note = sine_with_dwell_marks(result)
    elif manoeuvre == "lane_change_iso3888_2":
        course = iso3888_2_course(float(scenario.metadata["vehicle_width"]), float(scenario.metadata["entry"]))
    return PlotContext(scenario.description, run_conditions(setup, scenario), marks, note, points, course)


def export_system(name: str, options: RunOptions, setup: VehicleSetup, fmu_dir: Path,
                  tables: Path) -> System:
    """The System of a scenario for export to SSP, the Driver carrying the
    scenario's tables; A must be given for scenarios that need it."""
    spec = entry(name)

    def A() -> float:
        if options.A_deg is None:
            raise ValueError(f"scenario {name!r} needs --A (the characteristic amplitude in deg)")
        return options.A_deg * DEG

    return vehicle_system(spec.build(options, A), fmu_dir, tables, setup, embed_tables=True)

