"""The experiment design of the identification campaign: which manoeuvres, roads, vehicle variants
and damper excitations, and which split (train / validation / test) each experiment belongs to.

Each :class:`ExperimentSpec` is reproducible from its fields alone: the manoeuvre is a name in
:data:`BUILDERS` with its keyword arguments. The default design (:func:`default_design`) covers
what the yaw-rate and modal sensors must handle (the identify issue's list); its test experiments
differ from every training and validation experiment in manoeuvre, speed, seed, friction or
vehicle variant.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field

from vsensor.cosim.scenarios import manoeuvres as lib
from vsensor.cosim.scenarios.spec import Scenario
from vsensor.cosim.units import DEG, KMH

from . import excitation as ex

BUILDERS: Mapping[str, Callable[..., Scenario]] = {
    "random_steer": ex.random_steer,
    "multisine": ex.multisine_steer,
    "turn": ex.turn_with_longitudinal,
    "step_steer": lib.step_steer,
    "reversal_steer": lib.reversal_steer,
    "sine_with_dwell": lib.sine_with_dwell,
    "split_mu_braking": lib.split_mu_braking,
    "straight": lib.straight_line,
    "ride": lib.ride,
    "bump": lib.bump,
    "one_sided_bump": ex.one_sided_bump,
    "rough_turn": ex.rough_turn,
    "rig_sweep": ex.rig_sweep,
}


@dataclass(frozen=True)
class Dampers:
    """How the damper currents are driven: ``passive`` at ``current`` [A], ``skyhook`` (the modal
    skyhook on its accelerometers), or ``random`` (white noise of ``spread`` [A] around ``current``,
    through the valve's lag, clipped to the damper's range)."""

    mode: str = "passive"
    current: float = 0.8
    spread: float = 0.0
    seed: int = 1

    def __post_init__(self) -> None:
        if self.mode not in ("passive", "skyhook", "random"):
            raise ValueError(f"Dampers.mode {self.mode!r}: must be passive, skyhook or random")


@dataclass(frozen=True)
class Variant:
    """A vehicle variant: rolling-radius factors per wheel (fl, fr, rl, rr), added payload [kg] and
    its position (longitudinal offset of the CoG [m], positive rearwards, and CoG height change [m])."""

    radius_factor: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    payload: float = 0.0
    cog_shift: float = 0.0
    cog_rise: float = 0.0

    def plant_parameters(self, defaults: Mapping[str, float]) -> dict[str, float]:
        """The VehiclePlant parameters of this variant, from the plant's ``defaults``."""
        out: dict[str, float] = {}
        for corner, k in zip(("fl", "fr", "rl", "rr"), self.radius_factor):
            if k != 1.0:
                out[f"rolling_radius_{corner}"] = defaults[f"rolling_radius_{corner}"] * k
        if self.payload:
            out["mass"] = defaults["mass"] + self.payload
        if self.cog_shift:
            out["cog_to_front_axle"] = defaults["cog_to_front_axle"] + self.cog_shift
        if self.cog_rise:
            out["cog_height"] = defaults["cog_height"] + self.cog_rise
        return out


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment of the campaign."""

    name: str
    manoeuvre: str
    args: tuple[tuple[str, float | int | str | tuple], ...]
    split: str
    sensors: tuple[str, ...]          # which virtual sensors it serves: "yaw-rate", "modal"
    tags: tuple[str, ...] = ()
    variant: Variant = Variant()
    dampers: Dampers = Dampers()
    esp: bool = True
    #: cross-slope of the road (0.04 = 4 %, left edge higher), ramped in over 20 m from 30 m
    bank: float = 0.0

    def __post_init__(self) -> None:
        if self.manoeuvre not in BUILDERS:
            raise ValueError(f"experiment {self.name!r}: unknown manoeuvre {self.manoeuvre!r}")
        if self.split not in ("train", "validation", "test"):
            raise ValueError(f"experiment {self.name!r}: split {self.split!r} is not train, validation or test")

    def scenario(self) -> Scenario:
        scenario = BUILDERS[self.manoeuvre](**dict(self.args))
        return lib.on_bank(scenario, lib.cross_slope_ramp(self.bank)) if self.bank else scenario

    def digest(self) -> str:
        """A hash of everything that defines the experiment (reruns reuse files with the same digest)."""
        return hashlib.sha256(json.dumps(asdict(self), sort_keys=True, default=str).encode()).hexdigest()[:16]


def _args(**kw: float | int | str | tuple) -> tuple[tuple[str, float | int | str | tuple], ...]:
    return tuple(sorted(kw.items()))


@dataclass
class _Builder:
    specs: list[ExperimentSpec] = field(default_factory=list)

    def add(self, name: str, manoeuvre: str, split: str, sensors: tuple[str, ...], tags: tuple[str, ...] = (),
            variant: Variant = Variant(), dampers: Dampers = Dampers(), bank: float = 0.0,
            **args: float | int | str | tuple) -> None:
        self.specs.append(ExperimentSpec(name, manoeuvre, _args(**args), split, sensors, tags, variant, dampers,
                                         bank=bank))


def _variant(i: int) -> Variant:
    """A deterministic spread of vehicle variants: radius factors within +-0.5 %, payload 0-250 kg."""
    import numpy as np
    rng = np.random.default_rng(1000 + i)
    radius = tuple(float(round(1.0 + rng.uniform(-0.005, 0.005), 5)) for _ in range(4))
    return Variant(radius_factor=radius, payload=float(round(rng.uniform(0, 250), 1)),
                   cog_shift=float(round(rng.uniform(-0.05, 0.15), 3)), cog_rise=float(round(rng.uniform(0, 0.05), 3)))


YAW = ("yaw-rate",)
MODAL = ("modal",)


def default_design(quick: bool = False) -> list[ExperimentSpec]:
    """The default identification campaign (``quick``: a small subset for tests and demos)."""
    b = _Builder()
    speeds = (30, 50, 70, 90, 110, 130, 150)
    frictions = (1.0, 0.7, 0.5, 0.3)
    k = 0
    # random and multisine steering across speed and friction, vehicle variants
    for i, v in enumerate(speeds):
        for j, mu in enumerate(frictions):
            split = ("train", "train", "validation", "train")[(i + j) % 4]
            ay = min(3.5, 5.0 * mu)
            b.add(f"rs_{v}_{mu:g}", "random_steer", split, YAW, ("random",), _variant(k),
                  speed=v * KMH, ay_rms=ay * 0.5, duration=20.0, seed=k, friction=mu)
            k += 1
            b.add(f"ms_{v}_{mu:g}", "multisine", ("train", "validation")[(i + j) % 2] if split != "validation"
                  else "train", YAW, ("multisine",), _variant(k),
                  speed=v * KMH, ay_peak=ay, duration=20.0, seed=k, friction=mu)
            k += 1
    # impulsive manoeuvres (train/validation at other speeds and levels than the test ones)
    for i, (v, ay) in enumerate([(60, 3.0), (100, 5.0), (60, 6.0), (120, 3.0), (100, 2.0), (50, 4.0)]):
        split = "validation" if i % 3 == 2 else "train"
        angle = ex.steer_for_ay(ay, v * KMH)
        b.add(f"step_{v}_{ay:g}", "step_steer", split, YAW, ("impulsive",), _variant(k),
              angle=angle, speed=v * KMH); k += 1
        b.add(f"reversal_{v}_{ay:g}", "reversal_steer", split, YAW, ("impulsive",), _variant(k),
              angle=angle, speed=v * KMH); k += 1
    for i, amp in enumerate((1.5, 3.0, 5.0, 6.5)):
        b.add(f"swd_{amp:g}A_{70}", "sine_with_dwell", "train" if i % 2 == 0 else "validation", YAW,
              ("impulsive",), _variant(k), A=22.5 * DEG, amplitude_factor=amp, speed=70 * KMH,
              direction=1 if i % 2 == 0 else -1); k += 1
    # braking / accelerating in turns, split-mu
    for i, (v, ay, action, level, mu) in enumerate([
            (80, 3.0, "brake", 2500.0, 1.0), (60, 2.0, "brake", 4000.0, 0.5), (100, 2.0, "accelerate", 5.0, 1.0),
            (50, 2.0, "accelerate", 4.0, 0.4), (90, 4.0, "brake", 3000.0, 1.0), (70, 1.5, "brake", 2500.0, 0.3)]):
        b.add(f"{action}_turn_{v}_{mu:g}", "turn", "validation" if i == 4 else "train", YAW, ("turn",),
              _variant(k), speed=v * KMH, ay=ay, action=action, level=level, friction=mu); k += 1
    b.add("split_mu_90", "split_mu_braking", "train", YAW, ("braking",), _variant(k),
          speed=90 * KMH, friction_left=1.0, friction_right=0.4, brake_demand=3000.0); k += 1
    b.add("split_mu_brake_turn", "turn", "validation", YAW, ("braking",), _variant(k),
          speed=70 * KMH, ay=2.0, action="brake", level=3000.0, split_friction=(0.9, 0.3)); k += 1
    # straight driving with radius variants
    for i, v in enumerate((60, 100, 140)):
        b.add(f"straight_{v}", "straight", "train" if i != 1 else "validation", YAW, ("straight",),
              _variant(k), speed=v * KMH, duration=8.0); k += 1

    # banked roads: the lateral accelerometer reads g sin(bank) with no turn
    for i, (v, slope) in enumerate(((60, 0.04), (100, -0.05), (130, 0.03))):
        b.add(f"bank_straight_{v}_{slope:+g}", "straight", "train" if i != 1 else "validation", YAW,
              ("straight", "bank"), _variant(k), bank=slope, speed=v * KMH, duration=8.0, hold_lane=True); k += 1
        b.add(f"bank_rs_{v}_{slope:+g}", "random_steer", "train", YAW, ("random", "bank"), _variant(k), bank=slope,
              speed=v * KMH, ay_rms=1.0, duration=15.0, seed=k, friction=1.0); k += 1

    # the sine with dwell on lower friction, up to the 270 deg the FMVSS 126 series reaches: the car
    # slides (ay is then no longer v r) while the ESP brakes, and steering x speed spans the series'
    for i, (amp, v, mu, split) in enumerate(((5.0, 70, 0.5, "train"), (6.5, 80, 0.7, "train"),
                                              (4.0, 60, 0.4, "validation"), (12.0, 85, 0.8, "train"),
                                              (7.0, 70, 0.5, "train"), (5.5, 90, 0.6, "train"))):
        b.add(f"swd_{amp:g}A_{v}_mu{mu:g}", "sine_with_dwell", split, YAW, ("impulsive",), _variant(k),
              A=22.5 * DEG, amplitude_factor=amp, speed=v * KMH, friction=mu,
              direction=1 if i % 2 == 0 else -1); k += 1

    # ---- held-out test experiments for the yaw-rate sensor ----
    base = Variant()
    b.add("test_step_80_4", "step_steer", "test", YAW, ("impulsive", "step"), base,
          angle=ex.steer_for_ay(4.0, 80 * KMH), speed=80 * KMH)
    b.add("test_reversal_80_4", "reversal_steer", "test", YAW, ("impulsive", "reversal"), base,
          angle=ex.steer_for_ay(4.0, 80 * KMH), speed=80 * KMH)
    b.add("test_swd_80_5A", "sine_with_dwell", "test", YAW, ("impulsive", "sine_with_dwell"), base,
          A=22.5 * DEG, amplitude_factor=5.0, speed=80 * KMH)
    b.add("test_random_120_0.8", "random_steer", "test", YAW, ("random",), _variant(900),
          speed=120 * KMH, ay_rms=1.5, duration=20.0, seed=901, friction=0.8)
    b.add("test_brake_turn_70", "turn", "test", YAW, ("turn",), _variant(902),
          speed=70 * KMH, ay=3.0, action="brake", level=3500.0, friction=0.8)
    b.add("test_straight_120", "straight", "test", YAW, ("straight", "straight_120"), base,
          speed=120 * KMH, duration=10.0)
    b.add("test_straight_120_rr+0.2%", "straight", "test", YAW, ("straight", "straight_120", "radius_mismatch"),
          Variant(radius_factor=(1.0, 1.0, 1.0, 1.002)), speed=120 * KMH, duration=10.0)

    b.add("test_bank_straight_120_+5%", "straight", "test", YAW, ("straight", "straight_120", "bank"), base,
          bank=0.05, speed=120 * KMH, duration=10.0, hold_lane=True)
    b.add("test_bank_rs_80_-4%", "random_steer", "test", YAW, ("random", "bank"), _variant(904), bank=-0.04,
          speed=80 * KMH, ay_rms=1.2, duration=15.0, seed=905, friction=1.0)

    # ---- modal sensor: roads, bumps, potholes, currents ----
    dampers = [Dampers("random", 0.9, 0.4, 11), Dampers("skyhook"), Dampers("passive", 0.5),
               Dampers("random", 1.1, 0.5, 12), Dampers("passive", 1.4), Dampers("random", 0.7, 0.3, 13)]
    m = 0
    for cls in "ABCD":
        for v in (40, 70, 100, 130, 160):
            if cls == "D" and v > 100:
                continue
            split = ("train", "train", "validation")[m % 3]
            b.add(f"ride_{cls}_{v}", "ride", split, MODAL, ("road",), _variant(50 + m), dampers[m % len(dampers)],
                  road_class=cls, speed=v * KMH, duration=12.0, seed=100 + m)
            m += 1
    for i, v in enumerate((40, 70, 100, 130, 160)):
        b.add(f"bump_{v}", "bump", ("train", "validation")[i % 2], MODAL, ("bump",), _variant(70 + i),
              dampers[i % len(dampers)], speed=v * KMH, height=0.05)
        b.add(f"pothole_right_{v}", "one_sided_bump", "train", MODAL, ("bump",), _variant(80 + i),
              dampers[(i + 1) % len(dampers)], speed=v * KMH, height=-0.04, side="right")
        b.add(f"bump_left_{v}", "one_sided_bump", ("validation", "train")[i % 2], MODAL, ("bump",),
              _variant(90 + i), dampers[(i + 2) % len(dampers)], speed=v * KMH, height=0.04, side="left")
    b.add("rough_turn_C_60", "rough_turn", "train", MODAL, ("road", "turn"), _variant(95), dampers[0],
          road_class="C", speed=60 * KMH, ay=3.0, duration=12.0, seed=300)
    b.add("rough_turn_B_90", "rough_turn", "validation", MODAL, ("road", "turn"), _variant(96), dampers[1],
          road_class="B", speed=90 * KMH, ay=2.5, duration=12.0, seed=301)
    # turn entries on rough roads, both ways (the roll the lateral acceleration drives, which the
    # suspension forces alone do not explain)
    for j, (cls, v, ay, split) in enumerate((("A", 100, 2.0, "train"), ("B", 50, -3.5, "train"),
                                              ("D", 40, 2.5, "train"), ("C", 110, -3.0, "train"),
                                              ("B", 130, 2.0, "train"), ("C", 80, -2.5, "validation"))):
        b.add(f"rough_turn_{cls}_{v}_{ay:+g}", "rough_turn", split, MODAL, ("road", "turn"), _variant(110 + j),
              dampers[(j + 2) % len(dampers)], road_class=cls, speed=v * KMH, ay=ay, duration=12.0, seed=310 + j)
    # 4-post rig sweeps at standstill
    b.add("rig_heave", "rig_sweep", "train", MODAL, ("rig",), base, Dampers("random", 0.9, 0.4, 31), mode="heave")
    b.add("rig_roll", "rig_sweep", "train", MODAL, ("rig",), base, Dampers("passive", 0.6), mode="roll",
          rear_delay=0.7)
    b.add("rig_heave_pitch", "rig_sweep", "validation", MODAL, ("rig",), _variant(97), Dampers("skyhook"),
          mode="heave", rear_delay=0.35)
    b.add("ride_C_50_bank", "ride", "train", MODAL, ("road", "bank"), _variant(98), dampers[3], bank=0.04,
          road_class="C", speed=50 * KMH, duration=12.0, seed=302)
    # held-out modal tests: new roads (seeds), speeds, one-sided pothole, rough road in a turn
    b.add("test_ride_B_80", "ride", "test", MODAL, ("road",), base, Dampers("skyhook"),
          road_class="B", speed=80 * KMH, duration=12.0, seed=901)
    b.add("test_ride_C_60", "ride", "test", MODAL, ("road",), _variant(903), Dampers("random", 0.9, 0.4, 21),
          road_class="C", speed=60 * KMH, duration=12.0, seed=902)
    b.add("test_bump_60", "bump", "test", MODAL, ("bump",), base, Dampers("passive", 0.8),
          speed=60 * KMH, height=0.05)
    b.add("test_pothole_left_90", "one_sided_bump", "test", MODAL, ("bump",), base, Dampers("skyhook"),
          speed=90 * KMH, height=-0.05, side="left")
    b.add("test_rough_turn_C_70", "rough_turn", "test", MODAL, ("road", "turn"), base, Dampers("skyhook"),
          road_class="C", speed=70 * KMH, ay=3.0, duration=12.0, seed=903)

    specs = b.specs
    if quick:
        keep = {"rs_30_1", "rs_70_0.5", "rs_110_1", "rs_150_0.7", "ms_50_1", "ms_90_0.7", "ms_130_0.5",
                "rs_90_1", "step_60_3", "reversal_100_5", "swd_1.5A_70", "swd_3A_70", "brake_turn_80_1",
                "straight_60", "straight_100", "ride_B_70", "ride_C_100", "ride_A_130", "bump_40", "bump_70",
                "pothole_right_100", "bump_left_40", "rough_turn_C_60", "rough_turn_B_90", "bank_straight_60_+0.04",
                "bank_rs_100_-0.05", "rig_heave", "rig_heave_pitch"}
        specs = [s for s in specs if s.name in keep or s.split == "test"]
    names = [s.name for s in specs]
    assert len(set(names)) == len(names), "experiment names must be unique"
    return specs
