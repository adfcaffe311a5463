"""The FMUs' Enumeration types as Python IntEnums, read from the packaged source
model descriptions (modelDescription/<Model>.xml, ``<TypeDefinitions>``): the one
place each mode or code is declared. The build generates the C enums in
model_vars.h from the same XML, so Python, C and the FMU's model description
cannot disagree. A member is the item's name in upper case
(``stuck_value`` -> ``FaultType.STUCK_VALUE``); on the command line it is written
in lower case with dashes (``stuck-value``)."""

from __future__ import annotations

from enum import IntEnum

from .model_description import load_source


def enumeration(model: str, type_name: str) -> type[IntEnum]:
    """The IntEnum of the SimpleType ``type_name`` declared in modelDescription/<model>.xml."""
    en = load_source(model).enumerations.get(type_name)
    if en is None:
        raise KeyError(f"{model}.xml declares no Enumeration type {type_name!r}")
    cls = IntEnum(type_name, [(i.name.upper(), i.value) for i in en.items], module=__name__)  # type: ignore[misc]
    cls.__doc__ = f"{model}: {en.description}. " + "; ".join(
        f"{i.name.upper()} = {i.value}: {i.description}" for i in en.items)
    return cls


def cli_name(member: IntEnum) -> str:
    """How the command line writes a member: FaultType.STUCK_VALUE -> 'stuck-value'."""
    return member.name.lower().replace("_", "-")


def cli_choices(enum: type[IntEnum]) -> dict[str, IntEnum]:
    """Command-line name -> member, in the order of the values."""
    return {cli_name(m): m for m in sorted(enum, key=int)}


FaultType = enumeration("FaultInjector", "FaultType")
YawRateSource = enumeration("EspController", "YawRateSource")
MonitorReference = enumeration("EspController", "MonitorReference")
SkyhookMode = enumeration("SkyhookController", "SkyhookMode")
SteeringMode = enumeration("Driver", "SteeringMode")
PathController = enumeration("Driver", "PathController")
