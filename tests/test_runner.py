"""Runner: instances kept between runs (fmi2Reset) give the results of fresh ones."""

from __future__ import annotations

import pandas as pd
import pytest

from vsensor.cosim.master import FMUError, RunTimeout, simulate
from vsensor.cosim.runner import Runner
from vsensor.cosim.scenarios.catalog import RunOptions, entry
from vsensor.cosim.vehicle import Fault, FaultType, VehicleSetup, YawRateSource, vehicle_system

LOOP = ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector")


@pytest.fixture(scope="module")
def fmus(fmu_dir, fmu_path):
    for name in LOOP:
        fmu_path(name)
    return fmu_dir


def _cases():
    straight = entry("straight").build(RunOptions(duration=3.0), lambda: 0.0)
    sine = entry("sine-with-dwell").build(RunOptions(A_deg=20.0, friction=0.5), lambda: 0.0)
    yaw = "esp.yaw_rate_sensor"
    return [
        (straight, VehicleSetup(faults=(Fault(yaw, FaultType.OFFSET, 1.0, 0.0, 0.1),))),
        (sine, VehicleSetup(faults=(Fault(yaw, FaultType.NOISE, 1.0, 0.0, 0.05, seed=3),),
                            plant={"mass": 1500.0})),
        (sine, VehicleSetup(yaw_rate_source=YawRateSource.AUTO, virtual_sensors="truth",
                            faults=(Fault(yaw, FaultType.STUCK_LAST, 1.5),))),
        (straight, VehicleSetup(faults=(Fault(yaw, FaultType.NONE),))),
    ]


def test_reused_instances_give_the_results_of_fresh_ones(fmus, tmp_path):
    with Runner() as runner:
        for round_ in range(2):
            for k, (scenario, setup) in enumerate(_cases()):
                reused = runner.simulate(vehicle_system(scenario, fmus, tmp_path / f"r{round_}{k}", setup))
                fresh = simulate(vehicle_system(scenario, fmus, tmp_path / f"f{round_}{k}", setup),
                                 progress=False)
                pd.testing.assert_frame_equal(reused, fresh)
        # every FMU extracted once, every instance instantiated once, over eight runs
        assert runner.extractions == len(LOOP)
        assert runner.instantiations == len(LOOP)


def test_a_failed_run_does_not_spoil_the_next(fmus, tmp_path):
    scenario, setup = _cases()[0]
    bad = VehicleSetup(faults=setup.faults, plant={"mass": -1.0})   # refused by the plant's range check
    with Runner() as runner:
        runner.simulate(vehicle_system(scenario, fmus, tmp_path / "a", setup))
        with pytest.raises(FMUError, match="plant"):
            runner.simulate(vehicle_system(scenario, fmus, tmp_path / "b", bad))
        with pytest.raises(RunTimeout, match="time budget"):
            runner.simulate(vehicle_system(scenario, fmus, tmp_path / "c", setup), timeout=1e-6)
        again = runner.simulate(vehicle_system(scenario, fmus, tmp_path / "d", setup))
    fresh = simulate(vehicle_system(scenario, fmus, tmp_path / "e", setup), progress=False)
    pd.testing.assert_frame_equal(again, fresh)
