"""The observer FMUs: identified specs (linear with the wheel-radius correction and the turn
features, scheduled, recursive; with and without ``ay``; the modal sensor) packaged with
``vsensor package`` and run through fmpy's raw calls against ``vsensor.identify.spec.predict``."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from vsensor.cli import main
from vsensor.cosim.observer_fmu import package, source_xml
from vsensor.cosim.observer_run import run
from vsensor.identify.collect import collect
from vsensor.identify.design import Dampers, ExperimentSpec, Variant
from vsensor.identify.frontend import port_matrix
from vsensor.identify.observer_resource import HEADER, resource_bytes
from vsensor.identify.select import Candidate, identify
from vsensor.identify.linear import LinearDVS
from vsensor.identify.lpv import LpvDVS
from vsensor.identify.modal import ModalBandDVS
from vsensor.identify.nsm import NSMEstimator
from vsensor.identify.recursive import RecursiveDVS
from vsensor.identify.statespace import StateSpaceEstimator
from vsensor.identify.signals import kind
from vsensor.identify.spec import ObserverSpec, predict



class Loaded:
    """An extracted observer FMU that makes FMU2Slave instances with a logger that records."""

    def __init__(self, fmu: Path, unzip: Path, recorder: type) -> None:
        self.md = read_model_description(str(unzip))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.unzip = unzip
        self.recorder = recorder

    def slave(self, name: str = "inst"):
        log = self.recorder()
        fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(self.unzip),
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        fmu._vsensor_log = log
        fmu.instantiate(callbacks=log.callbacks)
        return fmu, log

KMH = 1 / 3.6
RTOL = 1e-9


def _rs(name: str, split: str, seed: int, speed: float) -> ExperimentSpec:
    return ExperimentSpec(name, "random_steer", (("ay_rms", 1.5), ("duration", 5.0), ("friction", 1.0),
                                                 ("seed", seed), ("speed", speed)), split, ("yaw-rate",), (),
                          Variant(radius_factor=(1.0, 1.0, 1.0 + 0.002 * seed, 1.0)))


def _ride(name: str, split: str, seed: int, speed: float, dampers: Dampers) -> ExperimentSpec:
    return ExperimentSpec(name, "ride", (("duration", 5.0), ("road_class", "B"), ("seed", seed), ("speed", speed)),
                          split, ("modal",), ("road",), Variant(), dampers)


@pytest.fixture(scope="module")
def data(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("observer_data")
    rnd = Dampers("random", 0.9, 0.4, 11)
    design = [_rs("a", "train", 1, 20.0), _rs("b", "train", 2, 30.0), _rs("c", "validation", 3, 25.0),
              ExperimentSpec("t", "step_steer", (("angle", 0.4), ("speed", 22.0)), "test", ("yaw-rate",),
                             ("impulsive", "step")),
              # braked to rest in a turn: the speed schedule's lowest knots and a standstill vertex
              ExperimentSpec("t-stop", "turn", (("action", "brake"), ("ay", 3.0), ("friction", 0.8),
                                                ("level", 3500.0), ("speed", 15.0)), "test", ("yaw-rate",), ("turn",)),
              _ride("ra", "train", 101, 20.0, rnd), _ride("rb", "train", 102, 30.0, Dampers("passive", 0.5)),
              _ride("rc", "validation", 103, 25.0, rnd), _ride("rt", "test", 104, 28.0, Dampers("skyhook"))]
    return collect(out, fmu_dir, design, progress=False).dataset


CASES = {
    "linear-yaw": ("yaw-rate", Candidate("linear yaw nu=5", "linear", {}, lambda: LinearDVS(5, 5, "yaw"))),
    "lpv-no-ay": ("yaw-rate-no-ay", Candidate("lpv speed x3", "lpv", {},
                                              lambda: LpvDVS(5, 5, (("speed", 3),), "yaw"))),
    "lpv-speed-slip": ("yaw-rate", Candidate("lpv speed x3 slip x2", "lpv", {},
                                             lambda: LpvDVS(5, 5, (("speed", 3), ("slip", 2)), "yaw", stride=4))),
    "lpv-yaw-bank": ("yaw-rate", Candidate("lpv yaw-bank speed x2", "lpv", {},
                                           lambda: LpvDVS(3, 3, (("speed", 2),), "yaw-bank", stride=4))),
    "lpv-standstill": ("yaw-rate", Candidate("lpv slip x2 speed x3 standstill", "lpv", {},
                                             lambda: LpvDVS(5, 5, (("slip", 2), ("speed", 3)), "yaw", stride=4,
                                                            standstill=True))),
    "recursive-modal": ("modal", Candidate("recursive", "recursive", {},
                                           lambda: RecursiveDVS(nu=4, ny=4, nz=2, max_nfev=3, stride=8))),
    "linear-modal-physics": ("modal", Candidate("linear modal", "linear", {}, lambda: LinearDVS(4, 4, "modal"))),
    "nsm-yaw": ("yaw-rate", Candidate("nsm", "nsm", {}, lambda: NSMEstimator(
        nu=2, ny=2, stride=10, prior_nu=5, prior_ny=5, prior_stride=2, max_points=400, pool=5000, pair_samples=800))),
    "nsm-no-ay-whiten": ("yaw-rate-no-ay", Candidate("nsm", "nsm", {}, lambda: NSMEstimator(
        nu=3, ny=0, stride=4, prior="none", normalise="whiten", max_points=300, pool=4000, pair_samples=800))),
    "nsm-modal-on-linear": ("modal", Candidate("nsm on linear", "nsm", {}, lambda: _NSMOnLinear())),
    "statespace-yaw": ("yaw-rate", Candidate("statespace", "statespace", {}, lambda: StateSpaceEstimator(3, "raw"))),
    "statespace-no-ay": ("yaw-rate-no-ay", Candidate("statespace", "statespace", {},
                                                     lambda: StateSpaceEstimator(2, "differences"))),
    "linear-modal-band": ("modal", Candidate("linear modal-band", "linear", {}, lambda: ModalBandDVS())),
}
"""Every structure identify produces; the NSM ones with a ridge prior (yaw rate), none (y = [], whitened
regressor) and an identified linear DVS as the prior (modal: the FMU runs the linear structure nested)."""


class _NSMOnLinear:
    """NSM on the residual of a linear DVS fitted first on the same data."""

    def fit(self, dataset, sensor):
        base = LinearDVS(3, 3, "modal").fit(dataset, sensor)
        return NSMEstimator(nu=1, ny=1, stride=5, prior=base, max_points=300, pool=4000,
                            pair_samples=800).fit(dataset, sensor)


@pytest.fixture(scope="module")
def observers(data, tmp_path_factory):
    """case -> (spec, FMU path, extracted folder)."""
    out = tmp_path_factory.mktemp("observer_fmus")
    made = {}
    for case, (sensor, cand) in CASES.items():
        spec = identify(kind(sensor), data, candidates=[cand], progress=False)
        fmu = package(spec, out / case / f"{spec.model_name}.fmu")
        made[case] = (spec, fmu, extract(str(fmu), str(out / f"unzip-{case}")))
    return made


def _test_experiments(data, spec):
    return list(data.split("test").tagged("modal" if spec.sensor == "modal" else "yaw-rate"))


def _held(x: np.ndarray, m: int) -> np.ndarray:
    """The input sequence a step of m samples feeds the observer: each sample sees the inputs at its
    step's end."""
    j = np.arange(len(x))
    return x[np.minimum(len(x) - 1, m * np.ceil(j / m).astype(int))]


@pytest.mark.parametrize("step", [1, 2, 0.2], ids=["5ms", "10ms", "1ms"])
@pytest.mark.parametrize("case", list(CASES))
def test_outputs_equal_predict(case, step, observers, data):
    spec, fmu, unzip = observers[case]
    names = [p.name for p in spec.inputs]
    exps = _test_experiments(data, spec)
    assert exps
    for e in exps:
        x = port_matrix(e, names, [p.column for p in spec.inputs])
        x = x[: len(x) - (len(x) - 1) % 2]          # a whole number of 10 ms steps
        fed = _held(x, step) if step >= 1 else x
        ref = predict(spec, pd.DataFrame(fed, columns=names))
        cols = [p.name for p in spec.outputs] + list(spec.bound_names)
        t, out, valid = run(fmu, x, spec.sample_time, step, unzip=unzip)
        k = np.floor(t / spec.sample_time + 1e-6).astype(int)   # the last sample taken
        r = ref[cols].to_numpy()[k]
        scale = np.abs(ref[cols].to_numpy()).max(axis=0)
        err = np.abs(out - r) / np.where(scale > 0, scale, 1.0)
        print(case, e.name, step, "max relative error", err.max(axis=0))
        assert np.all(err <= RTOL), (case, e.name, err.max(axis=0))
        assert np.array_equal(valid, ref["valid"].to_numpy()[k])
        if step < 1:    # held between samples
            assert np.array_equal(out[1:5], np.repeat(out[:1], 4, axis=0))


def test_the_standstill_vertex_reads_zero_at_rest_in_the_fmu(observers, data):
    """The braked-to-rest run reaches rest; there the FMU's yaw rate is 0, and on the way down it
    crosses the faded band below the lowest fitted knot (where it equals predict, checked above)."""
    spec, fmu, unzip = observers["lpv-standstill"]
    e = data["t-stop"]
    names = [p.name for p in spec.inputs]
    x = port_matrix(e, names, [p.column for p in spec.inputs])
    speed = 0.15 * (e.column("wheel_speed_rl") + e.column("wheel_speed_rr"))
    knots = next(sc["knots"] for sc in spec.structure["schedule"] if sc["feature"] == "speed")
    assert knots[0] == 0.0 and ((speed > 0.5) & (speed < knots[1])).sum() > 20
    t, out, _ = run(fmu, x, spec.sample_time, 1, unzip=unzip)
    k = np.floor(t / spec.sample_time + 1e-6).astype(int)
    still = speed[k] <= 0.0
    print("samples at rest", still.sum(), "lowest fitted knot", knots[1])
    assert still.sum() > 20 and np.all(out[still, 0] == 0.0)


@pytest.mark.parametrize("case", ["nsm-yaw", "nsm-modal-on-linear", "statespace-no-ay", "linear-yaw"])
def test_bound_and_valid_outputs(case, observers, data):
    """``*_bound``: the NSM's pointwise worst-case bound (the estimator's own), else the constant
    validation bound the spec documents; ``valid`` drops while an input is implausible or outside the
    identified domain, and comes back."""
    spec, fmu, unzip = observers[case]
    e = _test_experiments(data, spec)[0]
    names = [p.name for p in spec.inputs]
    x = port_matrix(e, names, [p.column for p in spec.inputs])[:601]
    _, out, valid = run(fmu, x, spec.sample_time, 1, unzip=unzip)
    nz = len(spec.outputs)
    if spec.structure["type"] == "nsm":
        assert spec.bound.type == "structure"
        est = spec.estimator()
        from vsensor.identify.spec import as_experiment, corrected_inputs
        half = est.predict_bound(as_experiment(spec, corrected_inputs(spec, pd.DataFrame(x, columns=names))))
        np.testing.assert_allclose(out[:, nz:], half, rtol=RTOL, atol=RTOL * np.abs(half).max())
        assert np.all(out[:, nz:] > 0) and np.ptp(out[:, nz:], axis=0).min() > 0     # pointwise, not constant
    else:
        assert spec.bound.type == "constant"
        assert np.array_equal(out[:, nz:], np.tile(spec.bound.value, (len(out), 1)))
    assert np.array_equal(valid, predict(spec, pd.DataFrame(x, columns=names))["valid"].to_numpy())
    assert valid[:200].any()
    broken = x.copy()
    j = names.index("ay" if "ay" in names else names[-1])
    broken[200:300, j] = 1e3                                  # far outside the plausible range
    _, _, v = run(fmu, broken, spec.sample_time, 1, unzip=unzip)
    assert np.array_equal(v, predict(spec, pd.DataFrame(broken, columns=names))["valid"].to_numpy())
    assert not v[200:300].any() and np.array_equal(v[:200], valid[:200])
    span = spec.domain.max[0] - spec.domain.min[0]
    if spec.domain.of == "inputs":
        outside = x.copy()
        k = names.index(spec.domain.names[0])
        outside[400:450, k] = spec.domain.max[0] + 0.5 * span if spec.domain.max[0] + 0.5 * span <= (
            spec.inputs[k].max or np.inf) else spec.domain.min[0] - 0.5 * span
        _, _, v = run(fmu, outside, spec.sample_time, 1, unzip=unzip)
        ref = predict(spec, pd.DataFrame(outside, columns=names))["valid"].to_numpy()
        assert np.array_equal(v, ref) and not v[400:450].any()


def test_the_modal_observer_fmu_ignores_the_strokes_static_level(observers, data):
    """The FMU's estimates with every stroke offset (a sensor's zero, a payload's static stroke) are
    those without, from the first step on (its filters start in the steady state of the first
    sample), and so is its validity (the domain leaves the strokes' level out)."""
    spec, fmu, unzip = observers["linear-modal-band"]
    names = [p.name for p in spec.inputs]
    e = _test_experiments(data, spec)[0]
    x = port_matrix(e, names, [p.column for p in spec.inputs])
    shifted = x.copy()
    for corner, offset in zip(("fl", "fr", "rl", "rr"), (0.04, -0.03, 0.035, 0.02)):
        shifted[:, names.index(f"stroke_{corner}")] += offset
    _, out, valid = run(fmu, x, spec.sample_time, 1, unzip=unzip)
    _, moved, moved_valid = run(fmu, shifted, spec.sample_time, 1, unzip=unzip)
    np.testing.assert_array_equal(moved_valid, valid)
    assert not {f"stroke_{c}" for c in ("fl", "fr", "rl", "rr")} & set(spec.domain.names)
    n = len(spec.outputs)
    scale = np.abs(out[:, :n]).max(axis=0)
    assert np.all(scale > 0)
    np.testing.assert_allclose(moved[:, :n] / scale, out[:, :n] / scale, rtol=0, atol=1e-9)


def test_the_wheel_radius_correction_and_features_are_in_the_fmu(observers):
    ops = {f["op"] for f in observers["linear-modal-physics"][0].structure["features"]}
    assert {"filter", "digressive"} <= ops
    spec, _, _ = observers["linear-yaw"]
    assert spec.corrections and any(f["op"] == "product" for f in spec.structure["features"])
    assert [p.name for p in spec.inputs][-1] == "ay"
    no_ay, _, _ = observers["lpv-no-ay"]
    assert "ay" not in [p.name for p in no_ay.inputs]


def test_model_description_follows_the_spec(observers):
    for case, (spec, fmu, _) in observers.items():
        assert validate_fmu(str(fmu)) == []
        md = read_model_description(str(fmu))
        names = [v.name for v in md.modelVariables]
        assert names == [p.name for p in spec.inputs] + [p.name for p in spec.outputs] + list(spec.bound_names) + ["valid"]
        assert md.modelName == spec.model_name and "spec sha256" in md.description
        assert "experiments" in md.description
        units = {v.name: (v.unit, v.displayUnit) for v in md.modelVariables}
        if spec.sensor != "modal":
            assert units["yaw_rate_virtual"] == ("rad/s", "deg/s")
            assert units["steering_wheel_angle"] == ("rad", "deg")
    # the guid derives from the spec's content
    spec, fmu, _ = observers["linear-yaw"]
    other = ObserverSpec.from_dict({**spec.to_dict(), "bound": {**spec.bound.to_dict(), "value": [1.0]}})
    assert source_xml(other) != source_xml(spec)
    assert read_model_description(str(fmu)).guid != read_model_description(
        str(package(other, fmu.parent / "other" / f"{spec.model_name}.fmu"))).guid


def test_fmpy_simulates_the_observer(observers):
    _, fmu, _ = observers["recursive-modal"]
    res = simulate_fmu(str(fmu), stop_time=0.5, output_interval=0.005)
    assert len(res) > 50 and np.all(np.isfinite(res["heave_velocity_virtual"]))


@pytest.fixture(scope="module")
def loaded(observers, log_recorder):
    return lambda case: Loaded(observers[case][1], Path(observers[case][2]), log_recorder)


@pytest.mark.parametrize("h", [0.003, 0.0075, 0.007])
def test_steps_neither_multiple_nor_divisor_are_refused(h, loaded):
    ld = loaded("linear-yaw")
    fmu, log = ld.slave()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, h)
    assert "neither a multiple nor a divisor" in log.text(), log.text()
    fmu.freeInstance()


def test_a_divisor_step_may_not_pass_a_sample(loaded):
    ld = loaded("linear-yaw")
    fmu, log = ld.slave()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.001)
    fmu.doStep(0.001, 0.001)
    with pytest.raises(FMICallException):
        fmu.doStep(0.002, 0.005)      # a multiple, but from between samples: would end off a sample
    assert "sample" in log.text()
    fmu.freeInstance()


def _run_steps(fmu, ld, spec, k0, k1, x):
    vr_in = [ld.vr[p.name] for p in spec.inputs]
    vr_out = [ld.vr[n] for n in [p.name for p in spec.outputs] + list(spec.bound_names)]
    rows = []
    for k in range(k0, k1):
        fmu.setReal(vr_in, list(x[k + 1]))
        fmu.doStep(k * spec.sample_time, spec.sample_time)
        rows.append(tuple(fmu.getReal(vr_out)) + (fmu.getBoolean([ld.vr["valid"]])[0],))
    return rows


def test_state_restore_serialise_reset_and_three_instances(observers, loaded, data):
    spec, _, _ = observers["linear-yaw"]
    ld = loaded("linear-yaw")
    e = _test_experiments(data, spec)[0]
    x = port_matrix(e, [p.name for p in spec.inputs], [p.column for p in spec.inputs])
    a, _ = ld.slave("a")
    a.setupExperiment(startTime=0.0)
    a.enterInitializationMode()
    a.setReal([ld.vr[p.name] for p in spec.inputs], list(x[0]))
    a.exitInitializationMode()
    first = _run_steps(a, ld, spec, 0, 200, x)
    state = a.getFMUstate()
    blob = a.serializeFMUstate(state)
    ref = _run_steps(a, ld, spec, 200, 400, x)
    a.setFMUstate(state)
    assert _run_steps(a, ld, spec, 200, 400, x) == ref          # bit for bit
    b, _ = ld.slave("b")
    b.setupExperiment(startTime=0.0)
    b.enterInitializationMode()
    b.exitInitializationMode()
    b.setFMUstate(b.deSerializeFMUstate(blob))
    assert _run_steps(b, ld, spec, 200, 400, x) == ref
    # three instances: one stepped on other inputs in between does not change the others
    c, _ = ld.slave("c")
    c.setupExperiment(startTime=0.0)
    c.enterInitializationMode()
    c.exitInitializationMode()
    _run_steps(c, ld, spec, 0, 100, x[::-1].copy())
    a.reset()
    a.setupExperiment(startTime=0.0)
    a.enterInitializationMode()
    a.setReal([ld.vr[p.name] for p in spec.inputs], list(x[0]))
    a.exitInitializationMode()
    assert _run_steps(a, ld, spec, 0, 200, x) == first           # reset: the same run again
    a.freeFMUstate(state)
    for f in (a, b, c):
        f.terminate()
        f.freeInstance()


def _instantiate_with(observers, tmp_path, blob: bytes, recorder, case: str = "linear-yaw") -> tuple[bool, str]:
    """Instantiate the observer of ``case`` with resources/observer.bin replaced by blob."""
    spec, fmu, unzip = observers[case]
    d = tmp_path / f"u-{case}"
    if not d.exists():
        extract(str(fmu), str(d))
    (d / "resources" / "observer.bin").write_bytes(blob)
    log = recorder()
    md = read_model_description(str(d))
    f = FMU2Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="x")
    try:
        f.instantiate(callbacks=log.callbacks)
    except Exception:
        return False, log.text()
    f.freeInstance()
    return True, log.text()


def test_real_resource_loads(observers, tmp_path, log_recorder):
    spec, _, unzip = observers["linear-yaw"]
    blob = (Path(unzip) / "resources" / "observer.bin").read_bytes()
    assert blob == resource_bytes(spec)
    ok, text = _instantiate_with(observers, tmp_path, blob, log_recorder)
    assert ok, text


def _recrc(b: bytearray) -> bytes:
    b[-4:] = struct.pack("<I", zlib.crc32(bytes(b[:-4])))
    return bytes(b)


@pytest.mark.parametrize("case", ["linear-yaw", "nsm-yaw", "nsm-modal-on-linear", "statespace-yaw"])
def test_truncated_and_flipped_resources_are_refused(case, observers, tmp_path, log_recorder):
    spec, _, unzip = observers[case]
    blob = (Path(unzip) / "resources" / "observer.bin").read_bytes()
    assert blob == resource_bytes(spec)
    assert _instantiate_with(observers, tmp_path, blob, log_recorder, case)[0]
    rng = np.random.default_rng(1)
    cuts = sorted(set([0, 1, 8, 23, 24, 27, 28, 100, len(blob) // 2, len(blob) - 5, len(blob) - 1]
                      + list(rng.integers(0, len(blob), 20))))
    for n in cuts:
        ok, text = _instantiate_with(observers, tmp_path, blob[:n], log_recorder, case)
        assert not ok and "observer resource" in text, (n, text)
    for pos in sorted(set(rng.integers(0, len(blob), 60)) | {0, 8, 12, 16, len(blob) - 1}):
        b = bytearray(blob)
        b[pos] ^= 0xFF
        ok, text = _instantiate_with(observers, tmp_path, bytes(b), log_recorder, case)
        assert not ok and ("checksum" in text or "magic" in text or "version" in text or "flags" in text
                           or "header says" in text), (pos, text)
    # truncated inside the structure's block, size and checksum fixed up: the body's own bounds checks
    start = len(resource_bytes(spec)) - len(_block(spec))
    for n in sorted(set([start + 4, start + 8, start + 27, len(blob) - 12] + list(rng.integers(start, len(blob) - 4, 20)))):
        b = bytearray(blob[:n] + b"\0\0\0\0")
        b[16:24] = struct.pack("<Q", len(b))
        ok, text = _instantiate_with(observers, tmp_path, _recrc(b), log_recorder, case)
        assert not ok and ("truncated" in text or "trailing" in text or "outside" in text), (n, text)
    # random flips with the checksum recomputed: refused or loaded, never a crash
    for seed in range(100):
        r = np.random.default_rng(seed)
        b = bytearray(blob)
        b[int(r.integers(start, len(blob) - 4))] ^= 1 << int(r.integers(0, 8))
        _instantiate_with(observers, tmp_path, _recrc(b), log_recorder, case)


def _block(spec: ObserverSpec) -> bytes:
    """The structure's block (code onwards) and the checksum: what follows the common sections."""
    return _block_of(spec.structure, spec) + b"crc!"


def _patch(blob: bytes, spec: ObserverSpec, offset: int, fmt: str, *values) -> bytes:
    """blob with ``values`` packed at ``offset`` bytes into the structure's block, checksum recomputed."""
    b = bytearray(blob)
    at = len(blob) - len(_block(spec)) + offset
    b[at:at + struct.calcsize(fmt)] = struct.pack(fmt, *values)
    return _recrc(b)


def test_inconsistent_nsm_and_statespace_blocks_are_refused(observers, tmp_path, log_recorder):
    """Each check of the new blocks, with a consistent size and checksum: dimensions, limits, NaN, signs."""
    spec, _, unzip = observers["nsm-yaw"]
    blob = (Path(unzip) / "resources" / "observer.bin").read_bytes()
    # block: u32 code, n_out, depth, dim, N, prior, pdim, taps (2 u32 each), then f64 mean[dim], ...
    code, nz, depth, dim, n, prior, pdim = struct.unpack("<7I", _block(spec)[:28])
    assert (code, nz, prior) == (4, 1, 1) and dim == len(spec.structure["normalisation"]["mean"])
    taps = 28
    mean = taps + 8 * dim
    gamma = mean + 8 * dim + 8 * dim * dim
    points = gamma + 16 * nz
    for offset, fmt, value, message in [
            (4, "<I", 2, "nsm outputs"), (8, "<I", 0, "depth"), (8, "<I", 10 ** 6, "depth"),
            (12, "<I", 0, "dimension"), (12, "<I", 10 ** 6, "dimension"), (12, "<I", dim + 1, ""),
            (16, "<I", 10 ** 7, "nsm points"), (16, "<I", n + 1, ""), (20, "<I", 7, "prior kind"),
            (24, "<I", pdim + 1, ""), (taps, "<I", 99, "input 99"), (taps + 4, "<I", depth, "lag"),
            (mean, "<d", float("nan"), "not finite"), (gamma, "<d", -1.0, "gamma"),
            (gamma + 8 * nz, "<d", -0.5, "epsilon"), (points + 8, "<d", float("inf"), "not finite")]:
        ok, text = _instantiate_with(observers, tmp_path, _patch(blob, spec, offset, fmt, value), log_recorder,
                                     "nsm-yaw")
        assert not ok and message in text, (offset, value, text)
    # the nested prior may not be an NSM itself, nor an unknown structure
    spec, _, unzip = observers["nsm-modal-on-linear"]
    blob = (Path(unzip) / "resources" / "observer.bin").read_bytes()
    block = _block(spec)
    nested = len(block) - 4 - len(_block_of(spec.structure["prior"]["structure"], spec))
    for code, message in [(4, "nsm"), (77, "unknown structure type 77")]:
        ok, text = _instantiate_with(observers, tmp_path, _patch(blob, spec, nested, "<I", code), log_recorder,
                                     "nsm-modal-on-linear")
        assert not ok and message in text, text
    # state space: u32 code, n_out, nx, m, schedule feature, P; f64 points[P] increasing, matrices
    spec, _, unzip = observers["statespace-yaw"]
    blob = (Path(unzip) / "resources" / "observer.bin").read_bytes()
    code, nz, nx, m, feat, npts = struct.unpack("<6I", _block(spec)[:24])
    assert (code, nx, npts) == (5, 5, len(spec.structure["schedule"]["points"]))
    for offset, fmt, value, message in [
            (8, "<I", 0, "states"), (8, "<I", 33, "states"), (12, "<I", 99, "model inputs"),
            (16, "<I", 99, "schedule: feature"), (20, "<I", 65, "scheduling points"), (20, "<I", npts + 1, "truncated"),
            (24, "<d", 1e9, "not increasing"), (24 + 8 * npts + 16, "<d", float("nan"), "not finite")]:
        ok, text = _instantiate_with(observers, tmp_path, _patch(blob, spec, offset, fmt, value), log_recorder,
                                     "statespace-yaw")
        assert not ok and message in text, (offset, value, text)


def _block_of(structure, spec: ObserverSpec) -> bytes:
    """The block of ``structure`` (a spec's or a nested one) as the resource holds it."""
    from vsensor.identify.observer_resource import Writer, write_structure, front_of
    ports = [p.name for p in spec.inputs]
    w = Writer()
    write_structure(w, structure, len(spec.outputs), front_of(spec.structure, ports), ports)
    return w.body()


def test_inconsistent_resources_are_refused(observers, tmp_path, log_recorder):
    spec, _, unzip = observers["linear-yaw"]
    blob = (Path(unzip) / "resources" / "observer.bin").read_bytes()
    # with a recomputed checksum the loader's own checks must catch inconsistent content
    b = bytearray(blob)
    b[HEADER:HEADER + 4] = struct.pack("<I", 99)          # 99 inputs
    ok, text = _instantiate_with(observers, tmp_path, _recrc(b), log_recorder)
    assert not ok and "number of inputs" in text, text
    b = bytearray(blob)
    b[HEADER + 8:HEADER + 16] = struct.pack("<d", float("nan"))   # sample_time NaN
    ok, text = _instantiate_with(observers, tmp_path, _recrc(b), log_recorder)
    assert not ok and "not finite" in text, text
    b = bytearray(blob)
    b[HEADER:HEADER + 4] = struct.pack("<I", 4)           # one input fewer than the model description
    ok, text = _instantiate_with(observers, tmp_path, _recrc(b), log_recorder)
    assert not ok, text
    ok, text = _instantiate_with(observers, tmp_path, blob + b"\0" * 8, log_recorder)
    assert not ok and "header says" in text
    # random flips with the checksum recomputed: refused or loaded, never a crash
    for seed in range(200):
        r = np.random.default_rng(seed)
        b = bytearray(blob)
        b[int(r.integers(HEADER, len(blob) - 4))] ^= 1 << int(r.integers(0, 8))
        _instantiate_with(observers, tmp_path, _recrc(b), log_recorder)
    # a resource larger than any observer may have
    ok, text = _instantiate_with(observers, tmp_path, blob[:-4] + b"\0" * (64 << 20) + blob[-4:], log_recorder)
    assert not ok and "oversized" in text, text


def test_a_filter_start_other_than_rest_or_steady_is_refused_by_the_loader(observers, tmp_path, log_recorder):
    """The modal observer's stroke high-passes start in the steady state (fourth weight 1); the C
    loader refuses any other start than 0 or 1, naming the feature."""
    spec, _, unzip = observers["linear-modal-band"]
    blob = (Path(unzip) / "resources" / "observer.bin").read_bytes()
    feature = next(f for f in spec.structure["features"] if f["name"] == "stroke_motion_fl")
    weights = struct.pack("<I", 4) + struct.pack("<4d", *feature["weights"])
    assert blob.count(weights) == 4            # the four corners' stroke high-passes
    at = blob.index(weights) + 4 + 3 * 8
    b = bytearray(blob)
    b[at:at + 8] = struct.pack("<d", 0.5)
    ok, text = _instantiate_with(observers, tmp_path, _recrc(b), log_recorder, case="linear-modal-band")
    assert not ok and "filter start 0.5" in text, text


def test_missing_resource_is_refused(observers, tmp_path, log_recorder):
    spec, fmu, _ = observers["linear-yaw"]
    d = tmp_path / "m"
    extract(str(fmu), str(d))
    (d / "resources" / "observer.bin").unlink()
    with pytest.raises(Exception):
        Loaded(fmu, d, log_recorder).slave()


def test_package_command(observers, tmp_path, capsys):
    spec, _, _ = observers["lpv-no-ay"]
    path = spec.save(tmp_path / "spec.json")
    assert main(["package", str(path), "--out", str(tmp_path / "YawRateObserver.fmu")]) == 0
    assert "YawRateObserver" in capsys.readouterr().out
    assert validate_fmu(str(tmp_path / "YawRateObserver.fmu")) == []
    assert main(["package", str(tmp_path / "nope.json"), "--out", str(tmp_path / "x.fmu")]) == 2
    assert "cannot read" in capsys.readouterr().err


FUZZ_HARNESS = Path(__file__).parent / "fuzz" / "fuzz_observer_loader.c"


def test_fuzz_the_loader_with_sanitizers(observers, tmp_path):
    """The loader and engine under AddressSanitizer and UBSan, fed mutations (bit flips, random
    bytes, truncations; most with the size and checksum fixed up so the body's checks are reached)
    of the real resources, for a bounded number of executions (a longer run: the harness's own
    command line, or libFuzzer as its header says)."""
    import shutil
    import subprocess
    from vsensor.cosim.build import fmu_source_dir
    cc = shutil.which("clang") or shutil.which("cc")
    if not cc:
        pytest.skip("no C compiler")
    src = fmu_source_dir() / "Observer"
    exe = tmp_path / "fuzz"
    cmd = [cc, "-std=c99", "-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover=undefined",
           "-DOBS_FUZZ_MAIN", f"-I{src}", "-o", str(exe), str(FUZZ_HARNESS), *map(str, sorted(src.glob("obs_*.c"))), "-lm"]
    built = subprocess.run(cmd, capture_output=True, text=True)
    if built.returncode != 0 and "sanitize" in built.stderr:
        pytest.skip(f"the compiler lacks the sanitizers: {built.stderr[-300:]}")
    assert built.returncode == 0, built.stderr
    seeds = [str(Path(u) / "resources" / "observer.bin") for _, _, u in observers.values()]
    proc = subprocess.run([str(exe), "6000", *seeds], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "6000 executions, no finding" in proc.stdout


@pytest.mark.parametrize("case", ["nsm-yaw", "nsm-modal-on-linear", "statespace-yaw"])
def test_valgrind_memcheck_clean_for_the_nsm_and_state_space_forms(case, observers, tmp_path):
    """The conformance suite's memcheck driver (every FMI call, states, reset, errors) on the new
    structures, the NSM's nested prior (its own allocation) included."""
    import re
    import shutil
    import subprocess
    from vsensor.cosim.build import fmi_headers_dir
    if not shutil.which("valgrind"):
        pytest.skip("valgrind is not installed: memcheck not run")
    conformance = (Path(__file__).parent / "test_fmi_conformance.py").read_text()
    (tmp_path / "driver.c").write_text(re.search(r'VALGRIND_DRIVER = r"""(.*?)"""', conformance, re.S).group(1))
    exe = tmp_path / "driver"
    subprocess.run(["cc", "-std=c99", "-O0", "-g", f"-I{fmi_headers_dir()}", "-o", str(exe), str(tmp_path / "driver.c"),
                    "-ldl"], check=True)
    spec, _, unzip = observers[case]
    so = next((Path(unzip) / "binaries").glob(f"*/{spec.model_name}.so"))
    proc = subprocess.run(["valgrind", "--error-exitcode=99", "--leak-check=full",
                           "--errors-for-leak-kinds=definite,indirect,possible", str(exe), str(so),
                           read_model_description(unzip).guid, (Path(unzip) / "resources").resolve().as_uri()],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr


def test_a_spec_beyond_the_engines_limits_is_refused_when_packaged(tmp_path, capsys):
    """The engine's size limits come from its header (every ``OBS_MAX_`` define read), and a spec
    beyond them is refused by ``vsensor package`` with the size and the limit, before any compiling."""
    from vsensor.cosim.build import fmu_source_dir
    from vsensor.cosim.observer_fmu import example_spec
    from vsensor.identify.observer_resource import engine_limits
    from vsensor.identify.spec import SpecError
    header = (fmu_source_dir() / "Observer" / "obs_engine.h").read_text()
    lim = engine_limits()
    assert len(lim) == header.count("#define OBS_MAX_") and lim["WIDTH"] == 2048 and lim["FILE"] == 64 << 20
    wide = example_spec("yaw-rate", "linear", order=250)        # 10 features x 251 lags
    with pytest.raises(SpecError, match=r"regressor entries .*, at most 2048 \(OBS_MAX_WIDTH in fmu_src/Observer"):
        package(wide, tmp_path / "YawRateObserver.fmu")
    assert not (tmp_path / "YawRateObserver.fmu").exists()
    path = wide.save(tmp_path / "wide.json")
    assert main(["package", str(path), "--out", str(tmp_path / "YawRateObserver.fmu")]) == 2
    assert "OBS_MAX_WIDTH" in capsys.readouterr().err


def test_a_structure_block_beyond_the_engine_is_refused_when_packaged(tmp_path, capsys):
    """Sizes inside a structure's own block (here a recursive observer's AR order, beyond what its
    block holds) are checked by the engine as it loads the resource; ``vsensor package``
    instantiates the FMU it built once, so such a spec is refused there with the engine's message
    and no FMU is written, instead of an FMU that no tool can instantiate."""
    from vsensor.cosim.observer_fmu import example_spec
    from vsensor.identify.spec import ObserverSpec, SpecError
    spec = example_spec("yaw-rate", "recursive", order=2)
    d = spec.to_dict()
    nar = 65
    d["structure"]["ar"] = [[0.5 / nar] * nar]
    deep = ObserverSpec.from_dict(d)
    out = tmp_path / "YawRateObserver.fmu"
    with pytest.raises(SpecError, match=r"does not load:(.|\n)*fmi2Instantiate(.|\n)*ar order = 65"):
        package(deep, out)
    assert not out.exists()
    assert main(["package", str(deep.save(tmp_path / "deep.json")), "--out", str(out)]) == 2
    assert "fmi2Instantiate" in capsys.readouterr().err and not out.exists()
    package(spec, out)                           # the same spec within the limits: written and loadable
    assert out.exists()
