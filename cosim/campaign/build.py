"""One row of a campaign as what runs: the Scenario, the RunOptions that judge it and the
VehicleSetup (FaultInjector, vehicle variant, ESP yaw-rate source, virtual sensor)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache

from ..enums import FaultType
from ..model_description import load_source
from ..scenarios.catalog import Entry, RunOptions, entry
from ..scenarios.spec import Scenario
from ..units import DEG
from ..vehicle import Fault, VehicleSetup
from .spec import FAULT_TYPES, VIRTUAL_SENSORS, YAW_RATE_SOURCES, CampaignSpec, Level, VehicleVariant

CORNERS = ("fl", "fr", "rl", "rr")


@dataclass(frozen=True)
class RunParts:
    entry: Entry
    options: RunOptions
    scenario: Scenario
    setup: VehicleSetup


@lru_cache(maxsize=1)
def _plant_start() -> dict[str, float]:
    return {v.name: float(v.start) for v in load_source("VehiclePlant").variables
            if v.causality == "parameter" and v.type == "Real" and v.start is not None}


def plant_parameters(variant: VehicleVariant, f: dict[str, Level | None]) -> dict[str, float]:
    """The VehiclePlant parameters of a vehicle variant, with the row's mass, wheel radius and
    tyre friction where it gives them: the yaw inertia scales with the mass, the four rolling
    radii take the wheel radius (the ESP keeps its calibrated one), the peak frictions scale."""
    start = _plant_start()
    out = dict(variant.plant)
    mass = f.get("mass") if f.get("mass") is not None else variant.mass
    if mass is not None:
        out["mass"] = float(mass)
        out["yaw_inertia"] = start["yaw_inertia"] * float(mass) / start["mass"]
    radius = f.get("wheel_radius") if f.get("wheel_radius") is not None else variant.wheel_radius
    if radius is not None:
        out.update({f"rolling_radius_{c}": float(radius) for c in CORNERS})
    wear = float(f["tyre_friction"]) if f.get("tyre_friction") is not None else variant.tyre_friction
    if wear != 1.0:
        for axle in ("front", "rear"):
            out[f"tyre_friction_{axle}"] = start[f"tyre_friction_{axle}"] * wear
    return out


def _on_friction(scenario: Scenario, mu: float) -> Scenario:
    """The scenario with its road's friction scaled by mu (split-mu keeps its ratio)."""
    if mu == 1.0:
        return scenario
    road = scenario.road.copy()
    for side in ("friction_left", "friction_right"):
        road[side] = road[side] * mu
    return dataclasses.replace(scenario, road=road, metadata={**scenario.metadata, "mu": mu})


def run_parts(spec: CampaignSpec, f: dict[str, Level | None]) -> RunParts:
    """What the row ``f`` (every factor's value) runs; a ValueError says what cannot be built."""
    e = entry(str(f["manoeuvre"]))
    speed = f.get("speed_kmh")
    options = RunOptions(speed_kmh=None if speed is None else float(speed), A_deg=spec.A_deg,
                         duration=spec.duration, seed=int(f["seed"]))
    scenario = _on_friction(e.build(options, lambda: spec.A_deg * DEG), float(f["mu"]))
    fault = Fault(spec.fault_target, FaultType(FAULT_TYPES[str(f["fault_type"])]),
                  start_time=float(f["fault_onset"]), duration=float(f["fault_duration"]),
                  magnitude=float(f["fault_magnitude"]), seed=int(f["seed"]))
    variant = spec.vehicles[str(f["vehicle"])]
    setup = VehicleSetup(yaw_rate_source=YAW_RATE_SOURCES[str(f["yaw_rate_source"])], step_size=spec.step_size,
                         faults=(fault,), plant={**plant_parameters(variant, f), "seed": int(f["seed"])},
                         **VIRTUAL_SENSORS[str(f["virtual_sensor"])])
    return RunParts(e, options, scenario, setup)
