"""A reference path through the coned lanes of a lane change that keeps the whole car inside them.

The path y(x) on a grid minimises the peak curvature (plus ``rate_length`` times the peak rate of
change of curvature, so the steering can follow it, plus ``total_weight`` times the total turning,
so it runs straight wherever the lanes do not ask for a turn) subject to every point of the car's
outline staying ``margin`` inside each coned lane while it is in it. The body is taken to point
into the turn by its expected sideslip (:func:`body_yaw`: proportional to the path's lateral
acceleration at ``speed`` a little earlier), give or take ``sideslip``. With small-angle
linearisation about the previous iterate this is a linear programme (HiGHS); a few iterations
settle it. The path starts straight on y = 0 and ends straight.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import optimize, sparse

from ..metrics.iso3888 import Footprint, LaneChangeCourse


@dataclass(frozen=True)
class PathPlan:
    """Settings of :func:`plan_lane_change` (lengths in m, angles in rad)."""

    margin: float = 0.06        # clearance of the car's outline from every lane edge
    sideslip: float = 0.015     # the body may point this far either side of its expected heading,
    sideslip_per_ay: float = 0.0055  # the path's heading plus this much per m/s^2 of lateral
    sideslip_lag: float = 0.25  # acceleration (to the left positive) sideslip_lag before [s]
    speed: float = 60.0 / 3.6   # for the lateral acceleration of the path [m/s]
    rate_length: float = 3.0    # weight of the peak curvature rate against the peak curvature
    total_weight: float = 0.02  # weight of the total turning (integral of |curvature|, rad) against it
    dx: float = 0.5             # grid spacing
    lead: float = 15.0          # the path is planned from this far before the entry ...
    tail: float = 15.0          # ... to this far after the exit
    iterations: int = 2

    def __post_init__(self) -> None:
        for name in ("margin", "sideslip", "sideslip_per_ay", "sideslip_lag", "rate_length", "total_weight"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"PathPlan.{name} = {getattr(self, name)!r} must be >= 0")
        for name in ("dx", "lead", "tail"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"PathPlan.{name} = {getattr(self, name)!r} must be > 0 m")
        if not self.speed > 0.0:
            raise ValueError(f"PathPlan.speed = {self.speed!r} must be > 0 m/s")
        if self.iterations < 1:
            raise ValueError(f"PathPlan.iterations = {self.iterations!r} must be >= 1")


class PathPlanningError(ValueError):
    """No path keeps the car inside the lanes with the requested margin."""


def _differences(n: int, dx: float) -> tuple[sparse.csr_matrix, sparse.csr_matrix, sparse.csr_matrix]:
    """First (central), second and third derivative operators on an n-point grid (interior rows)."""
    d1 = sparse.diags([-1.0, 1.0], [-1, 1], shape=(n, n), format="csr") / (2.0 * dx)
    d2 = sparse.diags([1.0, -2.0, 1.0], [0, 1, 2], shape=(n - 2, n), format="csr") / dx**2
    d3 = sparse.diags([-1.0, 2.0, -2.0, 1.0], [0, 1, 3, 4], shape=(n - 4, n), format="csr") / (2.0 * dx**3)
    return d1, d2, d3


def body_yaw(x: np.ndarray, curvature: np.ndarray, plan: PathPlan) -> np.ndarray:
    """Expected angle [rad] of the body from the path's heading at each x: in a turn the car's rear
    slides out, so the body points into the turn by ``plan.sideslip_per_ay`` per m/s^2 of the
    lateral acceleration ``plan.sideslip_lag`` seconds earlier."""
    ay = curvature * plan.speed**2
    return plan.sideslip_per_ay * np.interp(x - plan.sideslip_lag * plan.speed, x, ay)


def _outline_rows(x: np.ndarray, yp: np.ndarray, yaw: np.ndarray, course: LaneChangeCourse, body: np.ndarray,
                  plan: PathPlan, d1: sparse.csr_matrix) -> tuple[list[sparse.csr_matrix], list[np.ndarray]]:
    """Rows A y <= b keeping each outline point inside the lane it is in, linearised about slope yp,
    the body pointing yaw [rad] off the path's heading, give or take plan.sideslip."""
    n = x.size
    psi0 = np.arctan(yp)
    dpsi = 1.0 / (1.0 + yp**2)
    rows, bounds = [], []
    for side in (-1.0, 1.0):
        psi = psi0 + yaw + side * plan.sideslip
        c, s = np.cos(psi)[:, None], np.sin(psi)[:, None]
        px = x[:, None] + c * body[:, 0] - s * body[:, 1]
        offset = s * body[:, 0] + c * body[:, 1]                    # point y - centre y
        slope = (c * body[:, 0] - s * body[:, 1]) * dpsi[:, None]   # d offset / d y'
        for gate in course.gates:
            i, j = np.nonzero((px >= gate.x_start) & (px <= gate.x_end))
            if not i.size:
                continue
            pick = sparse.csr_matrix((np.ones(i.size), (np.arange(i.size), i)), shape=(i.size, n))
            row = pick + sparse.diags(slope[i, j]) @ (pick @ d1)
            const = offset[i, j] - slope[i, j] * yp[i]
            rows += [row, -row]
            bounds += [gate.left - plan.margin - const, const - gate.right - plan.margin]
    return rows, bounds


@lru_cache(maxsize=16)
def plan_lane_change(course: LaneChangeCourse, footprint: Footprint | None = None,
                     plan: PathPlan = PathPlan()) -> tuple[np.ndarray, np.ndarray]:
    """x, y [m] of a path through ``course`` for a car of ``footprint`` (default: the course's width).

    Raises PathPlanningError when the lanes are too narrow for the car with the margin.
    """
    body = (footprint or Footprint(width=course.vehicle_width)).outline(per_side=6)
    x = np.arange(course.entry - plan.lead, course.end + plan.tail + plan.dx / 2, plan.dx)
    n = x.size
    d1, d2, d3 = _differences(n, plan.dx)
    y = np.zeros(n)
    m = n - 2
    cost = np.zeros(n + 2 + m)    # variables: y, peak curvature, peak rate, |curvature| at each point
    cost[n], cost[n + 1] = 1.0, plan.rate_length
    cost[n + 2:] = plan.total_weight * plan.dx
    a_eq = sparse.lil_matrix((5, n + 2 + m))
    for k in range(3):                                    # straight on y = 0 at the start
        a_eq[k, k] = 1.0
    a_eq[3, n - 1], a_eq[3, n - 2], a_eq[4, n - 2], a_eq[4, n - 3] = 1.0, -1.0, 1.0, -1.0   # straight at the end
    for _ in range(plan.iterations + 1):
        yp = d1 @ y
        yp[[0, -1]] = yp[[1, -2]]
        scale = (1.0 + yp**2) ** -1.5                    # curvature = y'' (1 + y'^2)^-1.5
        curvature = sparse.diags(scale[1:-1]) @ d2
        rate = sparse.diags(scale[2:-2]) @ d3
        zero2 = sparse.csr_matrix((m, 2))
        peak_rate = sparse.csr_matrix(np.column_stack([np.zeros(n - 4), -np.ones(n - 4)]))
        peak = sparse.csr_matrix(np.column_stack([-np.ones(m), np.zeros(m)]))
        eye_u = sparse.identity(m, format="csr")
        rows = [sparse.hstack([curvature, zero2, -eye_u]), sparse.hstack([-curvature, zero2, -eye_u]),   # |k| <= u
                sparse.hstack([sparse.csr_matrix((m, n)), peak, eye_u]),                                # u <= peak
                sparse.hstack([rate, peak_rate, sparse.csr_matrix((n - 4, m))]),
                sparse.hstack([-rate, peak_rate, sparse.csr_matrix((n - 4, m))])]
        bounds = [np.zeros(m)] * 3 + [np.zeros(n - 4)] * 2
        kappa = np.zeros(n)
        kappa[1:-1] = curvature @ y
        outline, limits = _outline_rows(x, yp, body_yaw(x, kappa, plan), course, body, plan, d1)
        rows += [sparse.hstack([r, sparse.csr_matrix((r.shape[0], 2 + m))]) for r in outline]
        bounds += limits
        res = optimize.linprog(cost, A_ub=sparse.vstack(rows).tocsr(), b_ub=np.concatenate(bounds),
                               A_eq=a_eq.tocsr(), b_eq=np.zeros(5),
                               bounds=[(None, None)] * n + [(0.0, None)] * (2 + m), method="highs")
        if res.status != 0:
            raise PathPlanningError(f"no path keeps a {course.vehicle_width:g} m wide car {plan.margin:g} m inside "
                                    f"the lanes of this course: {res.message}")
        y = res.x[:n]
    x.setflags(write=False)
    y.setflags(write=False)
    return x, y
