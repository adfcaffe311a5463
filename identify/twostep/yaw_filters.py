"""Two-step yaw-rate virtual sensors: the single-track model with a Kalman filter.

Measurements are those of the direct virtual sensor: the lateral accelerometer (unless the sensor
kind has y = []) and the two axles' kinematic yaw rates from the four wheel speeds (see
:mod:`.measure`); the steering-wheel angle is the model's input. The state is

    x = [vy, r, b_front, b_rear, b_ay]

with b_front, b_rear the kinematic yaw rates' rolling-radius offsets per m/s of speed (random walks;
they read v b) and b_ay the accelerometer's offset (a random walk; also a banked road). The
stationary gains are scheduled on the speed (:mod:`.kalman`).

``parameters="identified"``: nominal masses and geometry (the plant's defaults, the data sheet) with
Cf, Cr and the accelerometer gain identified from the training split (:mod:`.single_track`), nominal
wheel radii. ``parameters="exact"``: the perfect-model filter, every figure from the plant's
parameters of each experiment (its payload, CoG, wheel radii, cornering stiffnesses at the static
loads, roll gradient). In both, the noise intensities are tuned on the validation split against the
development yaw-rate sensor (never against the plant's truth).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from ..dataset import Dataset, Experiment
from ..signals import SensorKind, kind as sensor_kind
from ..structures import register
from . import ekf, kalman
from .ekf import TyreCurve
from .measure import YawSignals, yaw_signals
from .tuning import coordinate_search
from .single_track import SingleTrack, identify
from .vehicle import CORNERS, axle_cornering_stiffness, ay_sensor_gain, chassis, plant_defaults, plant_parameters

PARAMETERS = ("identified", "exact")
SPEEDS = (1.0, 2.0, 3.0, 4.5, 6.0, 8.0, 10.0, 13.0, 16.0, 20.0, 24.0, 28.0, 33.0, 38.0, 44.0, 50.0, 60.0)
"""Speeds [m/s] at which the stationary gains are designed."""
YAW_SENSOR = "yaw_rate_sensor"


@dataclass(frozen=True)
class YawNoise:
    """Noise model of the single-track filter (continuous process-noise intensities per second,
    measurement variances per sample)."""

    q_vy: float = 0.05          # (m/s2)^2 s: lateral force model error
    q_r: float = 0.02           # (rad/s2)^2 s: yaw moment model error
    q_bias: float = 1e-8        # (rad/m)^2/s: kinematic yaw-rate offsets
    q_ay_bias: float = 1e-4     # (m/s2)^2/s: accelerometer offset
    r_ay: float = 0.06 ** 2     # (m/s2)^2
    r_kin: float = 0.0065 ** 2  # (rad/s)^2
    q_mu: float = 1e-3          # 1/s: road friction (EKF only)
    mu_tau: float = ekf.MU_TAU  # s: the friction's return to its first guess (EKF only)

    def scaled(self, **factors: float) -> YawNoise:
        return replace(self, **{k: getattr(self, k) * f for k, f in factors.items()})


def nominal_model(p: Mapping[str, float]) -> SingleTrack:
    """The single-track model of the plant with parameters ``p`` (exact figures)."""
    ch = chassis(p)
    cf, cr = axle_cornering_stiffness(p)
    return SingleTrack(mass=ch.m, yaw_inertia=ch.iz, a=ch.a, b=ch.b, cf=cf, cr=cr,
                       ay_gain=ay_sensor_gain(p), steering_ratio=p["steering_ratio"])


@dataclass(frozen=True)
class FilterSetup:
    """What one run of the filter needs: the model, the wheels' radii, the tracks, the yaw-rate
    sensor's offset (to compare with it while tuning)."""

    model: SingleTrack
    radii: tuple[float, float, float, float]
    track_front: float
    track_rear: float
    yaw_sensor_offset: float = 0.0
    tyre: TyreCurve | None = None
    friction: float = 1.0           # the EKF's first guess of the road friction


GENERIC_TYRE = (1.19, -1.0)
"""Shape and curvature of a generic car tyre's lateral magic formula (Pacejka 2006, Table A3.1,
205/60R15): what the identified EKF assumes, knowing nothing of the plant's tyre."""


def tyre_curve(p: Mapping[str, float], shape: float, curvature: float, exact_friction: bool) -> TyreCurve:
    """Each axle's peak force per unit road friction at the static loads of parameters ``p``: with the
    plant's friction coefficients and their load sensitivity when ``exact_friction``, else 1 per N."""
    ch = chassis(p)
    peaks = []
    for axle, fz in (("front", ch.fz0[:2]), ("rear", ch.fz0[2:])):
        if exact_friction:
            f = np.asarray(fz) / p["tyre_nominal_load"]
            mu = np.maximum(1.0 - p["tyre_friction_load_sensitivity"] * (f - 1.0), 0.2) * p[f"tyre_friction_{axle}"]
            peaks.append(float(np.sum(mu * np.asarray(fz))))
        else:
            peaks.append(float(np.sum(fz)))
    return TyreCurve(shape=shape, curvature=curvature, peak_front=peaks[0], peak_rear=peaks[1])


def _setup_exact(experiment: Experiment | None) -> FilterSetup:
    p = plant_parameters(experiment)
    friction = 1.0
    if experiment is not None:
        friction = float(experiment.scenario.get("args", {}).get("friction", 1.0))
    return FilterSetup(model=nominal_model(p), radii=tuple(p[f"rolling_radius_{c}"] for c in CORNERS),
                       track_front=p["track_front"], track_rear=p["track_rear"],
                       yaw_sensor_offset=p["yaw_rate_sensor_bias"],
                       tyre=tyre_curve(p, p["tyre_shape_lateral"], p["tyre_curvature_lateral"], True),
                       friction=friction)


def _plant(model: SingleTrack, with_ay: bool):
    nx = 5 if with_ay else 4

    def plant(v: float) -> tuple[np.ndarray, ...]:
        A2, B2, Cay, Day = model.matrices(v)
        A = np.zeros((nx, nx))
        A[:2, :2] = A2
        B = np.zeros((nx, 1))
        B[:2, 0] = B2
        rows, d = [], []
        if with_ay:
            rows.append(np.r_[model.ay_gain * Cay, 0.0, 0.0, 1.0])
            d.append(model.ay_gain * Day)
        rows.append(np.r_[0.0, 1.0, v, 0.0] if not with_ay else np.r_[0.0, 1.0, v, 0.0, 0.0])
        rows.append(np.r_[0.0, 1.0, 0.0, v] if not with_ay else np.r_[0.0, 1.0, 0.0, v, 0.0])
        d += [0.0, 0.0]
        return A, B, np.array(rows), np.array(d).reshape(-1, 1)
    return plant


def _covariances(noise: YawNoise, with_ay: bool) -> tuple[np.ndarray, np.ndarray]:
    q = [noise.q_vy, noise.q_r, noise.q_bias, noise.q_bias] + ([noise.q_ay_bias] if with_ay else [])
    r = ([noise.r_ay] if with_ay else []) + [noise.r_kin, noise.r_kin]
    return np.diag(q), np.diag(r)


def _prior(with_ay: bool) -> tuple[np.ndarray, np.ndarray]:
    p = [0.3 ** 2, 0.05 ** 2, 0.005 ** 2, 0.005 ** 2] + ([0.3 ** 2] if with_ay else [])
    return np.zeros(len(p)), np.diag(p)


def design_gains(model: SingleTrack, noise: YawNoise, with_ay: bool, sample_time: float,
                 speeds: tuple[float, ...] = SPEEDS) -> kalman.ScheduledGains:
    Q, R = _covariances(noise, with_ay)
    return kalman.design(_plant(model, with_ay), np.asarray(speeds), Q, R, sample_time)


def filter_run(gains: kalman.ScheduledGains, s: YawSignals, with_ay: bool, warm_up: int) -> np.ndarray:
    """The filtered states over one run (n, nx)."""
    y = np.stack(([s.ay] if with_ay else []) + [s.r_front, s.r_rear], axis=1)
    x0, P0 = _prior(with_ay)
    valid = np.concatenate([np.ones((len(s), 1), bool), s.valid], axis=1) if with_ay else s.valid
    return kalman.run(gains, s.v, s.delta[:, None], y, x0, P0, warm_up, valid)


def _yaw_experiments(ds: Dataset, kind: SensorKind) -> Dataset:
    """Experiments with every column the filter needs (those tagged with the kind when any is)."""
    need = [p.column for p in kind.inputs] + [YAW_SENSOR]
    usable = Dataset(tuple(e for e in ds if all(c in e.data.columns for c in need)))
    tagged = usable.tagged("yaw-rate")
    return tagged if len(tagged) else usable


@register("kf_single_track")
class SingleTrackKalman:
    """Single-track model + speed-scheduled stationary Kalman filter (see the module docstring).

    ``parameters``: ``"identified"`` or ``"exact"``; ``noise``: a fixed :class:`YawNoise` (else tuned on
    the validation split when ``tune``); ``warm_up`` [s]: time-varying start of the filter."""

    TYPE = "kf_single_track"
    #: noise intensities the validation search tunes
    TUNED: tuple[str, ...] = ("q_vy", "q_r", "q_bias", "q_ay_bias", "r_ay")

    def __init__(self, parameters: str = "identified", noise: YawNoise | None = None, tune: bool = True,
                 warm_up: float = 1.0, speeds: tuple[float, ...] = SPEEDS) -> None:
        if parameters not in PARAMETERS:
            raise ValueError(f"parameters = {parameters!r}: choose one of {', '.join(PARAMETERS)}")
        self.parameters = parameters
        self.noise = noise
        self.tune = tune
        self.warm_up = warm_up
        self.speeds = tuple(float(v) for v in speeds)

    # ---- fitting ---------------------------------------------------------------------------------
    def fit(self, dataset: Dataset, kind: SensorKind) -> SingleTrackKalman:
        if kind.name not in ("yaw-rate", "yaw-rate-no-ay"):
            raise ValueError(f"{self.TYPE} estimates the yaw rate, not {kind.name!r}")
        self.kind_ = kind.name
        self.with_ay_ = bool(kind.y)
        self.sample_time_ = dataset.sample_time
        p = plant_defaults()
        if self.parameters == "identified":
            train = _yaw_experiments(dataset.split("train"), kind)
            nominal = replace(nominal_model(p), ay_gain=1.0)
            radii = tuple(p[f"rolling_radius_{c}"] for c in CORNERS)
            sig = [yaw_signals(e, nominal.steering_ratio, radii, p["track_front"], p["track_rear"]) for e in train]
            model, report = identify(nominal, sig, [e.column(YAW_SENSOR) for e in train], self.sample_time_,
                                     fit_ay_gain=self.with_ay_)
            self.model_ = model
            self.identification_ = report
            self.setup_ = FilterSetup(model=model, radii=radii, track_front=p["track_front"],
                                      track_rear=p["track_rear"], yaw_sensor_offset=report["yaw_rate_sensor_offset"],
                                      tyre=tyre_curve(p, *GENERIC_TYRE, exact_friction=False))
        else:
            self.model_ = None
            self.identification_ = {}
        noise = self.noise or YawNoise()
        if self.tune and self.noise is None:
            val = _yaw_experiments(dataset.split("validation"), kind)
            if len(val):
                noise = self._tune(noise, val)
        self.noise_ = noise
        self._gains_cache: dict[Any, kalman.ScheduledGains] = {}
        return self

    def _setup(self, experiment: Experiment) -> FilterSetup:
        return self.setup_ if self.parameters == "identified" else _setup_exact(experiment)

    def _gains(self, setup: FilterSetup, noise: YawNoise) -> kalman.ScheduledGains:
        key = (tuple(setup.model.to_dict().values()), tuple(asdict(noise).values()))
        cache = getattr(self, "_gains_cache", None)
        if cache is None:
            cache = self._gains_cache = {}
        if key not in cache:
            if len(cache) > 64:
                cache.clear()
            cache[key] = design_gains(setup.model, noise, self.with_ay_, self.sample_time_, self.speeds)
        return cache[key]

    def _run(self, experiment: Experiment, noise: YawNoise) -> np.ndarray:
        setup = self._setup(experiment)
        s = yaw_signals(experiment, setup.model.steering_ratio, setup.radii, setup.track_front,
                        setup.track_rear, with_ay=self.with_ay_)
        warm = int(round(self.warm_up / experiment.sample_time))
        return filter_run(self._gains(setup, noise), s, self.with_ay_, warm)

    def _run_all(self, experiments: Sequence[Experiment], noise: YawNoise) -> list[np.ndarray]:
        """The filtered states over each of ``experiments``."""
        return [self._run(e, noise) for e in experiments]

    def _tune(self, noise: YawNoise, val: Dataset) -> YawNoise:
        """Coordinate search (factors of 10^(+-1/2)) of the noise intensities that minimise the RMS
        error against the development yaw-rate sensor on the validation experiments."""
        settle = int(round(0.5 / self.sample_time_))
        experiments = list(val)
        refs = [e.column(YAW_SENSOR) - self._setup(e).yaw_sensor_offset for e in experiments]

        def cost(nz: YawNoise) -> float:
            err = [np.square(x[settle:, 1] - ref[settle:]) for x, ref in zip(self._run_all(experiments, nz), refs)]
            return float(np.sqrt(np.mean(np.concatenate(err))))

        names = [k for k in self.TUNED if self.with_ay_ or k not in ("q_ay_bias", "r_ay")]
        best, best_cost = coordinate_search(noise, names, cost)
        self.tuning_cost_ = best_cost
        return best

    # ---- estimating ------------------------------------------------------------------------------
    def predict(self, experiment: Experiment) -> np.ndarray:
        """The yaw-rate estimate [rad/s], shape (n, 1)."""
        return self.predict_many([experiment])[0]

    def predict_many(self, experiments: Sequence[Experiment]) -> list[np.ndarray]:
        """:meth:`predict` of each of ``experiments`` (the extended filter runs them together)."""
        if not hasattr(self, "noise_"):
            raise RuntimeError(f"{self.TYPE}: call fit before predict")
        return [x[:, 1:2] for x in self._run_all(experiments, self.noise_)]

    def states(self, experiment: Experiment) -> np.ndarray:
        """Every filtered state (vy, r, b_front, b_rear[, b_ay]) over ``experiment``."""
        return self._run(experiment, self.noise_)

    # ---- structure -------------------------------------------------------------------------------
    def to_structure(self) -> dict[str, Any]:
        return {"type": self.TYPE, "parameters": self.parameters, "kind": self.kind_,
                "sample_time": self.sample_time_, "warm_up": self.warm_up, "speeds": list(self.speeds),
                "noise": asdict(self.noise_),
                "model": None if self.model_ is None else self.model_.to_dict(),
                "radii": None if self.parameters == "exact" else list(self.setup_.radii),
                "tracks": None if self.parameters == "exact" else [self.setup_.track_front, self.setup_.track_rear],
                "yaw_sensor_offset": None if self.parameters == "exact" else self.setup_.yaw_sensor_offset,
                "identification": self.identification_,
                "tyre": None if self.parameters == "exact" else self.setup_.tyre.to_dict()}

    @classmethod
    def from_structure(cls, d: Mapping[str, Any]) -> SingleTrackKalman:
        try:
            est = cls(parameters=d["parameters"], noise=YawNoise(**d["noise"]), tune=False,
                      warm_up=float(d["warm_up"]), speeds=tuple(d["speeds"]))
            est.kind_ = sensor_kind(d["kind"]).name
            est.with_ay_ = bool(sensor_kind(d["kind"]).y)
            est.sample_time_ = float(d["sample_time"])
            est.noise_ = est.noise
            est.identification_ = dict(d.get("identification", {}))
            if est.parameters == "identified":
                est.model_ = SingleTrack.from_dict(d["model"])
                est.setup_ = FilterSetup(model=est.model_, radii=tuple(float(r) for r in d["radii"]),
                                         track_front=float(d["tracks"][0]), track_rear=float(d["tracks"][1]),
                                         yaw_sensor_offset=float(d["yaw_sensor_offset"]),
                                         tyre=TyreCurve(**{k: float(v) for k, v in d["tyre"].items()}))
            else:
                est.model_ = None
        except (KeyError, TypeError, IndexError) as exc:
            raise ValueError(f"{cls.TYPE} structure: missing or malformed field {exc}") from exc
        return est


@register("ekf_single_track")
class SingleTrackEKF(SingleTrackKalman):
    """Single-track model with saturating tyres and the road friction as a state, extended Kalman
    filter (:mod:`.ekf`), same measurements as :class:`SingleTrackKalman`. Identified: the linear
    filter's identified model with a generic tyre curve (:data:`GENERIC_TYRE`) and axle peaks from
    the nominal static loads; exact: the plant's tyre curve, friction coefficients and loads, the
    friction first guessed from the experiment's road."""

    TYPE = "ekf_single_track"
    #: the linear filter's intensities and the friction's (its noise and its return time), all on validation
    TUNED = ("q_vy", "q_r", "q_mu", "mu_tau", "q_bias", "q_ay_bias", "r_ay")

    def _run(self, experiment: Experiment, noise: YawNoise) -> np.ndarray:
        return self._run_all([experiment], noise)[0]

    def _run_all(self, experiments: Sequence[Experiment], noise: YawNoise) -> list[np.ndarray]:
        Q, R = _covariances(noise, self.with_ay_)
        x0, P0 = _prior(self.with_ay_)
        q = np.r_[np.diag(Q), noise.q_mu]
        P0 = np.diag(np.r_[np.diag(P0), 0.1 ** 2])
        runs = []
        for e in experiments:
            setup = self._setup(e)
            s = yaw_signals(e, setup.model.steering_ratio, setup.radii, setup.track_front, setup.track_rear,
                            with_ay=self.with_ay_)
            runs.append(ekf.Run(setup.model, setup.tyre, s, np.r_[x0, setup.friction], noise.mu_tau))
        sample_times = {round(e.sample_time, 12) for e in experiments}
        if len(sample_times) > 1:
            raise ValueError(f"{self.TYPE}: the experiments have different sample times ({sorted(sample_times)})")
        return ekf.run_many(runs, self.with_ay_, q, np.diag(R), P0, sample_times.pop()) if runs else []
