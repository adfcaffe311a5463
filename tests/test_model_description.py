"""One source for each fact: enumerations, parameter ranges, the shared damper map and the
model description's metadata, checked on the built FMUs (loaded by fmpy) against the source
model descriptions, the generated C and the Python that reads them."""

from __future__ import annotations

import math
import zipfile
from importlib import metadata
from xml.etree import ElementTree as ET

import pytest
from fmpy import read_model_description, simulate_fmu

from vsensor.cosim import enums
from vsensor.cosim.build import available_models, stage_sources
from vsensor.cosim.model_description import (ModelDescriptionError, group_parameters, load_source,
                                             render_model_description)
from vsensor.cosim.units import DEG, KMH, RAD_TO_DEG, G

MODELS = available_models()
#: (model, parameter, Python enum) of every Enumeration parameter
ENUM_PARAMETERS = [("FaultInjector", "fault_type", enums.FaultType),
                   ("EspController", "yaw_rate_source", enums.YawRateSource),
                   ("EspController", "monitor_reference", enums.MonitorReference),
                   ("SkyhookController", "mode", enums.SkyhookMode),
                   ("Driver", "steering_mode", enums.SteeringMode),
                   ("Driver", "path_controller", enums.PathController)]


def _ranged(name: str) -> list:
    """The parameters of the built FMU with a declared min or max."""
    src = load_source(name)
    return [v for v in src.variables if v.minimum is not None or v.maximum is not None]


@pytest.mark.parametrize("model,param,enum", ENUM_PARAMETERS)
def test_enumerations_have_one_source(model, param, enum, fmu_path, tmp_path):
    md = read_model_description(str(fmu_path(model)))
    v = next(x for x in md.modelVariables if x.name == param)
    assert v.type == "Enumeration" and v.declaredType.name == enum.__name__
    items = [(i.name.upper(), int(i.value)) for i in v.declaredType.items]
    assert items == [(m.name, int(m)) for m in enum]
    stage_sources(model, tmp_path)
    header = (tmp_path / "model_vars.h").read_text()
    prefix = load_source(model).enumerations[enum.__name__].c_prefix
    for m in enum:
        assert f"    {prefix}_{m.name} = {int(m)}," in header


def test_existing_enum_names_and_cli_choices_are_kept():
    from vsensor.cli import FAULT_TYPES, SKYHOOK_MODES, YAW_SOURCES
    from vsensor.cosim.vehicle import FaultType, SkyhookMode, YawRateSource
    assert FaultType is enums.FaultType and FaultType.STUCK_VALUE == 1 and FaultType.NAN == 9
    assert list(FAULT_TYPES) == ["none", "stuck-value", "stuck-last", "offset", "drift", "gain", "noise",
                                 "dropout", "delay", "nan", "invalid"]
    assert YAW_SOURCES == {"sensor": YawRateSource.SENSOR, "virtual": YawRateSource.VIRTUAL,
                           "auto": YawRateSource.AUTO}
    assert list(SKYHOOK_MODES) == ["passive", "accelerometers", "external"] and SkyhookMode.EXTERNAL == 2


def test_enumeration_parameters_are_set_as_integers(fmu_path):
    """fmpy sets an Enumeration with an int; a value that is no item is refused by name."""
    fi = str(fmu_path("FaultInjector"))
    res = simulate_fmu(fi, stop_time=0.1, step_size=0.01,
                       start_values={"fault_type": int(enums.FaultType.STUCK_VALUE), "magnitude": 2.5})
    assert (res["signal_out"] == 2.5).all()
    messages: list[str] = []
    with pytest.raises(Exception):
        simulate_fmu(fi, stop_time=0.1, step_size=0.01, start_values={"fault_type": 11},
                     logger=lambda *a: messages.append(a[-1].decode()))
    assert any("fault_type = 11 is not one of 0 (none), 1 (stuck_value)" in m for m in messages), messages


def _init_messages(ld, name: str, value: float) -> tuple[bool, str]:
    """Set one parameter, leave initialisation mode; (accepted, what was logged)."""
    fmu, log = ld.slave()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    v = ld.var[name]
    if v.type == "Real":
        fmu.setReal([v.valueReference], [value])
    else:
        fmu.setInteger([v.valueReference], [int(value)])
    try:
        fmu.exitInitializationMode()
        ok = True
    except Exception:
        ok = False
    fmu.freeInstance()
    return ok, log.text()


@pytest.mark.parametrize("model", MODELS)
def test_declared_ranges_are_enforced_with_their_strictness(model, load_fmu):
    """Every min/max in the model description is what the FMU enforces: a value just outside
    (or at a strict bound) is refused naming the parameter; a value at an inclusive bound
    passes the range check (if anything else refuses it, the message is not about the range)."""
    ld = load_fmu(model)
    ranged = _ranged(model)
    if not ranged:
        pytest.skip(f"{model} declares no ranges")
    md_vars = ld.var
    for v in ranged:
        built = md_vars[v.name]
        assert (built.min, built.max) == (v.minimum, v.maximum), v.name   # FMI tools see them
        for bound, strict, sign in ((v.minimum, v.min_exclusive, -1), (v.maximum, v.max_exclusive, +1)):
            if bound is None:
                continue
            b = float(bound)
            step = 1 if v.type == "Integer" else 1e-9 * max(1.0, abs(b))
            outside = b if strict else b + sign * step
            ok, text = _init_messages(ld, v.name, outside)
            assert not ok and f"parameter {v.name} = " in text, (v.name, outside, text)
            if not strict:
                ok, text = _init_messages(ld, v.name, b)
                assert ok or f"parameter {v.name} = {b:g} must" not in text, (v.name, b, text)


def test_every_former_range_check_is_declared():
    """The checks the C code had before they moved to the model descriptions, with their
    strictness: POS (> 0), NONNEG (>= 0), FRACTION [0, 1), SHAPE (0, 2), BELOW1 (< 1)."""
    plant = {v.name: v for v in load_source("VehiclePlant").variables}
    assert (plant["mass"].minimum, plant["mass"].min_exclusive) == ("0", True)
    assert (plant["bump_stop_stiffness"].minimum, plant["bump_stop_stiffness"].min_exclusive) == ("0", False)
    f = plant["tyre_friction_load_sensitivity"]
    assert (f.minimum, f.maximum, f.min_exclusive, f.max_exclusive) == ("0", "1", False, True)
    s = plant["tyre_shape_lateral"]
    assert (s.minimum, s.maximum, s.min_exclusive, s.max_exclusive) == ("0", "2", True, True)
    c = plant["tyre_curvature_longitudinal"]
    assert (c.minimum, c.maximum, c.max_exclusive) == (None, "1", True)
    assert plant["wheel_speed_sensor_teeth"].minimum == "0"
    assert sum(1 for v in plant.values() if v.minimum or v.maximum) >= 80
    esp = {v.name: v for v in load_source("EspController").variables}
    assert (esp["brake_balance"].minimum, esp["brake_balance"].maximum) == ("0", "1")


def test_the_damper_map_is_one_group(fmu_path):
    names = group_parameters("damper_map")
    from vsensor.cosim.vehicle import DAMPER_MAP_PARAMETERS
    assert DAMPER_MAP_PARAMETERS == names and len(names) == 9
    plant, sky = (read_model_description(str(fmu_path(m))) for m in ("VehiclePlant", "SkyhookController"))
    for n in names:
        a = next(v for v in plant.modelVariables if v.name == n)
        b = next(v for v in sky.modelVariables if v.name == n)
        assert (a.start, a.min, a.max, a.unit, a.description) == (b.start, b.min, b.max, b.unit, b.description)


@pytest.mark.parametrize("model", ["VehiclePlant", "SkyhookController"])
@pytest.mark.parametrize("name,value", [("damper_current_max", 0.3), ("damper_force_hard_rebound", 900.0),
                                        ("damper_force_hard_compression", 400.0)])
def test_damper_map_relations_name_the_parameter(model, name, value, load_fmu):
    """vs_damper_load maps vs_damper_setup's complaint back to the group's variable."""
    ok, text = _init_messages(load_fmu(model), name, value)
    assert not ok and f"parameter {name} = {value:g} is invalid in the damper map" in text, text


def test_metadata_version_author_and_a_deterministic_time(monkeypatch):
    src = load_source("FaultInjector")
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    guid1, xml1 = render_model_description(src, ["a.c"])
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1800000000")
    guid2, xml2 = render_model_description(load_source("FaultInjector"), ["a.c"])
    assert guid1 == guid2 and xml1 != xml2      # the time is outside the guid's hash
    assert 'generationDateAndTime="2023-11-14T22:13:20Z"' in xml1
    assert f'version="{metadata.version("vsensor")}"' in xml1 and 'author="' in xml1
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "soon")
    with pytest.raises(ModelDescriptionError, match="SOURCE_DATE_EPOCH"):
        render_model_description(src, ["a.c"])


@pytest.mark.parametrize("model", MODELS)
def test_every_fmu_carries_its_metadata(model, fmu_path):
    md = read_model_description(str(fmu_path(model)))
    assert md.author and md.version == metadata.version("vsensor")
    assert md.generationTool == "vsensor build" and md.generationDateAndTime.endswith("Z")


def _source(tmp_path, body: str, types: str = "", root: str = "") -> None:
    (tmp_path / "M.xml").write_text(
        f'<fmiModelDescription fmiVersion="2.0" modelName="M"{root}>{types}<ModelVariables>{body}'
        '</ModelVariables></fmiModelDescription>')


TYPES = ('<TypeDefinitions><SimpleType name="Kind"><Enumeration>'
         '<Item name="a" value="0" description="A"/><Item name="b" value="2" description="B"/>'
         '</Enumeration></SimpleType></TypeDefinitions>')
PARAM = '<ScalarVariable name="p" causality="parameter" variability="fixed" description="d">{}</ScalarVariable>'
INPUT = '<ScalarVariable name="u" causality="input" description="d">{}</ScalarVariable>'


@pytest.mark.parametrize("body,types,root,needle", [
    (PARAM.format('<Real start="-1" min="0"/>'), "", "", "start=-1 must be >= 0"),
    (PARAM.format('<Real start="0" min="0" minExclusive="true"/>'), "", "", "start=0 must be > 0"),
    (PARAM.format('<Real start="1" maxExclusive="true"/>'), "", "", "maxExclusive without max"),
    (PARAM.format('<Real start="1" min="2" max="1"/>'), "", "", "exceeds max"),
    (INPUT.format('<Real start="1" min="0"/>'), "", "", "Real and Integer parameters only"),
    (PARAM.format('<Enumeration declaredType="Kind" start="1"/>'), TYPES, "", r"not an item of Kind \(\[0, 2\]\)"),
    (PARAM.format('<Enumeration declaredType="Other" start="0"/>'), TYPES, "", "not a SimpleType"),
    (PARAM.format('<Real start="1"/>'), TYPES, "", r"declared but no variable uses them"),
    (PARAM.format('<Real start="1"/>'), "", ' version="9"', "'version' is derived by the build"),
    ('<ParameterGroup ref="nowhere"/>', "", "", "no nowhere.xml"),
])
def test_source_rules_for_enumerations_ranges_groups(body, types, root, needle, tmp_path):
    _source(tmp_path, body, types, root)
    with pytest.raises(ModelDescriptionError, match=needle):
        load_source("M", tmp_path)


def test_a_group_is_expanded_in_place(tmp_path):
    (tmp_path / "g.xml").write_text('<ParameterGroup name="g">' + PARAM.format('<Real start="1"/>') + "</ParameterGroup>")
    _source(tmp_path, INPUT.format('<Real start="0"/>') + '<ParameterGroup ref="g"/>'
            + PARAM.format('<Integer start="1"/>').replace('name="p"', 'name="q"'))
    src = load_source("M", tmp_path)
    assert [v.name for v in src.variables] == ["u", "p", "q"] and src.groups == {"g": ("p",)}


def test_unit_constants():
    assert DEG * RAD_TO_DEG == pytest.approx(1.0) and DEG == math.pi / 180.0
    assert 100 * KMH == pytest.approx(27.7778, rel=1e-5) and G == 9.80665


@pytest.mark.parametrize("model", MODELS)
def test_fmu_state_code_is_its_own_source_file(model, fmu_path):
    """fmi2_state.c (FMU state snapshots and serialisation) is compiled beside the API layer."""
    with zipfile.ZipFile(fmu_path(model)) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
        shipped = set(zf.namelist())
    listed = {f.get("name") for f in root.iter("File")}
    assert {"fmi2_layer.c", "fmi2_state.c", "model_vars.c", "model.c"} <= listed
    assert {f"sources/{n}" for n in listed | {"vs_layer.h"}} <= shipped
