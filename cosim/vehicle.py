"""The closed-loop vehicle System: VehiclePlant, Driver, EspController and
SkyhookController, with optional FaultInjectors on any connection and an
optional external source of the virtual yaw rate.

Wiring (all names from INTERFACES.md)::

    driver  -> plant     steering, drive torque, road heights, frictions,
                         road bank angle                                      (delayed)
    plant   -> driver    vx, x, y, yaw
    driver  -> esp       brake_demand, drive_torque (-> drive_torque_request)
    plant   -> esp       steering_wheel_angle_sensor, wheel speeds, yaw_rate_sensor, ay_sensor
    esp     -> plant     brake torques, drive torque (traction control)       (delayed)
    plant   -> skyhook   body and wheel accelerometers, strokes
    skyhook -> plant     damper currents                                      (delayed)

A FaultInjector on an input that has a signal qualifier (``esp.yaw_rate_sensor`` with
``esp.yaw_rate_sensor_valid``) also sends its ``signal_valid`` to that qualifier: a NaN or
invalid-signal fault then reaches the consumer as a substitute value flagged invalid, as on a bus.

With ``virtual_sensors="observer"`` the identified observer FMUs join the loop
(instances ``yaw_observer`` and ``modal_observer``)::

    plant   -> yaw_observer    steering_wheel_angle_sensor, wheel speeds (and ay_sensor
                               when the observer has an ay input)
    yaw_observer   -> esp      yaw_rate_virtual, valid (-> yaw_rate_virtual_valid)
    plant   -> modal_observer  strokes
    skyhook -> modal_observer  damper currents                                (delayed)
    modal_observer -> skyhook  heave_velocity_in, roll_rate_in, pitch_rate_in

The modal observer reads the currents the skyhook commanded at the previous
communication point, the ones the plant's dampers are acting on.

Every loop is cut at the plant's inputs: the plant steps first on the
controllers' outputs of the previous communication point (one step, 5 ms by
default, as an ECU sampling the sensors and actuating at the next tick), and
the controllers step after it on its fresh outputs (Gauss-Seidel).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Literal

from .build import packaged_driver
from .enums import FaultType, SkyhookMode, SteeringMode, YawRateSource
from .model_description import group_parameters
from .scenarios.spec import Scenario
from .system import System, Value

CORNERS = ("fl", "fr", "rl", "rr")
PLANT, DRIVER, ESP, SKYHOOK = "plant", "driver", "esp", "skyhook"
YAW_OBSERVER, MODAL_OBSERVER = "yaw_observer", "modal_observer"
VirtualSensors = Literal["none", "truth", "observer"]


@dataclass(frozen=True)
class Fault:
    """A FaultInjector inserted in front of the input ``target`` (instance.variable)."""

    target: str
    fault_type: FaultType
    start_time: float = 0.0
    duration: float = 0.0
    magnitude: float = 0.0
    seed: int = 1

    def __post_init__(self) -> None:
        if "." not in self.target:
            raise ValueError(f"Fault.target {self.target!r} is not of the form instance.variable")
        if self.start_time < 0:
            raise ValueError(f"Fault.start_time = {self.start_time} must be >= 0")

    def parameters(self) -> dict[str, Value]:
        return {"fault_type": int(self.fault_type), "start_time": float(self.start_time),
                "duration": float(self.duration), "magnitude": float(self.magnitude),
                "seed": int(self.seed)}


@dataclass(frozen=True)
class Observers:
    """The identified observer FMUs that ``virtual_sensors="observer"`` wires into the loop
    (``vsensor package``: YawRateObserver.fmu, with or without its ay input, and
    ModalVelocityObserver.fmu); either may be left out when no consumer needs it."""

    yaw_rate: Path | None = None
    modal: Path | None = None

    def __post_init__(self) -> None:
        for what, path in (("yaw_rate", self.yaw_rate), ("modal", self.modal)):
            if path is not None and not Path(path).is_file():
                raise ValueError(f"Observers.{what}: {path} is not a file (an observer FMU from vsensor package)")

    @classmethod
    def from_dir(cls, folder: str | Path) -> Observers:
        """YawRateObserver.fmu and ModalVelocityObserver.fmu in ``folder`` (each where present)."""
        d = Path(folder)
        if not d.is_dir():
            raise ValueError(f"observer FMU folder {d} is not a folder")
        yaw, modal = d / "YawRateObserver.fmu", d / "ModalVelocityObserver.fmu"
        if not yaw.is_file() and not modal.is_file():
            raise ValueError(f"observer FMU folder {d} holds neither YawRateObserver.fmu nor "
                             "ModalVelocityObserver.fmu (vsensor package SPEC --out ...)")
        return cls(yaw if yaw.is_file() else None, modal if modal.is_file() else None)


EXTERNAL_SKYHOOK: Mapping[str, Value] = MappingProxyType({"stroke_tracker_acceleration": 2.5})
"""The SkyhookController's calibration in mode external (the modal velocities from outside, e.g. the
modal virtual sensor, and no accelerometer), under the setup's own ``skyhook`` parameters: the
same law and gains as on the accelerometers, the stroke velocities from the strokes alone by the
alpha-beta tracker instead of the filtered difference (on its accelerometers the skyhook joins the
front ones to the wheel accelerometers). Chosen on the ride grid (``cosim.ride_study.standard_cases``
with the rough turn: the virtual skyhook within 5 % of the accelerometer skyhook in 8 of 9 cases at
1.5 and 2.5 m/s2, 7 at 2 and 3, 5 at 4, 3 with the filtered difference) and checked on road
seeds it was not chosen on (``benchmarks/ride_study.py --seed 7`` and ``--seed 11``: 6 and 7 of the
7 road cases within 5 %; the bump and the pothole do not depend on the seed). Not re-tuned since
the skyhook high-passes external velocities itself (``external_highpass``) and the modal observer
delivers the velocities above 0.02 Hz: with those, 8 of 9 on the grid and 7 of 7 road cases on each of seeds 7
and 11. With the impact gains (``impact_crest_factor``, on by default) 7 of 9 on the grid: the
accelerometer skyhook then holds the body over the bump and the pothole better than the virtual
one, whose estimate errs most at an impact (bump pitch 1.06, pothole heave 1.14 times the
accelerometer skyhook's); no road case of the grid triggers them."""


@dataclass(frozen=True)
class VehicleSetup:
    """What runs in the loop, and how."""

    esp_enabled: bool = True
    yaw_rate_source: YawRateSource = YawRateSource.SENSOR
    skyhook_mode: SkyhookMode = SkyhookMode.PASSIVE
    #: without the skyhook controller the plant's damper currents keep their start values
    with_skyhook: bool = True
    step_size: float = 0.005
    faults: tuple[Fault, ...] = ()
    plant: dict[str, Value] = field(default_factory=dict)
    driver: dict[str, Value] = field(default_factory=dict)
    esp: dict[str, Value] = field(default_factory=dict)
    skyhook: dict[str, Value] = field(default_factory=dict)
    #: extra components: name -> (FMU path, start values); e.g. a virtual sensor
    extra: dict[str, tuple[Path, dict[str, Value]]] = field(default_factory=dict)
    #: extra connections (source, target), e.g. ("observer.yaw_rate_virtual", "esp.yaw_rate_virtual")
    extra_connections: tuple[tuple[str, str], ...] = ()
    #: what feeds the ESP's yaw_rate_virtual and the skyhook's external modal velocities when no
    #: extra connection does: "none" (nothing: the modes that need them are refused), "observer"
    #: (the identified observer FMUs of ``observers``, on the plant's sensor outputs) or "truth"
    #: (the plant's true yaw rate and modal velocities: an ideal reference, not a sensor)
    virtual_sensors: VirtualSensors = "none"
    observers: Observers = Observers()

    def __post_init__(self) -> None:
        if self.virtual_sensors not in ("none", "truth", "observer"):
            raise ValueError(f"virtual_sensors = {self.virtual_sensors!r} is not 'none', 'truth' or 'observer'")
        if self.virtual_sensors == "observer" and self.observers == Observers():
            raise ValueError("virtual_sensors='observer' needs observer FMUs (VehicleSetup.observers)")
        if not self.step_size > 0:
            raise ValueError(f"step_size = {self.step_size} must be > 0")


#: The ideal virtual sensors: the plant's truth where a virtual sensor would deliver it.
TRUTH_VIRTUAL_SENSORS = (
    (f"{PLANT}.yaw_rate", f"{ESP}.yaw_rate_virtual"),
    (f"{PLANT}.heave_velocity", f"{SKYHOOK}.heave_velocity_in"),
    (f"{PLANT}.roll_rate", f"{SKYHOOK}.roll_rate_in"),
    (f"{PLANT}.pitch_rate", f"{SKYHOOK}.pitch_rate_in"),
)
#: Plant parameters of the damper map that the skyhook's inverse map must share
#: (the parameter group modelDescription/damper_map.xml that both FMUs include).
DAMPER_MAP_PARAMETERS = group_parameters("damper_map")


def observer_inputs(fmu: Path) -> list[str]:
    """The input names of an observer FMU (its model description)."""
    from fmpy import read_model_description
    return [v.name for v in read_model_description(str(fmu)).modelVariables if v.causality == "input"]


#: Where each observer input comes from: the plant's sensor outputs (or the skyhook's commands).
OBSERVER_SOURCES = {
    "steering_wheel_angle": f"{PLANT}.steering_wheel_angle_sensor",
    **{f"wheel_speed_{c}": f"{PLANT}.wheel_speed_{c}" for c in CORNERS},
    "ay": f"{PLANT}.ay_sensor",
    **{f"stroke_{c}": f"{PLANT}.stroke_{c}" for c in CORNERS},
    **{f"damper_current_{c}": f"{SKYHOOK}.damper_current_{c}" for c in CORNERS},
}
#: What each observer's outputs feed.
OBSERVER_TARGETS = {
    YAW_OBSERVER: ((f"{YAW_OBSERVER}.yaw_rate_virtual", f"{ESP}.yaw_rate_virtual"),
                   (f"{YAW_OBSERVER}.valid", f"{ESP}.yaw_rate_virtual_valid")),
    MODAL_OBSERVER: ((f"{MODAL_OBSERVER}.heave_velocity_virtual", f"{SKYHOOK}.heave_velocity_in"),
                     (f"{MODAL_OBSERVER}.roll_rate_virtual", f"{SKYHOOK}.roll_rate_in"),
                     (f"{MODAL_OBSERVER}.pitch_rate_virtual", f"{SKYHOOK}.pitch_rate_in")),
}


def observer_components(setup: VehicleSetup) -> dict[str, Path]:
    """The observer instances of ``setup`` (instance name -> FMU): the yaw-rate observer where the ESP
    can use it, the modal observer where a skyhook is in the loop."""
    if setup.virtual_sensors != "observer":
        return {}
    out: dict[str, Path] = {}
    if setup.observers.yaw_rate is not None:
        out[YAW_OBSERVER] = Path(setup.observers.yaw_rate)
    if setup.observers.modal is not None and setup.with_skyhook:
        out[MODAL_OBSERVER] = Path(setup.observers.modal)
    return out


def observer_connections(name: str, fmu: Path) -> tuple[list[tuple[str, str]], list[tuple[str, str]]]:
    """(inputs, cut inputs) of observer instance ``name``: each of its inputs from the plant's sensor
    (the damper currents from the skyhook's previous commands: cut); refuses an input it cannot feed."""
    inputs, cut = [], []
    for var in observer_inputs(fmu):
        source = OBSERVER_SOURCES.get(var)
        if source is None:
            raise ValueError(f"observer {fmu}: input {var!r} has no source in the vehicle loop "
                             f"(known: {', '.join(OBSERVER_SOURCES)})")
        (cut if source.startswith(f"{SKYHOOK}.") else inputs).append((source, f"{name}.{var}"))
    return inputs, cut


def _virtual_connections(setup: VehicleSetup) -> list[tuple[str, str]]:
    """The connections that feed the virtual-sensor inputs, checked against the modes that need them."""
    extra = list(setup.extra_connections)
    if setup.virtual_sensors == "truth":
        fed = {t for _, t in extra}
        extra += [(s, t) for s, t in TRUTH_VIRTUAL_SENSORS if t not in fed]
    elif setup.virtual_sensors == "observer":
        fed = {t for _, t in extra}
        for name in observer_components(setup):
            extra += [(s, t) for s, t in OBSERVER_TARGETS[name] if t not in fed]
    fed = {t for _, t in extra}
    if setup.yaw_rate_source != YawRateSource.SENSOR and f"{ESP}.yaw_rate_virtual" not in fed:
        raise ValueError(f"yaw_rate_source {setup.yaw_rate_source.name.lower()} needs a virtual yaw-rate "
                         f"sensor feeding {ESP}.yaw_rate_virtual (virtual_sensors='observer' with a "
                         "YawRateObserver FMU, an extra connection, or virtual_sensors='truth' for an ideal one)")
    if setup.with_skyhook and setup.skyhook_mode == SkyhookMode.EXTERNAL:
        missing = [t for _, t in TRUTH_VIRTUAL_SENSORS[1:] if t not in fed]
        if missing:
            raise ValueError(f"skyhook mode external needs modal velocities feeding {', '.join(missing)} "
                             "(virtual_sensors='observer' with a ModalVelocityObserver FMU, extra "
                             "connections, or virtual_sensors='truth' for ideal ones)")
    return extra


#: Inputs that come with a signal qualifier (a Boolean input, true while the value is valid).
QUALIFIERS = {f"{ESP}.yaw_rate_sensor": f"{ESP}.yaw_rate_sensor_valid"}


def plant_to_controllers() -> list[tuple[str, str]]:
    """The plant's sensor outputs wired to the driver, the ESP and the skyhook."""
    pairs = [(f"{PLANT}.{v}", f"{DRIVER}.{v}") for v in ("vx", "x", "y", "yaw")]
    pairs.append((f"{PLANT}.steering_wheel_angle_sensor", f"{ESP}.steering_wheel_angle"))
    pairs += [(f"{PLANT}.wheel_speed_{c}", f"{ESP}.wheel_speed_{c}") for c in CORNERS]
    pairs += [(f"{PLANT}.yaw_rate_sensor", f"{ESP}.yaw_rate_sensor"),
              (f"{PLANT}.ay_sensor", f"{ESP}.ay_sensor"),
              (f"{DRIVER}.brake_demand", f"{ESP}.brake_demand"),
              (f"{DRIVER}.drive_torque", f"{ESP}.drive_torque_request")]
    pairs += [(f"{PLANT}.{v}", f"{SKYHOOK}.{v}") for v in
              ("body_accel_fl", "body_accel_fr", "body_accel_rl", "wheel_accel_fl", "wheel_accel_fr")]
    pairs += [(f"{PLANT}.stroke_{c}", f"{SKYHOOK}.stroke_{c}") for c in CORNERS]
    return pairs


def controllers_to_plant() -> list[tuple[str, str]]:
    """The actuations: these are the delayed (cut) connections."""
    pairs = [(f"{DRIVER}.steering_wheel_angle", f"{PLANT}.steering_wheel_angle"),
             (f"{ESP}.drive_torque", f"{PLANT}.drive_torque")]
    pairs += [(f"{DRIVER}.road_height_{c}", f"{PLANT}.road_height_{c}") for c in CORNERS]
    pairs += [(f"{DRIVER}.friction_{c}", f"{PLANT}.friction_{c}") for c in CORNERS]
    pairs.append((f"{DRIVER}.road_bank_angle", f"{PLANT}.road_bank_angle"))
    pairs += [(f"{ESP}.brake_torque_{c}", f"{PLANT}.brake_torque_{c}") for c in CORNERS]
    pairs += [(f"{SKYHOOK}.damper_current_{c}", f"{PLANT}.damper_current_{c}") for c in CORNERS]
    return pairs


def _steering_mode(scenario: Scenario) -> SteeringMode:
    return SteeringMode.PATH_FOLLOWER if scenario.steering_mode == "path" else SteeringMode.OPEN_LOOP


def driver_parameters(scenario: Scenario, tables_dir: Path) -> dict[str, Value]:
    """Write the scenario's tables and return the Driver's parameters for them."""
    paths = scenario.write_tables(tables_dir)
    params: dict[str, Value] = {
        "scenario_file": str(Path(paths["controls"]).resolve()),
        "road_file": str(Path(paths["road"]).resolve()),
        "steering_mode": int(_steering_mode(scenario)),
    }
    if "path" in paths:
        params["path_file"] = str(Path(paths["path"]).resolve())
    return params


def vehicle_system(scenario: Scenario, fmu_dir: Path, tables_dir: Path,
                   setup: VehicleSetup = VehicleSetup(), embed_tables: bool = False) -> System:
    """The closed loop for one scenario, FMUs taken from fmu_dir.

    The Driver reads the scenario's tables from tables_dir, or, with
    embed_tables, from a copy of Driver.fmu that carries them (written to
    tables_dir; see :func:`vsensor.cosim.build.packaged_driver`)."""
    fmu_dir = Path(fmu_dir)
    # the run covers the scenario, rounded up to whole communication steps
    n_steps = math.ceil(float(scenario.stop_time) / setup.step_size - 1e-9)
    system = System(step_size=setup.step_size, stop_time=n_steps * setup.step_size,
                    name=f"vehicle-{scenario.name}")
    system.add(PLANT, fmu_dir / "VehiclePlant.fmu", vx_start=float(scenario.initial_speed), **setup.plant)
    if embed_tables:
        driver_fmu, driver_params = packaged_driver(fmu_dir / "Driver.fmu", scenario, Path(tables_dir))
    else:
        driver_fmu, driver_params = fmu_dir / "Driver.fmu", driver_parameters(scenario, tables_dir)
    system.add(DRIVER, driver_fmu, **{**driver_params, **setup.driver})
    virtual = _virtual_connections(setup)
    # the monitor checks the sensor against the physical references, the wheel-speed kinematics and
    # the lateral acceleration together (the EspController's default monitor_reference), with or
    # without a virtual sensor in the loop (the limp-home fallback): an observer errs outside its
    # domain, and at large ay even while it is valid; where a virtual sensor feeds the ESP, the
    # monitor also compares the sensor with it while it is valid
    fed_virtual = any(t == f"{ESP}.yaw_rate_virtual" for _, t in virtual)
    esp = {"virtual_reference": fed_virtual, **setup.esp}
    system.add(ESP, fmu_dir / "EspController.fmu", enabled=bool(setup.esp_enabled),
               yaw_rate_source=int(setup.yaw_rate_source), **esp)
    if setup.with_skyhook:
        # the skyhook inverts the plant's damper map: give it the plant's map parameters
        shared = {k: v for k, v in setup.plant.items() if k in DAMPER_MAP_PARAMETERS}
        calibration = EXTERNAL_SKYHOOK if setup.skyhook_mode == SkyhookMode.EXTERNAL else {}
        system.add(SKYHOOK, fmu_dir / "SkyhookController.fmu", mode=int(setup.skyhook_mode),
                   **{**shared, **calibration, **setup.skyhook})
    for name, (fmu, start) in setup.extra.items():
        system.add(name, fmu, **start)
    observer_cuts: list[tuple[str, str]] = []
    observer_links: list[tuple[str, str]] = []
    for name, fmu in observer_components(setup).items():
        system.add(name, fmu)
        inputs, cut = observer_connections(name, fmu)
        observer_links += inputs
        observer_cuts += cut

    faults = {f.target: f for f in setup.faults}
    if len(faults) != len(setup.faults):
        raise ValueError("two faults on the same input: one FaultInjector per connection")
    wired: set[str] = set()
    present = {c.name for c in system.components}
    for source, target in plant_to_controllers() + observer_links + virtual:
        if source.split(".")[0] not in present or target.split(".")[0] not in present:
            continue
        wired.add(target)
        fault = faults.get(target)
        if fault is None:
            system.connect(source, target)
            continue
        name = "fault_" + target.replace(".", "_")
        system.add(name, fmu_dir / "FaultInjector.fmu", **fault.parameters())
        system.connect(source, f"{name}.signal_in")
        system.connect(f"{name}.signal_out", target)
        if target in QUALIFIERS:
            system.connect(f"{name}.signal_valid", QUALIFIERS[target])
    unknown = set(faults) - wired
    if unknown:
        raise ValueError(f"faults on {sorted(unknown)}: no such connection in the vehicle loop "
                         f"(faults go on a sensor input of a controller)")
    for source, target in controllers_to_plant() + observer_cuts:
        if source.split(".")[0] in present:
            system.connect(source, target, cut=True)
    return system
