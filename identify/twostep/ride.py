"""Two-step modal-velocity sensor: the 7-DOF ride model of VehiclePlant (body heave, roll, pitch,
four wheels on their tyres, the road under each wheel a random walk) with the current-dependent
damper map, and a stationary Kalman filter on the four damper strokes.

The damper force is F(i, v) of ``vs_damper.c`` (digressive shape, soft-to-hard by the current,
compression and rebound apart) on the valve's current, which lags the commanded current by the
damper time constant. The filter's model is linear with an equivalent damping ``c_eq`` in each
corner (the map's slope at mid current); what the map adds to it, F(i, v) - c_eq v at the
filter's own estimate of the stroke velocity, enters as a known, time-varying input. States:

    x = [z, theta, phi, zu_1..4, w, q, p, zu'_1..4, road_1..4]

(corner i of the body at z - x_i theta + y_i phi, x_i from the sprung CoG; strokes zu_i - body_i,
compression positive, as the plant's). Estimates heave velocity w, roll rate p and pitch rate q.
``parameters="identified"``: the nominal data sheet (the plant's defaults: the payload of an
experiment is unknown); ``"exact"``: each experiment's own parameters. The noise intensities are
tuned on the validation split against the off-line modal reference from the accelerometers.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any

import control
import numpy as np

from ..dataset import Dataset, Experiment
from ..scores import highpass
from ..signals import MODAL, SensorKind
from ..structures import register
from .tuning import coordinate_search
from .vehicle import CORNERS, GRAVITY, chassis, plant_defaults, plant_parameters

PARAMETERS = ("identified", "exact")
STROKES = tuple(f"stroke_{c}" for c in CORNERS)
CURRENTS = tuple(f"damper_current_{c}" for c in CORNERS)
REFERENCES = ("heave_velocity_reference", "roll_rate_reference", "pitch_rate_reference")
NX = 18
ROAD_TAU = 2.0
"""Time constant [s] with which the filter's road heights are forgotten."""
VELOCITY_WINDOW = 2
"""Samples over which the stroke velocity for the damper map is differenced."""
"""Time constant [s] with which the filter's road heights are forgotten."""


@dataclass(frozen=True)
class DamperMap:
    """VehiclePlant's damper map (vs_damper.c)."""

    current_min: float
    current_max: float
    v_ref: float
    v_knee: float
    digressivity: float
    f_soft_rebound: float
    f_hard_rebound: float
    f_soft_compression: float
    f_hard_compression: float
    scale: float = 1.0

    @classmethod
    def from_parameters(cls, p: Mapping[str, float]) -> DamperMap:
        return cls(current_min=p["damper_current_min"], current_max=p["damper_current_max"],
                   v_ref=p["damper_reference_velocity"], v_knee=p["damper_knee_velocity"],
                   digressivity=p["damper_digressivity"], f_soft_rebound=p["damper_force_soft_rebound"],
                   f_hard_rebound=p["damper_force_hard_rebound"],
                   f_soft_compression=p["damper_force_soft_compression"],
                   f_hard_compression=p["damper_force_hard_compression"], scale=p["damper_force_scale"])

    def shape(self, v: np.ndarray) -> np.ndarray:
        r = self.digressivity
        return v * (r + (1.0 - r) / (1.0 + np.abs(v) / self.v_knee))

    def force(self, current: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Damper force [N] at valve current [A] and stroke velocity v [m/s] (compression positive)."""
        s = self.shape(v)
        ref = self.shape(np.float64(self.v_ref))
        lam = np.clip((current - self.current_min) / (self.current_max - self.current_min), 0.0, 1.0)
        soft = np.where(v > 0.0, self.f_soft_compression, self.f_soft_rebound) / ref
        hard = np.where(v > 0.0, self.f_hard_compression, self.f_hard_rebound) / ref
        return self.scale * s * (soft + lam * (hard - soft))

    def equivalent_damping(self) -> float:
        """Slope [N s/m] of the map at zero velocity and mid current, mean of both directions."""
        mid = 0.5 * (self.current_min + self.current_max)
        dv = 1e-4
        return float(0.5 * (self.force(np.float64(mid), np.float64(dv)) - self.force(np.float64(mid), np.float64(-dv))) / dv)


@dataclass(frozen=True)
class RideModel:
    """The linear part of the ride model: x' = A x + B f, strokes = C x, with f the four damper
    forces less c_eq times the stroke velocities; S maps x to the stroke velocities."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    S: np.ndarray
    c_eq: float
    damper: DamperMap
    tau_valve: float


def ride_model(p: Mapping[str, float]) -> RideModel:
    """The ride model of VehiclePlant with parameters ``p``."""
    ch = chassis(p)
    L = ch.wheelbase
    xs = ch.a - ch.a_s                       # sprung CoG ahead of the whole CoG
    xc = np.array([ch.a, ch.a, -ch.b, -ch.b])
    xsc = xc - xs
    yc = np.array([0.5 * p["track_front"], -0.5 * p["track_front"], 0.5 * p["track_rear"], -0.5 * p["track_rear"]])
    ks = np.array([p["spring_stiffness_front"]] * 2 + [p["spring_stiffness_rear"]] * 2)
    karb = np.array([p["anti_roll_stiffness_front"] / p["track_front"] ** 2] * 2
                    + [p["anti_roll_stiffness_rear"] / p["track_rear"] ** 2] * 2)
    mu = np.array([p["unsprung_mass_front"]] * 2 + [p["unsprung_mass_rear"]] * 2)
    kt, ct = p["tyre_vertical_stiffness"], p["tyre_vertical_damping"]
    hrc = p["roll_centre_height_front"] + (p["roll_centre_height_rear"] - p["roll_centre_height_front"]) * ch.a_s / L
    e_phi = ch.h_s - hrc
    e_theta = ch.h_s - p["pitch_centre_height"]
    # VehiclePlant's effective roll and pitch inertias: the body's roll (pitch) acceleration moves
    # the whole car's CoG sideways (lengthways) against the tyres, k_ay (k_ax) couples the two
    rad = np.array([p[f"rolling_radius_{c}"] for c in CORNERS])
    hrc_i = np.array([p["roll_centre_height_front"]] * 2 + [p["roll_centre_height_rear"]] * 2)
    mu_i = np.array([p["unsprung_mass_front"]] * 2 + [p["unsprung_mass_rear"]] * 2)
    k_ay = ch.ms * e_phi + float(np.sum(mu_i * rad)) - float(np.sum(mu_i * (hrc - hrc_i)))
    k_ax = ch.ms * e_theta + float(np.sum(mu_i * rad))
    i_phi = p["roll_inertia"] + ch.ms * e_phi ** 2 - k_ay * ch.ms * e_phi / ch.m
    i_theta = p["pitch_inertia"] + ch.ms * e_theta ** 2 - k_ax * ch.ms * e_theta / ch.m
    damper = DamperMap.from_parameters(p)
    c_eq = damper.equivalent_damping() * damper.scale
    # body corner displacement = G @ [z, theta, phi]
    G = np.stack([np.ones(4), -xsc, yc], axis=1)
    # stroke s = zu - G q_body ; suspension force on the body (up) = K s + c_eq s' (+ input)
    other = np.array([1, 0, 3, 2])
    Ks = np.diag(ks + karb)                     # spring and anti-roll bar: karb (s_i - s_other)
    Ks[np.arange(4), other] = -karb
    Sq = np.hstack([-G, np.eye(4)])             # strokes from positions [z, th, ph, zu1..4]
    Mb = np.diag([ch.ms, i_theta, i_phi])
    Tb = G.T                                    # corner forces -> [heave force, pitch moment, roll moment]
    gravity = np.diag([0.0, ch.ms * GRAVITY * e_theta, ch.ms * GRAVITY * e_phi])
    n_pos = 7
    A = np.zeros((NX, NX))
    A[:n_pos, n_pos:2 * n_pos] = np.eye(n_pos)
    Fs_pos = Ks @ Sq                            # suspension force from positions (4 x 7)
    Fs_vel = c_eq * Sq                          # and from velocities
    # body
    A[n_pos:n_pos + 3, :n_pos] = np.linalg.solve(Mb, Tb @ Fs_pos)
    A[n_pos:n_pos + 3, :3] += np.linalg.solve(Mb, gravity)
    A[n_pos:n_pos + 3, n_pos:2 * n_pos] = np.linalg.solve(Mb, Tb @ Fs_vel)
    # wheels: mu zu'' = kt (road - zu) - ct zu' - F_susp
    Mw = np.diag(1.0 / mu)
    A[n_pos + 3:2 * n_pos, :n_pos] = -Mw @ Fs_pos
    A[n_pos + 3:2 * n_pos, 3:n_pos] += -Mw * kt
    A[n_pos + 3:2 * n_pos, n_pos:2 * n_pos] = -Mw @ Fs_vel
    A[n_pos + 3:2 * n_pos, n_pos + 3:2 * n_pos] += -Mw * ct
    A[n_pos + 3:2 * n_pos, 2 * n_pos:] = Mw * kt
    # road heights: slowly forgotten random walks (the car's absolute height is not observable from
    # its strokes; forgetting the road keeps the filter stable and acts below the modal band)
    A[2 * n_pos:, 2 * n_pos:] = -np.eye(4) / ROAD_TAU
    B = np.zeros((NX, 4))
    B[n_pos:n_pos + 3] = np.linalg.solve(Mb, Tb)
    B[n_pos + 3:2 * n_pos] = -Mw
    C = np.hstack([Sq, np.zeros((4, n_pos + 4))])
    S = np.hstack([np.zeros((4, n_pos)), Sq, np.zeros((4, 4))])
    return RideModel(A=A, B=B, C=C, S=S, c_eq=c_eq, damper=damper, tau_valve=p["damper_time_constant"])


@dataclass(frozen=True)
class RideNoise:
    """Process-noise intensities (per second) and the stroke sensor's variance."""

    q_body: float = 1.0          # (m/s2)^2 s on heave, (rad/s2)^2 s on roll and pitch (scaled by inertia)
    q_wheel: float = 10.0        # (m/s2)^2 s
    q_road: float = 2e-3         # (m/s)^2 s: road height rate (ISO 8608 class C at 70 km/h ~ 2e-3)
    r_stroke: float = 1.2e-8     # m^2

    def scaled(self, **f: float) -> RideNoise:
        return replace(self, **{k: getattr(self, k) * v for k, v in f.items()})


def gains(model: RideModel, noise: RideNoise, sample_time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ad, Bd (zero-order hold) and the a posteriori stationary gain M."""
    sysd = control.c2d(control.ss(model.A, model.B, model.C, np.zeros((4, 4))), sample_time, method="zoh")
    Ad, Bd = np.asarray(sysd.A), np.asarray(sysd.B)
    q = np.zeros(NX)
    q[7:10] = noise.q_body * np.array([1.0, 0.3, 0.3])
    q[10:14] = noise.q_wheel
    q[14:] = noise.q_road
    Qd = np.diag(q) * sample_time
    R = np.eye(4) * noise.r_stroke
    _, P, _ = control.dlqe(Ad, np.eye(NX), model.C, Qd, R)
    P = np.asarray(P)
    M = P @ model.C.T @ np.linalg.inv(model.C @ P @ model.C.T + R)
    return Ad, Bd, M


def valve_current(commanded: np.ndarray, tau: float, sample_time: float, d: DamperMap) -> np.ndarray:
    """The valve's current: the commanded one (clipped to the map's range) through the first-order lag."""
    i_cmd = np.clip(commanded, d.current_min, d.current_max)
    if tau <= 0:
        return i_cmd
    a = np.exp(-sample_time / tau)
    out = np.empty_like(i_cmd)
    out[0] = i_cmd[0]
    for k in range(1, i_cmd.shape[0]):
        out[k] = a * out[k - 1] + (1 - a) * i_cmd[k - 1]
    return out


def stroke_velocity(strokes: np.ndarray, sample_time: float) -> np.ndarray:
    """Causal stroke velocities (n, 4): the slope over the last ``VELOCITY_WINDOW`` samples."""
    k = VELOCITY_WINDOW
    sd = np.zeros_like(strokes)
    sd[k:] = (strokes[k:] - strokes[:-k]) / (k * sample_time)
    return sd


def run(model: RideModel, Ad: np.ndarray, Bd: np.ndarray, M: np.ndarray, strokes: np.ndarray,
        currents: np.ndarray, sample_time: float) -> np.ndarray:
    """The filtered states (n, NX) from the strokes (n, 4) and commanded currents (n, 4).

    The map's departure from the equivalent damping is evaluated at the measured stroke velocities
    (differenced strokes), so it is a known input: feeding back the filter's own velocity estimate
    through the stiff, digressive map makes the estimator unstable when it trusts the strokes."""
    n = strokes.shape[0]
    cur = valve_current(currents, model.tau_valve, sample_time, model.damper)
    y = strokes - strokes[0]                    # deviations from the first (static) strokes
    sd = stroke_velocity(strokes, sample_time)
    u = model.damper.force(cur, sd) - model.c_eq * sd
    Bu = u @ Bd.T
    x = np.zeros(NX)
    out = np.empty((n, NX))
    C = model.C
    for k in range(n):
        x = x + M @ (y[k] - C @ x)
        out[k] = x
        x = Ad @ x + Bu[k]
    return out


OUTPUT_STATES = (7, 9, 8)   # heave velocity w, roll rate p, pitch rate q


@register("kf_ride")
class RideKalman:
    """7-DOF ride model with the damper map + stationary Kalman filter on the strokes."""

    TYPE = "kf_ride"

    def __init__(self, parameters: str = "identified", noise: RideNoise | None = None, tune: bool = True) -> None:
        if parameters not in PARAMETERS:
            raise ValueError(f"parameters = {parameters!r}: choose one of {', '.join(PARAMETERS)}")
        self.parameters = parameters
        self.noise = noise
        self.tune = tune

    def fit(self, dataset: Dataset, kind: SensorKind = MODAL) -> RideKalman:
        if kind.name != MODAL.name:
            raise ValueError(f"kf_ride estimates the modal velocities, not {kind.name!r}")
        self.sample_time_ = dataset.sample_time
        noise = self.noise or RideNoise()
        if self.tune and self.noise is None:
            need = STROKES + CURRENTS + REFERENCES
            val = [e for e in dataset.split("validation") if all(c in e.data.columns for c in need)]
            if val:
                noise = self._tune(noise, val)
        self.noise_ = noise
        self._cache: dict[Any, Any] = {}
        return self

    def _filter(self, experiment: Experiment | None, noise: RideNoise):
        p = plant_parameters(experiment if self.parameters == "exact" else None)
        key = (tuple(sorted(p.items())), tuple(asdict(noise).values()))
        cache = getattr(self, "_cache", None)
        if cache is None:
            cache = self._cache = {}
        if key not in cache:
            if len(cache) > 64:
                cache.clear()
            model = ride_model(p)
            cache[key] = (model, *gains(model, noise, self.sample_time_))
        return cache[key]

    def _run(self, experiment: Experiment, noise: RideNoise) -> np.ndarray:
        model, Ad, Bd, M = self._filter(experiment, noise)
        strokes = np.stack([experiment.column(c) for c in STROKES], axis=1)
        currents = np.stack([experiment.column(c) for c in CURRENTS], axis=1)
        return run(model, Ad, Bd, M, strokes, currents, experiment.sample_time)

    def _tune(self, noise: RideNoise, val: list[Experiment]) -> RideNoise:
        """The noise intensities (coordinate search) that maximise the mean fit of the three high-passed modal velocities against the accelerometer reference."""
        refs = [(e, np.stack([highpass(e.column(c), e.sample_time) for c in REFERENCES], axis=1)) for e in val]

        def cost(nz: RideNoise) -> float:
            fits = []
            for e, ref in refs:
                est = self._run(e, nz)[:, OUTPUT_STATES]
                for j in range(3):
                    zh = highpass(est[:, j], e.sample_time)
                    den = np.linalg.norm(ref[:, j] - ref[:, j].mean())
                    if den > 0:
                        fits.append(np.linalg.norm(ref[:, j] - zh) / den)
            return float(np.mean(fits))

        best, best_cost = coordinate_search(noise, ("q_body", "q_wheel", "q_road"), cost)
        self.tuning_fit_ = 100.0 * (1.0 - best_cost)
        return best

    def predict(self, experiment: Experiment) -> np.ndarray:
        """Heave velocity [m/s], roll rate, pitch rate [rad/s]: shape (n, 3)."""
        if not hasattr(self, "noise_"):
            raise RuntimeError("kf_ride: call fit before predict")
        return self._run(experiment, self.noise_)[:, OUTPUT_STATES]

    def to_structure(self) -> dict[str, Any]:
        return {"type": self.TYPE, "parameters": self.parameters, "sample_time": self.sample_time_,
                "noise": asdict(self.noise_)}

    @classmethod
    def from_structure(cls, d: Mapping[str, Any]) -> RideKalman:
        try:
            est = cls(parameters=d["parameters"], noise=RideNoise(**d["noise"]), tune=False)
            est.sample_time_ = float(d["sample_time"])
        except (KeyError, TypeError) as exc:
            raise ValueError(f"kf_ride structure: missing or malformed field {exc}") from exc
        est.noise_ = est.noise
        return est
