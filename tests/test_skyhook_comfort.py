"""The modal skyhook on the five accelerometers against the passive sweep, in closed loop (plant,
driver, ESP and skyhook FMUs in the fmpy master; body motion from the plant's truth).

A semi-active suspension must give the comfort of the softest passive setting with the body control
of the best one (issue 10, item 3): on each case the RMS of heave velocity, roll rate and pitch rate
each at most that of the best of six constant currents from 0.3 to 1.6 A for that quantity, the
ISO 2631 Wk-weighted a_w within 3 % of the softest setting, the RMS dynamic tyre load within 5 % of
it. The same controller with every gain at zero is the softest damper and must fail.

A subset of the grid runs here (15 s roads); benchmarks/ride_study.py runs the whole of it
(classes B and C at 60, 80 and 100 km/h, the bump, the pothole) and draws the trade-off plot.
Known gaps (see there): the pitch rate on class B at 80 km/h (about 1 % over the softest) and the
comfort in the rough turn (about 4 % over the softest). The one-sided pothole passes with the
impact gains (impact_crest_factor): without them the hardest passive setting damps its heave faster.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from vsensor.cosim import ride_study as rs
from vsensor.cosim.vehicle import SkyhookMode

ZERO = rs.Setting("zero gains", skyhook={"c_heave": 0.0, "c_roll": 0.0, "c_pitch": 0.0})
SKYHOOK = rs.Setting("skyhook")            # the tuned defaults of SkyhookController.xml
CASES = {"B 60": lambda: rs.road_case("B", 60.0), "C 100": lambda: rs.road_case("C", 100.0),
         "bump": rs.bump_case, "pothole": rs.pothole_case}


@pytest.fixture(scope="module")
def fmus(fmu_dir, fmu_path):
    for name in ("VehiclePlant", "Driver", "EspController", "SkyhookController"):
        fmu_path(name)
    return fmu_dir


def _show(df: pd.DataFrame, checks: pd.DataFrame) -> None:
    with pd.option_context("display.width", 200, "display.float_format", "{:.4g}".format):
        print(f"\n{df.drop(columns='case').to_string(index=False)}\n{checks.to_string(index=False)}")


@pytest.mark.parametrize("name", ["B 60", "C 100", "bump", "pothole"])
def test_skyhook_meets_the_targets_and_zero_gains_do_not(name, fmus, tmp_path):
    case = CASES[name]()
    df = rs.study(case, fmus, tmp_path, [SKYHOOK, ZERO], progress=False)
    sky, zero = rs.targets(df, SKYHOOK.name), rs.targets(df, ZERO.name)
    _show(df, pd.concat([sky.assign(setting=SKYHOOK.name), zero.assign(setting=ZERO.name)]))
    assert sky["passed"].all(), sky.to_dict("records")
    passive = df[df["setting"] == "passive"]
    # the zero-gain controller is the softest damper: the same run to rounding
    soft = passive.loc[passive["current"].idxmin(), list(rs.UNITS)[3:]].to_numpy(dtype=float)
    mine = df.loc[df["setting"] == ZERO.name, list(rs.UNITS)[3:]].to_numpy(dtype=float)[0]
    np.testing.assert_allclose(mine, soft, rtol=1e-6, atol=1e-12)
    if passive["heave_velocity"].idxmin() != passive["current"].idxmin():
        assert not zero["passed"].all()          # the softest is not the best at heave: it fails
    # and the skyhook earns its heave figure: below the softest setting's
    me = df[df["setting"] == SKYHOOK.name].iloc[0]
    assert me["heave_velocity"] < passive.loc[passive["current"].idxmin(), "heave_velocity"]


def test_without_the_impact_gains_the_pothole_heave_is_behind_the_hardest_passive(fmus, tmp_path):
    """impact_crest_factor 0: the plain skyhook after a one-sided pothole (about 1.14 x the hardest
    setting's heave RMS), with the other targets met; the impact gains are what closes it."""
    plain = rs.Setting("plain skyhook", skyhook={"impact_crest_factor": 0.0})
    df = rs.study(CASES["pothole"](), fmus, tmp_path, [plain, SKYHOOK], progress=False)
    old, new = rs.targets(df, plain.name).iloc[0], rs.targets(df, SKYHOOK.name).iloc[0]
    assert old["heave_velocity_ratio"] > 1.05 and new["heave_velocity_ratio"] <= 1.0
    assert old["roll_rate_ratio"] <= 1.0 and old["pitch_rate_ratio"] <= 1.0
    assert old["a_w_ratio"] <= 1.03 and old["tyre_load_ratio"] <= 1.05


def test_tradeoff_plot_and_units(fmus, tmp_path):
    """The study's table has its units, and the trade-off plot is written (a short bump run)."""
    df = rs.study(rs.bump_case(), fmus, tmp_path, [SKYHOOK], currents=rs.passive_currents(5),
                  progress=False)
    assert list(df.columns) == list(rs.UNITS) and df.attrs["units"]["a_w"] == "m/s2"
    assert len(df) == 6 and df["current"].iloc[:5].is_monotonic_increasing
    path = rs.tradeoff_plot(df, tmp_path / "tradeoff.png", title="bump")
    assert path.stat().st_size > 10_000


def test_study_refuses_bad_input(fmus, tmp_path):
    with pytest.raises(ValueError, match="at least 5"):
        rs.passive_currents(3)
    with pytest.raises(ValueError, match="not unique"):
        rs.study(rs.bump_case(), fmus, tmp_path, [SKYHOOK, rs.Setting("skyhook", SkyhookMode.PASSIVE)])
    with pytest.raises(ValueError, match="passive"):
        rs.Setting("passive")
