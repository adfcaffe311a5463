"""What each virtual sensor reads and estimates: its ports, their dataset columns and units.

A virtual sensor maps measured inputs u and outputs y to the unmeasured variable z. Each
:class:`SensorKind` names its ports as the observer FMU does (``../shared/INTERFACES.md``) and the
dataset column each port reads (the names of VehiclePlant's outputs, see :mod:`.dataset`):

- ``z`` are the development sensors that measure the target during the experiments (the yaw-rate
  sensor; for the modal sensor the reference modal velocities computed off-line from the
  accelerometers, see :mod:`.modal_reference`);
- ``truth`` are the plant's true values of the same quantities, used only to score.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Port:
    """One signal of a virtual sensor: the observer's variable ``name`` reads dataset ``column``."""

    name: str
    column: str
    unit: str
    description: str


@dataclass(frozen=True)
class SensorKind:
    """The signals of one virtual sensor (u inputs, y measured outputs, z targets)."""

    name: str
    model_name: str
    u: tuple[Port, ...]
    y: tuple[Port, ...]
    z: tuple[Port, ...]
    truth: tuple[str, ...]
    #: development sensors measured as states during the experiments (the state-space form)
    states: tuple[str, ...] = ()
    #: z is a rate of the body that is zero while the car stands still (the development sensor's
    #: offset is read there, see :func:`.select.reference_offset`)
    zero_at_standstill: bool = False

    @property
    def inputs(self) -> tuple[Port, ...]:
        """The observer's input ports: u then y."""
        return self.u + self.y

    def columns(self) -> tuple[str, ...]:
        """Every dataset column this sensor needs to be identified and scored."""
        cols = [p.column for p in self.inputs + self.z] + list(self.truth) + list(self.states)
        return tuple(dict.fromkeys(cols))


CORNERS = ("fl", "fr", "rl", "rr")

_STEER = Port("steering_wheel_angle", "steering_wheel_angle_sensor", "rad", "Steering-wheel angle, left positive")
_WHEELS = tuple(Port(f"wheel_speed_{c}", f"wheel_speed_{c}", "rad/s", f"Wheel speed {c} (ABS pick-up)")
                for c in CORNERS)
_AY = Port("ay", "ay_sensor", "m/s2", "Lateral acceleration at the centre of gravity (sensor)")
_YAW = Port("yaw_rate_virtual", "yaw_rate_sensor", "rad/s", "Yaw rate, left positive")

YAW_RATE = SensorKind(
    name="yaw-rate", model_name="YawRateObserver", u=(_STEER, *_WHEELS), y=(_AY,), z=(_YAW,),
    truth=("yaw_rate",),
    states=("yaw_rate_sensor", "ay_sensor", "sideslip_sensor", "ay_front_sensor", "ay_rear_sensor"),
    zero_at_standstill=True,
)
"""Yaw rate from steering and wheel speeds, with the lateral acceleration."""

YAW_RATE_NO_AY = SensorKind(
    name="yaw-rate-no-ay", model_name="YawRateObserver", u=(_STEER, *_WHEELS), y=(), z=(_YAW,),
    truth=("yaw_rate",),
    states=("yaw_rate_sensor", "sideslip_sensor", "ay_front_sensor", "ay_rear_sensor"),
    zero_at_standstill=True,
)
"""The seed's y = [] case: yaw rate from steering and wheel speeds alone (ay failed too)."""

MODAL = SensorKind(
    name="modal", model_name="ModalVelocityObserver",
    u=tuple(Port(f"damper_current_{c}", f"damper_current_{c}", "A", f"Damper current command {c}")
            for c in CORNERS),
    y=tuple(Port(f"stroke_{c}", f"stroke_{c}", "m", f"Damper stroke {c}, compression positive")
            for c in CORNERS),
    z=(Port("heave_velocity_virtual", "heave_velocity_reference", "m/s", "Body heave velocity, up positive"),
       Port("roll_rate_virtual", "roll_rate_reference", "rad/s", "Body roll rate"),
       Port("pitch_rate_virtual", "pitch_rate_reference", "rad/s", "Body pitch rate")),
    truth=("heave_velocity", "roll_rate", "pitch_rate"),
)
"""Chassis modal velocities from four damper strokes and the four damper currents."""

KINDS: dict[str, SensorKind] = {k.name: k for k in (YAW_RATE, YAW_RATE_NO_AY, MODAL)}


def kind(name: str) -> SensorKind:
    """The sensor kind called ``name``; a clear error for an unknown one."""
    try:
        return KINDS[name]
    except KeyError:
        raise ValueError(f"unknown virtual sensor {name!r}: choose one of {', '.join(KINDS)}") from None
