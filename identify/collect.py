"""The identification campaign: drive VehiclePlant through the co-simulation harness for every
experiment of a design and save each one as a dataset experiment (see :mod:`.dataset`).

The ESP runs on its yaw-rate sensor (its interventions and the anti-lock braking are in the data);
the damper currents are those of the experiment's :class:`~.design.Dampers`. What is stored is
what the plant's sensors reported, the commanded damper currents, the development sensors, and
the plant's truth (for scoring only). A rerun reuses every experiment whose digest is unchanged and that ran with the same FMUs (guids).
"""

from __future__ import annotations

import hashlib
import json
import zipfile
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from fmpy import read_model_description
from tqdm import tqdm

from vsensor.cosim.build import read_guid
from vsensor.cosim.master import FMUError, simulate
from vsensor.cosim.vehicle import SKYHOOK, SkyhookMode, VehicleSetup, vehicle_system

from .dataset import Dataset, Experiment, load_dataset, save_experiment, write_index
from .design import ExperimentSpec, default_design
from .modal_reference import add_modal_reference

CORNERS = ("fl", "fr", "rl", "rr")
PLANT = "plant"
#: plant outputs stored in every experiment
PLANT_COLUMNS = (
    "steering_wheel_angle_sensor", *(f"wheel_speed_{c}" for c in CORNERS), "yaw_rate_sensor", "ay_sensor",
    "ay_front_sensor", "ay_rear_sensor", "sideslip_sensor",
    "body_accel_fl", "body_accel_fr", "body_accel_rl", "wheel_accel_fl", "wheel_accel_fr",
    *(f"stroke_{c}" for c in CORNERS),
    # truth, for scoring only
    "vx", "vy", "yaw_rate", "sideslip", "ax", "ay", "roll", "pitch", "roll_rate", "pitch_rate", "heave",
    "heave_velocity", "road_wheel_angle", *(f"normal_force_{c}" for c in CORNERS),
    *(f"slip_ratio_{c}" for c in CORNERS), *(f"wheel_angular_velocity_{c}" for c in CORNERS),
)
ESP_COLUMNS = ("esp_active", "abs_active")
CURRENT_NOISE = "current_noise_"


@dataclass(frozen=True)
class CollectResult:
    dataset: Dataset
    ran: tuple[str, ...]
    reused: tuple[str, ...]
    failed: tuple[tuple[str, str], ...]


def plant_defaults(fmu_dir: Path) -> dict[str, float]:
    """The VehiclePlant's parameter defaults, read from its model description."""
    md = read_model_description(str(Path(fmu_dir) / "VehiclePlant.fmu"))
    return {v.name: float(v.start) for v in md.modelVariables
            if v.causality == "parameter" and v.type == "Real" and v.start is not None}


def experiment_setup(spec: ExperimentSpec, defaults: dict[str, float], fmu_dir: Path,
                     scenario_meta: dict | None = None) -> VehicleSetup:
    """The closed loop of one experiment: ESP on its sensor, the plant variant, the damper excitation
    (and, for a 4-post-rig scenario, the Driver playing the road table by time)."""
    d = spec.dampers
    meta = scenario_meta or {}
    driver = ({"road_by_time": True, "rig_rear_delay": float(meta.get("rig_rear_delay", 0.0))}
              if meta.get("road_by_time") else {})
    plant = spec.variant.plant_parameters(defaults)
    if d.mode == "random":
        # four FaultInjectors add white noise (through the valve's lag) to a constant current
        extra = {f"{CURRENT_NOISE}{c}": (Path(fmu_dir) / "FaultInjector.fmu",
                                        {"signal_in": d.current, "fault_type": 6, "magnitude": d.spread,
                                         "seed": d.seed * 10 + i})
                 for i, c in enumerate(CORNERS)}
        conns = tuple((f"{CURRENT_NOISE}{c}.signal_out", f"{PLANT}.damper_current_{c}") for c in CORNERS)
        return VehicleSetup(esp_enabled=spec.esp, with_skyhook=False, plant=plant, driver=driver, extra=extra,
                            extra_connections=conns)
    mode = SkyhookMode.ACCELEROMETERS if d.mode == "skyhook" else SkyhookMode.PASSIVE
    return VehicleSetup(esp_enabled=spec.esp, skyhook_mode=mode, plant=plant, driver=driver,
                        skyhook={"passive_current": d.current} if d.mode == "passive" else {})


def _commanded_currents(df: pd.DataFrame, spec: ExperimentSpec) -> dict[str, pd.Series]:
    out = {}
    for c in CORNERS:
        for src in (f"{CURRENT_NOISE}{c}.signal_out", f"{SKYHOOK}.damper_current_{c}"):
            if src in df.columns:
                out[f"damper_current_{c}"] = df[src]
                break
        else:
            out[f"damper_current_{c}"] = pd.Series(spec.dampers.current, index=df.index)
    return out


def to_experiment(df: pd.DataFrame, spec: ExperimentSpec, step: float, defaults: dict[str, float],
                  plant_units: dict[str, str], fmus: str = "") -> Experiment:
    """The dataset experiment of one simulated run (``defaults``: the plant's parameter defaults)."""
    changed = spec.variant.plant_parameters(defaults)
    cols: dict[str, pd.Series] = {"time": df["time"]}
    units = {"time": "s"}
    for name in PLANT_COLUMNS:
        cols[name] = df[f"{PLANT}.{name}"]
        units[name] = plant_units.get(f"{PLANT}.{name}", "")
    for name in ESP_COLUMNS:
        if f"esp.{name}" in df.columns:
            cols[name] = df[f"esp.{name}"].astype(float)
            units[name] = "1"
    for name, series in _commanded_currents(df, spec).items():
        cols[name] = series
        units[name] = "A"
    data = pd.DataFrame(cols).reset_index(drop=True)
    data["time"] = data["time"] - data["time"].iloc[0]
    data, units = add_modal_reference(data, units, {**defaults, **changed})
    scenario = spec.scenario()
    meta = {"manoeuvre": scenario.metadata.get("manoeuvre", spec.manoeuvre), "description": scenario.description,
            "builder": spec.manoeuvre, "args": {k: v for k, v in spec.args}, "digest": spec.digest(),
            "dampers": spec.dampers.__dict__, "sensors": list(spec.sensors), "fmus": fmus}
    data.attrs["units"] = units
    return Experiment(name=spec.name, data=data, split=spec.split, sample_time=step, units=units,
                      scenario=meta, parameters=changed,
                      seed=spec.dampers.seed, tags=tuple(spec.tags) + tuple(spec.sensors))


LOOP_FMUS = ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector")


def fmu_signature(fmu_dir: Path) -> str:
    """A hash of the loop's FMUs (each one's guid, which changes with its interface or a default, and
    its compiled model code): an experiment collected with other FMUs is not reused."""
    h = hashlib.sha256()
    for name in LOOP_FMUS:
        path = Path(fmu_dir) / f"{name}.fmu"
        h.update(read_guid(path).encode())
        with zipfile.ZipFile(path) as z:
            for member in sorted(n for n in z.namelist() if n.startswith("binaries/")):
                h.update(z.read(member))
    return h.hexdigest()[:16]


def _is_current(directory: Path, spec: ExperimentSpec, signature: str) -> bool:
    meta = directory / f"{spec.name}.json"
    if not meta.exists() or not (directory / f"{spec.name}.parquet").exists():
        return False
    try:
        scenario = json.loads(meta.read_text()).get("scenario", {})
    except (OSError, json.JSONDecodeError):
        return False
    return scenario.get("digest") == spec.digest() and scenario.get("fmus") == signature


def collect(out: str | Path, fmu_dir: str | Path, design: Sequence[ExperimentSpec] | None = None,
            progress: bool = True) -> CollectResult:
    """Run every experiment of ``design`` (the default design when None) into the dataset folder ``out``.

    A failed experiment is reported and left out; the others are kept. The index is written last."""
    out, fmu_dir = Path(out), Path(fmu_dir)
    out.mkdir(parents=True, exist_ok=True)
    design = list(default_design() if design is None else design)
    defaults = plant_defaults(fmu_dir)
    signature = fmu_signature(fmu_dir)
    ran, reused, failed, done = [], [], [], []
    bar = tqdm(design, desc="collect", unit="exp", disable=not progress)
    with tempfile.TemporaryDirectory(prefix="vsensor-collect-") as tmp:
        for spec in bar:
            bar.set_postfix_str(spec.name)
            if _is_current(out, spec, signature):
                reused.append(spec.name)
                done.append(spec.name)
                continue
            scenario = spec.scenario()
            setup = experiment_setup(spec, defaults, fmu_dir, scenario.metadata)
            system = vehicle_system(scenario, fmu_dir, Path(tmp) / spec.name, setup)
            try:
                df = simulate(system, progress=False)
            except FMUError as exc:
                failed.append((spec.name, str(exc)))
                continue
            exp = to_experiment(df, spec, setup.step_size, defaults, df.attrs.get("units", {}), signature)
            save_experiment(exp, out)
            ran.append(spec.name)
            done.append(spec.name)
            write_index(out, done)
    write_index(out, done)
    return CollectResult(load_dataset(out), tuple(ran), tuple(reused), tuple(failed))
