"""Identification of an observer spec: fit every candidate structure on the training experiments,
score it on the validation experiments (never the test ones), keep the best, and describe it.

``identify(kind, dataset)`` returns the :class:`.spec.ObserverSpec`; ``spec.selection["candidates"]``
holds the table of every candidate (also :func:`candidate_table`). ``identify_structures`` also returns
the spec of the best candidate of each other structure type, for scoring every structure on the test
experiments (``vsensor evaluate --structures``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from vsensor.cosim.units import RAD_TO_DEG

from . import corrections as corr
from . import forked
from .dataset import Dataset, Experiment, standstill_mask
from .linear import LinearDVS
from .lpv import SIGNED_SLIP, LpvDVS
from .mirror import mirror_column, standstill_means, with_mirrored_training
from .modal import SLOW_TAUS, TAUS, ModalBandDVS
from .nsm import NSMEstimator
from .recursive import RecursiveDVS
from .regressors import target
from .scores import highpass
from .frontend import port_matrix
from .spec import Domain, ErrorBound, ObserverSpec, corrected_inputs, ports_of
from .signals import MODAL, SensorKind
from .statespace import StateSpaceEstimator
from .structures import Estimator

SETTLE = 0.5
"""Seconds at the start of each experiment left out of the validation errors (estimators start at rest)."""


@dataclass(frozen=True)
class Candidate:
    """One structure with its orders: ``factory()`` makes the unfitted estimator."""

    label: str
    structure: str
    params: dict[str, Any]
    factory: Callable[[], Estimator]


@dataclass
class Scored:
    candidate: Candidate
    estimator: Estimator | None
    rms: np.ndarray
    max: np.ndarray
    score: float
    seconds: float
    error: str = ""


def linear_candidates(kind: SensorKind, orders: Sequence[int] = (5, 10, 20, 30), stride: int = 1) -> list[Candidate]:
    """Linear DVS over ``nu = ny`` in ``orders``, on the plain inputs and (yaw rate) with the turn kinematics."""
    feats = ("raw",) if kind.name == MODAL.name else ("raw", "yaw")
    return [Candidate(f"linear {f} nu={n} ny={n}", "linear", {"features": f, "nu": n, "ny": n},
                      lambda f=f, n=n: LinearDVS(nu=n, ny=n, features=f, stride=stride))
            for f in feats for n in orders]


def lpv_candidates(orders: Sequence[int] = (10, 20), knots: Sequence[int] = (3,), features: str = "raw",
                   stride: int = 2, slip: int = 0, axle_slip: Sequence[float] = (),
                   standstill: bool = False) -> list[Candidate]:
    """Speed-scheduled DVS (knots over the training speeds) for each order ``nu = ny``; with ``slip``
    knots of the wheel-slip indicator too (the tensor grid of both), or with the knots ``axle_slip``
    of its signed form (:func:`.lpv.with_axle_slip`: which axle's wheels run slower); ``standstill``:
    the zero vertex at 0 m/s (:class:`.lpv.LpvDVS`; the default yaw-rate candidates have it)."""
    def schedules(k: int) -> tuple[tuple[str, int | tuple[float, ...]], ...]:
        if axle_slip:
            return (("speed", k), (SIGNED_SLIP, tuple(axle_slip)))
        return (("speed", k),) + ((("slip", slip),) if slip else ())
    label = (f" axle-slip {'/'.join(f'{v:g}' for v in axle_slip)}" if axle_slip
             else f" slip x{slip}" if slip else "") + (" standstill" if standstill else "")
    return [Candidate(f"lpv {features} speed x{k}{label} nu={n} ny={n}", "lpv",
                      {"features": features, "schedule": f"speed x{k}{label}", "nu": n, "ny": n},
                      lambda n=n, k=k: LpvDVS(nu=n, ny=n, schedules=schedules(k), features=features, stride=stride,
                                              standstill=standstill))
            for k in knots for n in orders]


def recursive_candidates(orders: Sequence[tuple[int, int]] = ((10, 2),), max_nfev: int = 10,
                         stride: int = 8, features: str = "raw") -> list[Candidate]:
    """Recursive DVS fitted by output error (at most ``max_nfev`` simulations of the training data, the
    residuals of every ``stride``-th sample), for each (``nu = ny``, ``nz``)."""
    return [Candidate(f"recursive {features} nu={n} ny={n} nz={nz}", "recursive",
                      {"features": features, "nu": n, "ny": n, "nz": nz},
                      lambda n=n, nz=nz: RecursiveDVS(nu=n, ny=n, nz=nz, features=features, max_nfev=max_nfev,
                                                      stride=stride))
            for n, nz in orders]


def statespace_candidates(speeds: Sequence[int] = (1, 2)) -> list[Candidate]:
    """The seed's state-space form (:class:`.statespace.StateSpaceEstimator`: the development sensors as
    states, C = I, turned into the observer by a Kalman gain) with each number of speed scheduling points."""
    return [Candidate(f"statespace speed x{n}", "statespace", {"speeds": n},
                      lambda n=n: StateSpaceEstimator(speeds=n)) for n in speeds]


def nsm_candidates(pool: int = 20000, max_points: int = 1000, pair_samples: int = 2000) -> list[Candidate]:
    """Nonlinear set membership on the residual of its ridge prior (:class:`.nsm.NSMEstimator`, gamma and
    epsilon estimated from the data), reduced to ``max_points`` points drawn from a ``pool`` of
    training samples so that one evaluation stays cheap."""
    return [Candidate(f"nsm points={max_points}", "nsm", {"points": max_points},
                      lambda: NSMEstimator(pool=pool, max_points=max_points, pair_samples=pair_samples))]


def modal_band_candidates(taus: Sequence[tuple[float, ...]] = (TAUS,)) -> list[Candidate]:
    """The modal sensor from the suspension forces (:mod:`.modal`), one per bank of integral time constants."""
    return [Candidate(f"linear modal-band taus={','.join(f'{t:g}' for t in ts)}", "linear",
                      {"features": "modal-band", "nu": 0, "ny": 0},
                      lambda ts=ts: ModalBandDVS(taus=ts)) for ts in taus]


#: knots of the signed axle slip in the default yaw-rate candidates: a braked front wheel at about 40 %
#: slip gives -0.1, a braked rear wheel +0.1
AXLE_SLIP_KNOTS = (-0.1, 0.0, 0.1)


def default_candidates(kind: SensorKind) -> list[Candidate]:
    """The default search: every structure (linear, LPV, recursive, state-space, NSM) is fitted and
    scored on validation, so the selection table holds each of them, listed roughly costliest first
    (the order the worker processes of :func:`score_candidates` start them in).

    - Yaw rate: the form scheduled on speed and on the signed slip of the axles (:func:`.lpv.with_axle_slip`:
      which axle the ESP or the ABS brakes, and so which axle's speed difference still tells the yaw
      rate) of two orders, on every 4th sample (20 ms: as good on the validation experiments as every
      2nd, at half the cost), with the zero vertex at rest (``standstill``); the recursive form by output
      error (three simulations of the training data, every 16th residual); NSM on 1000 points; the
      seed's state-space form at one and at two speed points; the linear form on the turn kinematics.
    - Modal: NSM, the recursive form on the physics features, the sensor from the suspension forces
      fitted as scored and in the skyhook's band (two banks of integrals: :data:`.modal.TAUS` and
      :data:`.modal.SLOW_TAUS`), a plain linear form and one on the physics features of
      :func:`.features.modal_features`. The state-space form needs states measured during development,
      which the modal sensor has not (its reference is computed off-line).

    The recursive and NSM settings are what keeps all three sensors within the 60 s of
    ``benchmarks/identify.py``; more simulations (``recursive_candidates(max_nfev=10, stride=8,
    features="yaw")``) or
    points (``nsm_candidates(40000, 2000, 5000)``) scored slightly better on validation on the default
    campaign (yaw rate with ay: 0.183 and 0.230 against 0.186 and 0.238) and neither came near the LPV
    form (0.128). On the campaign data of an earlier plant the speed-only schedule (validation RMS 0.56
    against 0.49 deg/s) did not beat the signed-slip one. The schedule on the unsigned slip
    (``lpv_candidates(slip=2)``) is not in the default search although, on the campaign collected with
    the FMUs of that time (an earlier plant), it scored better on validation with ay (0.119 against
    0.128; without ay 0.176 against 0.176): with it, the ESP on the virtual yaw rate followed the
    sensor-based ESP less closely in the FMVSS 126 series (peak yaw rate within 10 % in 25 of 44 runs
    against 34). That is a choice made on closed-loop results, which are then no longer independent
    evidence; the unsigned schedule and the speed-only one remain candidates to pass.

    The low-pass bank of the turn kinematics (``features="yaw-bank"``, :func:`.features.yaw_features`:
    a longer memory of the steering and of the axles' wheel-speed differences) is not in the default
    search either, for the same reason. On the default campaign it scores better on validation (with
    ay 0.117 against 0.128, without 0.170 against 0.179) and on the held-out tests (0.59 against 0.61
    deg/s RMS; 1.03 against 1.21), but in closed loop: with ay the ESP on that virtual yaw rate had its
    peak yaw rate within 10 % of the sensor-based ESP's in 27 of the 44 runs of the series (up to 23 %
    above it from 10.5 A) and its ratios within 10.5 points (44 of 44 and 0.60 points without the
    bank); without ay the limp-home campaign's auto mode failed 8 of 440 runs (6 of them y = [] runs
    of the sine with dwell at friction 1) against 4."""
    if kind.name == MODAL.name:
        physics = [Candidate("linear modal nu=2 ny=2", "linear", {"features": "modal", "nu": 2, "ny": 2},
                             lambda: LinearDVS(nu=2, ny=2, features="modal", stride=2))]
        return (nsm_candidates() + recursive_candidates(((10, 2),), max_nfev=3, stride=16, features="modal")
                + modal_band_candidates((TAUS, SLOW_TAUS)) + linear_candidates(kind, (10,)) + physics)
    return (lpv_candidates((30, 20), (3,), features="yaw", stride=4, axle_slip=AXLE_SLIP_KNOTS, standstill=True)
            + recursive_candidates(((10, 2),), max_nfev=3, stride=16, features="yaw") + nsm_candidates()
            + statespace_candidates() + linear_candidates(kind, (20,), stride=4)[1:])


def default_corrections(kind: SensorKind) -> tuple[corr.WheelRadiusCorrection, ...]:
    names = {p.name for p in kind.inputs}
    return (corr.WheelRadiusCorrection(),) if set(corr.WHEELS) | {corr.STEER} <= names else ()


def for_sensor(dataset: Dataset, kind: SensorKind) -> Dataset:
    """The experiments made for this sensor (tagged with its name, ``yaw-rate`` for both yaw kinds);
    every experiment when none is tagged."""
    tag = "modal" if kind.name == MODAL.name else "yaw-rate"
    sub = dataset.tagged(tag)
    return sub if len(sub) else dataset


def corrected_dataset(dataset: Dataset, spec: ObserverSpec) -> Dataset:
    """Each experiment with its input columns replaced by the corrected inputs (the other columns kept)."""
    if not spec.corrections:
        return dataset
    out = []
    for e in dataset:
        x = corrected_inputs(spec, e)
        df = e.data.copy()
        for i, p in enumerate(spec.inputs):
            df[p.column] = x[:, i]
        out.append(Experiment(e.name, df, e.split, e.sample_time, e.units, e.scenario, e.parameters, e.seed, e.tags))
    return Dataset(tuple(out))


STANDSTILL = 0.5
"""Wheel speed [rad/s] below which (all four) the car stands still."""


def reference_offset(dataset: Dataset, kind: SensorKind) -> tuple[np.ndarray, int]:
    """The development sensor's offset: the mean of z over the training samples where the car stands
    still (every wheel speed below ``STANDSTILL``, e.g. on the four-post rig), as a gyro is zeroed at
    standstill; zeros when the kind's z is not zero at rest or no training sample stands still.
    Returns the offset (nz,) and the number of samples it is the mean of."""
    nz = len(kind.z)
    if not kind.zero_at_standstill:
        return np.zeros(nz), 0
    zs = []
    for e in dataset.split("train"):
        still = standstill_mask(e, STANDSTILL)
        if still is None or not {p.column for p in kind.z} <= set(e.data.columns):
            continue
        zs.append(target(e, kind)[still])
    z = np.vstack(zs) if zs else np.zeros((0, nz))
    return (z.mean(axis=0) if len(z) else np.zeros(nz)), len(z)


def zeroed_dataset(dataset: Dataset, kind: SensorKind, offset: np.ndarray) -> Dataset:
    """Each experiment with ``offset`` taken from its z columns."""
    if not np.any(offset):
        return dataset
    out = []
    for e in dataset:
        df = e.data.copy()
        for k, p in enumerate(kind.z):
            df[p.column] = df[p.column].to_numpy(float) - offset[k]
        out.append(Experiment(e.name, df, e.split, e.sample_time, e.units, e.scenario, e.parameters, e.seed, e.tags))
    return Dataset(tuple(out))


def validation_errors(estimator: Estimator, validation: Dataset, kind: SensorKind) -> list[np.ndarray]:
    """z - zhat on each validation experiment after its first ``SETTLE`` seconds; for the modal sensor
    both high-passed first, as ``vsensor evaluate`` scores them (:data:`.scores.MODAL_HIGHPASS`)."""
    out = []
    for e in validation:
        k = int(round(SETTLE / e.sample_time))
        err = target(e, kind) - np.asarray(estimator.predict(e), float).reshape(len(e.data), -1)
        if kind.name == MODAL.name:
            err = np.column_stack([highpass(err[:, j], e.sample_time) for j in range(err.shape[1])])
        out.append(err[k:])
    return out


def score_candidate(c: Candidate, data: Dataset, kind: SensorKind, zscale: np.ndarray) -> Scored:
    t0 = time.perf_counter()
    val = data.split("validation")
    try:
        est = c.factory().fit(data, kind)
        errs = validation_errors(est, val, kind)
    except (ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
        nz = len(kind.z)
        return Scored(c, None, np.full(nz, np.nan), np.full(nz, np.nan), np.inf, time.perf_counter() - t0, str(exc))
    e = np.vstack(errs)
    rms = np.sqrt(np.mean(e ** 2, axis=0))
    mx = np.max(np.abs(e), axis=0)
    score = float(np.mean(rms / zscale))
    if not np.isfinite(score):
        score = np.inf
    return Scored(c, est, rms, mx, score, time.perf_counter() - t0)


def _score_forked(index: int) -> tuple[Any, ...]:
    """Candidate ``index`` of the list a worker was forked with, fitted and scored there; returned without
    the candidate (its factory is a closure, which does not pickle)."""
    cands, data, kind, zscale = forked.data()
    s = score_candidate(cands[index], data, kind, zscale)
    return s.estimator, s.rms, s.max, s.score, s.seconds, s.error


def score_candidates(cands: Sequence[Candidate], data: Dataset, kind: SensorKind, zscale: np.ndarray,
                     workers: int = forked.WORKERS, progress: bool = True) -> list[Scored]:
    """Each candidate fitted and scored (:func:`score_candidate`), in the order given, in up to ``workers``
    processes forked with the data (:mod:`.forked`; started in the order given, so list the costly ones
    first), one BLAS thread each; here, one after the other, with one worker or one candidate."""
    pool = forked.pool(workers, len(cands), list(cands), data, kind, zscale)
    with tqdm(total=len(cands), desc=f"identify {kind.name}", unit="candidate", disable=not progress) as bar:
        if pool is None:
            # the products are per experiment and small: one BLAS thread is faster than several contending ones
            with threadpool_limits(1, "blas"):
                out = []
                for c in cands:
                    out.append(score_candidate(c, data, kind, zscale))
                    bar.update()
            return out
        results: dict[int, Scored] = {}
        with forked.running(pool):
            futures = {pool.submit(_score_forked, i): i for i in range(len(cands))}
            for f in as_completed(futures):
                i = futures[f]
                results[i] = Scored(cands[i], *f.result())
                bar.update()
    return [results[i] for i in range(len(cands))]


def table(scored: Sequence[Scored], kind: SensorKind) -> list[dict[str, Any]]:
    rows = []
    for s in scored:
        est = s.estimator
        rows.append({"label": s.candidate.label, "structure": s.candidate.structure, **s.candidate.params,
                     "score": s.score if np.isfinite(s.score) else None,
                     "validation_rms": [float(v) if np.isfinite(v) else None for v in s.rms],
                     "validation_max": [float(v) if np.isfinite(v) else None for v in s.max],
                     "n_parameters": int(getattr(est, "n_parameters", 0) or 0),
                     "fit_seconds": round(s.seconds, 3), "error": s.error})
    return rows


def candidate_table(spec: ObserverSpec) -> pd.DataFrame:
    """The selection table of ``spec`` (one row per candidate, best first), errors in display units."""
    rows = spec.selection.get("candidates", [])
    df = pd.DataFrame(rows)
    if df.empty:
        return df
    units = {}
    for k, p in enumerate(spec.outputs):
        f, unit = (RAD_TO_DEG, "deg/s") if p.unit == "rad/s" else (1.0, p.unit)
        short = p.name.replace("_virtual", "")
        for stat in ("rms", "max"):
            col = f"{stat}_{short}"
            df[col] = [None if v[k] is None else v[k] * f for v in df[f"validation_{stat}"]]
            units[col] = unit
    df = df.drop(columns=["validation_rms", "validation_max"]).sort_values("score", na_position="last")
    df.attrs["units"] = units
    return df.reset_index(drop=True)


def training_description(dataset: Dataset, kind: SensorKind) -> dict[str, Any]:
    """Experiment names, splits, durations, manoeuvres and the speed range (from the rear wheels when
    the sensor reads them, else from the scenario)."""
    rows, speeds = [], []
    for e in dataset:
        if {"wheel_speed_rl", "wheel_speed_rr"} <= set(e.data.columns):
            v = 0.15 * (e.column("wheel_speed_rl") + e.column("wheel_speed_rr"))
            lo, hi = float(v.min()), float(v.max())
        else:
            s = float(e.scenario.get("args", {}).get("speed", np.nan)) if isinstance(e.scenario, dict) else np.nan
            lo = hi = s
        speeds += [lo, hi]
        rows.append({"name": e.name, "split": e.split, "duration": round(e.duration, 3),
                     "manoeuvre": str(e.scenario.get("manoeuvre", "")), "tags": list(e.tags),
                     "speed_min": None if np.isnan(lo) else round(lo, 3),
                     "speed_max": None if np.isnan(hi) else round(hi, 3)})
    sp = [s for s in speeds if np.isfinite(s)]
    return {"experiments": rows, "sensor": kind.name,
            "duration": {s: round(sum(r["duration"] for r in rows if r["split"] == s), 3)
                         for s in ("train", "validation")},
            "speed_range": [round(min(sp), 3), round(max(sp), 3)] if sp else None,
            "units": {"duration": "s", "speed_min": "m/s", "speed_max": "m/s", "speed_range": "m/s"}}


def identify(kind: SensorKind, dataset: Dataset, candidates: Sequence[Candidate] | None = None,
             corrections: Sequence[corr.WheelRadiusCorrection] | None = None, margin: float = 0.1,
             progress: bool = True, mirror: bool = True, workers: int = forked.WORKERS) -> ObserverSpec:
    """Fit every candidate (default :func:`default_candidates`; pass any registered estimator's
    factory as a :class:`Candidate`), select the least validation error (mean over outputs of the
    RMS error divided by the validation RMS of z), and return its spec. ``mirror``: the training
    experiments of a yaw-rate sensor are fitted together with their mirrors (:mod:`.mirror`); ``workers``:
    processes the candidates are fitted in (:func:`score_candidates`)."""
    return identify_structures(kind, dataset, candidates, corrections, margin, progress, mirror, workers,
                               structures=False)[0]


def identify_structures(kind: SensorKind, dataset: Dataset, candidates: Sequence[Candidate] | None = None,
                        corrections: Sequence[corr.WheelRadiusCorrection] | None = None, margin: float = 0.1,
                        progress: bool = True, mirror: bool = True, workers: int = forked.WORKERS,
                        structures: bool = True) -> tuple[ObserverSpec, dict[str, ObserverSpec]]:
    """:func:`identify` (the candidates fitted in up to ``workers`` processes, :func:`score_candidates`),
    and beside the selected spec the spec of the best candidate of each other structure type
    (``linear``, ``lpv``, ``recursive``, ``statespace``, ``nsm``: keyed by it) that could be fitted,
    each described as the selected one is (its ``selection`` names it and keeps the whole table),
    so that ``vsensor evaluate`` can score every structure on the test experiments (``structures``
    False: none, as :func:`identify`)."""
    data = for_sensor(dataset, kind).split("train", "validation")
    if not len(data.split("train")) or not len(data.split("validation")):
        raise ValueError(f"identify {kind.name}: needs train and validation experiments")
    inputs, outputs = ports_of(kind)
    corrections = default_corrections(kind) if corrections is None else tuple(corrections)
    base = ObserverSpec(kind.name, kind.model_name, data.sample_time, inputs, outputs,
                        structure={"type": "linear"}, corrections=corrections)
    data = corrected_dataset(data, base)
    offset, n_still = reference_offset(dataset, kind)
    data = zeroed_dataset(data, kind, offset)
    measured = data
    centres: dict[str, float] = {}
    if mirror:
        # the measured outputs y (the lateral accelerometer) read 0 at rest on a level road, so their
        # reading at standstill is the sensor's offset; a steering wheel at rest is where the driver left it
        odd = [p.column for p in kind.y if mirror_column(p.column) == (p.column, -1.0)]
        centres = standstill_means(data, odd, STANDSTILL)
        data = with_mirrored_training(data, kind, centres)
    zval = np.vstack([target(e, kind) for e in data.split("validation")])
    zscale = np.sqrt(np.mean((zval - zval.mean(axis=0)) ** 2, axis=0))
    zscale = np.where(zscale > 0, zscale, 1.0)
    cands = list(candidates) if candidates is not None else default_candidates(kind)
    scored = score_candidates(cands, data, kind, zscale, workers, progress)
    scored.sort(key=lambda s: s.score)
    best = scored[0]
    if best.estimator is None:
        raise ValueError(f"identify {kind.name}: no candidate could be fitted ({best.error})")
    train = data.split("train")
    rows = table(scored, kind)
    training = {**training_description(measured, kind),
                "mirrored": {"experiments": len(data) - len(measured), "centres": centres,
                             "description": "each training experiment also fitted in its left-right mirror "
                                            "(identify/mirror.py), the odd inputs in centres mirrored about "
                                            "their mean at standstill, the others about 0; the experiments "
                                            "above are as measured"}
                if len(data) > len(measured) else None,
                "reference_offset": {"value": [float(v) for v in offset], "samples": n_still,
                                     "description": "mean of z at standstill in the training experiments "
                                                    "(every wheel speed below "
                                                    f"{STANDSTILL:g} rad/s), taken from z before fitting"}}

    def spec_of(chosen: Scored) -> ObserverSpec:
        est = chosen.estimator
        assert est is not None
        bound = ErrorBound("structure" if hasattr(est, "predict_bound") else "constant",
                           tuple(float(v) for v in chosen.max), tuple(float(v) for v in chosen.rms), SETTLE)
        selection: dict[str, Any] = {"criterion": "mean over outputs of validation RMS(z - zhat) / RMS(z - mean z), "
                                                  f"first {SETTLE} s of each experiment left out",
                                     "selected": chosen.candidate.label, "candidates": rows}
        if chosen is not best:
            selection["note"] = (f"the best {chosen.candidate.structure} candidate, not the selection: "
                                 f"identify selected {best.candidate.label}")
        structure = est.to_structure()
        return ObserverSpec(kind.name, kind.model_name, data.sample_time, inputs, outputs, structure,
                            corrections, _domain(est, structure, train, inputs, margin), bound, training,
                            selection, getattr(est, "output_filter_", None))

    spec = spec_of(best)
    others: dict[str, ObserverSpec] = {}
    for s in scored if structures else ():      # best first: the first fitted one of each other type
        kind_of = s.candidate.structure
        if s.estimator is not None and kind_of != best.candidate.structure and kind_of not in others:
            others[kind_of] = spec_of(s)
    if progress:
        print(f"identify {kind.name}: candidates by validation error (selected {best.candidate.label})")
        print(candidate_table(spec).drop(columns=["error"]).to_string())
    return spec, others


def _domain(est: Estimator, structure: dict[str, Any], train: Dataset, inputs: Sequence[Any],
            margin: float) -> Domain:
    """The validity domain of a fitted estimator (``structure``: its ``to_structure()``) over the
    training experiments: of its features when it has a feature matrix (those it says matter,
    ``domain_features_``; never the low-pass bank's terms, group ``b``: a unit-gain low-pass stays
    within its source's range, which the domain holds, while the range of its training values is
    narrower than the source's, so a long steady turn would leave it), else of its input ports."""
    if hasattr(est, "feature_matrix"):
        names = [f["name"] for f in structure["features"]]
        values = np.vstack([est.feature_matrix(e) for e in train])  # type: ignore[attr-defined]
        chosen = getattr(est, "domain_features_", None)     # the features whose range matters, if it says
        bank = {f["name"] for f in structure["features"] if f.get("group") == "b"}
        chosen = [n for n in (names if chosen is None else chosen) if n not in bank]
        values = values[:, [names.index(n) for n in chosen]]
        return Domain.of_values("features", chosen, values, margin)
    values = np.vstack([port_matrix(e, [p.name for p in inputs], [p.column for p in inputs]) for e in train])
    return Domain.of_values("inputs", [p.name for p in inputs], values, margin)
