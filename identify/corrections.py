"""On-line corrections applied to an observer's inputs before its structure sees them.

``wheel_radius``: the rolling radius of a tyre drifts from the experiments' (wear, pressure, a new
tyre); 0.2 % between left and right is 2.5 deg/s of kinematic yaw rate at 120 km/h. While the car
drives straight the four wheels cover the same distance, so the observer learns one scale factor per
wheel that makes each wheel agree with its axle's mean, and multiplies the wheel speeds by it.

At every sample t, with ``w_i`` the four raw wheel speeds (fl, fr, rl, rr) and ``h`` the sample time:

1. ``count_t = count_{t-1} + 1`` if ``|steer_t| < steer_max`` else ``0`` (``count_{-1} = 0``);
2. ``v_t = radius * (w_fl + w_fr + w_rl + w_rr) / 4``; per axle ``m_front = (w_fl + w_fr) / 2``,
   ``m_rear = (w_rl + w_rr) / 2``;
3. the learning condition ``g_t`` holds when ``count_t >= round(hold / h)``, ``v_t > speed_min``,
   ``|ay_t| < ay_max`` (only when the observer has an ``ay`` input), every wheel within ``slip_max``
   of its axle's mean (``|w_i / m_axle - 1| < slip_max``: no wheel slips or locks) and the two axle
   means within ``slip_max`` of each other (``|m_front / m_rear - 1| < slip_max``);
4. when ``g_t``: ``s_i <- s_i + rate * (m_axle(i) / w_i - s_i)`` (``rate = h / time_constant``); the
   factors start at ``initial``;
5. the corrected wheel speed is ``w_i * clip(s_i, 1 - max_correction, 1 + max_correction)``.

The steps are causal and need only the previous count and the four factors as state; the Python
reference evaluates them vectorised (the update is an exponential average over the samples where
``g_t`` holds) and equals the sample-by-sample recursion to rounding.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy import signal

WHEELS = ("wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr")
STEER = "steering_wheel_angle"
AY = "ay"


class CorrectionError(ValueError):
    """A correction's definition is malformed; the message names the field."""


@dataclass(frozen=True)
class WheelRadiusCorrection:
    """Per-wheel scale factors learnt while driving straight (see the module docstring)."""

    steer_max: float = np.deg2rad(2.0)      # rad, steering-wheel angle
    hold: float = 1.0                        # s
    speed_min: float = 40.0 / 3.6            # m/s
    ay_max: float = 0.6                      # m/s2
    slip_max: float = 0.01                   # 1
    time_constant: float = 1.0               # s of straight driving
    max_correction: float = 0.02             # 1
    radius: float = 0.3                      # m
    initial: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)

    type = "wheel_radius"
    UNITS = {"steer_max": "rad", "hold": "s", "speed_min": "m/s", "ay_max": "m/s2", "slip_max": "1",
             "time_constant": "s", "max_correction": "1", "radius": "m", "initial": "1"}

    def __post_init__(self) -> None:
        for key in ("steer_max", "hold", "speed_min", "ay_max", "slip_max", "time_constant", "max_correction",
                    "radius"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and v >= 0):
                raise CorrectionError(f"corrections.wheel_radius.{key} = {v!r}: must be a finite number >= 0")
        if self.time_constant <= 0 or self.radius <= 0:
            raise CorrectionError("corrections.wheel_radius: time_constant and radius must be > 0")
        if len(self.initial) != 4 or not all(np.isfinite(v) and v > 0 for v in self.initial):
            raise CorrectionError("corrections.wheel_radius.initial: four positive factors (fl, fr, rl, rr)")

    # ---- evaluation -----------------------------------------------------------------------------
    def condition(self, x: np.ndarray, ports: Sequence[str], sample_time: float) -> np.ndarray:
        """The learning condition g_t (n,) of the port samples ``x`` (n, len(ports))."""
        col = {p: x[:, i] for i, p in enumerate(ports)}
        w = np.column_stack([col[p] for p in WHEELS])
        n = len(x)
        idx = np.arange(n)
        small = np.abs(col[STEER]) < self.steer_max
        last_break = np.maximum.accumulate(np.where(small, -1, idx))
        g = idx - last_break >= int(round(self.hold / sample_time))
        g &= self.radius * w.mean(axis=1) > self.speed_min
        if AY in col:
            g &= np.abs(col[AY]) < self.ay_max
        front, rear = w[:, :2].mean(axis=1), w[:, 2:].mean(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            axle = np.column_stack([front, front, rear, rear])
            g &= np.all(np.abs(w / axle - 1.0) < self.slip_max, axis=1)
            g &= np.abs(front / rear - 1.0) < self.slip_max
        return g

    def factors(self, x: np.ndarray, ports: Sequence[str], sample_time: float) -> np.ndarray:
        """The learnt (unclipped) factors s_t (n, 4) after the update of each sample."""
        self.check_ports(ports)
        x = np.asarray(x, float)
        g = self.condition(x, ports, sample_time)
        s0 = np.asarray(self.initial, float)
        out = np.tile(s0, (len(x), 1))
        k = np.flatnonzero(g)
        if k.size:
            col = {p: i for i, p in enumerate(ports)}
            w = x[k][:, [col[p] for p in WHEELS]]
            axle = np.repeat(np.column_stack([w[:, :2].mean(axis=1), w[:, 2:].mean(axis=1)]), 2, axis=1)
            r = axle / w
            a = sample_time / self.time_constant
            s = signal.lfilter([a], [1.0, a - 1.0], r, axis=0, zi=((1.0 - a) * s0)[None, :])[0]
            # hold each learnt value until the next learning sample
            last = np.maximum.accumulate(np.where(g, np.arange(len(x)), -1))
            pos = np.cumsum(g) - 1
            has = last >= 0
            out[has] = s[pos[has]]
        return out

    def apply(self, x: np.ndarray, ports: Sequence[str], sample_time: float) -> np.ndarray:
        """The port samples with the wheel speeds corrected."""
        x = np.array(x, float, copy=True)
        s = np.clip(self.factors(x, ports, sample_time), 1.0 - self.max_correction, 1.0 + self.max_correction)
        idx = [list(ports).index(p) for p in WHEELS]
        x[:, idx] *= s
        return x

    def check_ports(self, ports: Sequence[str]) -> None:
        missing = [p for p in (*WHEELS, STEER) if p not in ports]
        if missing:
            raise CorrectionError(f"corrections.wheel_radius needs input(s) {', '.join(missing)}")

    # ---- serialisation --------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["initial"] = list(self.initial)
        return {"type": self.type, **{k: float(v) if k != "initial" else v for k, v in d.items()},
                "units": dict(self.UNITS)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "corrections[0]") -> WheelRadiusCorrection:
        known = set(cls.__dataclass_fields__)
        kw: dict[str, Any] = {}
        for key, v in d.items():
            if key in ("type", "units"):
                continue
            if key not in known:
                raise CorrectionError(f"{where}.{key}: unknown parameter of wheel_radius")
            if key == "initial":
                if not isinstance(v, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                      for x in v):
                    raise CorrectionError(f"{where}.initial: must be a list of four numbers")
                v = tuple(float(x) for x in v)
            elif not isinstance(v, (int, float)) or isinstance(v, bool):
                raise CorrectionError(f"{where}.{key}: must be a number")
            kw[key] = v
        try:
            return cls(**kw)
        except CorrectionError as exc:
            raise CorrectionError(f"{where}: {exc}") from None


CORRECTIONS = {WheelRadiusCorrection.type: WheelRadiusCorrection}


def from_dict(d: Any, where: str) -> WheelRadiusCorrection:
    if not isinstance(d, Mapping):
        raise CorrectionError(f"{where}: must be an object")
    t = d.get("type")
    if t not in CORRECTIONS:
        raise CorrectionError(f"{where}.type = {t!r}: one of {', '.join(CORRECTIONS)}")
    return CORRECTIONS[t].from_dict(d, where)


def step(correction: WheelRadiusCorrection, state: dict[str, Any], x: np.ndarray, ports: Sequence[str],
         sample_time: float) -> np.ndarray:
    """One sample of the recursion as the C engine runs it (``state``: ``count``, ``s``), for checking
    the vectorised form; returns the corrected ports."""
    col = {p: float(x[i]) for i, p in enumerate(ports)}
    w = np.array([col[p] for p in WHEELS])
    state["count"] = state.get("count", 0) + 1 if abs(col[STEER]) < correction.steer_max else 0
    s = state.setdefault("s", np.asarray(correction.initial, float).copy())
    front, rear = (w[0] + w[1]) / 2, (w[2] + w[3]) / 2
    axle = np.array([front, front, rear, rear])
    g = (state["count"] >= int(round(correction.hold / sample_time))
         and correction.radius * w.mean() > correction.speed_min
         and (AY not in col or abs(col[AY]) < correction.ay_max)
         and rear != 0 and bool(np.all(axle != 0))
         and bool(np.all(np.abs(w / axle - 1.0) < correction.slip_max))
         and abs(front / rear - 1.0) < correction.slip_max)
    if g:
        s += sample_time / correction.time_constant * (axle / w - s)
    out = np.array(x, float, copy=True)
    idx = [list(ports).index(p) for p in WHEELS]
    out[idx] = w * np.clip(s, 1 - correction.max_correction, 1 + correction.max_correction)
    return out
