"""FaultInjector.fmu: every fault type on a known ramp, checked analytically."""

from __future__ import annotations

import numpy as np
import pytest

from vsensor.cosim.vehicle import FaultType

H = 0.01
START, DURATION = 0.5, 0.3


def _run(ld, fault_type: int, magnitude: float, duration: float = DURATION, seed: int = 1,
         substitute: int = 0, substitute_value: float = 0.0, with_valid: bool = False):
    fmu, log = ld.slave()
    vr = ld.vr
    fmu.setInteger([vr["fault_type"], vr["seed"], vr["substitute"]], [fault_type, seed, substitute])
    fmu.setReal([vr["start_time"], vr["duration"], vr["magnitude"], vr["substitute_value"]],
                [START, duration, magnitude, substitute_value])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    t, u, y, active, valid = [], [], [], [], []
    for k in range(100):
        uk = 1.0 + 2.0 * k * H                     # the input held over [t_k, t_k+1]
        fmu.setReal([vr["signal_in"]], [uk])
        fmu.doStep(k * H, H)
        t.append((k + 1) * H)
        u.append(uk)
        y.append(fmu.getReal([vr["signal_out"]])[0])
        active.append(fmu.getBoolean([vr["fault_active"]])[0])
        valid.append(fmu.getBoolean([vr["signal_valid"]])[0])
    fmu.freeInstance()
    out = np.array(t), np.array(u), np.array(y), np.array(active, dtype=bool)
    return (*out, np.array(valid, dtype=bool)) if with_valid else out


@pytest.fixture(scope="module")
def fi(load_fmu):
    return load_fmu("FaultInjector")


def _window(t):
    return (t >= START - 1e-12) & (t < START + DURATION - 1e-12)


@pytest.mark.parametrize("kind,magnitude,expected", [
    (FaultType.NONE, 7.0, lambda t, u, last: u),
    (FaultType.STUCK_VALUE, 0.25, lambda t, u, last: np.full_like(u, 0.25)),
    (FaultType.STUCK_LAST, 0.0, lambda t, u, last: np.full_like(u, last)),
    (FaultType.OFFSET, -3.0, lambda t, u, last: u - 3.0),
    (FaultType.DRIFT, 2.0, lambda t, u, last: u + 2.0 * (t - START)),
    (FaultType.GAIN, 0.5, lambda t, u, last: 0.5 * u),
    (FaultType.DROPOUT, 0.0, lambda t, u, last: np.zeros_like(u)),
])
def test_deterministic_faults(fi, kind, magnitude, expected):
    t, u, y, active = _run(fi, int(kind), magnitude)
    window = _window(t) if kind != FaultType.NONE else np.zeros_like(t, dtype=bool)
    assert (active == window).all()
    np.testing.assert_allclose(y[~window], u[~window], rtol=0, atol=1e-12)   # healthy outside
    last = u[np.argmax(window) - 1]                                          # last healthy value
    np.testing.assert_allclose(y[window], expected(t, u, last)[window], rtol=0, atol=1e-12)


def test_noise_is_seeded_and_of_the_given_size(fi):
    t, u, y1, _ = _run(fi, int(FaultType.NOISE), 0.5, duration=0.0, seed=7)
    _, _, y2, _ = _run(fi, int(FaultType.NOISE), 0.5, duration=0.0, seed=7)
    _, _, y3, _ = _run(fi, int(FaultType.NOISE), 0.5, duration=0.0, seed=8)
    on = t >= START
    assert (y1 == y2).all() and not (y1[on] == y3[on]).all()
    e = y1[on] - u[on]
    assert 0.35 < np.std(e) < 0.65 and abs(np.mean(e)) < 0.2
    assert (y1[~on] == u[~on]).all()


def test_delay(fi):
    t, u, y, _ = _run(fi, int(FaultType.DELAY), 0.05, duration=0.0)
    on = t >= START + 0.05
    # the input seen at t_k+1 is u held from t_k; delayed by 0.05 s = 5 steps on the ramp
    np.testing.assert_allclose(y[on], u[on] - 2.0 * 0.05, atol=1e-9)


@pytest.mark.parametrize("kind", [FaultType.NAN, FaultType.INVALID])
def test_lost_signal_holds_the_last_valid_value_flagged_invalid(fi, kind):
    """A NaN or an invalid-signal fault: signal_out carries what a bus would (the last valid value,
    never a NaN) and signal_valid is false exactly while the fault is active."""
    t, u, y, active, valid = _run(fi, int(kind), 0.0, with_valid=True)
    w = _window(t)
    assert (active == w).all() and (valid == ~w).all()
    assert np.isfinite(y).all()
    np.testing.assert_allclose(y[w], u[np.argmax(w) - 1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(y[~w], u[~w], rtol=0, atol=1e-12)


@pytest.mark.parametrize("kind", [FaultType.NAN, FaultType.INVALID])
def test_lost_signal_with_a_defined_substitute(fi, kind):
    t, u, y, _, valid = _run(fi, int(kind), 0.0, substitute=1, substitute_value=-7.5, with_valid=True)
    w = _window(t)
    assert (y[w] == -7.5).all() and (valid == ~w).all()


def test_raw_nan_on_request(fi):
    """substitute nan: the nan fault passes the NaN itself (a raw signal with no bus); an invalid
    fault still holds the last valid value."""
    t, u, y, _, valid = _run(fi, int(FaultType.NAN), 0.0, substitute=2, with_valid=True)
    w = _window(t)
    assert np.isnan(y[w]).all() and not np.isnan(y[~w]).any() and (valid == ~w).all()
    _, _, y2, _ = _run(fi, int(FaultType.INVALID), 0.0, substitute=2)
    assert np.isfinite(y2).all()


@pytest.mark.parametrize("kind", [k for k in FaultType if k not in (FaultType.NAN, FaultType.INVALID, FaultType.DROPOUT)])
def test_other_faults_keep_the_signal_valid(fi, kind):
    *_, valid = _run(fi, int(kind), 0.5, with_valid=True)
    assert valid.all()


def test_dropout_is_flagged_invalid(fi):
    t, _, y, _, valid = _run(fi, int(FaultType.DROPOUT), 0.0, with_valid=True)
    w = _window(t)
    assert (valid == ~w).all() and (y[w] == 0.0).all()


def test_permanent_fault_with_zero_duration(fi):
    t, u, y, active = _run(fi, int(FaultType.OFFSET), 1.0, duration=0.0)
    assert (active == (t >= START - 1e-12)).all()


def test_bad_parameters_are_refused_with_their_name(fi):
    from fmpy.fmi1 import FMICallException
    for kind, magnitude, needle in ((99, 0.0, "fault_type = 99"), (int(FaultType.DELAY), -1.0, "magnitude"),
                                    (int(FaultType.NOISE), -1.0, "magnitude")):
        fmu, log = fi.slave()
        fmu.setInteger([fi.vr["fault_type"]], [kind])
        fmu.setReal([fi.vr["magnitude"]], [magnitude])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        with pytest.raises(FMICallException):
            fmu.exitInitializationMode()
        assert needle in log.text()
        fmu.freeInstance()
