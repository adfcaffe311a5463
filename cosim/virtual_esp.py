"""The ESP on the virtual yaw rate against the ESP on the sensor, in the vehicle loop.

Each manoeuvre runs twice with the same car and ESP: ``yaw_rate_source`` sensor (the production
yaw-rate sensor) and ``yaw_rate_source`` virtual (the identified YawRateObserver.fmu on the plant's
steering, wheel-speed and ay sensors feeding ``esp.yaw_rate_virtual``; the sensor is bypassed).

- :func:`sine_with_dwell_comparison`: the FMVSS 126 series at mu = 1 both ways, one row per
  (source, direction, amplitude) with the ratios, the first peak and the verdict;
  :func:`sine_with_dwell_agreement` pairs them (ratio differences in points, peak ratio).
- :func:`manoeuvre_comparison`: severe step steer, reversal steer, ISO 3888-2 lane change and
  split-mu braking, one row per (manoeuvre, source) with the handling figures and the virtual
  sensor's error against the truth; :func:`comparison_plot` draws the seed's figure 3 for them
  (true yaw rate with the sensor-based ESP, with the virtual-sensor ESP, and the virtual estimate).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from tqdm import tqdm  # noqa: E402

from .enums import YawRateSource  # noqa: E402
from .master import simulate  # noqa: E402
from .metrics import fmvss126, iso3888  # noqa: E402
from .metrics.views import plant_log  # noqa: E402
from .plots import save  # noqa: E402
from .scenarios import manoeuvres  # noqa: E402
from .scenarios.spec import Scenario  # noqa: E402
from .units import KMH, RAD_TO_DEG  # noqa: E402
from .vehicle import YAW_OBSERVER, Observers, VehicleSetup, vehicle_system  # noqa: E402

SOURCES = {"sensor": YawRateSource.SENSOR, "virtual": YawRateSource.VIRTUAL}

SWD_UNITS = {"source": "", "direction": "1", "amplitude_A": "1", "amplitude": "deg", "ratio_1000": "1",
             "ratio_1750": "1", "peak_yaw_rate": "deg/s", "lateral_displacement": "m", "spin": "",
             "passed": "", "virtual_rms_error": "deg/s", "virtual_max_error": "deg/s", "virtual_valid": "1"}


def setup_for(source: str, observers: Observers, **kw: object) -> VehicleSetup:
    """The loop with the ESP on ``source`` ("sensor" or "virtual"); the observer is in the loop in
    both (so both runs log its estimate), only the virtual run uses it."""
    if source not in SOURCES:
        raise ValueError(f"source {source!r} is not one of {', '.join(SOURCES)}")
    return VehicleSetup(yaw_rate_source=SOURCES[source], virtual_sensors="observer", observers=observers,
                        **kw)  # type: ignore[arg-type]


def observer_error(df: pd.DataFrame) -> dict[str, float]:
    """The virtual yaw rate against the plant's truth over the run [deg/s], and the share of the
    run the observer declared itself valid."""
    col = f"{YAW_OBSERVER}.yaw_rate_virtual"
    if col not in df.columns:
        return {"virtual_rms_error": float("nan"), "virtual_max_error": float("nan"), "virtual_valid": float("nan")}
    e = (df[col].to_numpy(float) - df["plant.yaw_rate"].to_numpy(float)) * RAD_TO_DEG
    return {"virtual_rms_error": float(np.sqrt(np.mean(e ** 2))), "virtual_max_error": float(np.max(np.abs(e))),
            "virtual_valid": float(np.mean(df[f"{YAW_OBSERVER}.valid"].to_numpy(bool)))}


def _with_units(rows: list[dict[str, object]], units: Mapping[str, str]) -> pd.DataFrame:
    out = pd.DataFrame(rows)
    out.attrs["units"] = {k: v for k, v in units.items() if k in out.columns}
    return out


def sine_with_dwell_comparison(A: float, fmu_dir: Path, observers: Observers, work: Path,
                               sources: Sequence[str] = tuple(SOURCES), directions: Sequence[int] = (1, -1),
                               friction: float = 1.0, progress: bool = True) -> pd.DataFrame:
    """The FMVSS 126 series (1.5 A up to max(6.5 A, 270 deg)) for each source and direction."""
    runs = [(s, d, k, sc) for s in sources for d in directions
            for k, sc in enumerate(manoeuvres.sine_with_dwell_series(A, direction=d, friction=friction))]
    rows: list[dict[str, object]] = []
    for source, direction, k, sc in tqdm(runs, desc="sine with dwell", unit="run", disable=not progress):
        df = simulate(vehicle_system(sc, fmu_dir, Path(work) / f"{source}_{direction:+d}_{k}",
                                     setup_for(source, observers)), progress=False)
        r = fmvss126.sine_with_dwell_result(plant_log(df), **dict(sc.metadata))
        rows.append({"source": source, "direction": direction, "amplitude_A": round(float(r.amplitude) / A, 3),
                     "amplitude": float(r.amplitude) * RAD_TO_DEG, "ratio_1000": r.ratio_1000,
                     "ratio_1750": r.ratio_1750, "peak_yaw_rate": r.peak_yaw_rate * RAD_TO_DEG,
                     "lateral_displacement": r.lateral_displacement, "spin": bool(r.spin),
                     "passed": bool(r.passed), **observer_error(df)})
    return _with_units(rows, SWD_UNITS)


def sine_with_dwell_agreement(df: pd.DataFrame, ratio_points: float = 5.0, peak_tolerance: float = 0.10
                              ) -> pd.DataFrame:
    """Virtual against sensor, per (direction, amplitude): the ratio differences in points (100 x
    ratio), the peak yaw rate ratio, both verdicts and ``agrees`` (the virtual run passes wherever the
    sensor run does, ratios within ``ratio_points``, peak within ``peak_tolerance``)."""
    key = ["direction", "amplitude_A"]
    s = df[df["source"] == "sensor"].set_index(key)
    v = df[df["source"] == "virtual"].set_index(key)
    both = s.add_suffix("_sensor").join(v.add_suffix("_virtual"), how="inner")
    out = pd.DataFrame({
        "amplitude": both["amplitude_sensor"],
        "passed_sensor": both["passed_sensor"], "passed_virtual": both["passed_virtual"],
        "d_ratio_1000_points": 100.0 * (both["ratio_1000_virtual"] - both["ratio_1000_sensor"]),
        "d_ratio_1750_points": 100.0 * (both["ratio_1750_virtual"] - both["ratio_1750_sensor"]),
        "peak_ratio": both["peak_yaw_rate_virtual"] / both["peak_yaw_rate_sensor"],
    }).reset_index()
    out["agrees"] = ((~out["passed_sensor"] | out["passed_virtual"])
                     & (out["d_ratio_1000_points"].abs() <= ratio_points)
                     & (out["d_ratio_1750_points"].abs() <= ratio_points)
                     & ((out["peak_ratio"] - 1.0).abs() <= peak_tolerance))
    out.attrs["units"] = {"amplitude": "deg", "d_ratio_1000_points": "%-points", "d_ratio_1750_points": "%-points",
                          "peak_ratio": "1"}
    return out


@dataclass(frozen=True)
class Manoeuvre:
    """A named manoeuvre of the comparison."""

    name: str
    scenario: Scenario


def standard_manoeuvres(A: float) -> list[Manoeuvre]:
    """Severe step and reversal steer at 80 km/h (steering at 3 x the 4 m/s2 step, so that the ESP
    intervenes), the ISO 3888-2 lane change at 60 km/h (the catalogue's speed: at 80 km/h this car
    leaves the course with either yaw rate) and split-mu braking (1.0 / 0.3) from 80 km/h."""
    severe = 3.0 * manoeuvres.step_steer_angle(A)
    return [Manoeuvre("step steer", manoeuvres.step_steer(severe)),
            Manoeuvre("reversal steer", manoeuvres.reversal_steer(severe)),
            Manoeuvre("lane change", manoeuvres.lane_change(60.0 * KMH)),
            Manoeuvre("split-mu braking", manoeuvres.split_mu_braking())]


MANOEUVRE_UNITS = {"manoeuvre": "", "source": "", "peak_yaw_rate": "deg/s", "max_sideslip": "deg",
                   "max_heading": "deg", "esp_active_time": "s", "max_yaw_moment": "N.m",
                   "max_lateral_error": "m", "cone_hit": "", "stopping_distance": "m", **{
                       k: v for k, v in SWD_UNITS.items() if k.startswith("virtual")}}


MOVING = 3.0
"""Speed [m/s] above which the handling figures are taken."""


def handling_figures(df: pd.DataFrame, scenario: Scenario) -> dict[str, object]:
    """What the comparison table shows for one run (yaw rate, sideslip and heading while the car
    moves faster than ``MOVING``: the sideslip angle means nothing at standstill)."""
    log = plant_log(df)
    t = log["time"].to_numpy(float)
    h = float(np.median(np.diff(t)))
    moving = log["vx"].to_numpy(float) > MOVING
    out: dict[str, object] = {
        "peak_yaw_rate": float(np.max(np.abs(log["yaw_rate"][moving]))) * RAD_TO_DEG,
        "max_sideslip": float(np.max(np.abs(np.unwrap(log["sideslip"])[moving]))) * RAD_TO_DEG,
        "max_heading": float(np.max(np.abs(log["yaw"][moving]))) * RAD_TO_DEG,
        "esp_active_time": float(df["esp.esp_active"].to_numpy(bool).sum() * h),
        "max_yaw_moment": float(np.max(np.abs(df["esp.yaw_moment_demand"]))),
    }
    if "driver.path_lateral_error" in df.columns and scenario.steering_mode == "path":
        out["max_lateral_error"] = float(np.max(np.abs(df["driver.path_lateral_error"])))
    if scenario.metadata.get("manoeuvre") == "lane_change_iso3888_2":
        course = iso3888.iso3888_2_course(float(scenario.metadata["vehicle_width"]), float(scenario.metadata["entry"]))
        out["cone_hit"] = bool(iso3888.cone_check(log, course).hit)
    if scenario.metadata.get("manoeuvre") == "split_mu_braking":
        moving = log["vx"].to_numpy() > 0.5
        stop = int(np.argmin(moving)) if not moving.all() else len(log) - 1
        out["stopping_distance"] = float(log["x"].iloc[stop])
    return out


def manoeuvre_comparison(cases: Sequence[Manoeuvre], fmu_dir: Path, observers: Observers, work: Path,
                         progress: bool = True) -> tuple[pd.DataFrame, dict[tuple[str, str], pd.DataFrame]]:
    """Each case with the ESP on each source: the figures table and the runs' results."""
    rows: list[dict[str, object]] = []
    logs: dict[tuple[str, str], pd.DataFrame] = {}
    runs = [(c, s) for c in cases for s in SOURCES]
    for k, (case, source) in enumerate(tqdm(runs, desc="ESP manoeuvres", unit="run", disable=not progress)):
        df = simulate(vehicle_system(case.scenario, fmu_dir, Path(work) / f"m{k}", setup_for(source, observers)),
                      progress=False)
        logs[(case.name, source)] = df
        rows.append({"manoeuvre": case.name, "source": source, **handling_figures(df, case.scenario),
                     **observer_error(df)})
    return _with_units(rows, MANOEUVRE_UNITS), logs


def finish(fig: plt.Figure, path: Path, title: str = "") -> Path:
    """``fig`` with its title, laid out and written as a PNG to ``path`` (closed)."""
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save(fig, Path(path))


def comparison_plot(logs: Mapping[tuple[str, str], pd.DataFrame], path: Path, title: str = "") -> Path:
    """The seed's figure 3 for each manoeuvre: the true yaw rate with the ESP on the sensor and on
    the virtual sensor, the virtual estimate in the virtual run, and the ESP's yaw moment in both."""
    names = list(dict.fromkeys(m for m, _ in logs))
    fig, axes = plt.subplots(2, len(names), figsize=(4.2 * len(names), 6.0), squeeze=False, sharex="col")
    for j, name in enumerate(names):
        top, bottom = axes[0][j], axes[1][j]
        for source, style in (("sensor", "-"), ("virtual", "--")):
            df = logs.get((name, source))
            if df is None:
                continue
            t = df["time"].to_numpy(float)
            top.plot(t, df["plant.yaw_rate"] * RAD_TO_DEG, style, lw=1.2, label=f"true, ESP on {source}")
            if source == "virtual" and f"{YAW_OBSERVER}.yaw_rate_virtual" in df.columns:
                top.plot(t, df[f"{YAW_OBSERVER}.yaw_rate_virtual"] * RAD_TO_DEG, lw=0.7, alpha=0.8,
                         label="virtual sensor (its run)")
            bottom.plot(t, df["esp.yaw_moment_demand"], style, lw=1.0, label=f"ESP on {source}")
        top.set_title(name, fontsize=10)
        top.set_ylabel("yaw rate [deg/s]")
        bottom.set_ylabel("ESP yaw moment [N·m]")
        bottom.set_xlabel("time [s]")
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7, loc="best")
    return finish(fig, path, title)


def swd_plot(df: pd.DataFrame, path: Path, title: str = "") -> Path:
    """Ratios at 1.000 s and 1.750 s and the first yaw-rate peak against the amplitude, sensor
    against virtual, each direction."""
    fig, axes = plt.subplots(1, 3, figsize=(13.0, 3.8))
    for source, style in (("sensor", "o-"), ("virtual", "s--")):
        for direction in sorted(df["direction"].unique()):
            part = df[(df["source"] == source) & (df["direction"] == direction)].sort_values("amplitude")
            label = f"{source}, {'left' if direction > 0 else 'right'} first"
            for ax, col in zip(axes, ("ratio_1000", "ratio_1750", "peak_yaw_rate")):
                y = part[col].abs() if col == "peak_yaw_rate" else 100.0 * part[col]
                ax.plot(part["amplitude"], y, style, ms=3, lw=1.0, label=label)
    for ax, limit, name in zip(axes, (35.0, 20.0, None), ("ratio at 1.000 s [%]", "ratio at 1.750 s [%]",
                                                          "|first yaw-rate peak| [deg/s]")):
        if limit is not None:
            ax.axhline(limit, color="red", lw=0.8, ls=":", label="FMVSS 126 limit")
        ax.set_xlabel("steering amplitude [deg]")
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
    axes[2].legend(fontsize=7)
    return finish(fig, path, title)


def write_table(df: pd.DataFrame, path: Path) -> Path:
    """``df`` as CSV, the units in a second header line."""
    units = df.attrs.get("units", {})
    head = pd.DataFrame([[units.get(c, "") for c in df.columns]], columns=df.columns)
    pd.concat([head, df.astype(object)], ignore_index=True).to_csv(path, index=False)
    return Path(path)


def read_table(path: Path) -> pd.DataFrame:
    """A table of :func:`write_table` (the units line skipped; a fault named ``nan`` stays a name)."""
    return pd.read_csv(path, skiprows=[1], keep_default_na=False, na_values=[""])


def run_comparison(out: Path, fmu_dir: Path, observers: Observers, A: float | None = None,
                   progress: bool = True, friction: float = 1.0) -> dict[str, Path]:
    """The whole comparison into ``out``: swd.csv, swd_agreement.csv, swd.png, manoeuvres.csv and
    manoeuvres.png (A found by slowly increasing steer with the sensor-based ESP when not given, on
    friction 1; ``friction``: the road of the sine-with-dwell series)."""
    if not 0.0 < friction <= 1.5:
        raise ValueError(f"friction {friction!r}: must lie in (0, 1.5]")
    from .run_scenario import characteristic_amplitude
    from .scenarios.catalog import RunOptions
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if A is None:
        A = characteristic_amplitude(VehicleSetup(), RunOptions(), fmu_dir, out / "work" / "sis")
    files: dict[str, Path] = {}
    swd = sine_with_dwell_comparison(A, fmu_dir, observers, out / "work" / "swd", friction=friction,
                                     progress=progress)
    files["swd"] = write_table(swd, out / "swd.csv")
    files["swd_agreement"] = write_table(sine_with_dwell_agreement(swd), out / "swd_agreement.csv")
    files["swd_plot"] = swd_plot(swd, out / "swd.png", f"Sine with dwell, mu = {friction:g}, A = {A * RAD_TO_DEG:.1f} deg: "
                                 "ESP on the yaw-rate sensor against the virtual sensor")
    table, logs = manoeuvre_comparison(standard_manoeuvres(A), fmu_dir, observers, out / "work" / "man",
                                       progress=progress)
    files["manoeuvres"] = write_table(table, out / "manoeuvres.csv")
    files["plot"] = comparison_plot(logs, out / "manoeuvres.png",
                                    f"ESP on the yaw-rate sensor against the virtual sensor (A = {A * RAD_TO_DEG:.1f} deg)")
    return files
