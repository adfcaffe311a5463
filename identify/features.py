"""Features of a direct virtual sensor: simple, documented formulas of its input ports that an
observer (the Python reference and the C engine alike) computes at every sample before lagging.

Each :class:`Feature` is one of three operations (the only ones a spec may use):

- ``input``: the port itself, ``f = x[port]``;
- ``linear``: a weighted sum of ports, ``f = sum_i weights[i] * x[ports[i]]`` (wheel-speed
  differences, the speed from the mean of the rear wheels times the nominal radius, ...);
- ``product``: the product of two features defined before it, ``f = f[a] * f[b]`` (steering x speed);
- ``abs``: the magnitude of a feature defined before it, ``f = |f[a]|``;
- ``ratio``: ``f = f[a] / max(f[b], weights[0])`` of two features defined before it (``weights[0] > 0``
  keeps the denominator away from zero);
- ``filter``: a first-order recursive filter of a feature ``g`` defined before it,
  ``f_t = weights[0] * f_{t-1} + weights[1] * g_t + weights[2] * g_{t-1}`` with ``f_{-1} = g_{-1} = 0``
  (the one feature with a state; ``|weights[0]| < 1``): a leaky integral with ``(exp(-h / tau), h, 0)``,
  a low-passed derivative with ``(a, (1 - a) / h, -(1 - a) / h)``, ``a = exp(-h / tau)``. An optional
  fourth weight 1 starts it in the steady state of the first sample instead (``g_{-1} = g_0``, ``f_{-1}``
  the filter's steady response to ``g_0``; 0, or no fourth weight: at rest): a derivative or a high-pass
  then starts at 0 whatever the level of ``g``, so that a sensor's offset (a stroke sensor's zero, the
  static stroke of a payload) gives no start-up transient;
- ``digressive``: the shape of a digressive damper curve of a feature ``v`` defined before it,
  ``f = v * (weights[0] + (1 - weights[0]) / (1 + |v| / weights[1]))`` (digressivity in (0, 1], knee
  velocity > 0), as in the plant's damper map (``fmu_src/common/vs_damper.c``).

Every feature belongs to a ``group``: ``u`` (lagged ``nu`` samples), ``y`` (lagged ``ny``), ``b`` (in the
regressor at its current sample only, lag 0: the terms of a filter bank, whose filters are their memory)
or ``s`` (computed for a schedule or the validity domain only, not in the regressor: lag -1). Group
``b`` holds unit-gain first-order low-passes only (weights ``(a, 1 - a, 0)``), which stay within their
source's range: the validity domain leaves them out (its sources are in it). After a source has left
its range and come back, ``valid`` is true again at once while the low-passes still remember the
excursion for about three time constants.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import signal

from .signals import SensorKind

OPS = ("input", "linear", "product", "abs", "ratio", "filter", "digressive")
ON_FEATURES = ("product", "abs", "ratio", "filter", "digressive")
GROUPS = ("u", "y", "b", "s")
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
        if self.group not in GROUPS:
            raise FeatureError(f"{where}: group {self.group!r} must be 'u', 'y', 'b' or 's'")
        need = {"input": 1, "product": 2, "abs": 1, "ratio": 2, "filter": 1, "digressive": 1}.get(self.op)
        if need is not None and len(self.args) != need:
            raise FeatureError(f"{where}: op {self.op!r} takes {need} argument(s), got {len(self.args)}")
        if self.op == "linear" and (not self.args or len(self.weights) != len(self.args)):
            raise FeatureError(f"{where}: op 'linear' needs one weight per argument")
        if self.op == "ratio" and (len(self.weights) != 1 or not self.weights[0] > 0):
            raise FeatureError(f"{where}: op 'ratio' needs one weight, the denominator's floor > 0")
        if self.op == "filter" and (len(self.weights) not in (3, 4) or not abs(self.weights[0]) < 1
                                    or len(self.weights) == 4 and self.weights[3] not in (0.0, 1.0)):
            raise FeatureError(f"{where}: op 'filter' needs three weights (pole, b0, b1), |pole| < 1, and "
                               "optionally a fourth, its start: 0 at rest, 1 in the steady state of the first sample")
        if self.op == "digressive" and (len(self.weights) != 2 or not 0 < self.weights[0] <= 1
                                        or not self.weights[1] > 0):
            raise FeatureError(f"{where}: op 'digressive' needs two weights, digressivity in (0, 1] and knee > 0")
        if not all(np.isfinite(self.weights)):
            raise FeatureError(f"{where}: weights must be finite")
        if self.group == "b" and not (self.op == "filter" and 0.0 <= self.weights[0] < 1.0 and self.weights[2] == 0.0
                                      and abs(self.weights[1] - (1.0 - self.weights[0])) <= 1e-12):
            raise FeatureError(f"{where}: group 'b' holds unit-gain first-order low-passes only: op 'filter' "
                               "with weights (a, 1 - a, 0), 0 <= a < 1")

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"name": self.name, "op": self.op, "args": list(self.args), "group": self.group,
                             "unit": self.unit, "description": self.description}
        if self.op in ("linear", "ratio", "filter", "digressive"):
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
            elif f.op == "filter":
                out[f.name] = filter_feature(f.weights, out[f.args[0]])
            elif f.op == "digressive":
                v = out[f.args[0]]
                r, knee = f.weights
                out[f.name] = v * (r + (1.0 - r) / (1.0 + np.abs(v) / knee))
            else:
                out[f.name] = out[f.args[0]] / np.maximum(out[f.args[1]], f.weights[0])
        return np.column_stack([out[n] for n in self.names]) if self.features else np.zeros((len(x), 0))

    def lags(self, nu: int, ny: int) -> tuple[int, ...]:
        return tuple({"y": ny, "u": nu, "b": 0}.get(f.group, -1) for f in self.features)

    def to_list(self) -> list[dict[str, Any]]:
        return [f.to_dict() for f in self.features]

    @classmethod
    def from_list(cls, ports: Sequence[str], items: Any, where: str = "features") -> FeatureSet:
        if not isinstance(items, list):
            raise FeatureError(f"{where}: must be a list")
        return cls(tuple(ports), tuple(Feature.from_dict(d, f"{where}[{i}]") for i, d in enumerate(items)))


def filter_feature(weights: Sequence[float], g: np.ndarray) -> np.ndarray:
    """The ``filter`` op over the samples ``g``: at rest, or (``weights[3] == 1``) started in the steady
    state of ``g[0]`` (scipy's ``lfilter_zi``: ``f_{-1}`` and ``g_{-1} = g_0`` such that ``f_0`` is the
    filter's steady response to ``g_0``)."""
    b, a = [weights[1], weights[2]], [1.0, -weights[0]]
    if len(weights) < 4 or weights[3] == 0.0 or not len(g):
        return signal.lfilter(b, a, g)
    return signal.lfilter(b, a, g, zi=signal.lfilter_zi(b, a) * g[0])[0]


def raw_features(kind: SensorKind) -> FeatureSet:
    """One ``input`` feature per port of ``kind`` (the plain DVS regressor)."""
    ports = tuple(p.name for p in kind.inputs)
    feats = [Feature(p.name, "input", (p.name,), group="y" if p in kind.y else "u", unit=p.unit,
                     description=p.description) for p in kind.inputs]
    return FeatureSet(ports, tuple(feats))


YAW_BANK_TAUS = (0.05, 0.1, 0.2, 0.4, 0.8)
"""Time constants [s] of the low-pass bank of :func:`yaw_features` (``bank=True``): from the wheel-speed
sensors' lag to beyond the yaw and roll responses of a car at speed (0.1 to 0.5 s)."""


def low_pass(source: str, tau: float, sample_time: float, unit: str = "") -> Feature:
    """``source`` (of ``unit``) through a first-order low-pass of unit gain at zero frequency (``tau`` [s]),
    group ``b``, started in the steady state of the first sample (as the lags start filled with it)."""
    a = float(np.exp(-sample_time / tau))
    return Feature(f"low_pass_{source}_{tau:g}", "filter", (source,), (a, 1.0 - a, 0.0, 1.0), group="b",
                   unit=unit, description=f"{source} low-passed ({tau:g} s)")


def yaw_features(kind: SensorKind, radius: float = NOMINAL_RADIUS, bank: bool = False,
                 taus: Sequence[float] = YAW_BANK_TAUS, sample_time: float = 0.005) -> FeatureSet:
    """The plain inputs plus the kinematics of a turn: wheel-speed differences per axle, the speed
    (mean rear wheel speed x ``radius``) and steering x speed.

    ``bank``: also a bank of first-order low-passes (time constants ``taus``) of steering x speed, the
    steering angle and both axles' wheel-speed differences, each in the regressor at its current
    sample (group ``b``). The lags of the inputs reach ``nu`` samples back (0.15 s at 30); the bank
    gives the regression the longer memory of a car's yaw response (the single-track model's states:
    the steady gain of a step steer, the load transfer that lags the turn and shifts the wheels'
    rolling radii). It is not in the default search: better in open loop, worse in closed loop at
    the grip limit (:func:`.select.default_candidates`)."""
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
    if not bank:
        return FeatureSet(ports, base.features + extra)
    sources = ["steer_speed", "steering_wheel_angle", "rear_difference", "front_difference"]
    units = {f.name: f.unit for f in base.features + extra}
    lows = tuple(low_pass(src, tau, sample_time, units[src]) for src in sources for tau in taus)
    return FeatureSet(ports, base.features + extra + lows)


MODAL_INTEGRAL_TIME = 20.0
"""Time constant [s] of the leaky integrals in :func:`modal_features` (far below the 0.2 Hz band)."""
MODAL_DERIVATIVE_TIME = 0.01
"""Time constant [s] of the low-pass on the stroke rates in :func:`modal_features`."""
NOMINAL_DIGRESSIVITY, NOMINAL_KNEE = 0.5, 0.15
"""The damper curve's shape (the plant's defaults): digressivity [1] and knee velocity [m/s]."""


def damper_terms(corner: str, current: str, derivative_time: float, sample_time: float,
                 rate_group: str = "s", steady_start: bool = False) -> list[Feature]:
    """The damper force's terms at ``corner``: the stroke rate (the derivative of ``stroke_<corner>``,
    low-passed with ``derivative_time`` [s]; in ``rate_group``; with ``steady_start`` it starts at 0
    whatever the stroke's level), its digressive shape d, |d|, and d and |d| times the feature
    ``current``."""
    s, h = f"stroke_{corner}", sample_time
    a_d = float(np.exp(-h / derivative_time))
    rate, shape, shape_abs = f"stroke_rate_{corner}", f"damper_shape_{corner}", f"damper_shape_abs_{corner}"
    start = (1.0,) if steady_start else ()
    return [
        Feature(rate, "filter", (s,), (a_d, (1 - a_d) / h, -(1 - a_d) / h) + start, group=rate_group,
                unit="m/s", description=f"d/dt {s}, low-passed ({derivative_time:g} s)"),
        Feature(shape, "digressive", (rate,), (NOMINAL_DIGRESSIVITY, NOMINAL_KNEE),
                group="s", unit="m/s", description=f"digressive shape of {rate}"),
        Feature(shape_abs, "abs", (shape,), group="s", unit="m/s", description=f"|{shape}|"),
        Feature(f"damper_shape_current_{corner}", "product", (shape, current), group="s", unit="m/s.A",
                description=f"{shape} x {current}"),
        Feature(f"damper_shape_abs_current_{corner}", "product", (shape_abs, current), group="s",
                unit="m/s.A", description=f"{shape_abs} x {current}"),
    ]


def modal_features(kind: SensorKind, sample_time: float = 0.005) -> FeatureSet:
    """The plain inputs plus, per corner, what the suspension forces make of the body velocity. The body
    velocity is the integral of the spring and damper forces over the sprung mass: k s + F(ds/dt, i),
    with F a digressive curve whose slope the current sets (softer in rebound than in compression).
    So per corner: the stroke rate v (low-passed derivative), its digressive shape d, |d| (the
    compression/rebound asymmetry), d x current and |d| x current, and the leaky integrals of the
    stroke and of those four; the regression finds the stiffnesses and damping rates."""
    base = raw_features(kind)
    corners = [c for c in ("fl", "fr", "rl", "rr")
               if {f"stroke_{c}", f"damper_current_{c}"} <= set(base.ports)]
    h = sample_time
    a_i = float(np.exp(-h / MODAL_INTEGRAL_TIME))
    integral = (a_i, h, 0.0)
    extra: list[Feature] = []
    for c in corners:
        s, i = f"stroke_{c}", f"damper_current_{c}"
        extra += damper_terms(c, i, MODAL_DERIVATIVE_TIME, h)
        for src in (s, f"damper_shape_{c}", f"damper_shape_abs_{c}", f"damper_shape_current_{c}",
                    f"damper_shape_abs_current_{c}"):
            extra.append(Feature(f"integral_{src}", "filter", (src,), integral, unit="",
                                 description=f"leaky integral of {src} ({MODAL_INTEGRAL_TIME:g} s)"))
    return FeatureSet(base.ports, base.features + tuple(extra))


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
