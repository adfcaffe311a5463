"""The plant's vehicle data as a model-based filter sees it: VehiclePlant's parameter defaults (its
model description, the "data sheet"), the parameters of one experiment, and the single-track and
ride figures derived from them with the plant's own formulas (static loads, load-dependent
cornering stiffness, roll gradient).

The perfect-model filters read the exact figures of each experiment from here; the identified
filters read only the nominal geometry and masses and identify the rest from training data.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from vsensor.cosim.model_description import load_source
from vsensor.cosim.units import G as GRAVITY

from ..dataset import Experiment

CORNERS = ("fl", "fr", "rl", "rr")


@lru_cache(maxsize=1)
def _defaults() -> tuple[tuple[str, float], ...]:
    src = load_source("VehiclePlant")
    out = []
    for v in src.variables:
        if v.causality == "parameter" and v.type == "Real" and v.start is not None:
            out.append((v.name, float(v.start)))
    return tuple(out)


def plant_defaults() -> dict[str, float]:
    """VehiclePlant's Real parameters at their defaults (read from its model description)."""
    return dict(_defaults())


def plant_parameters(experiment: Experiment | None = None,
                     overrides: Mapping[str, float] | None = None) -> dict[str, float]:
    """The plant's parameters of ``experiment`` (its metadata lists those that differ from the
    defaults), then ``overrides``."""
    p = plant_defaults()
    if experiment is not None:
        unknown = [k for k in experiment.parameters if k not in p]
        if unknown:
            raise ValueError(f"experiment {experiment.name!r}: parameter(s) {', '.join(unknown)} "
                             "are not VehiclePlant parameters")
        p.update({k: float(v) for k, v in experiment.parameters.items()})
    if overrides:
        p.update({k: float(v) for k, v in overrides.items()})
    return p


@dataclass(frozen=True)
class Chassis:
    """Masses and geometry of the plant's body model (as VehiclePlant derives them)."""

    m: float            # whole vehicle mass [kg]
    ms: float           # sprung mass [kg]
    iz: float           # yaw inertia [kg m2]
    a: float            # CoG to front axle [m]
    b: float            # CoG to rear axle [m]
    a_s: float          # sprung CoG to front axle [m]
    h_s: float          # sprung CoG height [m]
    h_ra: float         # roll-axis height under the sprung CoG [m]
    fz0: tuple[float, float, float, float]   # static normal forces per corner [N]

    @property
    def wheelbase(self) -> float:
        return self.a + self.b


def chassis(p: Mapping[str, float]) -> Chassis:
    """The body figures of VehiclePlant's ``setup_geometry`` for parameters ``p``."""
    L, a = p["wheelbase"], p["cog_to_front_axle"]
    muf, mur = p["unsprung_mass_front"], p["unsprung_mass_rear"]
    m = p["mass"]
    ms = m - 2.0 * muf - 2.0 * mur
    a_s = (m * a - 2.0 * mur * L) / ms
    rad = [p[f"rolling_radius_{c}"] for c in CORNERS]
    sum_mur = muf * (rad[0] + rad[1]) + mur * (rad[2] + rad[3])
    h_s = (m * p["cog_height"] - sum_mur) / ms
    h_ra = p["roll_centre_height_front"] + (p["roll_centre_height_rear"] - p["roll_centre_height_front"]) * a_s / L
    fz = []
    for i in range(4):
        front = i < 2
        fs0 = 0.5 * ms * GRAVITY * ((L - a_s) if front else a_s) / L
        fz.append(fs0 + (muf if front else mur) * GRAVITY)
    return Chassis(m=m, ms=ms, iz=p["yaw_inertia"], a=a, b=L - a, a_s=a_s, h_s=h_s, h_ra=h_ra,
                   fz0=(fz[0], fz[1], fz[2], fz[3]))


def tyre_cornering_stiffness(p: Mapping[str, float], fz: np.ndarray | float, front: bool) -> np.ndarray:
    """Cornering stiffness [N/rad] of one tyre at normal force ``fz`` (VehiclePlant's
    ``tyre_cornering_stiffness``: c f (1 + k (1 - f)), f = fz / fz0, rising to its peak load)."""
    c = p["tyre_cornering_stiffness_front" if front else "tyre_cornering_stiffness_rear"]
    k = p["tyre_cornering_stiffness_load_sensitivity"]
    f = np.asarray(fz, float) / p["tyre_nominal_load"]
    if k > 0:
        f = np.minimum(f, (1.0 + k) / (2.0 * k))
    return c * f * (1.0 + k * (1.0 - f))


def axle_cornering_stiffness(p: Mapping[str, float]) -> tuple[float, float]:
    """Front and rear axle cornering stiffness [N/rad] at the static loads (two tyres each)."""
    ch = chassis(p)
    cf = float(np.sum(tyre_cornering_stiffness(p, np.array(ch.fz0[:2]), True)))
    cr = float(np.sum(tyre_cornering_stiffness(p, np.array(ch.fz0[2:]), False)))
    return cf, cr


def roll_stiffness(p: Mapping[str, float]) -> float:
    """Roll stiffness of the body on its tyres [N m/rad]: springs and anti-roll bars of both
    axles, each in series with the tyres' vertical stiffness."""
    total = 0.0
    for axle in ("front", "rear"):
        t = p[f"track_{axle}"]
        susp = 0.5 * p[f"spring_stiffness_{axle}"] * t * t + p[f"anti_roll_stiffness_{axle}"]
        tyre = 0.5 * p["tyre_vertical_stiffness"] * t * t
        total += susp * tyre / (susp + tyre)
    return total


def roll_gradient(p: Mapping[str, float]) -> float:
    """Steady-state body roll per lateral acceleration [rad per m/s2]: the sprung mass's moment
    about the roll axis against the roll stiffness less its gravity term."""
    ch = chassis(p)
    e_phi = ch.h_s - ch.h_ra
    # VehiclePlant's k_ay: the sprung mass, the unsprung masses' couples and the links' levers
    mu = (p["unsprung_mass_front"],) * 2 + (p["unsprung_mass_rear"],) * 2
    hrc = (p["roll_centre_height_front"],) * 2 + (p["roll_centre_height_rear"],) * 2
    k_ay = ch.ms * e_phi + sum(mu[i] * (p[f"rolling_radius_{c}"] - (ch.h_ra - hrc[i]))
                               for i, c in enumerate(CORNERS))
    return k_ay / (roll_stiffness(p) - ch.ms * GRAVITY * e_phi)


def ay_sensor_gain(p: Mapping[str, float]) -> float:
    """What the body-fixed lateral accelerometer reads per m/s2 of lateral acceleration in a steady
    turn: 1 plus the tilt of its axis by the body roll (g sin(roll))."""
    return 1.0 + GRAVITY * roll_gradient(p)
