"""ISO 3888-2 obstacle-avoidance lane change: the coned course and the cone-hit check.

Course (x forward from the course entry, y left, the car enters centred on y = 0): five sections of
12 / 13.5 / 11 / 12.5 / 12 m (61 m). Sections 1, 3 and 5 are coned lanes of widths 1.1 w + 0.25,
w + 1 and 1.3 w + 0.25 (at least 3 m) for a vehicle width w; lane 3's right edge lies 1 m left of lane 1's
left edge; lane 5 shares lane 1's right edge. Sections 2 and 4 are free transitions.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np
import pandas as pd
from scipy import optimize

from ._signals import signals

SECTION_LENGTHS = (12.0, 13.5, 11.0, 12.5, 12.0)
"""Lengths of the five ISO 3888-2 sections [m]."""


@dataclass(frozen=True)
class Gate:
    """A coned lane: from x_start to x_end [m], between the right and left boundaries y [m]."""

    name: str
    x_start: float
    x_end: float
    right: float
    left: float

    @property
    def width(self) -> float:
        """Lane width [m]."""
        return self.left - self.right

    @property
    def centre(self) -> float:
        """Lateral position of the lane centre [m]."""
        return 0.5 * (self.left + self.right)


def smoothstep(s: np.ndarray) -> np.ndarray:
    """Quintic 0 -> 1 blend 10 s^3 - 15 s^4 + 6 s^5 of s clipped to [0, 1] (zero slope and curvature at ends)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


@dataclass(frozen=True)
class LaneChangeCourse:
    """An ISO 3888-2 course for ``vehicle_width`` [m] starting at x = ``entry`` [m]."""

    vehicle_width: float
    entry: float
    gates: tuple[Gate, Gate, Gate]

    @property
    def end(self) -> float:
        """x of the course exit [m]."""
        return self.gates[-1].x_end

    def centre_line(self, x: np.ndarray, margin: float = 0.5) -> np.ndarray:
        """Reference y [m] at x [m]: the lane centres joined by quintic blends (C2: curvature continuous).

        Each blend is centred on its transition section and reaches ``margin`` (a fraction) of the
        way into the lanes' slack (lane half-width less half the vehicle width) where the coned
        sections begin and end, so it is longer, and gentler, than the free section alone.
        """
        y = np.full_like(np.asarray(x, dtype=float), self.gates[0].centre)
        for a, b in zip(self.gates[:-1], self.gates[1:]):
            jump = b.centre - a.centre
            slack = margin * 0.5 * (min(a.width, b.width) - self.vehicle_width)
            gap = b.x_start - a.x_end
            s_edge = _inverse_smoothstep(slack / abs(jump)) if slack > 0 else 0.0
            overlap = s_edge * gap / (1.0 - 2.0 * s_edge)
            y = y + jump * smoothstep((x - a.x_end + overlap) / (gap + 2.0 * overlap))
        return y


def _inverse_smoothstep(value: float) -> float:
    """s in [0, 0.5] with smoothstep(s) = value (value in [0, 0.5])."""
    return float(optimize.brentq(lambda s: float(smoothstep(np.array(s))) - value, 0.0, 0.5))


def iso3888_2_course(vehicle_width: float = 1.75, entry: float = 30.0) -> LaneChangeCourse:
    """The ISO 3888-2 course for a vehicle of width ``vehicle_width`` [m], entry at x = ``entry`` [m]."""
    if not vehicle_width > 0:
        raise ValueError(f"vehicle_width: must be > 0 m, got {vehicle_width!r}")
    w = float(vehicle_width)
    edges = entry + np.concatenate(([0.0], np.cumsum(SECTION_LENGTHS)))
    half1 = 0.5 * (1.1 * w + 0.25)
    right3 = half1 + 1.0
    lane1 = Gate("lane 1", edges[0], edges[1], -half1, half1)
    lane3 = Gate("lane 3", edges[2], edges[3], right3, right3 + w + 1.0)
    lane5 = Gate("lane 5", edges[4], edges[5], -half1, -half1 + max(1.3 * w + 0.25, 3.0))
    return LaneChangeCourse(w, float(entry), (lane1, lane3, lane5))


@dataclass(frozen=True)
class Footprint:
    """The car seen from above: a rectangle length x width [m], the CoG cog_to_front [m] behind its front."""

    length: float = 4.25
    width: float = 1.75
    cog_to_front: float = 1.9

    def outline(self, per_side: int = 9) -> np.ndarray:
        """Points on the rectangle's perimeter in the body frame (x forward, y left) [m], shape (P, 2)."""
        front, rear, half = self.cog_to_front, self.cog_to_front - self.length, 0.5 * self.width
        s = np.linspace(0.0, 1.0, per_side, endpoint=False)
        corners = np.array([[front, half], [rear, half], [rear, -half], [front, -half], [front, half]])
        return np.concatenate([a + s[:, None] * (b - a) for a, b in zip(corners[:-1], corners[1:])])


@dataclass(frozen=True)
class ConeCheck:
    """Result of the cone-hit check.

    Attributes:
        hit: some point of the car crossed a lane boundary inside a coned section.
        hits: samples with a crossing, per gate name.
        max_violation: largest distance beyond a boundary [m] (0 when clean).
        first_hit_time: time of the first crossing [s] (nan when clean).
        completed: the car's rear passed the course exit.
    """

    hit: bool
    hits: dict[str, int]
    max_violation: float
    first_hit_time: float
    completed: bool

    UNITS: ClassVar[Mapping[str, str]] = MappingProxyType({"max_violation": "m", "first_hit_time": "s", "hits": "1"})


def cone_check(
    log: pd.DataFrame,
    course: LaneChangeCourse,
    footprint: Footprint | None = None,
    columns: tuple[str, str, str] = ("x", "y", "yaw"),
) -> ConeCheck:
    """Did the car stay inside the lanes? ``log`` has time [s], x, y [m] of the CoG and yaw [rad]."""
    shape = footprint if footprint is not None else Footprint(width=course.vehicle_width)
    sig = signals(log, columns)
    x, y, yaw = (sig[c] for c in columns)
    body = shape.outline()
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    px = x[:, None] + c * body[:, 0] - s * body[:, 1]
    py = y[:, None] + s * body[:, 0] + c * body[:, 1]
    per_sample = np.zeros(x.size)
    hits: dict[str, int] = {}
    for gate in course.gates:
        inside = (px >= gate.x_start) & (px <= gate.x_end)
        beyond = np.where(inside, np.maximum(py - gate.left, gate.right - py), 0.0).clip(min=0.0).max(axis=1)
        hits[gate.name] = int((beyond > 0).sum())
        per_sample = np.maximum(per_sample, beyond)
    hit_rows = np.flatnonzero(per_sample > 0)
    return ConeCheck(
        hit=bool(hit_rows.size),
        hits=hits,
        max_violation=float(per_sample.max()),
        first_hit_time=float(sig.time[hit_rows[0]]) if hit_rows.size else float("nan"),
        completed=bool((px.min(axis=1) > course.end).any()),
    )
