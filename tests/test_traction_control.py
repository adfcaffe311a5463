"""Traction control (ASR) of the EspController in the closed vehicle loop (real FMUs): full throttle
from 30 km/h on mu 0.3 and on split mu. Each driven wheel's slip stays below 15 % after the first
0.3 s, and the car accelerates at least 80 % as hard as with the best constant drive torque (found
by a search over constant torques with traction control off, on the same window)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from vsensor.cosim.master import simulate
from vsensor.cosim.scenarios import manoeuvres
from vsensor.cosim.vehicle import VehicleSetup, vehicle_system

SETTLE = 0.3                   # s after the throttle step, excluded from the figures
SLIP_LIMIT = 0.15
SURFACES = {"mu 0.3": (0.3, 0.3), "split mu 1.0 / 0.3": (1.0, 0.3)}


@pytest.fixture(scope="module")
def fmus(fmu_dir, fmu_path):
    for name in ("VehiclePlant", "Driver", "EspController", "SkyhookController"):
        fmu_path(name)
    return fmu_dir


def _run(fmus: Path, work: Path, friction: tuple[float, float], asr: bool,
         torque: float | None = None) -> tuple[pd.DataFrame, float]:
    """One full-throttle run; torque: the Driver's drive_torque_max (its saturated speed
    controller then asks for this constant torque). Returns the results and the throttle time."""
    sc = manoeuvres.full_throttle(friction_left=friction[0], friction_right=friction[1])
    setup = VehicleSetup(esp={"asr_enabled": asr},
                         driver={} if torque is None else {"drive_torque_max": float(torque)})
    return simulate(vehicle_system(sc, fmus, work, setup), progress=False), float(sc.metadata["throttle_start"])


def _figures(df: pd.DataFrame, throttle: float) -> tuple[float, float]:
    """Mean acceleration [m/s2] and largest driven-wheel slip [-] after throttle + SETTLE."""
    t, vx = df["time"].to_numpy(), df["plant.vx"].to_numpy()
    t0 = throttle + SETTLE
    window = t >= t0
    acc = (vx[-1] - np.interp(t0, t, vx)) / (t[-1] - t0)
    slip = max(float(df[f"plant.slip_ratio_{c}"][window].max()) for c in ("fl", "fr"))
    return float(acc), slip


def _best_constant_torque(fmus: Path, work: Path, friction: tuple[float, float]) -> tuple[float, float]:
    """(torque [N.m], mean acceleration [m/s2]) of the best constant drive torque, traction control
    off: a grid of 100 N.m from 300 to 2000 N.m, refined by 10 N.m around its best."""
    found: dict[float, float] = {}

    def acc(torque: float) -> float:
        if torque not in found:
            df, throttle = _run(fmus, work / f"T{torque:.0f}", friction, asr=False, torque=torque)
            found[torque] = _figures(df, throttle)[0]
        return found[torque]

    coarse = max(np.arange(300.0, 2000.1, 100.0), key=acc)
    fine = max(np.arange(max(coarse - 100.0, 10.0), coarse + 100.1, 10.0), key=acc)
    return float(fine), found[float(fine)]


@pytest.mark.parametrize("surface", list(SURFACES))
def test_traction_control_limits_slip_and_accelerates_near_the_best_constant_torque(fmus, tmp_path, surface):
    friction = SURFACES[surface]
    df, throttle = _run(fmus, tmp_path / "asr", friction, asr=True)
    acc, slip = _figures(df, throttle)
    best_torque, best_acc = _best_constant_torque(fmus, tmp_path / "search", friction)
    off, _ = _run(fmus, tmp_path / "off", friction, asr=False)
    acc_off, slip_off = _figures(off, throttle)
    print(f"full throttle from 30 km/h, {surface}: ASR mean acceleration {acc:.3f} m/s2, largest "
          f"driven-wheel slip after {SETTLE} s {slip:.3f}; best constant torque {best_torque:.0f} N.m: "
          f"{best_acc:.3f} m/s2 (ratio {acc / best_acc:.3f}); ASR off at full throttle: {acc_off:.3f} m/s2, "
          f"slip {slip_off:.2f}")
    assert slip_off > 1.0                           # full throttle does spin a wheel without ASR
    assert slip < SLIP_LIMIT
    assert acc >= 0.8 * best_acc
    assert df["esp.asr_active"].any()
    # the drive torque the plant got is the request less the reduction
    assert (df["esp.drive_torque"] <= df["driver.drive_torque"] + 1e-9).all()
    late = df["time"] > throttle + SETTLE
    if friction[0] == friction[1]:                  # even friction: the drive torque is reduced
        assert df["esp.drive_torque"][late].mean() < 0.9 * df["driver.drive_torque"][late].mean()
        assert (df["esp.asr_brake_torque_fl"] == 0).all() and (df["esp.asr_brake_torque_fr"] == 0).all()
    else:                                           # split: the spinning low-friction wheel is braked
        low = "fr" if friction[1] < friction[0] else "fl"
        assert df[f"esp.asr_brake_torque_{low}"][late].mean() > 100.0


def test_traction_control_off_passes_the_request_on(fmus, tmp_path):
    df, _ = _run(fmus, tmp_path, SURFACES["mu 0.3"], asr=False)
    np.testing.assert_array_equal(df["esp.drive_torque"], df["driver.drive_torque"])
    assert not df["esp.asr_active"].any()
