"""The limp-home campaign: faults on the yaw-rate sensor in the vehicle loop, the ESP in auto mode
(the sensor, falling back to the identified YawRateObserver when its monitor declares the sensor
faulty), and what the monitor and the observer's ``valid`` say on fault-free driving.

A campaign is a list of :class:`RunSpec` (plain dataclasses) run one after the other by
:func:`run_campaign` with a progress bar, one row per run in a DataFrame (units in ``attrs``):

- :func:`fault_specs`: every fault of :func:`fault_cases` injected before and during each manoeuvre
  of :func:`manoeuvre_cases`, at each friction, with the ay observer and again with ay failed too
  (the no-ay observer, and ``esp.ay_sensor`` stuck at zero);
- :func:`sensor_only_specs`: the sine with dwell with the same faults and the ESP on the faulty
  sensor alone (what auto mode must beat);
- :func:`fault_free_specs`: no fault, over at least 30 minutes of driving (severe manoeuvres,
  straight runs and rough roads), for the false alarms of the sensor monitor and of ``valid``.

Per run: ``detected`` (the monitor's ``sensor_fault`` rose at or after the fault's start),
``detection_time`` (from the start of the fault), ``alarm_before_fault``, ``limp_home``,
``passed`` (the manoeuvre's criterion: FMVSS 126 for the sine with dwell, no cone and the course
completed for the lane change, a stable car otherwise), the time the observer spent not valid, and
``twin_alarm``: whether the same run without the fault raised the alarm too (its detections are
then not the fault's, and the detection tables leave it out).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from tqdm import tqdm  # noqa: E402

from vsensor.identify.excitation import rough_turn, turn_with_longitudinal  # noqa: E402

from .enums import FaultType, YawRateSource  # noqa: E402
from .master import FMUError, RunTimeout, simulate  # noqa: E402
from .metrics import fmvss126, iso3888  # noqa: E402
from .metrics.views import plant_log  # noqa: E402
from .scenarios import manoeuvres  # noqa: E402
from .scenarios.spec import Scenario, flat_road  # noqa: E402
from .units import DEG, KMH, RAD_TO_DEG  # noqa: E402
from .virtual_esp import finish, write_table  # noqa: E402
from .vehicle import ESP, PLANT, YAW_OBSERVER, Fault, Observers, VehicleSetup, vehicle_system  # noqa: E402

TARGET = f"{ESP}.yaw_rate_sensor"
AY_TARGET = f"{ESP}.ay_sensor"
#: a car whose sideslip (while moving) exceeds this has lost control
SIDESLIP_LIMIT = 10.0 * DEG
MOVING = 3.0


@dataclass(frozen=True)
class FaultCase:
    """A fault on the yaw-rate sensor: the FaultInjector's type and magnitude (SI: rad/s, rad/s2)."""

    name: str
    fault_type: FaultType
    magnitude: float = 0.0
    #: size of the fault in deg/s (offsets, noise; the drift after 1 s; NaN where it has none):
    #: the detection-time target applies to faults of 5 deg/s and more
    size: float = float("nan")

    def fault(self, start: float, target: str = TARGET) -> Fault:
        return Fault(target, self.fault_type, start, 0.0, self.magnitude)


def fault_cases() -> list[FaultCase]:
    """The campaign's faults, those the FaultInjector has (cosim/enums.py, read from its model
    description): stuck at zero and at the last value, offsets of 5 and 10 deg/s, a drift of
    2 deg/s2, noise of 5 deg/s, dropout, a sign flip, a gain of 0.5 and, where the FaultInjector
    declares it (with its signal qualifier), an invalid signal and a NaN."""
    f = FaultType
    cases = [FaultCase("stuck-zero", f.STUCK_VALUE, 0.0, float("inf")),
             FaultCase("stuck-last", f.STUCK_LAST),
             FaultCase("offset-5", f.OFFSET, 5.0 * DEG, 5.0),
             FaultCase("offset-10", f.OFFSET, 10.0 * DEG, 10.0),
             FaultCase("drift-2", f.DRIFT, 2.0 * DEG, 2.0),
             FaultCase("noise-5", f.NOISE, 5.0 * DEG, 5.0),
             FaultCase("dropout", f.DROPOUT, 0.0, float("inf")),
             FaultCase("sign-flip", f.GAIN, -1.0, float("inf")),
             FaultCase("gain-0.5", f.GAIN, 0.5)]
    if "INVALID" in f.__members__:        # the FaultInjector sends a signal qualifier: NaN reaches no FMU
        cases += [FaultCase("invalid", f["INVALID"], 0.0, float("inf")), FaultCase("nan", f.NAN, 0.0, float("inf"))]
    return cases


@dataclass(frozen=True)
class ManoeuvreCase:
    """A manoeuvre at a friction, and when a fault "during" it starts [s] (or a function of the
    friction giving it)."""

    name: str
    build: Callable[[float, float], Scenario]          # (friction, A [rad]) -> scenario
    during: float | Callable[[float], float]

    def during_at(self, friction: float) -> float:
        return float(self.during(friction) if callable(self.during) else self.during)


def _sine_with_dwell(mu: float, A: float) -> Scenario:
    return manoeuvres.sine_with_dwell(A, 6.5, friction=mu)


def _straight(mu: float, A: float, duration: float = 10.0) -> Scenario:
    v = 80.0 * KMH
    return manoeuvres.straight_line(v, duration, road=flat_road(v * duration * 1.2 + 50.0, mu, mu),
                                    name=f"straight_80kmh_mu{mu:g}")


def _braking_in_turn(mu: float, A: float) -> Scenario:
    return turn_with_longitudinal(80.0 * KMH, min(4.0, 6.0 * mu), "brake", 2500.0 * mu, duration=7.0,
                                  friction=mu)


#: the lane change's entry speed at friction 1; at friction mu it is scaled by sqrt(mu) (the same
#: lateral acceleration relative to the grip: the ISO 3888-2 course at 60 km/h is beyond the grip of
#: mu 0.5, where the car leaves it whatever its yaw-rate source)
LANE_CHANGE_SPEED = 60.0 * KMH


def _lane_change(mu: float, A: float) -> Scenario:
    return manoeuvres.lane_change(LANE_CHANGE_SPEED * float(np.sqrt(min(mu, 1.0))), friction=mu)


def _lane_change_during(mu: float) -> float:
    """0.4 s past the course's entry (30 m; at 60 km/h from 2.2 s)."""
    return 30.0 / (LANE_CHANGE_SPEED * float(np.sqrt(min(mu, 1.0)))) + 0.4


def manoeuvre_cases() -> list[ManoeuvreCase]:
    """Straight driving, step steer (to the 4 m/s2 angle), sine with dwell at 6.5 A, the ISO 3888-2
    lane change at 60 km/h (scaled by sqrt(mu): 42 km/h at mu 0.5) and braking in a turn (from 3 s,
    in a turn of min(4, 6 mu) m/s2)."""
    return [
        ManoeuvreCase("straight", _straight, 3.0),
        ManoeuvreCase("step steer", lambda mu, A: manoeuvres.step_steer(manoeuvres.step_steer_angle(A), friction=mu),
                      1.3),
        ManoeuvreCase("sine with dwell", _sine_with_dwell, 1.4),
        ManoeuvreCase("lane change", _lane_change, _lane_change_during),
        ManoeuvreCase("braking in turn", _braking_in_turn, 3.2),
    ]


#: the fault "before" the manoeuvre: on the straight run-up, when the monitor has nothing to compare
BEFORE = 0.5


@dataclass(frozen=True)
class RunSpec:
    """One run of the campaign."""

    manoeuvre: str
    friction: float
    fault: FaultCase | None = None
    timing: str = "none"                 # "before", "during" or "none"
    observer: str = "ay"                 # "ay" or "no-ay" (ay failed too)
    source: YawRateSource = YawRateSource.AUTO
    #: with ay failed too: esp.ay_sensor stuck at zero from the yaw-rate fault's start
    ay_failed: bool = False
    esp: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.timing not in ("before", "during", "none"):
            raise ValueError(f"RunSpec.timing {self.timing!r} is not before, during or none")
        if (self.fault is None) != (self.timing == "none"):
            raise ValueError("RunSpec: a fault needs timing before or during, no fault timing none")
        if self.observer not in ("ay", "no-ay"):
            raise ValueError(f"RunSpec.observer {self.observer!r} is not ay or no-ay")


def fault_specs(frictions: Sequence[float] = (1.0, 0.5), faults: Sequence[FaultCase] | None = None,
                cases: Sequence[ManoeuvreCase] | None = None) -> list[RunSpec]:
    faults = fault_cases() if faults is None else faults
    cases = manoeuvre_cases() if cases is None else cases
    return [RunSpec(c.name, mu, f, timing, obs, ay_failed=obs == "no-ay")
            for obs in ("ay", "no-ay") for mu in frictions for c in cases for f in faults
            for timing in ("before", "during")]


def sensor_only_specs(frictions: Sequence[float] = (1.0, 0.5), faults: Sequence[FaultCase] | None = None
                      ) -> list[RunSpec]:
    """The sine with dwell with each fault (during) and the ESP on the faulty sensor alone."""
    faults = fault_cases() if faults is None else faults
    return [RunSpec("sine with dwell", mu, f, "during", source=YawRateSource.SENSOR) for mu in frictions
            for f in faults]


@dataclass(frozen=True)
class Driving:
    """A fault-free drive of the false-alarm set."""

    name: str
    scenario: Scenario


def fault_free_drives(A: float) -> list[Driving]:
    """At least 30 minutes of driving: the campaign's manoeuvres at both frictions, the
    sine-with-dwell series both ways, severe step and reversal steer, split-mu braking, long straight
    runs and rough roads (classes B to D, also in steady turns), the ISO 4138 circle."""
    drives = [Driving(f"{c.name} mu {mu:g}", c.build(mu, A)) for c in manoeuvre_cases() for mu in (1.0, 0.5)]
    drives += [Driving(f"sine with dwell {sc.metadata['amplitude_factor']:g} A {d:+d}", sc) for d in (1, -1)
               for sc in manoeuvres.sine_with_dwell_series(A, direction=d)]
    severe = 3.0 * manoeuvres.step_steer_angle(A)
    drives += [Driving("severe step steer", manoeuvres.step_steer(severe)),
               Driving("severe reversal steer", manoeuvres.reversal_steer(severe)),
               Driving("split-mu braking", manoeuvres.split_mu_braking())]
    for speed, mu in ((50.0, 1.0), (80.0, 1.0), (100.0, 1.0), (130.0, 1.0), (80.0, 0.5)):
        v = speed * KMH
        drives.append(Driving(f"straight {speed:g} km/h mu {mu:g}", manoeuvres.straight_line(
            v, 120.0, road=flat_road(v * 150.0 + 50.0, mu, mu), name="straight_long")))
    for road, speed in (("B", 60.0), ("B", 100.0), ("C", 80.0), ("C", 100.0), ("D", 60.0)):
        drives.append(Driving(f"ride {road} {speed:g} km/h", manoeuvres.ride(road, speed * KMH, duration=120.0, seed=7)))
    for road, speed, ay in (("C", 80.0, 3.0), ("D", 60.0, 4.0), ("C", 100.0, 5.0)):
        drives.append(Driving(f"rough turn {road} {speed:g} km/h {ay:g} m/s2", rough_turn(road, speed * KMH, ay, 60.0, seed=5)))
    drives.append(Driving("circle", manoeuvres.steady_state_circle()))
    return drives


UNITS = {"manoeuvre": "", "friction": "1", "fault": "", "timing": "", "observer": "", "source": "",
         "fault_start": "s", "detected": "", "detection_time": "s", "alarm_before_fault": "", "limp_home": "",
         "passed": "", "max_sideslip": "deg", "duration": "s", "observer_invalid_time": "s",
         "sensor_fault_time": "s", "first_alarm": "s", "fault_size": "deg/s", "error_onset": "s",
         "detection_latency": "s", "twin_alarm": "", "error": ""}


def _passed(df: pd.DataFrame, scenario: Scenario) -> tuple[bool, float]:
    """(the manoeuvre's criterion, the largest sideslip while moving [rad])."""
    log = plant_log(df)
    moving = log["vx"].to_numpy(float) > MOVING
    beta = float(np.max(np.abs(np.unwrap(log["sideslip"].to_numpy(float))[moving]))) if moving.any() else 0.0
    kind = scenario.metadata.get("manoeuvre")
    if kind == "sine_with_dwell":
        return bool(fmvss126.sine_with_dwell_result(log, **dict(scenario.metadata)).passed), beta
    if kind == "lane_change_iso3888_2":
        course = iso3888.iso3888_2_course(float(scenario.metadata["vehicle_width"]), float(scenario.metadata["entry"]))
        check = iso3888.cone_check(log, course)
        return bool(check.completed and not check.hit), beta
    return beta < SIDESLIP_LIMIT, beta


def _first_rise(t: np.ndarray, flag: np.ndarray, start: float = 0.0) -> float:
    """Time of the first rising edge of ``flag`` at or after ``start`` (NaN: none)."""
    rise = flag & ~np.concatenate([[False], flag[:-1]])
    hit = np.flatnonzero(rise & (t >= start - 1e-9))
    return float(t[hit[0]]) if hit.size else float("nan")


#: the sensor error from which the detection-time target applies
ERROR_SIZE = 5.0 * DEG


def error_onset(df: pd.DataFrame, start: float, size: float = ERROR_SIZE) -> float:
    """When, after ``start`` [s], the faulty sensor first errs by ``size`` or more (its FaultInjector's
    output against the plant's sensor) or is flagged invalid, from ``start`` [s]; NaN: never (a
    stuck, sign-flipped or halved sensor reads right while the yaw rate is small)."""
    name = "fault_" + TARGET.replace(".", "_")
    out, sensor = f"{name}.signal_out", f"{PLANT}.{TARGET.split('.')[1]}"
    if out not in df.columns or sensor not in df.columns:
        return float("nan")
    t = df["time"].to_numpy(float)
    bad = np.abs(df[out].to_numpy(float) - df[sensor].to_numpy(float)) >= size
    if f"{name}.signal_valid" in df.columns:
        bad |= ~df[f"{name}.signal_valid"].to_numpy(bool)
    hit = np.flatnonzero(bad & (t >= start - 1e-9))
    return float(t[hit[0]] - start) if hit.size else float("nan")


def evaluate(df: pd.DataFrame, scenario: Scenario, start: float | None) -> dict[str, object]:
    """The row of one run (``start``: the fault's start [s], None without a fault).  Detection time
    from the fault's start, and latency from the error's onset (:func:`error_onset`): negative
    when the monitor declared the sensor faulty before its error reached 5 deg/s."""
    t = df["time"].to_numpy(float)
    h = float(np.median(np.diff(t)))
    alarm = df[f"{ESP}.sensor_fault"].to_numpy(bool)
    passed, beta = _passed(df, scenario)
    row: dict[str, object] = {"passed": passed, "max_sideslip": beta * RAD_TO_DEG, "duration": float(t[-1]),
                              "limp_home": bool(df[f"{ESP}.limp_home"].to_numpy(bool).any()),
                              "sensor_fault_time": float(alarm.sum() * h), "first_alarm": _first_rise(t, alarm)}
    valid = f"{YAW_OBSERVER}.valid"
    row["observer_invalid_time"] = float((~df[valid].to_numpy(bool)).sum() * h) if valid in df.columns else float("nan")
    if start is None:
        row.update(fault_start=float("nan"), detected=False, detection_time=float("nan"),
                   alarm_before_fault=bool(alarm.any()), error_onset=float("nan"), detection_latency=float("nan"))
    else:
        first, onset = _first_rise(t, alarm, start), error_onset(df, start)
        row.update(fault_start=start, detected=bool(np.isfinite(first)), detection_time=first - start,
                   alarm_before_fault=bool(alarm[t < start - 1e-9].any()), error_onset=onset,
                   detection_latency=first - start - onset)
    return row


def _setup(spec: RunSpec, observers: Mapping[str, Observers], start: float | None) -> VehicleSetup:
    faults: tuple[Fault, ...] = ()
    if spec.fault is not None and start is not None:
        faults = (spec.fault.fault(start),)
        if spec.ay_failed:
            faults += (Fault(AY_TARGET, FaultType.STUCK_VALUE, start, 0.0, 0.0),)
    return VehicleSetup(yaw_rate_source=spec.source, virtual_sensors="observer", observers=observers[spec.observer],
                        faults=faults, esp=dict(spec.esp))


def row_head(spec: RunSpec) -> dict[str, object]:
    """The columns of a run's row that its spec gives (``error`` empty)."""
    return {"manoeuvre": spec.manoeuvre, "friction": spec.friction, "fault": spec.fault.name if spec.fault else "none",
            "timing": spec.timing, "observer": spec.observer, "source": spec.source.name.lower(),
            "fault_size": spec.fault.size if spec.fault else float("nan"), "error": ""}


#: wall-clock seconds one run may take (checked between groups of steps; a run of the campaign takes
#: well under a second): past it the run is a row with ``passed`` False and the reason in ``error``
RUN_TIMEOUT = 120.0


def run_one(spec: RunSpec, fmu_dir: Path, observers: Mapping[str, Observers], A: float, work: Path,
            scenario: Scenario | None = None, timeout: float | None = RUN_TIMEOUT) -> dict[str, object]:
    """Run ``spec`` (a manoeuvre of :func:`manoeuvre_cases`, or the given ``scenario``); a run that
    stops with an FMU error or passes ``timeout`` [s] of wall-clock time is a failed row that says so."""
    case = next((c for c in manoeuvre_cases() if c.name == spec.manoeuvre), None)
    if scenario is None:
        if case is None:
            raise ValueError(f"RunSpec.manoeuvre {spec.manoeuvre!r} is not one of the campaign's manoeuvres")
        scenario = case.build(spec.friction, A)
    start = None
    if spec.fault is not None:
        start = case.during_at(spec.friction) if spec.timing == "during" and case else BEFORE
    row = row_head(spec)
    try:
        df = simulate(vehicle_system(scenario, fmu_dir, work, _setup(spec, observers, start)), progress=False,
                      timeout=timeout)
    except FMUError as exc:          # a run that stops is a result too: say so in its row
        return {**row, "passed": False, "error": str(exc)}
    except RunTimeout as exc:
        return {**row, "passed": False, "error": f"timeout: {exc}"}
    return {**row, **evaluate(df, scenario, start)}


#: (jobs of (RunSpec, the scenario of a fault-free drive or None), progress label) -> one row per
#: job, in order: :func:`serial_runner` here, :func:`.limp_home_cluster.cluster_runner` on Dask
RunJobs = Callable[[Sequence[tuple[RunSpec, "Scenario | None"]], str], list[dict[str, object]]]


def serial_runner(fmu_dir: Path, observers: Mapping[str, Observers], A: float, work: Path,
                  progress: bool = True) -> RunJobs:
    """Each job in turn in this process (a plain loop with a progress bar)."""
    def run(jobs: Sequence[tuple[RunSpec, Scenario | None]], label: str) -> list[dict[str, object]]:
        return [run_one(s, fmu_dir, observers, A, Path(work) / f"{label}{k}", scenario=sc)
                for k, (s, sc) in enumerate(tqdm(jobs, desc=label, unit="run", disable=not progress))]
    return run


def _table(rows: list[dict[str, object]]) -> pd.DataFrame:
    out = pd.DataFrame(rows, columns=list(UNITS))
    out.attrs["units"] = dict(UNITS)
    return out


def run_campaign(specs: Sequence[RunSpec], fmu_dir: Path, observers: Mapping[str, Observers], A: float,
                 work: Path, progress: bool = True, runner: RunJobs | None = None) -> pd.DataFrame:
    """Each spec (by ``runner``: default :func:`serial_runner`): one row per run."""
    return campaign_rows(runner or serial_runner(fmu_dir, observers, A, work, progress), specs)


def campaign_rows(run: RunJobs, specs: Sequence[RunSpec]) -> pd.DataFrame:
    """The campaign's manoeuvre runs of ``specs`` by ``run``: one row per run."""
    return _table(run([(s, None) for s in specs], "limp-home"))


def fault_free_jobs(drives: Sequence[Driving], observer_names: Sequence[str] = ("ay", "no-ay"),
                    esp: Mapping[str, float] | None = None) -> list[tuple[RunSpec, Scenario]]:
    """Each fault-free drive with the ESP in auto mode (``esp``: its parameters), for each observer."""
    return [(RunSpec(d.name, float(d.scenario.road["friction_left"].iloc[0]), observer=o, esp=dict(esp or {})),
             d.scenario) for o in observer_names for d in drives]


def run_fault_free(drives: Sequence[Driving], fmu_dir: Path, observers: Mapping[str, Observers], A: float,
                   work: Path, observer_names: Sequence[str] = ("ay", "no-ay"), progress: bool = True,
                   esp: Mapping[str, float] | None = None, runner: RunJobs | None = None) -> pd.DataFrame:
    """Each fault-free drive with the ESP in auto mode (``esp``: its parameters), for each observer:
    one row per run."""
    return fault_free_rows(runner or serial_runner(fmu_dir, observers, A, work, progress), drives, observer_names, esp)


def fault_free_rows(run: RunJobs, drives: Sequence[Driving], observer_names: Sequence[str] = ("ay", "no-ay"),
                    esp: Mapping[str, float] | None = None) -> pd.DataFrame:
    """The fault-free drives (:func:`fault_free_jobs`) by ``run``: one row per run."""
    return _table(run(fault_free_jobs(drives, observer_names, esp), "fault-free"))


# ---- tables and plots -------------------------------------------------------------------------------

def with_twins(runs: pd.DataFrame, free: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with ``twin_alarm``: whether the fault-free run of the same manoeuvre, friction and
    observer (``"<manoeuvre> mu <friction>"`` in ``free``) raised the monitor's alarm at all; a
    detection in a run whose twin alarms is not attributable to the fault (a twin that stopped with
    an error has no alarm to blame)."""
    key = free.set_index(["manoeuvre", "observer"])["alarm_before_fault"].astype("boolean").fillna(False).astype(bool)
    names = runs["manoeuvre"] + " mu " + runs["friction"].map(lambda m: f"{m:g}")
    out = runs.copy()
    out["twin_alarm"] = [bool(key.get((n, o), False)) for n, o in zip(names, runs["observer"])]
    out.attrs["units"] = dict(runs.attrs.get("units", UNITS))
    return out


def _attributable(df: pd.DataFrame) -> pd.DataFrame:
    """The auto-mode runs whose fault-free twin raised no alarm (all of them without twins)."""
    auto = df[df["source"] == "auto"]
    if "twin_alarm" in auto.columns:
        auto = auto[~auto["twin_alarm"].fillna(False).astype(bool)]
    return auto


def by_fault_and_manoeuvre(df: pd.DataFrame) -> pd.DataFrame:
    """Per fault type and manoeuvre (over frictions, timings and observers; auto mode, runs whose
    fault-free twin raised no alarm): runs, detected share, median and largest detection time,
    passed share."""
    auto = _attributable(df)
    g = auto.groupby(["fault", "manoeuvre"], sort=False)
    out = pd.DataFrame({"runs": g.size(), "detected": g["detected"].mean(),
                        "detection_time_median": g["detection_time"].median(),
                        "detection_time_max": g["detection_time"].max(),
                        "runs_with_error": g["error_onset"].apply(lambda v: int(np.isfinite(v.to_numpy(float)).sum())),
                        "latency_max": g["detection_latency"].max(),
                        "passed": g["passed"].mean()}).reset_index()
    out.attrs["units"] = {"detected": "share", "passed": "share", "detection_time_median": "s",
                          "detection_time_max": "s", "latency_max": "s"}
    return out


def detection_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per fault type (auto mode, runs whose fault-free twin raised no alarm): detected share and
    detection times from the fault's start; over the runs where the sensor error reached 5 deg/s
    (``runs_with_error``; the others have nothing to detect at that size), the share detected and
    the latency from the error's onset; ``target_met`` for faults of 5 deg/s and more: every run
    with the error detected within 100 ms of its onset."""
    auto = _attributable(df)
    g = auto.groupby("fault", sort=False)
    err = auto[np.isfinite(auto["error_onset"].to_numpy(float))]
    ge = err.groupby("fault", sort=False)
    latency = err["detection_latency"].where(err["detected"].astype(bool))
    out = pd.DataFrame({"runs": g.size(), "size": g["fault_size"].first(), "detected": g["detected"].mean(),
                        "detection_time_median": g["detection_time"].median(),
                        "detection_time_max": g["detection_time"].max(),
                        "runs_with_error": ge.size(), "detected_with_error": ge["detected"].mean(),
                        "latency_median": latency.groupby(err["fault"], sort=False).median(),
                        "latency_max": latency.groupby(err["fault"], sort=False).max()}).reset_index()
    out["runs_with_error"] = out["runs_with_error"].fillna(0).astype(int)
    big = out["size"] >= 5.0
    met = (out["detected_with_error"] == 1.0) & (out["latency_max"] <= 0.100 + 1e-9)
    out["target_met"] = np.where(big, met, np.nan)
    out.attrs["units"] = {"size": "deg/s", "detected": "share", "detection_time_median": "s",
                          "detection_time_max": "s", "detected_with_error": "share", "latency_median": "s",
                          "latency_max": "s"}
    return out


def auto_against_sensor(df: pd.DataFrame) -> pd.DataFrame:
    """The sine with dwell with each fault (during): auto mode against the ESP on the faulty sensor."""
    swd = df[(df["manoeuvre"] == "sine with dwell") & (df["timing"] == "during") & (df["observer"] == "ay")]
    key = ["fault", "friction"]
    a = swd[swd["source"] == "auto"].set_index(key)["passed"]
    s = swd[swd["source"] == "sensor"].set_index(key)["passed"]
    out = pd.DataFrame({"passed_sensor_only": s, "passed_auto": a}).dropna().reset_index()
    out["auto_rescues"] = ~out["passed_sensor_only"].astype(bool) & out["passed_auto"].astype(bool)
    return out


def false_alarms(free: pd.DataFrame) -> pd.DataFrame:
    """Per observer: simulated time, runs with a monitor alarm, runs with ``valid`` false, and the time."""
    g = free.groupby("observer", sort=False)
    out = pd.DataFrame({"runs": g.size(), "driving_time": g["duration"].sum(),
                        "runs_with_monitor_alarm": g["alarm_before_fault"].sum(),
                        "monitor_alarm_time": g["sensor_fault_time"].sum(),
                        "runs_with_observer_invalid": g["observer_invalid_time"].apply(lambda v: int((v > 0).sum())),
                        "observer_invalid_time": g["observer_invalid_time"].sum()}).reset_index()
    out.attrs["units"] = {"driving_time": "s", "monitor_alarm_time": "s", "observer_invalid_time": "s"}
    return out


def detection_plot(df: pd.DataFrame, path: Path, title: str = "") -> Path:
    """Detection latency per fault type, from the onset of a 5 deg/s error (each run a dot, by
    observer, at least 1 ms; auto mode, runs whose fault-free twin raised no alarm), the 100 ms
    target, and the share of the runs with such an error that were detected."""
    auto = _attributable(df)
    faults = list(dict.fromkeys(auto["fault"]))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13.0, 4.5), gridspec_kw={"width_ratios": [3, 1]})
    rng = np.random.default_rng(0)
    for k, (obs, colour) in enumerate((("ay", "C0"), ("no-ay", "C1"))):
        for j, f in enumerate(faults):
            part = auto[(auto["fault"] == f) & (auto["observer"] == obs) & auto["detected"].astype(bool)
                        & np.isfinite(auto["error_onset"].to_numpy(float))]
            x = j + (k - 0.5) * 0.3 + rng.uniform(-0.08, 0.08, len(part))
            ax.plot(x, np.maximum(1e3 * part["detection_latency"], 1.0), "o", ms=3, color=colour, alpha=0.6,
                    label=f"observer {obs}" if j == 0 else None)
    ax.axhline(100.0, color="red", ls=":", lw=1.0, label="target 100 ms (faults >= 5 deg/s)")
    ax.set_xticks(range(len(faults)), faults, rotation=30, ha="right")
    ax.set_ylabel("detection from a 5 deg/s error [ms]")
    ax.set_yscale("log")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=7)
    with_error = auto[np.isfinite(auto["error_onset"].to_numpy(float))]
    share = with_error.groupby("fault", sort=False)["detected"].mean().reindex(faults)
    bx.barh(range(len(faults)), 100.0 * share.to_numpy(float))
    bx.set_yticks(range(len(faults)), faults)
    bx.invert_yaxis()
    bx.set_xlabel("runs with a 5 deg/s error detected [%]")
    bx.grid(True, alpha=0.3)
    return finish(fig, path, title)


@dataclass(frozen=True)
class Campaign:
    """What :func:`limp_home` runs: frictions, faults, manoeuvres, the fault-free drives."""

    frictions: tuple[float, ...] = (1.0, 0.5)
    faults: tuple[FaultCase, ...] = field(default_factory=lambda: tuple(fault_cases()))
    cases: tuple[ManoeuvreCase, ...] = field(default_factory=lambda: tuple(manoeuvre_cases()))
    #: the fault-free drives (None: :func:`fault_free_drives` for the campaign's A)
    drives: tuple[Driving, ...] | None = None
    esp: Mapping[str, float] = field(default_factory=dict)

    def specs(self) -> list[RunSpec]:
        runs = fault_specs(self.frictions, self.faults, self.cases) + sensor_only_specs(self.frictions, self.faults)
        return [replace(s, esp=dict(self.esp)) for s in runs]


def quick_campaign(A: float) -> Campaign:
    """A short campaign (tests, `--quick`): mu 1, straight driving and the sine with dwell, a dozen
    fault-free drives of at most 15 s."""
    cases = tuple(c for c in manoeuvre_cases() if c.name in ("straight", "sine with dwell"))
    drives = tuple(d for d in fault_free_drives(A) if d.scenario.stop_time <= 15.0)[:12]
    return Campaign(frictions=(1.0,), cases=cases, drives=drives)


def limp_home(out: Path, fmu_dir: Path, observers: Mapping[str, Observers], A: float,
              campaign: Campaign = Campaign(), progress: bool = True, *, workers: int | None = None,
              scheduler: str | None = None) -> dict[str, Path]:
    """The campaign into ``out``: runs.csv (every run), fault_free.csv, by_fault_and_manoeuvre.csv,
    detection.csv, false_alarms.csv, auto_vs_sensor.csv and detection.png. With ``workers`` (a
    LocalCluster of that many processes) or ``scheduler`` (an existing Dask cluster), the runs are
    tasks on Dask distributed (:mod:`.limp_home_cluster`); otherwise they run here, one after another."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    drives = fault_free_drives(A) if campaign.drives is None else campaign.drives
    if workers is None and scheduler is None:
        return _limp_home(out, campaign, drives, serial_runner(fmu_dir, observers, A, out / "work", progress))
    from .limp_home_cluster import cluster_runner
    with cluster_runner(fmu_dir, observers, A, scheduler=scheduler, workers=workers, progress=progress) as run:
        return _limp_home(out, campaign, drives, run)


def _limp_home(out: Path, campaign: Campaign, drives: Sequence[Driving], run: RunJobs) -> dict[str, Path]:
    free = fault_free_rows(run, drives, esp=campaign.esp)
    runs = with_twins(campaign_rows(run, campaign.specs()), free)
    files = {"runs": write_table(runs, out / "runs.csv"), "fault_free": write_table(free, out / "fault_free.csv"),
             "by_fault_and_manoeuvre": write_table(by_fault_and_manoeuvre(runs), out / "by_fault_and_manoeuvre.csv"),
             "detection": write_table(detection_summary(runs), out / "detection.csv"),
             "false_alarms": write_table(false_alarms(free), out / "false_alarms.csv"),
             "auto_vs_sensor": write_table(auto_against_sensor(runs), out / "auto_vs_sensor.csv")}
    files["plot"] = detection_plot(runs, out / "detection.png",
                                   "Yaw-rate sensor faults: detection by the ESP's monitor (auto mode)")
    return files
