"""Closed-loop verification with the physical sensors: plant, driver, ESP and
skyhook FMUs in the fmpy master (the figures go into the issue's note)."""

from __future__ import annotations

import numpy as np
import pytest

from vsensor.cosim import scenarios
from vsensor.cosim.catalog import RunOptions
from vsensor.cosim.master import simulate
from vsensor.cosim.metrics import fmvss126, ride
from vsensor.cosim.run import characteristic_amplitude
from vsensor.cosim.vehicle import Fault, FaultType, SkyhookMode, VehicleSetup, YawRateSource, plant_log, vehicle_system

DEG = np.pi / 180.0


@pytest.fixture(scope="module")
def fmus(fmu_dir, fmu_path):
    for name in ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector"):
        fmu_path(name)
    return fmu_dir


@pytest.fixture(scope="module")
def A(fmus, tmp_path_factory) -> float:
    """FMVSS 126 characteristic amplitude of the plant, from slowly increasing steer both ways."""
    return characteristic_amplitude(VehicleSetup(), RunOptions(), fmus, tmp_path_factory.mktemp("sis"))


def _series(A: float, fmus, work, setup: VehicleSetup):
    results = []
    for direction in (1, -1):
        for k, sc in enumerate(scenarios.sine_with_dwell_series(A, direction=direction)):
            df = simulate(vehicle_system(sc, fmus, work / f"{direction:+d}_{k}", setup), progress=False)
            results.append(fmvss126.sine_with_dwell_result(plant_log(df), **dict(sc.metadata)))
    return results


def test_characteristic_amplitude_is_plausible(A):
    # a compact car with a steering ratio of 15 needs about 15-40 deg for 0.3 g at 80 km/h
    assert 10 * DEG < A < 40 * DEG


def test_sine_with_dwell_esp_off_fails_at_high_amplitude(A, fmus, tmp_path):
    results = _series(A, fmus, tmp_path, VehicleSetup(esp_enabled=False))
    high = [r for r in results if r.amplitude >= 6.5 * A * (1 - 1e-9)]
    assert high
    assert not any(r.passed for r in high), [(r.amplitude / A, r.ratio_1750, r.spin) for r in high]
    assert not fmvss126.series_passed(results)


def test_sine_with_dwell_esp_on_with_the_sensor_passes_every_amplitude(A, fmus, tmp_path):
    results = _series(A, fmus, tmp_path, VehicleSetup(esp_enabled=True, yaw_rate_source=YawRateSource.SENSOR))
    assert len(results) >= 2 * 10
    failed = [(r.direction, round(r.amplitude / A, 2), r.ratio_1000, r.ratio_1750, r.lateral_displacement, r.spin)
              for r in results if not r.passed]
    assert not failed
    assert fmvss126.series_passed(results)


@pytest.mark.parametrize("road_class", ["B", "C"])
@pytest.mark.parametrize("speed_kmh", [60.0, 80.0, 100.0])
def test_skyhook_on_the_accelerometers_improves_comfort(road_class, speed_kmh, fmus, tmp_path):
    """Wk-weighted RMS body acceleration (mean of the three body accelerometers)
    at least 15 % lower than passive; RMS dynamic tyre load not more than 10 % higher."""
    sc = scenarios.ride(road_class, speed_kmh / 3.6, duration=20.0, seed=3)
    settle = float(sc.metadata["settle_time"])
    summary = {}
    for mode in (SkyhookMode.PASSIVE, SkyhookMode.ACCELEROMETERS):
        df = simulate(vehicle_system(sc, fmus, tmp_path / mode.name, VehicleSetup(skyhook_mode=mode)),
                      progress=False)
        summary[mode] = ride.ride_summary(plant_log(df), settle=settle)
    a_passive = np.mean(list(summary[SkyhookMode.PASSIVE].a_w.values()))
    a_sky = np.mean(list(summary[SkyhookMode.ACCELEROMETERS].a_w.values()))
    load_passive = summary[SkyhookMode.PASSIVE].tyre_load.mean_dynamic
    load_sky = summary[SkyhookMode.ACCELEROMETERS].tyre_load.mean_dynamic
    assert a_sky <= 0.85 * a_passive, (a_passive, a_sky)
    assert load_sky <= 1.10 * load_passive, (load_passive, load_sky)


def test_yaw_rate_sensor_fault_latches_limp_home(fmus, tmp_path):
    """A yaw-rate sensor stuck at zero on a step steer: with source auto the
    monitor declares it faulty and the ESP falls back (here to the plant's
    true yaw rate standing in for a virtual sensor)."""
    sc = scenarios.step_steer(40 * DEG)
    setup = VehicleSetup(yaw_rate_source=YawRateSource.AUTO,
                         faults=(Fault("esp.yaw_rate_sensor", FaultType.STUCK_VALUE, 1.2, 0.0, 0.0),),
                         extra_connections=(("plant.yaw_rate", "esp.yaw_rate_virtual"),))
    df = simulate(vehicle_system(sc, fmus, tmp_path, setup), progress=False)
    t = df["time"].to_numpy()
    assert not df["esp.limp_home"][t < 1.2].any()
    assert df["esp.limp_home"].iloc[-1]
    late = t > t[np.argmax(df["esp.limp_home"].to_numpy())] + 0.05
    np.testing.assert_allclose(df["esp.yaw_rate_used"][late], df["plant.yaw_rate"][late], atol=1e-9)
