"""Plots of a closed-loop vehicle run (PNG, matplotlib without a display).

A plot must be readable without the command line that made it: the title says what ran and under
which conditions (:func:`run_conditions`), every panel names its quantity and unit, each quantity
has a minimum span so that floating-point dust is not blown up to fill a panel, the FMVSS 126
events and ratios are marked (:func:`sine_with_dwell_marks`) and the lane change is drawn from
above with its cones.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
import textwrap
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .metrics.iso3888 import Footprint, LaneChangeCourse, cone_check  # noqa: E402

from .units import MS_TO_KMH, RAD_TO_DEG  # noqa: E402


@dataclass(frozen=True)
class Quantity:
    """What a panel shows: ``name [unit]`` on the axis, values = column * ``scale``.

    ``min_span`` [unit] is the smallest y range the panel shows (centred on the data; from zero for
    a ``nonnegative`` quantity), so that a trace that is zero up to rounding stays a flat line at zero.
    """

    name: str
    unit: str
    min_span: float
    scale: float = 1.0
    nonnegative: bool = False

    @property
    def label(self) -> str:
        return f"{self.name} [{self.unit}]"


STEERING = Quantity("steering-wheel angle", "deg", 10.0, RAD_TO_DEG)
YAW_RATE = Quantity("yaw rate", "deg/s", 5.0, RAD_TO_DEG)
LATERAL_ACCELERATION = Quantity("lateral acceleration", "m/s²", 1.0)
SIDESLIP = Quantity("sideslip angle", "deg", 2.0, RAD_TO_DEG)
BRAKE_TORQUE = Quantity("brake torque", "N·m", 100.0, nonnegative=True)
BODY_ACCELERATION = Quantity("vertical body acceleration", "m/s²", 0.5)
HEAVE_VELOCITY = Quantity("heave velocity", "m/s", 0.05)
ROLL_RATE = Quantity("roll rate", "deg/s", 1.0, RAD_TO_DEG)
PITCH_RATE = Quantity("pitch rate", "deg/s", 1.0, RAD_TO_DEG)
DAMPER_CURRENT = Quantity("damper current", "A", 0.2, nonnegative=True)


@dataclass(frozen=True)
class Mark:
    """A vertical line on every time panel at ``time`` [s], named ``label``."""

    time: float
    label: str


@dataclass(frozen=True)
class Point:
    """A marked value ``value`` [SI] at ``time`` [s] on the panel of ``quantity``, named ``label``."""

    time: float
    value: float
    label: str
    quantity: Quantity


@dataclass(frozen=True)
class PlotContext:
    """What a plot says besides its traces.

    Attributes:
        title: what ran (the scenario's description).
        conditions: what differs between runs of it (ESP, dampers, road, speed, faults).
        marks: events to draw on the time panels.
        note: a line under the title (e.g. the verdict and the ratios).
        points: values to mark on their quantity's panel.
        course: the lane-change course to draw from above, with its cones.
        footprint: the car's outline for the plan view.
    """

    title: str
    conditions: str = ""
    marks: tuple[Mark, ...] = ()
    note: str = ""
    points: tuple[Point, ...] = ()
    course: LaneChangeCourse | None = None
    footprint: Footprint | None = None

    @property
    def heading(self) -> str:
        return "\n".join(textwrap.fill(line, 120) for line in (self.title, self.conditions, self.note) if line)


Series = Sequence[tuple[str, str]]   # (column, legend label) pairs


# ---- what the title says --------------------------------------------------------------------------

_YAW_SOURCES = {0: "yaw rate from the sensor", 1: "yaw rate from the virtual sensor",
                2: "yaw rate from the sensor, virtual sensor on a fault"}
_SKYHOOK_MODES = {0: "passive dampers", 1: "modal skyhook on the five accelerometers",
                  2: "modal skyhook on the external modal velocities"}


def run_conditions(setup: Any, scenario: Any) -> str:
    """One line naming what distinguishes this run: ESP and its yaw-rate source, dampers and their
    sensor, road and speed, virtual sensors and faults (``setup``: a VehicleSetup, ``scenario``: a
    Scenario)."""
    esp = (f"ESP on ({_YAW_SOURCES.get(int(setup.yaw_rate_source), f'yaw_rate_source {int(setup.yaw_rate_source)}')})"
           if setup.esp_enabled else "ESP off")
    dampers = (_SKYHOOK_MODES.get(int(setup.skyhook_mode), f"skyhook mode {int(setup.skyhook_mode)}")
               if setup.with_skyhook else "dampers at fixed current")
    meta = scenario.metadata
    if "road_class" in meta:
        road = f"ISO 8608 class {meta['road_class']} road"
    else:
        road = "level road"
    mu_l, mu_r = (float(scenario.road[c].iloc[0]) for c in ("friction_left", "friction_right"))
    road += f", μ = {mu_l:g}" if mu_l == mu_r else f", μ = {mu_l:g} left / {mu_r:g} right"
    parts = [esp, dampers, f"{road}, {scenario.initial_speed * MS_TO_KMH:.0f} km/h"]
    if setup.virtual_sensors != "none" or setup.extra_connections:
        parts.append(f"virtual sensors: {setup.virtual_sensors if setup.virtual_sensors != 'none' else 'extra'}")
    for f in setup.faults:
        parts.append(f"fault on {f.target}: {f.fault_type.name.lower().replace('_', '-')} from {f.start_time:g} s")
    return " · ".join(parts)


def _percent(ratio: float) -> str:
    return f"{round(100.0 * float(ratio), 1) + 0.0:.1f} %"      # + 0.0: no "-0.0 %"


def sine_with_dwell_marks(result: Mapping[str, Any]) -> tuple[tuple[Mark, ...], tuple[Point, ...], str]:
    """Marks (BOS, COS, COS + 1.000 s, COS + 1.750 s), the yaw rates the ratios compare (the first
    peak, at COS + 1.000 s and + 1.750 s) and a note with the verdict and the ratios, from the
    sine-with-dwell metrics (``SineWithDwellResult.to_dict()``)."""
    bos, cos = float(result["bos"]), float(result["cos"])
    r1000, r1750 = _percent(result["ratio_1000"]), _percent(result["ratio_1750"])
    marks = (Mark(bos, "BOS"), Mark(cos, "COS"), Mark(cos + 1.0, f"COS + 1.000 s: {r1000}"),
             Mark(cos + 1.75, f"COS + 1.750 s: {r1750}"))
    points = (Point(float(result["peak_time"]), float(result["peak_yaw_rate"]), "first peak", YAW_RATE),
              Point(cos + 1.0, float(result["yaw_rate_1000"]), f"{r1000} of the peak", YAW_RATE),
              Point(cos + 1.75, float(result["yaw_rate_1750"]), f"{r1750}", YAW_RATE))
    verdict = "passed" if result.get("passed") else "FAILED" + (" (spin)" if result.get("spin") else "")
    note = (f"FMVSS 126 {verdict}: yaw-rate ratio {r1000} at COS + 1.000 s (limit 35 %), {r1750} at "
            f"COS + 1.750 s (limit 20 %); lateral displacement {result['lateral_displacement']:.2f} m")
    return marks, points, note


# ---- drawing --------------------------------------------------------------------------------------

def _values(df: pd.DataFrame, column: str, q: Quantity) -> np.ndarray:
    v = df[column].to_numpy(dtype=float)
    if q is SIDESLIP:
        v = np.unwrap(v)     # atan2(vy, vx) jumps by 2 pi when the car spins
    return v * q.scale


def _limit(ax: Axes, data: list[np.ndarray], q: Quantity) -> None:
    """y limits: the data's range with a margin, widened to the quantity's minimum span."""
    finite = np.concatenate([d[np.isfinite(d)] for d in data]) if data else np.zeros(0)
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 0.0)
    if hi - lo < q.min_span:
        if q.nonnegative and 0.0 <= lo < 0.5 * q.min_span:
            lo, hi = 0.0, max(hi, q.min_span)
        else:
            mid = 0.5 * (lo + hi)
            lo, hi = mid - 0.5 * q.min_span, mid + 0.5 * q.min_span
    pad = 0.05 * (hi - lo)
    ax.set_ylim(lo - pad, hi + pad)
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")


def _panel(ax: Axes, t: np.ndarray, df: pd.DataFrame, q: Quantity, series: Series,
           points: Sequence[Point]) -> None:
    drawn = []
    for col, label in series:
        if col in df.columns:
            v = _values(df, col, q)
            ax.plot(t, v, label=label, lw=1.0)
            drawn.append(v)
    for k, p in enumerate(p for p in points if p.quantity == q):
        v = p.value * q.scale
        ax.plot([p.time], [v], ls="none", marker="o", ms=5, mfc="none", mec="black", gid=f"point:{p.label}")
        up = 1.0 if v >= 0 else -1.0          # label away from the zero line, staggered
        ax.annotate(p.label, (p.time, v), xytext=(4, up * (6 + 9 * (k % 2))), textcoords="offset points",
                    fontsize=7, va="center")
        drawn.append(np.array([v]))
    ax.set_ylabel(q.label)
    ax.grid(True, alpha=0.3)
    _limit(ax, drawn, q)
    if len(ax.lines) > 1:
        ax.legend(loc="best", fontsize=7)


def _mark(axes: Sequence[Axes], marks: Sequence[Mark]) -> None:
    for ax in axes:
        for m in marks:
            ax.axvline(m.time, color="0.3", ls=(0, (4, 3)), lw=0.8, gid=f"mark:{m.label}")
    for k, m in enumerate(marks):     # labels on the top panel, staggered so that they do not overlap
        axes[0].annotate(m.label, (m.time, 1.0), xycoords=("data", "axes fraction"), xytext=(2, -10 - 9 * (k % 3)),
                         textcoords="offset points", fontsize=7, color="0.2")


def _time_figure(df: pd.DataFrame, panels: Sequence[tuple[Quantity, Series]], ctx: PlotContext,
                 plan_view: bool = False) -> Figure:
    """One panel per quantity sharing the time axis (columns missing from df are skipped), under a
    plan view of the course when ``plan_view``."""
    t = df["time"].to_numpy(dtype=float)
    rows = len(panels) + (1 if plan_view else 0)
    fig = plt.figure(figsize=(10, 2.3 * rows + 1.0))
    grid = fig.add_gridspec(rows, 1, height_ratios=[1.6] * plan_view + [1.0] * len(panels))
    offset = 1 if plan_view else 0
    if plan_view:
        _plan_view(fig.add_subplot(grid[0]), df, ctx)
    axes: list[Axes] = []
    for k, (q, series) in enumerate(panels):
        ax = fig.add_subplot(grid[k + offset], sharex=axes[0] if axes else None)
        _panel(ax, t, df, q, series, ctx.points)
        axes.append(ax)
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("time [s]")
    _mark(axes, ctx.marks)
    fig.suptitle(ctx.heading, fontsize=10)
    fig.tight_layout()
    return fig


def cone_positions(course: LaneChangeCourse, spacing: float = 3.0) -> np.ndarray:
    """Cones along both edges of each coned lane, ``spacing`` [m] apart at most: (x, y) rows [m]."""
    cones = []
    for g in course.gates:
        n = int(np.ceil((g.x_end - g.x_start) / spacing)) + 1
        xs = np.linspace(g.x_start, g.x_end, n)
        cones += [(x, y) for x in xs for y in (g.right, g.left)]
    return np.array(cones)


def _plan_view(ax: Axes, df: pd.DataFrame, ctx: PlotContext) -> None:
    """The course from above: cones, the car's path and outline every 0.2 s, hits in red."""
    course = ctx.course
    assert course is not None
    shape = ctx.footprint or Footprint(width=course.vehicle_width)
    cones = cone_positions(course)
    ax.plot(cones[:, 0], cones[:, 1], ls="none", marker="^", ms=5, color="tab:orange", label="cones", gid="cones")
    for g in course.gates:
        ax.fill_between([g.x_start, g.x_end], g.right, g.left, color="tab:orange", alpha=0.08, lw=0)
    if {"plant.x", "plant.y", "plant.yaw"} <= set(df.columns):
        log = pd.DataFrame({"time": df["time"], "x": df["plant.x"], "y": df["plant.y"], "yaw": df["plant.yaw"]})
        x, y, yaw = (log[c].to_numpy(dtype=float) for c in ("x", "y", "yaw"))
        ax.plot(x, y, color="tab:blue", lw=1.0, label="centre of gravity")
        body = np.vstack([shape.outline(), shape.outline()[:1]])
        t = log["time"].to_numpy(dtype=float)
        inside = (x + shape.cog_to_front >= course.entry - 5.0) & (x - shape.length <= course.end + 5.0)
        for k in np.flatnonzero(inside)[:: max(1, int(round(0.2 / max(np.median(np.diff(t)), 1e-9))))]:
            c, s = np.cos(yaw[k]), np.sin(yaw[k])
            ax.plot(x[k] + c * body[:, 0] - s * body[:, 1], y[k] + s * body[:, 0] + c * body[:, 1],
                    color="tab:blue", lw=0.5, alpha=0.5)
        check = cone_check(log, course, shape)
        verdict = ("no cone touched" if not check.hit else
                   f"cones touched: worst {100 * check.max_violation:.1f} cm beyond a lane edge")
        ax.set_title(f"from above: {verdict}", loc="left", fontsize=9, color="black" if not check.hit else "tab:red")
    else:
        ax.set_title("from above", loc="left", fontsize=9)
    ax.set_xlim(course.entry - 10.0, course.end + 10.0)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("lateral position y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)


# ---- the plots ------------------------------------------------------------------------------------

def _context(context: PlotContext | str) -> PlotContext:
    return context if isinstance(context, PlotContext) else PlotContext(str(context))


def handling_figure(df: pd.DataFrame, context: PlotContext | str) -> Figure:
    """Steering, yaw rates (truth, sensor, virtual sensor when in the loop, ESP's reference and used), lateral acceleration, sideslip
    and brake torques over time; a plan view with the cones first when the context has a course."""
    ctx = _context(context)
    return _time_figure(df, [
        (STEERING, [("driver.steering_wheel_angle", "steering-wheel angle")]),
        (YAW_RATE, [("plant.yaw_rate", "truth"), ("plant.yaw_rate_sensor", "sensor"),
                    ("yaw_observer.yaw_rate_virtual", "virtual sensor"),
                    ("esp.yaw_rate_reference", "ESP reference"), ("esp.yaw_rate_used", "ESP used")]),
        (LATERAL_ACCELERATION, [("plant.ay", "truth"), ("plant.ay_sensor", "sensor")]),
        (SIDESLIP, [("plant.sideslip", "at the centre of gravity (truth)")]),
        (BRAKE_TORQUE, [(f"esp.brake_torque_{c}", c) for c in ("fl", "fr", "rl", "rr")]),
    ], ctx, plan_view=ctx.course is not None)


def ride_figure(df: pd.DataFrame, context: PlotContext | str) -> Figure:
    """Body accelerations, modal velocities (truth, the virtual sensor when in the loop, used by the skyhook), damper currents."""
    return _time_figure(df, [
        (BODY_ACCELERATION, [(f"plant.body_accel_{c}", c) for c in ("fl", "fr", "rl")]),
        (HEAVE_VELOCITY, [("plant.heave_velocity", "truth"), ("modal_observer.heave_velocity_virtual", "virtual sensor"),
                          ("skyhook.heave_velocity_used", "used by the skyhook")]),
        (ROLL_RATE, [("plant.roll_rate", "truth"), ("modal_observer.roll_rate_virtual", "virtual sensor"),
                     ("skyhook.roll_rate_used", "used by the skyhook")]),
        (PITCH_RATE, [("plant.pitch_rate", "truth"), ("modal_observer.pitch_rate_virtual", "virtual sensor"),
                      ("skyhook.pitch_rate_used", "used by the skyhook")]),
        (DAMPER_CURRENT, [(f"skyhook.damper_current_{c}", c) for c in ("fl", "fr", "rl", "rr")]),
    ], _context(context))


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG to ``path`` and close it."""
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def handling_plot(df: pd.DataFrame, path: Path, context: PlotContext | str) -> Path:
    """:func:`handling_figure` written to ``path``."""
    return save(handling_figure(df, context), path)


def ride_plot(df: pd.DataFrame, path: Path, context: PlotContext | str) -> Path:
    """:func:`ride_figure` written to ``path``."""
    return save(ride_figure(df, context), path)
