"""SSP 1.0 save/load of a System, checked by running it (real FaultInjector FMUs)
in the harness and in fmpy.ssp.simulate_ssp."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd

from vsensor.cosim.build import build_fmu
from vsensor.cosim.fmu_check import UntrustedInputError
from vsensor.cosim.master import simulate
from vsensor.cosim.ssp import SspError, load_ssp, save_ssp, ssp_parameter_set
from vsensor.cosim.system import System

OFFSET, DRIFT, GAIN = 3, 4, 5
H = 0.01
SLOPE = 2.0


@pytest.fixture(scope="module")
def fi(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_fmu("FaultInjector", tmp_path_factory.mktemp("fmu"))


def chain(fi: Path, stop: float = 0.5) -> System:
    """A (1 + SLOPE t) -> B (+2) -> C (+4), and a loop D (x 0.5) <-> E (+1) cut at D -> E."""
    s = System(step_size=H, stop_time=stop, name="chain")
    s.add("A", fi, fault_type=DRIFT, magnitude=SLOPE, signal_in=1.0)
    s.add("B", fi, fault_type=OFFSET, magnitude=2.0)
    s.add("C", fi, fault_type=OFFSET, magnitude=4.0, seed=7)
    s.add("D", fi, fault_type=GAIN, magnitude=0.5, signal_in=4.0)
    s.add("E", fi, fault_type=OFFSET, magnitude=1.0)
    s.connect("A.signal_out", "B.signal_in")
    s.connect("B.signal_out", "C.signal_in")
    s.connect("D.signal_out", "E.signal_in", cut=True)
    s.connect("E.signal_out", "D.signal_in")
    return s


def test_round_trip_gives_the_same_system_and_results(fi: Path, tmp_path: Path) -> None:
    s = chain(fi)
    path = save_ssp(s, tmp_path / "chain.ssp")
    with zipfile.ZipFile(path) as zf:
        assert sorted(zf.namelist()) == ["SystemStructure.ssd", "resources/FaultInjector.fmu"]
    back = load_ssp(path, tmp_path / "unpacked")
    assert back.connections == s.connections and back.preferred_cuts == s.preferred_cuts
    assert [c.name for c in back.components] == [c.name for c in s.components]
    assert [c.start_values for c in back.components] == [c.start_values for c in s.components]
    assert (back.step_size, back.start_time, back.stop_time, back.name) == (H, 0.0, 0.5, "chain")
    assert all(c.fmu.parent == tmp_path / "unpacked" / "resources" for c in back.components)
    first, again = simulate(s, progress=False), simulate(back, progress=False)
    assert first.attrs["delayed"] == again.attrs["delayed"] == ["D.signal_out -> E.signal_in"]
    assert first.equals(again)


def test_fmpy_reads_the_ssd(fi: Path, tmp_path: Path) -> None:
    path = save_ssp(chain(fi), tmp_path / "chain.ssp")
    ssd = read_ssd(str(path))  # validates against the SSP 1.0 schema
    components = {e.name: e for e in ssd.system.elements}
    assert list(components) == ["A", "B", "C", "D", "E"]
    assert components["A"].source == "resources/FaultInjector.fmu"
    assert [(c.startElement, c.startConnector, c.endElement, c.endConnector)
            for c in ssd.system.connections][0] == ("A", "signal_out", "B", "signal_in")
    (binding,) = components["C"].parameterBindings
    values = {p.name: (p.type, p.value) for p in binding.parameterValues[0].parameters}
    assert values == {"fault_type": ("Integer", "3"), "magnitude": ("Real", "4.0"),
                      "seed": ("Integer", "7")}
    # only connected inputs are connectors (simulate_ssp would drive the others from 0)
    assert [c.name for c in components["A"].connectors] == ["signal_out", "fault_active", "signal_valid"]


def test_simulate_ssp_matches_within_the_jacobi_tolerance(fi: Path, tmp_path: Path) -> None:
    """simulate_ssp is Jacobi: every connection is delayed by one step and starts at 0, and
    its row labelled t_k holds the values after the step, at t_k+1.  The harness delays none
    of A -> B -> C, so a signal that crossed d connections lags by d steps in simulate_ssp:
    after the first d+1 points (the zero start), |harness - ssp| <= d h max|dA/dt|
    = d h SLOPE, i.e. 0.02 for B and 0.04 for C; A (d = 0) matches exactly.
    In the loop D <-> E the harness delays D -> E only; Jacobi also delays E -> D, so
    E(t_k+1) = 0.5 E(t_k-1) + 1 there: both tend to 2 (D to 1); after 30 steps the
    difference is below 2 * 0.5**14 (the slower decay, 0.5 per two steps, from a start
    at most 2 away), so the tolerance there is 1e-4."""
    s = chain(fi)
    harness = simulate(s, progress=False)
    path = save_ssp(s, tmp_path / "chain.ssp")
    n = round(s.stop_time / H)
    # stop half a step early: simulate_ssp loops `while time < stop_time`, adding h each time
    ssp = simulate_ssp(str(path), stop_time=s.stop_time - H / 2, step_size=H,
                       parameter_set=ssp_parameter_set(s))
    assert len(ssp) == n
    np.testing.assert_allclose(ssp["time"], H * np.arange(n), atol=1e-9)
    after = slice(1, None)  # harness rows 1..n are the times of ssp rows 0..n-1
    for name, d in (("A", 0), ("B", 1), ("C", 2)):
        ours = harness[f"{name}.signal_out"].to_numpy()[after]
        theirs = ssp[f"{name}.signal_out"]
        tol = d * H * SLOPE + 1e-9
        assert np.max(np.abs(ours - theirs)[d + 1:]) <= tol
        # and the lag is exactly d steps: not a loose fit
        np.testing.assert_allclose(theirs[d + 1:], ours[d + 1:] - d * H * SLOPE, atol=1e-9)
        assert ssp[f"{name}.fault_active"].all()
    for name in ("D", "E"):
        ours = harness[f"{name}.signal_out"].to_numpy()[after]
        assert np.max(np.abs(ours - ssp[f"{name}.signal_out"])[30:]) <= 1e-4


def test_jacobi_mode_reproduces_simulate_ssp(fi: Path, tmp_path: Path) -> None:
    """coupling="jacobi" is simulate_ssp's scheme: every connection delayed by one step, every
    connected input 0 over the first step (D's start input 4 is overridden, as in
    simulate_ssp).  Row labels: simulate_ssp's row k (labelled t_k) holds the values after the
    step from t_k, so it is the harness row k + 1 (t_k+1); the harness row 0 (t_0, after
    initialisation) has no counterpart.  Every output, chain and loop alike, matches to 1e-12."""
    path = save_ssp(chain(fi), tmp_path / "chain.ssp")
    s = load_ssp(path, tmp_path / "unpacked")
    harness = simulate(s, progress=False, coupling="jacobi")
    assert harness.attrs["coupling"] == "jacobi"
    assert harness.attrs["order"] == ["A", "B", "C", "D", "E"]
    assert harness.attrs["delayed"] == [str(c) for c in s.connections]
    n = round(s.stop_time / H)
    ssp = simulate_ssp(str(path), stop_time=s.stop_time - H / 2, step_size=H,
                       parameter_set=ssp_parameter_set(s))
    assert len(ssp) == n and len(harness) == n + 1
    np.testing.assert_allclose(harness["time"].to_numpy()[1:], ssp["time"] + H, atol=1e-9)
    outputs = [c for c in harness.columns if c != "time"]
    assert len(outputs) == 15 and all(c in ssp.dtype.names for c in outputs)   # 5 x 3 outputs
    worst = max(float(np.max(np.abs(harness[c].to_numpy(dtype=float)[1:]
                                    - ssp[c].astype(float)))) for c in outputs)
    print(f"\njacobi harness vs simulate_ssp: max |difference| over {len(outputs)} outputs "
          f"x {n} rows = {worst:.3g}")
    assert worst <= 1e-12
    # not trivially equal: the delays show (B lags A by one step, C by two; the first step
    # gives B and C the input 0, so B(t_1) = 2 and C(t_1) = C(t_2) - ... = 4)
    a, b, c = (harness[f"{x}.signal_out"].to_numpy() for x in "ABC")
    assert b[1] == 2.0 and c[1] == 4.0 and c[2] == 6.0
    np.testing.assert_allclose(b[2:], a[1:-1] + 2.0, atol=1e-12)
    np.testing.assert_allclose(c[3:], a[1:-2] + 6.0, atol=1e-12)
    # the loop: D and E both start from 0 inputs, then each sees the other one step late
    d, e = (harness[f"{x}.signal_out"].to_numpy() for x in "DE")
    assert (d[1], e[1]) == (0.0, 1.0)
    np.testing.assert_allclose(d[2:], 0.5 * e[1:-1], atol=1e-12)
    np.testing.assert_allclose(e[2:], d[1:-1] + 1.0, atol=1e-12)


def test_parameter_set_refuses_instance_names_that_prefix_others(fi: Path) -> None:
    s = System(step_size=H, stop_time=0.1)
    s.add("A", fi, magnitude=1.0)
    s.add("AB", fi, magnitude=2.0)
    with pytest.raises(SspError, match='instance "A" would also take the parameters of "AB"'):
        ssp_parameter_set(s)


def test_hand_written_ssd_with_ssv_file_and_reversed_connection_loads(fi: Path,
                                                                      tmp_path: Path) -> None:
    ssd = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="hand"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">
  <ssd:System name="hand">
    <ssd:Elements>
      <ssd:Component name="A" source="resources/FI.fmu">
        <ssd:Connectors><ssd:Connector name="signal_out" kind="output"/></ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/A.ssv" prefix="A."/>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="B" source="resources/FI.fmu">
        <ssd:Connectors><ssd:Connector name="signal_in" kind="input"/></ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="B" startConnector="signal_in"
                      endElement="A" endConnector="signal_out"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.1"/>
</ssd:SystemStructureDescription>"""
    ssv = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="A"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>
    <ssv:Parameter name="A.fault_type"><ssv:Integer value="3"/></ssv:Parameter>
    <ssv:Parameter name="A.magnitude"><ssv:Real value="2.5"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>"""
    path = tmp_path / "hand.ssp"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        zf.writestr("resources/A.ssv", ssv)
        zf.write(fi, "resources/FI.fmu")
    with pytest.raises(SspError, match="no communication step"):
        load_ssp(path, tmp_path / "x")
    s = load_ssp(path, tmp_path / "y", step_size=0.05)
    assert s.component("A").start_values == {"fault_type": 3, "magnitude": 2.5}
    assert [str(c) for c in s.connections] == ["A.signal_out -> B.signal_in"]
    df = simulate(s, progress=False)
    assert (df["B.signal_out"] == 2.5).all()


def _ssp_with(tmp_path: Path, fi: Path, name: str, source: str = "resources/FI.fmu",
              extra: tuple[str, bytes] | None = None, fmu: bytes | None = None) -> Path:
    """A saved one-component package, edited: FMU renamed FI.fmu (or replaced), source
    attribute changed, a member added."""
    good = save_ssp(_one(fi), tmp_path / "good.ssp")
    out = tmp_path / name
    with zipfile.ZipFile(good) as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "SystemStructure.ssd":
                zout.writestr(info.filename,
                              data.replace(b"resources/FaultInjector.fmu", source.encode()))
            else:
                zout.writestr("resources/FI.fmu", fmu if fmu is not None else data)
        if extra:
            zout.writestr(*extra)
    return out


def _one(fi: Path) -> System:
    s = System(step_size=H, stop_time=0.1)
    s.add("A", fi)
    return s


@pytest.mark.parametrize("case, message", [
    ("dotdot-member", 'climbs out of the archive with ".."'),
    ("source-outside", "must be a relative path inside the package"),
    ("source-absolute", "must be a relative path inside the package"),
    ("bad-fmu", "no binary for this platform"),
])
def test_untrusted_ssp_is_refused(fi: Path, tmp_path: Path, case: str, message: str) -> None:
    if case == "dotdot-member":
        path = _ssp_with(tmp_path, fi, "a.ssp", extra=("resources/../../evil.txt", b"x"))
    elif case == "source-outside":
        path = _ssp_with(tmp_path, fi, "b.ssp", source="../FI.fmu")
    elif case == "source-absolute":
        path = _ssp_with(tmp_path, fi, "c.ssp", source=str(fi))
    else:
        nobin = tmp_path / "nobin.fmu"
        with zipfile.ZipFile(fi) as zin, zipfile.ZipFile(nobin, "w") as zout:
            for info in zin.infolist():
                if not info.filename.startswith("binaries/"):
                    zout.writestr(info, zin.read(info))
        path = _ssp_with(tmp_path, fi, "d.ssp", fmu=nobin.read_bytes())
    with pytest.raises((SspError, UntrustedInputError)) as info:
        load_ssp(path, tmp_path / "out")
    assert message in str(info.value)
    assert not (tmp_path / "evil.txt").exists()
