"""The campaign specification, read from TOML: the factors and their levels (or ranges, for a
Latin hypercube), the vehicle variants, the criteria and the settings every run shares.

See ``examples/limp_home.toml`` in this package for a documented spec; :data:`FACTORS` lists
every factor with its unit and default."""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..enums import FaultType, YawRateSource, cli_choices
from ..scenarios.catalog import CATALOG

#: A factor's value in a run.
Level = float | int | str


@dataclass(frozen=True)
class Factor:
    """One factor a campaign can vary: its kind, default and unit."""

    kind: str                      # "category", "number" or "integer"
    default: Level | None
    unit: str
    doc: str


#: What each value of ``virtual_sensor`` sets in VehicleSetup (a new virtual sensor is one
#: more entry here: the VehicleSetup fields that put it in the loop).
VIRTUAL_SENSORS: dict[str, dict[str, Any]] = {
    "none": {"virtual_sensors": "none"},
    "truth": {"virtual_sensors": "truth"},
}

FAULT_TYPES = cli_choices(FaultType)
YAW_RATE_SOURCES = cli_choices(YawRateSource)

FACTORS: dict[str, Factor] = {
    "fault_type": Factor("category", "none", "", "FaultType on fault_target (command-line names)"),
    "fault_onset": Factor("number", 2.0, "s", "time the fault appears"),
    "fault_duration": Factor("number", 0.0, "s", "how long it lasts (0: to the end of the run)"),
    "fault_magnitude": Factor("number", 0.0, "signal unit", "stuck value, offset, drift rate, gain, noise "
                              "standard deviation or delay, in the SI unit of the signal (rad/s for the yaw rate)"),
    "manoeuvre": Factor("category", "straight", "", "a scenario of `vsensor run`"),
    "speed_kmh": Factor("number", None, "km/h", "speed (default: the manoeuvre's)"),
    "mu": Factor("number", 1.0, "1", "road friction coefficient"),
    "vehicle": Factor("category", "nominal", "", "a vehicle variant of [vehicles]"),
    "mass": Factor("number", None, "kg", "vehicle mass (default: the variant's)"),
    "wheel_radius": Factor("number", None, "m", "tyre rolling radius, all four (default: the variant's)"),
    "tyre_friction": Factor("number", None, "1", "tyre peak friction over the new tyre's (wear; default: the "
                            "variant's)"),
    "yaw_rate_source": Factor("category", "sensor", "", "the ESP's yaw rate: sensor, virtual or auto"),
    "virtual_sensor": Factor("category", "none", "", "what feeds the ESP's virtual yaw rate: "
                             + ", ".join(VIRTUAL_SENSORS)),
    "seed": Factor("integer", 1, "", "seed of the noise fault and of the plant's sensor noise"),
}


def choices(name: str, vehicles: dict[str, VehicleVariant] | None = None) -> tuple[str, ...]:
    """The values a category factor takes."""
    table = {"fault_type": tuple(FAULT_TYPES), "manoeuvre": tuple(CATALOG),
             "yaw_rate_source": tuple(YAW_RATE_SOURCES), "virtual_sensor": tuple(VIRTUAL_SENSORS),
             "vehicle": tuple(vehicles or {"nominal": None})}
    return table[name]


class SpecError(ValueError):
    """A campaign spec is malformed; the message names the file and the entry."""


@dataclass(frozen=True)
class VehicleVariant:
    """A vehicle: the nominal plant with some of its properties changed."""

    mass: float | None = None            # kg; the yaw inertia scales with it
    wheel_radius: float | None = None    # m, all four wheels (the ESP keeps its calibrated radius)
    tyre_friction: float = 1.0           # peak friction over the new tyre's (worn tyres < 1)
    plant: dict[str, float] = field(default_factory=dict)   # any other VehiclePlant parameter


@dataclass(frozen=True)
class Range:
    """A continuous factor of a Latin hypercube design: uniform in [low, high]."""

    low: float
    high: float


@dataclass(frozen=True)
class Design:
    """"full": every combination of the levels; "lhs": ``samples`` runs of a Latin hypercube."""

    kind: str = "full"
    samples: int = 0
    seed: int = 0


@dataclass(frozen=True)
class Criteria:
    """When a run passes."""

    #: a fault must raise the monitor's sensor_fault within this of its onset
    detection_time_max: float = 0.5


@dataclass(frozen=True)
class CampaignSpec:
    name: str
    description: str = ""
    design: Design = Design()
    #: factor -> levels (a tuple) or a Range (Latin hypercube only); missing factors take defaults
    factors: dict[str, tuple[Level, ...] | Range] = field(default_factory=dict)
    #: fault type -> its own magnitudes (replacing fault_magnitude's levels for that type)
    fault_magnitudes: dict[str, tuple[float, ...]] = field(default_factory=dict)
    vehicles: dict[str, VehicleVariant] = field(default_factory=lambda: {"nominal": VehicleVariant()})
    criteria: Criteria = Criteria()
    #: the input of the loop the FaultInjector sits in front of
    fault_target: str = "esp.yaw_rate_sensor"
    #: length of the straight-line runs (the other manoeuvres have their own) [s]
    duration: float = 10.0
    step_size: float = 0.005
    #: FMVSS 126 characteristic amplitude for the manoeuvres that scale with it [deg]
    A_deg: float = 22.7
    #: wall-clock seconds a run may take before it is stopped and recorded as failed
    timeout: float = 120.0
    #: result columns kept as each run's traces (besides time); [] keeps all
    traces: tuple[str, ...] = ()

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True, default=str)

    @classmethod
    def from_json(cls, text: str) -> CampaignSpec:
        """The spec written by :meth:`to_json`."""
        d = json.loads(text)
        factors = {k: Range(**v) if isinstance(v, dict) else tuple(v) for k, v in d["factors"].items()}
        return cls(**{**d, "design": Design(**d["design"]), "factors": factors,
                      "fault_magnitudes": {k: tuple(v) for k, v in d["fault_magnitudes"].items()},
                      "vehicles": {k: VehicleVariant(**v) for k, v in d["vehicles"].items()},
                      "criteria": Criteria(**d["criteria"]), "traces": tuple(d["traces"])})

    def digest(self) -> str:
        """Identifies what the runs compute (the timeout does not change a result)."""
        d = asdict(self)
        d.pop("timeout")
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


DEFAULT_TRACES = (
    "plant.vx", "plant.x", "plant.y", "plant.yaw_rate", "plant.yaw_rate_sensor", "plant.ay", "plant.sideslip",
    "driver.steering_wheel_angle",
    "esp.yaw_rate_used", "esp.yaw_rate_reference", "esp.yaw_rate_residual", "esp.sensor_fault", "esp.limp_home",
    "esp.esp_active", "esp.abs_active", "esp.fault_code",
)

_TOP = {"name", "description", "design", "factors", "fault_magnitudes", "vehicles", "criteria",
        "fault_target", "duration", "step_size", "A_deg", "timeout", "traces"}


def _number(where: str, value: Any, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError(f"{where}: {value!r} is not a number")
    if positive and not value > 0:
        raise SpecError(f"{where}: {value!r} must be > 0")
    return float(value)


def _unknown(where: str, given: dict, known: set[str] | dict) -> None:
    extra = sorted(set(given) - set(known))
    if extra:
        raise SpecError(f"{where}: unknown {', '.join(map(repr, extra))} (known: {', '.join(sorted(known))})")


def _level(where: str, name: str, value: Any, vehicles: dict[str, VehicleVariant]) -> Level:
    f = FACTORS[name]
    if f.kind == "category":
        if not isinstance(value, str) or value not in choices(name, vehicles):
            raise SpecError(f"{where}: {value!r} is not one of {', '.join(choices(name, vehicles))}")
        return value
    if f.kind == "integer":
        if isinstance(value, bool) or not isinstance(value, int):
            raise SpecError(f"{where}: {value!r} is not an integer")
        return value
    return _number(where, value)


def _levels(where: str, name: str, raw: Any, design: Design,
            vehicles: dict[str, VehicleVariant]) -> tuple[Level, ...] | Range:
    if isinstance(raw, dict):
        _unknown(where, raw, {"min", "max"})
        if FACTORS[name].kind != "number":
            raise SpecError(f"{where}: a range needs a numeric factor; give {name}'s levels as a list")
        if design.kind != "lhs":
            raise SpecError(f"{where}: a range {{min, max}} needs design.kind = \"lhs\"; give levels as a list")
        if "min" not in raw or "max" not in raw:
            raise SpecError(f"{where}: a range needs both min and max")
        low, high = _number(f"{where}.min", raw["min"]), _number(f"{where}.max", raw["max"])
        if not low < high:
            raise SpecError(f"{where}: min {low:g} must be below max {high:g}")
        return Range(low, high)
    values = raw if isinstance(raw, list) else [raw]
    if not values:
        raise SpecError(f"{where}: no levels")
    levels = tuple(_level(f"{where}[{k}]", name, v, vehicles) for k, v in enumerate(values))
    if len(set(levels)) != len(levels):
        raise SpecError(f"{where}: a level is given twice")
    return levels


def _vehicles(where: str, raw: dict) -> dict[str, VehicleVariant]:
    out = {"nominal": VehicleVariant()}
    for name, v in raw.items():
        w = f"{where}.{name}"
        if not isinstance(v, dict):
            raise SpecError(f"{w}: expected a table")
        _unknown(w, v, {"mass", "wheel_radius", "tyre_friction", "plant"})
        plant = v.get("plant", {})
        out[name] = VehicleVariant(
            mass=_number(f"{w}.mass", v["mass"], True) if "mass" in v else None,
            wheel_radius=_number(f"{w}.wheel_radius", v["wheel_radius"], True) if "wheel_radius" in v else None,
            tyre_friction=_number(f"{w}.tyre_friction", v.get("tyre_friction", 1.0), True),
            plant={k: _number(f"{w}.plant.{k}", x) for k, x in plant.items()})
    return out


def parse_spec(data: dict[str, Any], where: str = "campaign spec") -> CampaignSpec:
    """A CampaignSpec from the TOML's tables; SpecError names what is wrong."""
    _unknown(where, data, _TOP)
    if not isinstance(data.get("name"), str) or not data["name"]:
        raise SpecError(f"{where}: name (a string) is required")
    d = data.get("design", {})
    _unknown(f"{where}: design", d, {"kind", "samples", "seed"})
    design = Design(d.get("kind", "full"), int(d.get("samples", 0)), int(d.get("seed", 0)))
    if design.kind not in ("full", "lhs"):
        raise SpecError(f"{where}: design.kind {design.kind!r} is not \"full\" or \"lhs\"")
    if design.kind == "lhs" and design.samples < 1:
        raise SpecError(f"{where}: design.samples must be >= 1 for a Latin hypercube")
    vehicles = _vehicles(f"{where}: vehicles", data.get("vehicles", {}))
    raw = data.get("factors", {})
    _unknown(f"{where}: factors", raw, FACTORS)
    factors = {k: _levels(f"{where}: factors.{k}", k, v, design, vehicles) for k, v in raw.items()}
    mags = {}
    for kind, values in data.get("fault_magnitudes", {}).items():
        w = f"{where}: fault_magnitudes.{kind}"
        if kind not in FAULT_TYPES:
            raise SpecError(f"{w}: {kind!r} is not one of {', '.join(FAULT_TYPES)}")
        mags[kind] = tuple(_number(f"{w}[{k}]", x) for k, x in
                           enumerate(values if isinstance(values, list) else [values]))
    c = data.get("criteria", {})
    _unknown(f"{where}: criteria", c, {"detection_time_max"})
    traces = data.get("traces", list(DEFAULT_TRACES))
    if not isinstance(traces, list) or not all(isinstance(t, str) for t in traces):
        raise SpecError(f"{where}: traces must be a list of column names")
    target = data.get("fault_target", "esp.yaw_rate_sensor")
    if not isinstance(target, str) or "." not in target:
        raise SpecError(f"{where}: fault_target {target!r} is not of the form instance.variable")
    return CampaignSpec(
        name=data["name"], description=str(data.get("description", "")), design=design, factors=factors,
        fault_magnitudes=mags, vehicles=vehicles,
        criteria=Criteria(_number(f"{where}: criteria.detection_time_max",
                                  c.get("detection_time_max", 0.5), True)),
        fault_target=target,
        duration=_number(f"{where}: duration", data.get("duration", 10.0), True),
        step_size=_number(f"{where}: step_size", data.get("step_size", 0.005), True),
        A_deg=_number(f"{where}: A_deg", data.get("A_deg", 22.7), True),
        timeout=_number(f"{where}: timeout", data.get("timeout", 120.0), True),
        traces=tuple(traces))


def load_spec(path: str | Path) -> CampaignSpec:
    """Read a campaign spec from a TOML file."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: not valid TOML: {exc}") from None
    return parse_spec(data, str(path))


def example_spec_path(name: str = "limp_home") -> Path:
    """A spec that ships with the package (``examples/<name>.toml``)."""
    p = Path(__file__).parent / "examples" / f"{name}.toml"
    if not p.is_file():
        raise FileNotFoundError(f"no example campaign spec {name!r} ({p})")
    return p
