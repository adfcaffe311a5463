"""The master's plan, made from Systems whose model descriptions are parsed from XML written
here: no FMU exists, none is loaded.  The model "Mix" has inputs and outputs of every type
the master exchanges (an Enumeration travels as an Integer) and a String output, which is
not recorded."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from fmpy import read_model_description

from vsensor.cosim.plan import Input, Plan, SetCall, StartValues, make_plan
from vsensor.cosim.results import Block
from vsensor.cosim.system import Connection, System, SystemSpecError, resolve

MIX = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Mix" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}">
  <CoSimulation modelIdentifier="MixId"/>
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/></Unit></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration>
      <Item name="off" value="0"/><Item name="on" value="1"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="n_in" valueReference="0" causality="input" variability="discrete">
      <Integer start="0"/></ScalarVariable>
    <ScalarVariable name="n_out" valueReference="1" causality="output" variability="discrete">
      <Integer/></ScalarVariable>
    <ScalarVariable name="b_in" valueReference="0" causality="input" variability="discrete">
      <Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="b_out" valueReference="1" causality="output" variability="discrete">
      <Boolean/></ScalarVariable>
    <ScalarVariable name="mode_in" valueReference="2" causality="input" variability="discrete">
      <Enumeration declaredType="Mode" start="0"/></ScalarVariable>
    <ScalarVariable name="mode_out" valueReference="3" causality="output" variability="discrete">
      <Enumeration declaredType="Mode"/></ScalarVariable>
    <ScalarVariable name="z" valueReference="2" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="output" variability="discrete">
      <String/></ScalarVariable>
    <ScalarVariable name="gain" valueReference="3" causality="parameter" variability="fixed">
      <Real start="1"/></ScalarVariable>
    <ScalarVariable name="count" valueReference="4" causality="parameter" variability="fixed">
      <Integer start="0"/></ScalarVariable>
    <ScalarVariable name="flag" valueReference="2" causality="parameter" variability="fixed">
      <Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="name" valueReference="1" causality="parameter" variability="fixed">
      <String start=""/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/><Unknown index="4"/><Unknown index="6"/><Unknown index="8"/>
      <Unknown index="9"/><Unknown index="10"/></Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


@pytest.fixture(scope="module")
def mix(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201 (an fmpy ModelDescription)
    xml = tmp_path_factory.mktemp("md") / "Mix.xml"
    xml.write_text(MIX)
    return read_model_description(str(xml))


def system(tmp_path: Path, names: str = "ABC") -> System:
    s = System(step_size=0.1, stop_time=1.0, name="mix")
    for name in names:
        s.add(name, tmp_path / f"{name}.fmu")  # never created: planning opens no FMU
    return s


def planned(s: System, mix, coupling: str = "gauss-seidel") -> Plan:  # noqa: ANN001
    return make_plan(resolve(s, {c.name: mix for c in s.components}), coupling)  # type: ignore[arg-type]


def loop_with_a_branch(tmp_path: Path) -> System:
    """A <-> B over every type, B -> C; the Real loop is cut where the user asked (A -> B),
    the Integer and Boolean ones where the schedule decides."""
    s = system(tmp_path)
    s.connect("A.y", "B.u", cut=True)
    s.connect("B.y", "A.u")
    s.connect("A.n_out", "B.n_in")
    s.connect("B.b_out", "A.b_in")
    s.connect("B.mode_out", "C.mode_in")
    s.connect("B.z", "C.u")
    return s


def test_output_layout_and_get_calls(tmp_path: Path, mix) -> None:  # noqa: ANN001
    """One fmi2Get per instance and kind; an Enumeration is read as an Integer, a String
    output not at all; slots run on over the instances in declaration order."""
    p = planned(system(tmp_path, "AB"), mix)
    a, b = p.instances
    assert a.gets == (Block("Real", 0, (1, 2), ("y", "z")),
                      Block("Integer", 0, (1, 3), ("n_out", "mode_out")),
                      Block("Boolean", 2, (1,), ("b_out",)))
    assert [g.function for g in a.gets] == ["fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean"]
    assert [(g.kind, g.start) for g in b.gets] == [("Real", 2), ("Integer", 3), ("Boolean", 5)]
    assert (p.layout.n_real, p.layout.n_int) == (4, 6)
    assert [(c.name, c.kind, c.slot, c.unit) for c in p.layout.columns[:5]] == [
        ("A.y", "Real", 0, "m"), ("A.n_out", "Integer", 0, ""), ("A.b_out", "Boolean", 2, ""),
        ("A.mode_out", "Integer", 1, ""), ("A.z", "Real", 1, "")]
    assert "A.label" not in p.layout.slots()
    assert (a.guid, a.model_identifier, a.fmu) == (mix.guid, "MixId", tmp_path / "A.fmu")


def test_gauss_seidel_plan_names_every_call(tmp_path: Path, mix) -> None:  # noqa: ANN001
    p = planned(loop_with_a_branch(tmp_path), mix)
    assert p.coupling == "gauss-seidel" and p.order == ("B", "A", "C")
    assert [str(c) for c in p.delayed] == ["A.y -> B.u", "A.n_out -> B.n_in"]
    a, b, c = p.instances
    assert [i.name for i in p.stepped()] == ["B", "A", "C"]
    # B reads A one step back; A and C read B as it is after B's step
    assert b.sets == (SetCall("Real", (Input("u", 0, "A.y", 0, True),)),
                      SetCall("Integer", (Input("n_in", 0, "A.n_out", 0, True),)))
    assert a.sets == (SetCall("Real", (Input("u", 0, "B.y", 2, False),)),
                      SetCall("Boolean", (Input("b_in", 0, "B.b_out", 5, False),)))
    assert c.sets == (SetCall("Integer", (Input("mode_in", 2, "B.mode_out", 4, False),)),
                      SetCall("Real", (Input("u", 0, "B.z", 3, False),)))
    assert [s.function for s in c.sets] == ["fmi2SetInteger", "fmi2SetReal"]
    assert [s.buffer for s in c.sets] == ["int", "real"]
    # initialisation mode: the Gauss-Seidel inputs only, from the outputs of the feeding instances
    assert b.init_sets == () and a.init_sets == a.sets and c.init_sets == c.sets
    assert (a.gets_in_init, b.gets_in_init, c.gets_in_init) == (False, True, False)
    assert p.delayed_buffers() == {"real", "int"}
    assert p.delayed_start_from_outputs
    assert p.calls_per_step == (2 + 1 + 3) * 3
    assert (p.start_time, p.stop_time, p.step_size, p.n_steps) == (0.0, 1.0, 0.1, 10)
    assert p.describe().splitlines()[:2] == [
        "mix: gauss-seidel, 10 steps of 0.1 s",
        "B: fmi2SetReal(u <- A.y (t_k)); fmi2SetInteger(n_in <- A.n_out (t_k)); fmi2DoStep; "
        "fmi2GetReal(y, z); fmi2GetInteger(n_out, mode_out); fmi2GetBoolean(b_out)"]


def test_jacobi_plan_delays_everything_and_sets_nothing_in_initialisation(
        tmp_path: Path, mix) -> None:  # noqa: ANN001
    s = loop_with_a_branch(tmp_path)
    p = planned(s, mix, "jacobi")
    assert p.order == ("A", "B", "C") and p.delayed == tuple(s.connections)
    assert all(x.delayed for i in p.instances for call in i.sets for x in call.inputs)
    assert all(i.init_sets == () and not i.gets_in_init for i in p.instances)
    assert not p.delayed_start_from_outputs
    assert p.calls_per_step == planned(s, mix).calls_per_step


def test_only_real_loops_snapshot_only_the_real_buffer(tmp_path: Path, mix) -> None:  # noqa: ANN001
    s = system(tmp_path, "AB")
    s.connect("A.y", "B.u")
    s.connect("B.y", "A.u")
    s.connect("A.n_out", "B.n_in")
    assert planned(s, mix).delayed_buffers() == {"real"}
    chain = system(tmp_path, "AB")
    chain.connect("A.y", "B.u")
    assert planned(chain, mix).delayed_buffers() == frozenset()


def test_start_values_are_batched_by_type_and_converted(tmp_path: Path, mix) -> None:  # noqa: ANN001
    s = system(tmp_path, "A")
    s.component("A").start_values.update(gain=2, flag=True, count=-3, name="été", u=0.5,
                                          mode_in=1, b_in=False)
    (a,) = planned(s, mix).instances
    assert a.start_values == (
        StartValues("Real", ("gain", "u"), (3, 0), (2.0, 0.5)),
        StartValues("Boolean", ("flag", "b_in"), (2, 0), (1, 0)),
        StartValues("Integer", ("count", "mode_in"), (4, 2), (-3, 1)),
        StartValues("String", ("name",), (1,), ("été",)))
    assert type(a.start_values[0].values[0]) is float
    assert [b.function for b in a.start_values] == ["fmi2SetReal", "fmi2SetBoolean",
                                                    "fmi2SetInteger", "fmi2SetString"]


def test_the_plan_is_frozen_and_independent_of_later_changes(tmp_path: Path, mix) -> None:  # noqa: ANN001
    s = loop_with_a_branch(tmp_path)
    p = planned(s, mix)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.order = ("A",)  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.instances[0].sets[0].inputs[0].slot = 3  # type: ignore[misc]
    s.connect("C.y", "A.n_in")  # a type mismatch, but the plan is already made
    s.component("A").start_values["gain"] = 5.0
    assert p == planned(loop_with_a_branch(tmp_path), mix)


def test_resolving_without_fmus(tmp_path: Path, mix) -> None:  # noqa: ANN001
    """Given model descriptions the System is checked as usual, without opening a file."""
    s = loop_with_a_branch(tmp_path)
    with pytest.raises(SystemSpecError, match='component "A": FMU .* does not exist'):
        resolve(s)
    with pytest.raises(SystemSpecError, match='component "C": no model description given'):
        resolve(s, {"A": mix, "B": mix})
    s.connect("C.y", "A.n_in")
    with pytest.raises(SystemSpecError, match='"C.y -> A.n_in": type mismatch'):
        resolve(s, {c.name: mix for c in s.components})
    with pytest.raises(ValueError, match="coupling 'seidel' is not one of"):
        planned(loop_with_a_branch(tmp_path), mix, "seidel")
    assert Connection.of("A.y", "B.u") in planned(loop_with_a_branch(tmp_path), mix).delayed
