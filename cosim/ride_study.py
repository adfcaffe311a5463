"""Ride study: a sweep of constant passive damper currents against controller settings, on one road.

A semi-active suspension is only worth its valves if it beats every passive setting of the same
dampers where each is best: the comfort of the softest, the body control of the hardest. This module
runs the vehicle loop (:func:`vsensor.cosim.vehicle.vehicle_system`) on a ride case with the
SkyhookController in mode 0 at each of a sweep of constant currents and in the settings given, and
returns one row per run:

=================  ======  ================================================================
column             unit    what
=================  ======  ================================================================
case               -       the ride case's name
setting            -       ``passive`` or the controller setting's name
current            A       the constant current (passive rows), NaN otherwise
a_w                m/s2    ISO 2631-1 Wk-weighted RMS of the body acceleration (mean of the
                           three body accelerometers, :func:`metrics.ride.comfort`)
heave_velocity     m/s     RMS of the plant's true heave velocity
roll_rate          rad/s   RMS of the plant's true roll rate
pitch_rate         rad/s   RMS of the plant's true pitch rate
tyre_load          N       RMS dynamic tyre load, mean of the four corners
=================  ======  ================================================================

Every figure skips the case's ``settle`` time. :func:`targets` compares a setting with the sweep:
each body-motion RMS against the best passive value of that quantity, comfort and tyre load against
the softest passive setting. :func:`tradeoff_plot` draws comfort against body motion, the sweep as a
curve and each setting as a point.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from .master import simulate
from .metrics import ride
from .metrics.views import plant_log
from .scenarios import manoeuvres
from .units import KMH
from .scenarios.spec import Scenario
from .system import Value
from .vehicle import MODAL_OBSERVER, Observers, SkyhookMode, VehicleSetup, vehicle_system

#: the body-motion quantities (plant truth) and their units
MOTION: Mapping[str, str] = {"heave_velocity": "m/s", "roll_rate": "rad/s", "pitch_rate": "rad/s"}
UNITS: Mapping[str, str] = {"case": "", "setting": "", "current": "A", "a_w": "m/s2", **MOTION, "tyre_load": "N"}
#: the damper map's range (SkyhookController and VehiclePlant defaults)
CURRENT_MIN, CURRENT_MAX = 0.3, 1.6


def passive_currents(n: int = 6, low: float = CURRENT_MIN, high: float = CURRENT_MAX) -> tuple[float, ...]:
    """``n`` >= 5 constant currents [A] evenly from the damper's softest ``low`` to its hardest ``high``."""
    if n < 5:
        raise ValueError(f"passive_currents: n = {n}; a sweep needs at least 5 currents")
    if not 0 <= low < high:
        raise ValueError(f"passive_currents: needs 0 <= low < high, got low = {low}, high = {high}")
    return tuple(float(i) for i in np.round(np.linspace(low, high, n), 6))


@dataclass(frozen=True)
class RideCase:
    """A scenario and the time [s] its ride figures skip (road fade-in, start transients)."""

    name: str
    scenario: Scenario
    settle: float

    def __post_init__(self) -> None:
        if not 0 <= self.settle < float(self.scenario.stop_time):
            raise ValueError(f"RideCase {self.name}: settle = {self.settle} s must lie in "
                             f"[0, stop_time = {self.scenario.stop_time} s)")


def road_case(road_class: str, speed_kmh: float, duration: float = 15.0, seed: int = 3) -> RideCase:
    """An ISO 8608 road with correlated left/right tracks (:func:`manoeuvres.ride`)."""
    sc = manoeuvres.ride(road_class, speed_kmh * KMH, duration=duration, seed=seed)
    return RideCase(f"{road_class.upper()} {speed_kmh:g} km/h", sc, float(sc.metadata["settle_time"]))


def bump_case(speed_kmh: float = 60.0, height: float = 0.04) -> RideCase:
    """A symmetric 1-cos bump on both tracks (:func:`manoeuvres.bump`); figures from 1 s before it."""
    sc = manoeuvres.bump(speed_kmh * KMH, height=height)
    return RideCase(f"bump {height * 1000:g} mm {speed_kmh:g} km/h", sc,
                    max(0.0, float(sc.metadata["bump_time"]) - 1.0))


def pothole_case(speed_kmh: float = 60.0, depth: float = 0.04, side: str = "left") -> RideCase:
    """A one-sided 1-cos pothole (:func:`vsensor.identify.excitation.one_sided_bump`, negative height)."""
    from vsensor.identify.excitation import one_sided_bump
    sc = one_sided_bump(speed_kmh * KMH, -abs(depth), side=side)
    return RideCase(f"pothole {depth * 1000:g} mm {side} {speed_kmh:g} km/h", sc,
                    max(0.0, 20.0 / (speed_kmh * KMH) - 1.0))


def rough_turn_case(road_class: str = "C", speed_kmh: float = 80.0, ay: float = 3.0, duration: float = 15.0,
                    seed: int = 5) -> RideCase:
    """A steady turn of ``ay`` [m/s2] on an ISO 8608 road (:func:`vsensor.identify.excitation.rough_turn`);
    figures from 3 s (the steering has faded in, the road too)."""
    from vsensor.identify.excitation import rough_turn
    sc = rough_turn(road_class, speed_kmh * KMH, ay, duration, seed)
    return RideCase(f"{road_class.upper()} {speed_kmh:g} km/h turn {ay:g} m/s2", sc, 3.0)


def road_grid(duration: float = 15.0, seed: int = 3) -> list[RideCase]:
    """The grid's roads: classes B and C at 60, 80 and 100 km/h (road profiles of ``seed``)."""
    return [road_case(c, v, duration, seed) for c in ("B", "C") for v in (60.0, 80.0, 100.0)]


def standard_cases(duration: float = 15.0, seed: int = 3) -> list[RideCase]:
    """The full grid: :func:`road_grid`, the bump and the pothole at 60 km/h."""
    return road_grid(duration, seed) + [bump_case(), pothole_case()]


@dataclass(frozen=True)
class Setting:
    """A SkyhookController setting: its mode and parameters (the plant's own are in ``plant``)."""

    name: str
    mode: SkyhookMode = SkyhookMode.ACCELEROMETERS
    skyhook: Mapping[str, Value] = field(default_factory=dict)
    #: the observer FMUs in the loop (``virtual_sensors="observer"``): with mode external, the skyhook
    #: on the ModalVelocityObserver
    observers: Observers | None = None

    def __post_init__(self) -> None:
        if self.name == "passive":
            raise ValueError("Setting.name 'passive' is the sweep's; choose another name")
        if self.mode == SkyhookMode.EXTERNAL and (self.observers is None or self.observers.modal is None):
            raise ValueError(f"Setting {self.name!r}: mode external needs observers with a ModalVelocityObserver")


def figures(log: pd.DataFrame, settle: float) -> dict[str, float]:
    """The ride figures of one plant log (see the module docstring) after ``settle`` [s]."""
    summary = ride.ride_summary(log, settle=settle)
    motion = ride.rms_rates(log, settle=settle, columns=tuple(MOTION))
    return {"a_w": float(np.mean(list(summary.a_w.values()))), **motion,
            "tyre_load": summary.tyre_load.mean_dynamic}


def ride_setup(mode: SkyhookMode, skyhook: Mapping[str, Value], plant: Mapping[str, Value] | None = None,
               observers: Observers | None = None) -> VehicleSetup:
    """The loop of a ride run: the skyhook in ``mode``, the observer FMUs in the loop when given."""
    virtual = {"virtual_sensors": "observer", "observers": observers} if observers is not None else {}
    return VehicleSetup(skyhook_mode=mode, skyhook=dict(skyhook), plant=dict(plant or {}), **virtual)  # type: ignore[arg-type]


def run_one(case: RideCase, fmu_dir: Path, work: Path, mode: SkyhookMode,
            skyhook: Mapping[str, Value], plant: Mapping[str, Value] | None = None,
            observers: Observers | None = None) -> dict[str, float]:
    """Figures of one closed-loop run of ``case`` with the skyhook in ``mode`` with ``skyhook`` parameters
    (and the observer FMUs of ``observers`` in the loop)."""
    df = simulate(vehicle_system(case.scenario, fmu_dir, work, ride_setup(mode, skyhook, plant, observers)),
                  progress=False)
    return figures(plant_log(df), case.settle)


def study(case: RideCase, fmu_dir: Path, work: Path, settings: Sequence[Setting] = (),
          currents: Sequence[float] = passive_currents(), plant: Mapping[str, Value] | None = None,
          progress: bool | None = None) -> pd.DataFrame:
    """The passive sweep at ``currents`` [A] and each of ``settings`` on ``case`` (see the module docstring).

    ``plant`` parameters go to the VehiclePlant (its damper-map parameters to the skyhook as well)."""
    if len(currents) < 1 and not settings:
        raise ValueError("study: nothing to run (no currents, no settings)")
    names = [s.name for s in settings]
    if len(set(names)) != len(names):
        raise ValueError(f"study: setting names {names} are not unique")
    runs: list[tuple[str, float, SkyhookMode, dict[str, Value], Observers | None]] = [
        ("passive", float(i), SkyhookMode.PASSIVE, {"passive_current": float(i)}, None) for i in currents]
    runs += [(s.name, float("nan"), s.mode, dict(s.skyhook), s.observers) for s in settings]
    rows = []
    work = Path(work)
    for k, (name, current, mode, params, observers) in enumerate(
            tqdm(runs, desc=case.name, unit="run", disable=progress is False, delay=2.0, leave=False)):
        got = run_one(case, fmu_dir, work / f"run{k}", mode, params, plant, observers)
        rows.append({"case": case.name, "setting": name, "current": current, **got})
    out = pd.DataFrame(rows, columns=list(UNITS))
    out.attrs["units"] = dict(UNITS)
    return out


def study_grid(cases: Sequence[RideCase], fmu_dir: Path, work: Path, settings: Sequence[Setting] = (),
               currents: Sequence[float] = passive_currents(), progress: bool | None = None) -> pd.DataFrame:
    """:func:`study` on each case, concatenated (progress per case)."""
    parts = [study(c, fmu_dir, Path(work) / f"case{k}", settings, currents, progress=progress)
             for k, c in enumerate(tqdm(cases, desc="ride cases", unit="case", disable=progress is False))]
    out = pd.concat(parts, ignore_index=True)
    out.attrs["units"] = dict(UNITS)
    return out


@dataclass(frozen=True)
class Targets:
    """What a setting must reach against the passive sweep (ratios, 1 = equal)."""

    motion: float = 1.0          # each body-motion RMS <= motion x the best passive value of it
    comfort: float = 1.03        # a_w <= comfort x the softest passive a_w
    tyre_load: float = 1.05      # tyre load <= tyre_load x the softest passive tyre load
    #: a quantity no passive setting moves above this RMS is not excited by the case (roll on a
    #: symmetric bump): it has no ratio, and the setting must keep it below the same value
    still: Mapping[str, float] = field(default_factory=lambda: {
        "heave_velocity": 1e-3, "roll_rate": 1e-3, "pitch_rate": 1e-3})


def targets(df: pd.DataFrame, setting: str, limits: Targets = Targets()) -> pd.DataFrame:
    """Per case, ``setting``'s ratios to the sweep and whether each target is met.

    Columns: case, then for each of heave_velocity, roll_rate, pitch_rate the ratio to the best
    passive value (``<q>_ratio``; NaN where the case does not excite it, see :class:`Targets`), ``a_w_ratio`` and ``tyre_load_ratio`` to the softest passive
    setting, and ``passed`` (all of them within ``limits``)."""
    rows = []
    for case, part in df.groupby("case", sort=False):
        passive = part[part["setting"] == "passive"]
        mine = part[part["setting"] == setting]
        if passive.empty or len(mine) != 1:
            raise ValueError(f"targets: case {case!r} needs passive rows and one {setting!r} row")
        me = mine.iloc[0]
        softest = passive.loc[passive["current"].idxmin()]
        row: dict[str, object] = {"case": case}
        ok = True
        for q in MOTION:
            best = float(passive[q].min())
            if float(passive[q].max()) < limits.still[q]:
                row[f"{q}_ratio"] = float("nan")      # the case does not excite it (roll on a symmetric bump)
                ok &= float(me[q]) < limits.still[q]
                continue
            row[f"{q}_ratio"] = float(me[q] / best)
            ok &= row[f"{q}_ratio"] <= limits.motion
        row["a_w_ratio"] = float(me["a_w"] / softest["a_w"])
        row["tyre_load_ratio"] = float(me["tyre_load"] / softest["tyre_load"])
        ok &= row["a_w_ratio"] <= limits.comfort and row["tyre_load_ratio"] <= limits.tyre_load
        row["passed"] = bool(ok)
        rows.append(row)
    out = pd.DataFrame(rows)
    out.attrs["units"] = {c: ("" if c in ("case", "passed") else "1") for c in out.columns}
    return out


def body_motion(df: pd.DataFrame, limits: Targets = Targets()) -> pd.Series:
    """One body-motion figure per row: the RMS of each quantity over its best passive value on that
    case, averaged over heave, roll and pitch [-] (1 = as still as the best passive setting of each);
    a quantity the case does not excite (``limits.still``) is left out of the mean."""
    passive = df[df["setting"] == "passive"]
    best = passive.groupby("case")[list(MOTION)].min().loc[df["case"]].to_numpy()
    peak = passive.groupby("case")[list(MOTION)].max().loc[df["case"]].to_numpy()
    excited = peak >= np.array([limits.still[q] for q in MOTION])
    scaled = np.where(excited, df[list(MOTION)].to_numpy() / np.where(excited, best, 1.0), np.nan)
    return pd.Series(np.nanmean(scaled, axis=1), index=df.index, name="body_motion")


def _save(fig, path: Path, dpi: int) -> Path:  # noqa: ANN001 (a matplotlib Figure)
    """``fig`` laid out and written as a PNG to ``path`` (its folder created), then closed."""
    import matplotlib.pyplot as plt
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def tradeoff_plot(df: pd.DataFrame, path: Path, title: str = "") -> Path:
    """Comfort (a_w) against body motion (:func:`body_motion`), one panel per case: the passive
    sweep as a curve labelled with its currents, every other setting as a point."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cases = list(dict.fromkeys(df["case"]))
    ncol = min(4, len(cases))
    nrow = -(-len(cases) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.0 * ncol, 3.4 * nrow), squeeze=False)
    motion = body_motion(df)
    settings = [s for s in dict.fromkeys(df["setting"]) if s != "passive"]
    markers = "o^sDv*"
    for ax, case in zip(axes.flat, cases):
        part = df[df["case"] == case]
        passive = part[part["setting"] == "passive"].sort_values("current")
        ax.plot(motion[passive.index], passive["a_w"], "-o", color="0.4", ms=4, label="passive sweep")
        for i, row in passive.iterrows():
            ax.annotate(f"{row['current']:.2f} A", (motion[i], row["a_w"]), fontsize=7,
                        textcoords="offset points", xytext=(4, 3), color="0.3")
        for k, s in enumerate(settings):
            mine = part[part["setting"] == s]
            ax.plot(motion[mine.index], mine["a_w"], markers[k % len(markers)], ms=8, label=s)
        ax.set_title(case, fontsize=10)
        ax.set_xlabel("body motion / best passive [-]")
        ax.set_ylabel("comfort a_w (ISO 2631 Wk) [m/s²]")
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[len(cases):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle((title + "\n" if title else "") + "body motion: RMS of heave velocity, roll and pitch rate, each "
                 "over the best passive value, averaged; comfort: ISO 2631 Wk a_w", fontsize=10)
    return _save(fig, path, 110)


#: the figures compared between two settings, and how (motion, comfort and tyre load alike)
FIGURES = ("heave_velocity", "roll_rate", "pitch_rate", "a_w", "tyre_load")


def agreement(df: pd.DataFrame, setting: str, reference: str, tolerance: float = 0.05,
              limits: Targets = Targets()) -> pd.DataFrame:
    """Per case, each figure of ``setting`` over that of ``reference`` (``<figure>_ratio``), and
    ``within`` (every ratio at most 1 + ``tolerance``; a body-motion quantity the case does not excite,
    see :class:`Targets`, only has to stay below the same still limit)."""
    rows = []
    for case, part in df.groupby("case", sort=False):
        mine, ref = part[part["setting"] == setting], part[part["setting"] == reference]
        if len(mine) != 1 or len(ref) != 1:
            raise ValueError(f"agreement: case {case!r} needs one {setting!r} and one {reference!r} row")
        me, them = mine.iloc[0], ref.iloc[0]
        row: dict[str, object] = {"case": case}
        ok = True
        for q in FIGURES:
            if q in limits.still and max(float(me[q]), float(them[q])) < limits.still[q]:
                row[f"{q}_ratio"] = float("nan")
                continue
            row[f"{q}_ratio"] = float(me[q] / them[q])
            ok &= row[f"{q}_ratio"] <= 1.0 + tolerance
        row["within"] = bool(ok)
        rows.append(row)
    out = pd.DataFrame(rows)
    out.attrs["units"] = {c: ("" if c in ("case", "within") else "1") for c in out.columns}
    return out


def modal_velocities(case: RideCase, fmu_dir: Path, work: Path, observers: Observers,
                     skyhook: Mapping[str, Value] | None = None) -> pd.DataFrame:
    """One run of ``case`` with the skyhook on its accelerometers and the ModalVelocityObserver in the
    loop: per modal velocity the plant's truth, the skyhook's accelerometer-based estimate and the
    virtual sensor (columns ``<q>_true``, ``<q>_accelerometers``, ``<q>_virtual``)."""
    df = simulate(vehicle_system(case.scenario, fmu_dir, work,
                                 ride_setup(SkyhookMode.ACCELEROMETERS, skyhook or {}, observers=observers)),
                  progress=False)
    out = pd.DataFrame({"time": df["time"]})
    for q in MOTION:
        out[f"{q}_true"] = df[f"plant.{q}"]
        out[f"{q}_accelerometers"] = df[f"skyhook.{q}_used"]
        out[f"{q}_virtual"] = df[f"{MODAL_OBSERVER}.{q}_virtual"]
    out.attrs["units"] = {"time": "s", **{c: MOTION[c.rsplit("_", 1)[0]] for c in out.columns if c != "time"}}
    out.attrs["settle"] = case.settle
    return out


def modal_velocity_plot(runs: Mapping[str, pd.DataFrame], path: Path, title: str = "", window: float = 4.0) -> Path:
    """The seed's figures 4 and 5: heave velocity, roll and pitch rate over ``window`` seconds after
    the settle time, true, accelerometer-based and virtual, one column per case; the RMS error of
    each estimate in the legend."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .units import RAD_TO_DEG
    names = list(runs)
    fig, axes = plt.subplots(len(MOTION), len(names), figsize=(5.0 * len(names), 7.5), squeeze=False, sharex="col")
    for j, name in enumerate(names):
        d = runs[name]
        t = d["time"].to_numpy(float)
        settle = float(d.attrs.get("settle", 0.0))
        shown = (t >= settle) & (t <= settle + window)
        after = t >= settle
        for i, q in enumerate(MOTION):
            scale = RAD_TO_DEG if MOTION[q] == "rad/s" else 1.0
            ax = axes[i][j]
            truth = d[f"{q}_true"].to_numpy(float)
            ax.plot(t[shown], scale * truth[shown], "k-", lw=1.3, label="true")
            for est, style in (("accelerometers", "C0-"), ("virtual", "C3--")):
                v = d[f"{q}_{est}"].to_numpy(float)
                rms = float(np.sqrt(np.mean((v[after] - truth[after]) ** 2))) * scale
                ax.plot(t[shown], scale * v[shown], style, lw=1.0, label=f"{est} (RMS error {rms:.3g})")
            ax.set_ylabel(f"{q.replace('_', ' ')} [{'deg/s' if scale != 1.0 else MOTION[q]}]")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7, loc="upper right")
        axes[0][j].set_title(name, fontsize=10)
        axes[-1][j].set_xlabel("time [s]")
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path, 100)
