"""Features of a direct virtual sensor: simple, documented formulas of its input ports that an
observer (the Python reference and the C engine alike) computes at every sample before lagging.

Each :class:`Feature` is one of three operations (the only ones a spec may use):

- ``input``: the port itself, ``f = x[port]``;
- ``linear``: a weighted sum of ports, ``f = sum_i weights[i] * x[ports[i]]`` (wheel-speed
  differences, the speed from the mean of the rear wheels times the nominal radius, ...);
- ``product``: the product of two features defined before it, ``f = f[a] * f[b]`` (steering x speed);
- ``abs``: the magnitude of a feature defined before it, ``f = |f[a]|``;
- ``ratio``: ``f = f[a] / max(f[b], weights[0])`` of two features defined before it (``weights[0] > 0``
  keeps the denominator away from zero).

Every feature belongs to a ``group``: ``u`` (lagged ``nu`` samples), ``y`` (lagged ``ny``) or ``s``
(computed for a schedule or the validity domain only, not in the regressor: lag -1).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .signals import SensorKind

OPS = ("input", "linear", "product", "abs", "ratio")
ON_FEATURES = ("product", "abs", "ratio")
NOMINAL_RADIUS = 0.3
"""Nominal rolling radius [m] that turns the mean rear wheel speed into a vehicle speed."""


class FeatureError(ValueError):
    """A feature definition is malformed; the message names the feature and the field."""


@dataclass(frozen=True)
class Feature:
    """One feature: ``op`` applied to ``args`` (port names, or feature names for ``product``)."""

    name: str
    op: str
    args: tuple[str, ...]
    weights: tuple[float, ...] = ()
    group: str = "u"
    unit: str = ""
    description: str = ""

    def __post_init__(self) -> None:
        where = f"feature {self.name!r}"
        if self.op not in OPS:
            raise FeatureError(f"{where}: op {self.op!r} is not one of {', '.join(OPS)}")
        if self.group not in ("u", "y", "s"):
            raise FeatureError(f"{where}: group {self.group!r} must be 'u', 'y' or 's'")
        need = {"input": 1, "product": 2, "abs": 1, "ratio": 2}.get(self.op)
        if need is not None and len(self.args) != need:
            raise FeatureError(f"{where}: op {self.op!r} takes {need} argument(s), got {len(self.args)}")
        if self.op == "linear" and (not self.args or len(self.weights) != len(self.args)):
            raise FeatureError(f"{where}: op 'linear' needs one weight per argument")
        if self.op == "ratio" and (len(self.weights) != 1 or not self.weights[0] > 0):
            raise FeatureError(f"{where}: op 'ratio' needs one weight, the denominator's floor > 0")
        if not all(np.isfinite(self.weights)):
            raise FeatureError(f"{where}: weights must be finite")

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"name": self.name, "op": self.op, "args": list(self.args), "group": self.group,
                             "unit": self.unit, "description": self.description}
        if self.op in ("linear", "ratio"):
            d["weights"] = [float(w) for w in self.weights]
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "feature") -> Feature:
        if not isinstance(d, Mapping):
            raise FeatureError(f"{where}: must be an object")
        for key in ("name", "op", "args"):
            if key not in d:
                raise FeatureError(f"{where}: missing field {key!r}")
        args, weights = d["args"], d.get("weights", [])
        if not isinstance(args, list) or not all(isinstance(a, str) for a in args):
            raise FeatureError(f"{where}.args: must be a list of names")
        if not isinstance(weights, list) or not all(isinstance(w, (int, float)) and not isinstance(w, bool)
                                                    for w in weights):
            raise FeatureError(f"{where}.weights: must be a list of numbers")
        return cls(name=str(d["name"]), op=str(d["op"]), args=tuple(args), weights=tuple(float(w) for w in weights),
                   group=str(d.get("group", "u")), unit=str(d.get("unit", "")),
                   description=str(d.get("description", "")))


@dataclass(frozen=True)
class FeatureSet:
    """An ordered list of features of the ports ``ports``."""

    ports: tuple[str, ...]
    features: tuple[Feature, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        known = set(self.ports)
        names: set[str] = set()
        for f in self.features:
            if f.name in names or f.name in known and f.op != "input":
                raise FeatureError(f"feature {f.name!r}: name used twice")
            pool = names if f.op in ON_FEATURES else known
            bad = [a for a in f.args if a not in pool]
            if bad:
                what = "features defined before it" if f.op in ON_FEATURES else "input ports"
                raise FeatureError(f"feature {f.name!r}: argument(s) {', '.join(bad)} are not {what}")
            names.add(f.name)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.features)

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        """The features (n, k) of the port samples ``x`` (n, len(ports))."""
        x = np.asarray(x, float)
        col = {p: x[:, i] for i, p in enumerate(self.ports)}
        out: dict[str, np.ndarray] = {}
        for f in self.features:
            if f.op == "input":
                out[f.name] = col[f.args[0]]
            elif f.op == "linear":
                out[f.name] = sum(w * col[a] for a, w in zip(f.args, f.weights))
            elif f.op == "product":
                out[f.name] = out[f.args[0]] * out[f.args[1]]
            elif f.op == "abs":
                out[f.name] = np.abs(out[f.args[0]])
            else:
                out[f.name] = out[f.args[0]] / np.maximum(out[f.args[1]], f.weights[0])
        return np.column_stack([out[n] for n in self.names]) if self.features else np.zeros((len(x), 0))

    def lags(self, nu: int, ny: int) -> tuple[int, ...]:
        return tuple({"y": ny, "u": nu}.get(f.group, -1) for f in self.features)

    def to_list(self) -> list[dict[str, Any]]:
        return [f.to_dict() for f in self.features]

    @classmethod
    def from_list(cls, ports: Sequence[str], items: Any, where: str = "features") -> FeatureSet:
        if not isinstance(items, list):
            raise FeatureError(f"{where}: must be a list")
        return cls(tuple(ports), tuple(Feature.from_dict(d, f"{where}[{i}]") for i, d in enumerate(items)))


def raw_features(kind: SensorKind) -> FeatureSet:
    """One ``input`` feature per port of ``kind`` (the plain DVS regressor)."""
    ports = tuple(p.name for p in kind.inputs)
    feats = [Feature(p.name, "input", (p.name,), group="y" if p in kind.y else "u", unit=p.unit,
                     description=p.description) for p in kind.inputs]
    return FeatureSet(ports, tuple(feats))


def yaw_features(kind: SensorKind, radius: float = NOMINAL_RADIUS) -> FeatureSet:
    """The plain inputs plus the kinematics of a turn: wheel-speed differences per axle, the speed
    (mean rear wheel speed x ``radius``) and steering x speed."""
    base = raw_features(kind)
    ports = base.ports
    if not {"wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr",
            "steering_wheel_angle"} <= set(ports):
        return base
    extra = (
        Feature("rear_difference", "linear", ("wheel_speed_rr", "wheel_speed_rl"), (1.0, -1.0), unit="rad/s",
                description="wheel_speed_rr - wheel_speed_rl"),
        Feature("front_difference", "linear", ("wheel_speed_fr", "wheel_speed_fl"), (1.0, -1.0), unit="rad/s",
                description="wheel_speed_fr - wheel_speed_fl"),
        Feature("speed", "linear", ("wheel_speed_rl", "wheel_speed_rr"), (radius / 2, radius / 2), unit="m/s",
                description=f"{radius:g} m x (wheel_speed_rl + wheel_speed_rr) / 2"),
        Feature("steer_speed", "product", ("steering_wheel_angle", "speed"), unit="rad m/s",
                description="steering_wheel_angle x speed"),
    )
    return FeatureSet(ports, base.features + extra)


def with_slip(features: FeatureSet) -> FeatureSet:
    """``features`` with ``slip``: the mismatch of the axles' wheel speeds,
    ``|w_fl + w_fr - w_rl - w_rr| / max(w_fl + w_fr + w_rl + w_rr, 4 rad/s)`` (0 when no wheel slips;
    braking, ABS and the ESP's interventions raise it)."""
    if "slip" in features.names:
        return features
    wheels = ("wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr")
    if not set(wheels) <= set(features.ports):
        raise FeatureError("slip: needs the four wheel speeds")
    extra = (
        Feature("axle_mismatch", "linear", wheels, (1.0, 1.0, -1.0, -1.0), group="s",
                unit="rad/s", description="wheel_speed_fl + wheel_speed_fr - wheel_speed_rl - wheel_speed_rr"),
        Feature("wheel_sum", "linear", wheels, (1.0, 1.0, 1.0, 1.0), group="s", unit="rad/s",
                description="wheel_speed_fl + wheel_speed_fr + wheel_speed_rl + wheel_speed_rr"),
        Feature("axle_mismatch_abs", "abs", ("axle_mismatch",), group="s", unit="rad/s",
                description="|axle_mismatch|"),
        Feature("slip", "ratio", ("axle_mismatch_abs", "wheel_sum"), (4.0,), group="s", unit="1",
                description="axle_mismatch_abs / max(wheel_sum, 4 rad/s)"),
    )
    return FeatureSet(features.ports, features.features + extra)
