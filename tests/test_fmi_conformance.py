"""FMI 2.0 conformance of every vsensor FMU, on the built FMUs loaded by fmpy."""

from __future__ import annotations

import ctypes
import math
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from vsensor.cosim.build import available_models, stage_sources
from vsensor.cosim.model_description import load_source, render_model_description

MODELS = available_models()
#: the built FMUs and the observer FMUs (packaged from example specs, see conftest.OBSERVERS)
WITH_OBSERVERS = MODELS + ["YawRateObserver", "ModalVelocityObserver"]
FMI2_CS_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}
H = 0.005


def _real_inputs(ld):
    return [v for v in ld.md.modelVariables if v.causality == "input" and v.type == "Real"]


def _outputs(ld, typ):
    return [v.valueReference for v in ld.md.modelVariables if v.causality == "output" and v.type == typ]


def _set_inputs(fmu, ld, k: int) -> None:
    """Deterministic, small, varying inputs around the start values."""
    ins = _real_inputs(ld)
    if ins:
        vals = [float(v.start) + 0.01 * abs(math.sin(0.05 * k * (j + 1))) for j, v in enumerate(ins)]
        fmu.setReal([v.valueReference for v in ins], vals)


def _snapshot(fmu, ld) -> tuple:
    r = fmu.getReal(_outputs(ld, "Real")) if _outputs(ld, "Real") else []
    b = fmu.getBoolean(_outputs(ld, "Boolean")) if _outputs(ld, "Boolean") else []
    i = fmu.getInteger(_outputs(ld, "Integer")) if _outputs(ld, "Integer") else []
    return tuple(r), tuple(b), tuple(i)


def _start(fmu) -> None:
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()


def _run(fmu, ld, k0: int, k1: int) -> list[tuple]:
    out = []
    for k in range(k0, k1):
        _set_inputs(fmu, ld, k)
        fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        out.append(_snapshot(fmu, ld))
    return out


def _free(fmu) -> None:
    fmu.freeInstance()


@pytest.mark.parametrize("name", WITH_OBSERVERS)
def test_validate_and_simulate(name, fmu_path):
    path = fmu_path(name)
    assert validate_fmu(str(path)) == []
    res = simulate_fmu(str(path), stop_time=1.0, step_size=H, output_interval=H)
    assert len(res) == 201
    assert res["time"][-1] == pytest.approx(1.0)


@pytest.mark.parametrize("name", WITH_OBSERVERS)
def test_only_fmi2_functions_exported(name, load_fmu):
    if not shutil.which("nm"):
        pytest.skip("nm (binutils) is not installed")
    ld = load_fmu(name)
    so = next((ld.unzipdir / "binaries").glob(f"*/{name}.so"))
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True,
                         check=True).stdout
    exported = {line.split()[-1] for line in out.splitlines() if line.split()[1] in "TDBR"}
    assert exported == FMI2_CS_FUNCTIONS


@pytest.mark.parametrize("name", WITH_OBSERVERS)
def test_state_save_restore_and_serialise_reproduce_exactly(name, load_fmu):
    ld = load_fmu(name)
    fmu, _ = ld.slave()
    _start(fmu)
    _run(fmu, ld, 0, 50)
    state = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(state)
    reference = _run(fmu, ld, 50, 120)

    fmu.setFMUstate(state)
    assert _run(fmu, ld, 50, 120) == reference
    fmu.freeFMUstate(state)

    other, _ = ld.slave("other")          # a fresh instance, never initialised
    st2 = other.deSerializeFMUstate(blob)
    other.setFMUstate(st2)
    assert _run(other, ld, 50, 120) == reference
    other.freeFMUstate(st2)
    _free(other)
    _free(fmu)


@pytest.mark.parametrize("name", WITH_OBSERVERS)
def test_reset_gives_the_same_run_again(name, load_fmu):
    ld = load_fmu(name)
    fmu, _ = ld.slave()
    _start(fmu)
    first = _run(fmu, ld, 0, 60)
    fmu.reset()
    _start(fmu)
    assert _run(fmu, ld, 0, 60) == first
    _free(fmu)


@pytest.mark.parametrize("name", MODELS)
def test_variable_communication_step(name, load_fmu):
    ld = load_fmu(name)
    fmu, _ = ld.slave()
    _start(fmu)
    t = 0.0
    for h in (0.001, 0.004, 0.0125, 0.002, 0.0305):
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    status = ctypes.c_double()
    fmu.fmi2GetRealStatus(fmu.component, 2, ctypes.byref(status))  # fmi2LastSuccessfulTime
    assert status.value == pytest.approx(t, abs=1e-12)
    _free(fmu)


def _expect_error(fmu, log, call, *needles: str) -> None:
    n = len(log.messages)
    with pytest.raises(FMICallException):
        call()
    new = log.messages[n:]
    assert any(status == 3 for status, _, _ in new), f"no error logged, got {new}"
    text = " ".join(m for _, _, m in new)
    for needle in needles:
        assert needle in text, f"{needle!r} not in {text!r}"


@pytest.mark.parametrize("name", WITH_OBSERVERS)
def test_illegal_calls_return_error_with_a_message(name, load_fmu):
    ld = load_fmu(name)
    out_vr = _outputs(ld, "Real")[0]
    ins = _real_inputs(ld)

    fmu, log = ld.slave()
    _expect_error(fmu, log, lambda: fmu.doStep(0.0, H), "fmi2DoStep", "not allowed", "instantiated")
    fmu.reset()
    _expect_error(fmu, log, lambda: fmu.getReal([out_vr]), "fmi2GetReal", "not allowed")
    fmu.reset()
    _expect_error(fmu, log, lambda: fmu.exitInitializationMode(), "fmi2ExitInitializationMode")
    fmu.reset()
    _expect_error(fmu, log, lambda: fmu.setReal([out_vr], [1.0]), "cannot be set")
    fmu.reset()
    _expect_error(fmu, log, lambda: fmu.fmi2SetDebugLogging(
        fmu.component, 1, 1, (ctypes.c_char_p * 1)(b"logNonsense")), "logNonsense")
    fmu.reset()

    def fresh():
        fmu.reset()
        _start(fmu)

    fresh()
    _expect_error(fmu, log, lambda: fmu.doStep(0.0, 0.0), "communicationStepSize")
    # after an error only reset (and get, free) is allowed
    _expect_error(fmu, log, lambda: fmu.doStep(0.0, H), "not allowed", "error")
    fresh()
    _expect_error(fmu, log, lambda: fmu.doStep(0.0, -H), "communicationStepSize")
    fresh()
    _expect_error(fmu, log, lambda: fmu.doStep(1.0, H), "currentCommunicationPoint")
    fresh()
    _expect_error(fmu, log, lambda: fmu.getReal([10_000]), "unknown value reference 10000")
    fresh()
    _expect_error(fmu, log, lambda: fmu.setInteger([10_000], [1]), "unknown value reference")
    fresh()
    _expect_error(fmu, log, lambda: fmu.fmi2DeSerializeFMUstate(
        fmu.component, ctypes.create_string_buffer(b"garbage", 7), 7, ctypes.byref(ctypes.c_void_p())),
        "fmi2DeSerializeFMUstate")
    if ins:
        for bad in (float("nan"), float("inf"), -float("inf")):
            fresh()
            _expect_error(fmu, log, lambda: fmu.setReal([ins[0].valueReference], [bad]),
                          ins[0].name, "not a finite number")
    # and it still works after all that
    fresh()
    _run(fmu, ld, 0, 5)
    fmu.terminate()
    _expect_error(fmu, log, lambda: fmu.doStep(5 * H, H), "not allowed", "terminated")
    _free(fmu)


@pytest.mark.parametrize("name", WITH_OBSERVERS)
def test_wrong_guid_is_refused_with_a_message(name, load_fmu, log_recorder):
    from fmpy.fmi2 import FMU2Slave
    ld = load_fmu(name)
    log = log_recorder()
    fmu = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=str(ld.unzipdir),
                    modelIdentifier=name, instanceName="wrong")
    with pytest.raises(Exception):
        fmu.instantiate(callbacks=log.callbacks)
    assert "does not match" in log.text()


def test_three_instances_are_independent(load_fmu):
    ld = load_fmu("FaultInjector")
    vr = ld.vr
    fmus = []
    for k, offset in enumerate((1.0, -2.0, 5.0)):
        f, _ = ld.slave(f"fi{k}")
        f.setInteger([vr["fault_type"]], [3])
        f.setReal([vr["magnitude"]], [offset])
        _start(f)
        fmus.append(f)
    for step in range(20):
        for k, f in enumerate(fmus):
            f.setReal([vr["signal_in"]], [float(step * (k + 1))])
            f.doStep(step * H, H)
    outs = [f.getReal([vr["signal_out"]])[0] for f in fmus]
    assert outs == [19.0 + 1.0, 38.0 - 2.0, 57.0 + 5.0]
    for f in fmus:
        f.freeInstance()


def test_guid_follows_interface_and_defaults(tmp_path):
    src = load_source("FaultInjector")
    guid, _ = render_model_description(src, ["a.c"])
    assert render_model_description(load_source("FaultInjector"), ["a.c"])[0] == guid  # deterministic
    text = src.path.read_text()
    changed_default = text.replace('<Real start="0"/></ScalarVariable>\n    <ScalarVariable name="seed"',
                                   '<Real start="0.5"/></ScalarVariable>\n    <ScalarVariable name="seed"')
    assert changed_default != text
    renamed = text.replace('name="signal_out"', 'name="signal_out2"')
    guids = set()
    for k, variant in enumerate((changed_default, renamed)):
        d = tmp_path / str(k)
        d.mkdir()
        (d / "FaultInjector.xml").write_text(variant)
        guids.add(render_model_description(load_source("FaultInjector", d), ["a.c"])[0])
    assert guid not in guids and len(guids) == 2


def test_generated_header_matches_model_description(tmp_path):
    """The C value references and the XML come from one source."""
    from fmpy import read_model_description
    for name in MODELS:
        guid, xml = stage_sources(name, tmp_path / name)
        (tmp_path / name / "modelDescription.xml").write_text(xml)
        header = (tmp_path / name / "model_vars.h").read_text()
        assert f'#define MODEL_GUID "{guid}"' in header
        md = read_model_description(str(tmp_path / name / "modelDescription.xml"), validate=False)
        for v in md.modelVariables:
            assert f"#define VR_{v.name} {v.valueReference} " in header


@pytest.mark.parametrize("name", WITH_OBSERVERS)
def test_source_fmu_compiles_on_its_own(name, fmu_path, tmp_path):
    """sources/ is a complete source FMU: fmpy's CMake build makes a working binary."""
    if not shutil.which("cmake"):
        pytest.skip("cmake is not installed")
    from fmpy.build import build_platform_binary
    d = tmp_path / "unzipped"
    with zipfile.ZipFile(fmu_path(name)) as zf:
        zf.extractall(d)
        assert not [n for n in zf.namelist() if n.startswith("sources/fmi2") and n.endswith(".h")], "FMI headers shipped"
    shutil.rmtree(d / "binaries")
    build_platform_binary(str(d.resolve()), all_warnings=True)
    res = simulate_fmu(str(d), stop_time=0.5, step_size=H, output_interval=H)
    ref = simulate_fmu(str(fmu_path(name)), stop_time=0.5, step_size=H, output_interval=H)
    for col in ref.dtype.names:
        np.testing.assert_allclose(res[col].astype(float), ref[col].astype(float), rtol=1e-9, atol=1e-12)


VALGRIND_DRIVER = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <stdarg.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...)
{ (void)e; (void)n; (void)s; (void)c; (void)m; }
#define LOAD(f) f##TYPE *f = (f##TYPE *)dlsym(h, #f); if (!f) { printf("missing %s", #f); return 2; }
int main(int argc, char **argv)
{
    void *h = dlopen(argv[1], RTLD_NOW);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c; fmi2FMUstate s = NULL, s2 = NULL; size_t n; fmi2Byte *buf; int k, r;
    double t = 0.0, h5 = 0.005; unsigned vr = 100000; double v;
    if (!h || argc < 4) return 3;
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2DoStep) LOAD(fmi2GetFMUstate) LOAD(fmi2SetFMUstate)
    LOAD(fmi2FreeFMUstate) LOAD(fmi2SerializedFMUstateSize) LOAD(fmi2SerializeFMUstate)
    LOAD(fmi2DeSerializeFMUstate) LOAD(fmi2Reset) LOAD(fmi2FreeInstance) LOAD(fmi2GetReal)
    LOAD(fmi2Terminate)
    c = fmi2Instantiate("vg", fmi2CoSimulation, argv[2], argv[3], &cb, fmi2False, fmi2True);
    if (!c) return 4;
    for (r = 0; r < 2; r++) {
        fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        fmi2EnterInitializationMode(c);
        if (fmi2ExitInitializationMode(c) != fmi2OK) return 5;
        for (k = 0, t = 0.0; k < 1000; k++, t += h5) {
            if (fmi2DoStep(c, t, h5, fmi2True) != fmi2OK) return 6;
            if (k == 500) fmi2GetFMUstate(c, &s);
        }
        fmi2SetFMUstate(c, s);
        fmi2SerializedFMUstateSize(c, s, &n);
        buf = (fmi2Byte *)malloc(n);
        fmi2SerializeFMUstate(c, s, buf, n);
        fmi2DeSerializeFMUstate(c, buf, n, &s2);
        fmi2SetFMUstate(c, s2);
        free(buf);
        fmi2FreeFMUstate(c, &s);
        fmi2FreeFMUstate(c, &s2);
        fmi2GetReal(c, &vr, 1, &v);  /* an error on purpose */
        fmi2Reset(c);
    }
    fmi2FreeInstance(c);
    dlclose(h);
    return 0;
}
"""


@pytest.mark.parametrize("name", WITH_OBSERVERS)
def test_valgrind_memcheck_clean(name, load_fmu, tmp_path):
    if not shutil.which("valgrind"):
        pytest.skip("valgrind is not installed: memcheck not run")
    from vsensor.cosim.build import fmi_headers_dir
    ld = load_fmu(name)
    src = tmp_path / "driver.c"
    src.write_text(VALGRIND_DRIVER)
    exe = tmp_path / "driver"
    subprocess.run(["cc", "-std=c99", "-O0", "-g", f"-I{fmi_headers_dir()}", "-o", str(exe), str(src),
                    "-ldl"], check=True)
    unzipped = ld.unzipdir
    if name == "Driver":
        # exercise the CSV loader and the path code too: the Driver finds tables in its resources
        from vsensor.cosim.scenarios.manoeuvres import lane_change
        unzipped = Path(shutil.copytree(ld.unzipdir, tmp_path / "driver_fmu"))
        for p in lane_change().write_tables(unzipped / "resources").values():
            assert p.is_file()
    so = next((unzipped / "binaries").glob(f"*/{name}.so"))
    uri = (unzipped / "resources").resolve().as_uri()
    proc = subprocess.run(["valgrind", "--error-exitcode=99", "--leak-check=full",
                           "--errors-for-leak-kinds=definite,indirect,possible", str(exe), str(so),
                           ld.md.guid, uri], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr


def _plant_run(ld, fmu, h: float, stop: float, every: float) -> list[tuple[float, ...]]:
    """Truth outputs of the plant on a steering sine, sampled every `every` s."""
    names = ["vx", "vy", "yaw_rate", "roll_rate", "pitch_rate", "heave", "wheel_angular_velocity_rl"]
    vrs = [ld.vr[n] for n in names]
    steer = ld.vr["steering_wheel_angle"]
    _start(fmu)
    out, t, k = [], 0.0, 0
    ratio = round(every / h)
    while t < stop - 1e-12:
        fmu.setReal([steer], [0.5 * math.sin(2.0 * t)])
        fmu.doStep(t, h)
        k += 1
        t = k * h
        if k % ratio == 0:
            out.append(tuple(fmu.getReal(vrs)))
    return out


def test_plant_internal_step_does_not_depend_on_the_communication_step(load_fmu):
    """Communication steps of 10 ms and of 20 ms, steering held over 20 ms in
    both: the fixed internal step (1 ms) makes the trajectories the same."""
    ld = load_fmu("VehiclePlant")
    a, _ = ld.slave("a")
    b, _ = ld.slave("b")
    steer = ld.vr["steering_wheel_angle"]
    runs = []
    for fmu, h in ((a, 0.01), (b, 0.02)):
        _start(fmu)
        rows, t = [], 0.0
        per_hold = round(0.02 / h)          # communication steps per 20 ms hold
        for k in range(150):
            fmu.setReal([steer], [0.5 * math.sin(2.0 * 0.02 * (k // per_hold))])
            fmu.doStep(k * h, h)
            if round((k + 1) * h / 0.02, 9).is_integer():
                rows.append(tuple(fmu.getReal([ld.vr[n] for n in ("vx", "vy", "yaw_rate", "roll_rate")])))
        runs.append(rows)
        fmu.freeInstance()
    n = min(len(runs[0]), len(runs[1]))
    assert n >= 70
    np.testing.assert_allclose(np.array(runs[0][:n]), np.array(runs[1][:n]), rtol=1e-9, atol=1e-12)


def test_three_plants_with_different_parameters_are_independent(load_fmu):
    """Three instances stepped interleaved in one process give exactly what each gives alone."""
    ld = load_fmu("VehiclePlant")
    masses = (1200.0, 1350.0, 1600.0)

    def make(k: int, m: float):
        f, _ = ld.slave(f"plant{k}")
        f.setReal([ld.vr["mass"]], [m])
        return f

    alone = []
    for k, m in enumerate(masses):
        f = make(k, m)
        alone.append(_plant_run(ld, f, 0.005, 2.0, 0.1))
        f.freeInstance()
    fmus = [make(k, m) for k, m in enumerate(masses)]
    for f in fmus:
        _start(f)
    steer, names = ld.vr["steering_wheel_angle"], ["vx", "vy", "yaw_rate", "roll_rate", "pitch_rate", "heave",
                                                   "wheel_angular_velocity_rl"]
    together: list[list[tuple[float, ...]]] = [[], [], []]
    for k in range(400):
        t = k * 0.005
        for j, f in enumerate(fmus):
            f.setReal([steer], [0.5 * math.sin(2.0 * t)])
            f.doStep(t, 0.005)
            if (k + 1) % 20 == 0:
                together[j].append(tuple(f.getReal([ld.vr[n] for n in names])))
    assert together == alone
    assert alone[0] != alone[1] != alone[2]
    for f in fmus:
        f.freeInstance()


@pytest.mark.parametrize("name", WITH_OBSERVERS)
def test_corrupted_serialised_state_is_refused(name, load_fmu):
    """Flipping any byte of a serialised state (here: one in the header, one in the middle, the
    FMI state field near the end) is detected: fmi2Error with a message, never a crash."""
    ld = load_fmu(name)
    fmu, log = ld.slave()
    _start(fmu)
    _run(fmu, ld, 0, 10)
    state = fmu.getFMUstate()
    blob = bytearray(fmu.serializeFMUstate(state))
    for pos in (30, len(blob) // 2, len(blob) - 30):
        bad = bytearray(blob)
        bad[pos] ^= 0x5A
        _expect_error(fmu, log, lambda: fmu.deSerializeFMUstate(bytes(bad)), "fmi2DeSerializeFMUstate")
        fmu.reset()
        _start(fmu)
    good = fmu.deSerializeFMUstate(bytes(blob))      # the intact one still restores
    fmu.setFMUstate(good)
    assert _run(fmu, ld, 10, 12)
    fmu.freeInstance()


def test_a_state_of_another_fmu_is_refused(load_fmu):
    plant, esp = load_fmu("VehiclePlant"), load_fmu("EspController")
    a, _ = plant.slave("a")
    b, log = esp.slave("b")
    _start(a)
    _start(b)
    state = a.getFMUstate()
    _expect_error(b, log, lambda: b.setFMUstate(state), "not a state of this FMU")
    a.freeInstance()
    b.freeInstance()


def test_a_huge_communication_step_is_refused(load_fmu):
    ld = load_fmu("VehiclePlant")
    fmu, log = ld.slave()
    _start(fmu)
    _expect_error(fmu, log, lambda: fmu.doStep(0.0, 1e300), "internal steps")
    fmu.freeInstance()


@pytest.mark.parametrize("attrs,needle", [
    ('causality="parameter" variability="continuous"', "cannot have variability 'continuous'"),
    ('causality="input" variability="fixed"', "cannot have variability 'fixed'"),
    ('causality="local" variability="continuous"', "causality 'local' is not supported"),
    ('causality="parameter" variability="fixed" initial="calculated"', "initial='calculated' is derived"),
])
def test_source_descriptions_breaking_fmi_rules_are_refused(attrs, needle, tmp_path):
    from vsensor.cosim.model_description import ModelDescriptionError
    (tmp_path / "M.xml").write_text(
        '<fmiModelDescription fmiVersion="2.0" modelName="M"><ModelVariables>'
        f'<ScalarVariable name="v" {attrs} description="d"><Real start="1"/></ScalarVariable>'
        '</ModelVariables></fmiModelDescription>')
    with pytest.raises(ModelDescriptionError, match=needle):
        load_source("M", tmp_path)


@pytest.mark.parametrize("start", ["1_0", "99999999999", "1.5", "-2147483649"])
def test_integer_starts_must_fit_32_bits(start, tmp_path):
    from vsensor.cosim.model_description import ModelDescriptionError
    (tmp_path / "M.xml").write_text(
        '<fmiModelDescription fmiVersion="2.0" modelName="M"><ModelVariables>'
        f'<ScalarVariable name="n" causality="parameter" variability="fixed" description="d">'
        f'<Integer start="{start}"/></ScalarVariable></ModelVariables></fmiModelDescription>')
    with pytest.raises(ModelDescriptionError, match="32-bit"):
        load_source("M", tmp_path)


def test_comment_closers_in_descriptions_do_not_break_the_header(tmp_path):
    from vsensor.cosim.model_description import render_vars_header
    (tmp_path / "M.xml").write_text(
        '<fmiModelDescription fmiVersion="2.0" modelName="M"><ModelVariables>'
        '<ScalarVariable name="u" causality="input" description="a */ b"><Real start="0"/></ScalarVariable>'
        '</ModelVariables></fmiModelDescription>')
    header = render_vars_header(load_source("M", tmp_path), "{g}")
    assert "*/ b" not in header and "a * / b" in header


def test_plant_variable_communication_steps_follow_the_same_trajectory(load_fmu):
    """Steps of 1, 4, 13, 2 and 30 ms (multiples of the 1 ms internal step), with the steering
    held over each 50 ms, give the trajectory of uniform 1 ms steps at the common points."""
    ld = load_fmu("VehiclePlant")
    names = ["vx", "vy", "yaw_rate", "roll_rate", "pitch_rate", "heave"]
    steer = ld.vr["steering_wheel_angle"]
    pattern = (1, 4, 13, 2, 30)                       # ms, sums to 50 ms

    def run(steps_ms):
        fmu, _ = ld.slave()
        _start(fmu)
        t_ms, rows = 0, {}
        for h_ms in steps_ms:
            fmu.setReal([steer], [0.6 * math.sin(2.0 * (t_ms // 50) * 0.05)])
            fmu.doStep(t_ms / 1000.0, h_ms / 1000.0)
            t_ms += h_ms
            if t_ms % 50 == 0:
                rows[t_ms] = fmu.getReal([ld.vr[n] for n in names])
        fmu.freeInstance()
        return rows

    variable = run(list(pattern) * 40)
    uniform = run([1] * 2000)
    assert len(variable) == 40
    for t_ms, row in variable.items():
        np.testing.assert_allclose(row, uniform[t_ms], rtol=1e-9, atol=1e-12, err_msg=f"t = {t_ms} ms")


LOG_CATEGORIES = ("logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal",
                  "logStatusPending", "logAll")


@pytest.mark.parametrize("name", WITH_OBSERVERS)
def test_log_categories_filter_the_debug_messages(name, load_fmu):
    """The declared categories are the standard ones; fmi2SetDebugLogging with one category lets
    through the debug messages of that category only (logAll: every one; off: none), while an
    error is reported whatever the setting, under logStatusError."""
    ld = load_fmu(name)
    assert tuple(c.name for c in ld.md.logCategories) == LOG_CATEGORIES
    bad_vr = max(v.valueReference for v in ld.md.modelVariables) + 1000

    def session(setting) -> list[tuple[int, str, str]]:
        fmu, log = ld.slave(logging_on=False)
        if setting is not None:
            fmu.setDebugLogging(*setting)
        _start(fmu)
        state = fmu.getFMUstate()
        fmu.doStep(0.0, H)
        fmu.setFMUstate(state)
        fmu.freeFMUstate(state)
        fmu.terminate()
        fmu.reset()
        with pytest.raises(FMICallException):
            fmu.setReal([bad_vr], [0.0])
        _free(fmu)
        assert all(cat in LOG_CATEGORIES for _, cat, _ in log.messages), log.messages
        return log.messages

    events = ("initialized at t = 0", "state restored at t = 0", "terminated at t = 0",
              "reset to the start values")
    for setting in (None, (False, []), *((True, [c]) for c in LOG_CATEGORIES), (True, [])):
        messages = session(setting)
        debug = [m for status, cat, m in messages if status == 0]
        errors = [(cat, m) for status, cat, m in messages if status == 3]
        shown = setting is not None and setting[0] and (not setting[1] or setting[1][0] in ("logEvents", "logAll"))
        if shown:           # every event, in order, under logEvents, and nothing else
            assert [m.split(" (")[0] for m in debug] == list(events), (setting, debug)
            assert {cat for status, cat, _ in messages if status == 0} == {"logEvents"}
        else:
            assert debug == [], (setting, debug)
        assert len(errors) == 1 and errors[0][0] == "logStatusError" and str(bad_vr) in errors[0][1], \
            (setting, errors)


def test_a_plant_low_speed_damping_beyond_the_internal_steps_stability_is_refused(load_fmu):
    """VehiclePlant: the tyres' longitudinal low-speed damping adds a fast real eigenvalue at
    standstill; a damping time the RK4 internal step cannot integrate is refused at initialisation,
    naming the parameter and the largest usable value (the default is well inside)."""
    ld = load_fmu("VehiclePlant")
    fmu, log = ld.slave("damped")
    fmu.setReal([ld.vr["tyre_low_speed_damping_longitudinal"]], [0.1])
    fmu.setupExperiment(startTime=0.0)
    _expect_error(fmu, log, lambda: fmu.enterInitializationMode() or fmu.exitInitializationMode(),
                  "tyre_low_speed_damping_longitudinal", "internal_step")
    _free(fmu)
