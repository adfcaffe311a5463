"""Split-mu braking in the vehicle loop (real FMUs, fmpy): 80 km/h, friction 1.0 on one side and
0.3 on the other, full brake demand, the driver holding the wheel straight. The ESP on the yaw-rate
sensor and on the virtual yaw rate (the YawRateObserver that ``vsensor build`` makes from the
shipped spec) must both keep the car stable, the virtual one stopping within 10 % of the sensor
one; without its measures for an estimated yaw rate (``split_friction_virtual`` false) the ESP on
the virtual yaw rate lets the car spin. Braking straight on even friction finds no split."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from vsensor.cosim.build import build_fmu
from vsensor.cosim.master import simulate
from vsensor.cosim.scenarios import manoeuvres
from vsensor.cosim.scenarios.spec import Scenario
from vsensor.cosim.vehicle import Observers, VehicleSetup, YawRateSource, vehicle_system
from vsensor.cosim.virtual_esp import handling_figures

SIDESLIP_MAX = 10.0        # deg, while moving (the comparison's handling figures: vx > 3 m/s)
STOP_TOLERANCE = 0.10      # the virtual run's stopping distance against the sensor run's


@pytest.fixture(scope="module")
def observers(tmp_path_factory) -> Observers:
    """The yaw-rate observer of the shipped spec, as ``vsensor build`` makes it."""
    return Observers(yaw_rate=build_fmu("YawRateObserver", tmp_path_factory.mktemp("observer")))


def braking(scenario: Scenario, fmus: Path, observers: Observers, source: YawRateSource, work: Path,
            **esp: object) -> pd.DataFrame:
    setup = VehicleSetup(yaw_rate_source=source, virtual_sensors="observer", observers=observers, esp=esp)
    return simulate(vehicle_system(scenario, fmus, work, setup), progress=False)


@pytest.mark.parametrize("left, right", [(1.0, 0.3), (0.3, 1.0)])
def test_split_mu_braking_on_the_virtual_yaw_rate_is_stable(loop_fmus, observers, tmp_path, left, right):
    sc = manoeuvres.split_mu_braking(friction_left=left, friction_right=right)
    runs = {s: braking(sc, loop_fmus, observers, s, tmp_path / s.name) for s in (YawRateSource.SENSOR,
                                                                                 YawRateSource.VIRTUAL)}
    got = {s: handling_figures(df, sc) for s, df in runs.items()}
    for s, f in got.items():
        print(f"split-mu {left:g}/{right:g}, ESP on {s.name.lower()}: max sideslip {f['max_sideslip']:.2f} deg, "
              f"stopping distance {f['stopping_distance']:.1f} m, max heading {f['max_heading']:.1f} deg")
    sensor, virtual = got[YawRateSource.SENSOR], got[YawRateSource.VIRTUAL]
    assert sensor["max_sideslip"] <= SIDESLIP_MAX and virtual["max_sideslip"] <= SIDESLIP_MAX
    assert abs(virtual["stopping_distance"] / sensor["stopping_distance"] - 1.0) <= STOP_TOLERANCE
    for df in runs.values():      # split friction found within 0.3 s of the brake application
        t = df["time"].to_numpy()
        found = df["esp.abs_split_friction"].to_numpy(bool)
        start = float(sc.metadata["brake_start"])
        assert found.any() and start < t[np.argmax(found)] < start + 0.3
        assert df["esp.abs_gma_active"].to_numpy(bool).any()
    # the estimate as it is, with the gains on the sensor: the car spins
    plain = handling_figures(braking(sc, loop_fmus, observers, YawRateSource.VIRTUAL, tmp_path / "plain",
                                     split_friction_virtual=False), sc)
    print(f"  without split_friction_virtual: max sideslip {plain['max_sideslip']:.1f} deg")
    assert plain["max_sideslip"] > 3.0 * SIDESLIP_MAX


@pytest.mark.parametrize("friction", [1.0, 0.3])
def test_straight_braking_on_even_friction_finds_no_split(loop_fmus, observers, tmp_path, friction):
    sc = manoeuvres.split_mu_braking(friction_left=friction, friction_right=friction)
    for source in (YawRateSource.SENSOR, YawRateSource.VIRTUAL):
        df = braking(sc, loop_fmus, observers, source, tmp_path / source.name)
        f = handling_figures(df, sc)
        print(f"braking on mu {friction:g}, ESP on {source.name.lower()}: stopping distance "
              f"{f['stopping_distance']:.1f} m, max sideslip {f['max_sideslip']:.2f} deg")
        assert df["esp.abs_active"].to_numpy(bool).any()          # the wheels are at the friction limit
        assert not df["esp.abs_split_friction"].to_numpy(bool).any()
        assert f["max_sideslip"] < 1.0
