"""The co-simulation master on chains and loops of real FaultInjector FMUs
(built with build_fmu, run through fmpy), checked against analytic values.

FaultInjector semantics used here (fault active from t = 0 for ever):
fault_type 3 adds ``magnitude``, 4 adds ``magnitude * t``, 5 multiplies by
``magnitude``, 9 with substitute 2 outputs NaN from ``start_time``; the output at a
communication point is computed from the input held over the step just taken.
"""

from __future__ import annotations

import stat
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from vsensor.cosim.build import build_fmu
from vsensor.cosim.fmu_check import UntrustedInputError, check_fmu, safe_extract
from vsensor.cosim import master
from vsensor.cosim.master import FMUError, simulate
from vsensor.cosim.plan import make_plan
from vsensor.cosim.schedule import plan, plan_system
from vsensor.cosim.system import Connection, System, SystemSpecError, resolve

OFFSET, DRIFT, GAIN, NAN = 3, 4, 5, 9
H = 0.01


@pytest.fixture(scope="module")
def fi(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_fmu("FaultInjector", tmp_path_factory.mktemp("fmu"))


def rewrite(src: Path, dst: Path, md: Callable[[str], str] | None = None,
            drop: str | None = None, extra: tuple[tuple[zipfile.ZipInfo, bytes], ...] = ()) -> Path:
    """Copy an FMU archive, editing its model description, dropping or adding members."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            if drop and info.filename.startswith(drop):
                continue
            data = zin.read(info)
            if md and info.filename == "modelDescription.xml":
                data = md(data.decode()).encode()
            zout.writestr(info, data)
        for info, data in extra:
            zout.writestr(info, data)
    return dst


def steps(df) -> np.ndarray:
    return np.rint((df["time"].to_numpy() - df["time"].iloc[0]) / H).astype(int)


# -- ordering --------------------------------------------------------------------------------

@pytest.mark.parametrize("take_threshold", [8, 0])
def test_chain_is_gauss_seidel_without_delay(fi: Path, take_threshold: int,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    """A -> B -> C declared backwards: stepped A, B, C; C sees A's output of the same instant.
    (take_threshold 0: inputs gathered by numpy.take, as for an instance with many inputs.)"""
    monkeypatch.setattr(master, "TAKE_THRESHOLD", take_threshold)
    s = System(step_size=H, stop_time=0.5)
    s.add("C", fi, fault_type=GAIN, magnitude=2.0)
    s.add("B", fi, fault_type=OFFSET, magnitude=3.0)
    s.add("A", fi, fault_type=DRIFT, magnitude=2.0, signal_in=1.0)
    s.connect("B.signal_out", "C.signal_in")
    s.connect("A.signal_out", "B.signal_in")
    df = simulate(s, progress=False)
    t = df["time"].to_numpy()
    assert df.attrs["order"] == ["A", "B", "C"]
    assert df.attrs["delayed"] == []
    a = 1.0 + 2.0 * t
    np.testing.assert_allclose(df["A.signal_out"], a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(df["B.signal_out"], a + 3.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(df["C.signal_out"], 2.0 * (a + 3.0), rtol=0, atol=1e-12)
    assert df["C.fault_active"].all()


def test_loop_cuts_one_connection_and_follows_the_recurrence(fi: Path) -> None:
    """A (gain 0.5) -> B (offset 1) -> A: the cut is B -> A (declaration order breaks the tie).

    Initialisation: A keeps its start input 4, so A = 2, B = 3.  Then
    B(t_k+1) = 0.5 B(t_k) + 1, i.e. B(t_k) = 2 + 0.5**k, A(t_k) = B(t_k) - 1.
    """
    s = System(step_size=H, stop_time=0.3)
    s.add("A", fi, fault_type=GAIN, magnitude=0.5, signal_in=4.0)
    s.add("B", fi, fault_type=OFFSET, magnitude=1.0)
    s.connect("A.signal_out", "B.signal_in")
    s.connect("B.signal_out", "A.signal_in")
    df = simulate(s, progress=False)
    assert df.attrs["delayed"] == ["B.signal_out -> A.signal_in"]
    assert df.attrs["order"] == ["A", "B"]
    k = steps(df)
    np.testing.assert_allclose(df["B.signal_out"], 2.0 + 0.5**k, rtol=0, atol=1e-12)
    np.testing.assert_allclose(df["A.signal_out"], 1.0 + 0.5**k, rtol=0, atol=1e-12)


def test_preferred_cut_is_the_delayed_connection(fi: Path) -> None:
    """The same loop cut at A -> B: stepped B, A; B keeps its start input 0 at initialisation,
    so B = 1, A = 0.5, then A(t_k+1) = 0.5 (A(t_k) + 1): A(t_k) = 1 - 0.5**(k+1)."""
    s = System(step_size=H, stop_time=0.3)
    s.add("A", fi, fault_type=GAIN, magnitude=0.5, signal_in=4.0)
    s.add("B", fi, fault_type=OFFSET, magnitude=1.0)
    s.connect("A.signal_out", "B.signal_in", cut=True)
    s.connect("B.signal_out", "A.signal_in")
    assert plan_system(s).delayed == (Connection.of("A.signal_out", "B.signal_in"),)
    df = simulate(s, progress=False)
    assert df.attrs["delayed"] == ["A.signal_out -> B.signal_in"]
    assert df.attrs["order"] == ["B", "A"]
    k = steps(df)
    np.testing.assert_allclose(df["A.signal_out"], 1.0 - 0.5 ** (k + 1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(df["B.signal_out"][1:], df["A.signal_out"][:-1].to_numpy() + 1.0,
                               rtol=0, atol=1e-12)


def test_three_loop_with_a_branch(fi: Path) -> None:
    """A -> B -> C -> A plus C -> D: one cut (C -> A); D sees C without delay.
    Offsets 1, 2, 3 and A's start input 0: C(t_k) = 6 (k + 1), D = C + 10."""
    s = System(step_size=H, stop_time=0.2)
    for name, m in (("A", 1.0), ("B", 2.0), ("C", 3.0), ("D", 10.0)):
        s.add(name, fi, fault_type=OFFSET, magnitude=m)
    for a, b in (("A", "B"), ("B", "C"), ("C", "A"), ("C", "D")):
        s.connect(f"{a}.signal_out", f"{b}.signal_in")
    df = simulate(s, progress=False)
    assert df.attrs["delayed"] == ["C.signal_out -> A.signal_in"]
    k = steps(df)
    np.testing.assert_allclose(df["C.signal_out"], 6.0 * (k + 1), rtol=0, atol=1e-9)
    np.testing.assert_allclose(df["D.signal_out"], 6.0 * (k + 1) + 10.0, rtol=0, atol=1e-9)


def test_jacobi_delays_every_connection_and_starts_connected_inputs_at_zero(fi: Path) -> None:
    """A (gain 0.5) <-> B (offset 1) with Jacobi coupling: both connections delayed, stepped
    in declaration order.  A's start input 4 lasts through initialisation only (A = 2, B = 1
    at t_0); the first step gives both inputs 0 (A = 0, B = 1 at t_1); then
    A(t_k+1) = 0.5 B(t_k) and B(t_k+1) = A(t_k) + 1, so A(t_k+2) = 0.5 A(t_k) + 0.5."""
    s = System(step_size=H, stop_time=0.3)
    s.add("B", fi, fault_type=OFFSET, magnitude=1.0)
    s.add("A", fi, fault_type=GAIN, magnitude=0.5, signal_in=4.0)
    s.connect("A.signal_out", "B.signal_in")
    s.connect("B.signal_out", "A.signal_in")
    sched = plan_system(s, "jacobi")
    assert sched.order == ("B", "A") and sched.gauss_seidel == ()
    assert sched.delayed == tuple(s.connections)
    df = simulate(s, progress=False, coupling="jacobi")
    assert df.attrs["coupling"] == "jacobi" and df.attrs["order"] == ["B", "A"]
    assert df.attrs["delayed"] == ["A.signal_out -> B.signal_in", "B.signal_out -> A.signal_in"]
    a, b = df["A.signal_out"].to_numpy(), df["B.signal_out"].to_numpy()
    assert (a[0], b[0]) == (2.0, 1.0)  # initialisation: start values, no input set
    assert (a[1], b[1]) == (0.0, 1.0)  # the first step: connected inputs 0
    np.testing.assert_allclose(a[2:], 0.5 * b[1:-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(b[2:], a[1:-1] + 1.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(a[3:], 0.5 * a[1:-2] + 0.5, rtol=0, atol=1e-15)
    # the default is unchanged: Gauss-Seidel, one cut (declaration order: B first)
    gs = simulate(s, progress=False)
    assert gs.attrs["coupling"] == "gauss-seidel"
    assert gs.attrs["delayed"] == ["A.signal_out -> B.signal_in"]
    with pytest.raises(ValueError, match="coupling 'seidel' is not one of gauss-seidel, jacobi"):
        simulate(s, progress=False, coupling="seidel")  # type: ignore[arg-type]


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_the_run_follows_its_plan(fi: Path, coupling: str) -> None:
    """The plan made from the resolved System (no FMU loaded) is what the run reports:
    the step order, the delayed connections, the calls per step and the columns."""
    s = System(step_size=H, stop_time=0.1)
    for name in "CAB":
        s.add(name, fi, fault_type=OFFSET, magnitude=1.0)
    for a, b in (("A", "B"), ("B", "C"), ("C", "A")):
        s.connect(f"{a}.signal_out", f"{b}.signal_in")
    p = make_plan(resolve(s), coupling)  # type: ignore[arg-type]
    df = simulate(s, progress=False, coupling=coupling)  # type: ignore[arg-type]
    assert df.attrs["order"] == list(p.order)
    assert df.attrs["delayed"] == [str(x) for x in p.delayed]
    assert df.attrs["timing"]["calls_per_step"] == p.calls_per_step == 3 * (1 + 1 + 2)
    assert list(df.columns) == ["time", *(col.name for col in p.layout.columns)]
    assert df.attrs["units"] == {"time": "s", **{col.name: col.unit for col in p.layout.columns}}


def c(text: str) -> Connection:
    a, b = text.split("->")
    return Connection.of(a.strip(), b.strip())


def test_plan_cuts_the_fewest_connections() -> None:
    # Two loops sharing B -> C: one cut there beats cutting C -> A and C -> B.
    edges = [c("A.y -> B.u"), c("B.y -> C.u"), c("C.y -> A.u"), c("C.z -> B.v")]
    sched = plan(["A", "B", "C"], edges)
    assert sched.delayed == (c("B.y -> C.u"),)
    assert sched.order == ("C", "A", "B")
    # Three parallel connections one way, one back: the single one is cut whatever the order.
    edges = [c("P.a -> Q.a"), c("P.b -> Q.b"), c("P.c -> Q.c"), c("Q.y -> P.u")]
    assert plan(["Q", "P"], edges).delayed == (c("Q.y -> P.u"),)


def test_plan_preferred_cuts_self_loops_and_acyclic_preferences() -> None:
    brakes = [c(f"esp.b{i} -> car.b{i}") for i in range(4)]
    edges = [c("car.r -> esp.r"), *brakes, c("car.x -> car.x_in"), c("drv.s -> car.s")]
    sched = plan(["drv", "car", "esp"], edges, preferred_cuts=[*brakes, c("drv.s -> car.s")])
    assert set(sched.delayed) == {*brakes, c("car.x -> car.x_in")}
    assert sched.order == ("drv", "car", "esp")
    assert "car.x -> car.x_in" in sched.describe()


# -- results ---------------------------------------------------------------------------------

def test_results_columns_dtypes_and_units(fi: Path, tmp_path: Path) -> None:
    """Every output of every instance at every point from t = start, with units."""
    with_unit = rewrite(fi, tmp_path / "Speed.fmu", md=lambda x: x.replace(
        "<Real />", '<Real unit="m/s" />', 1).replace(
        '<Unit name="s">', '<Unit name="m/s"><BaseUnit m="1" s="-1" /></Unit><Unit name="s">'))
    s = System(step_size=0.05, stop_time=1.0, start_time=0.5)
    s.add("v", with_unit, fault_type=OFFSET, magnitude=1.0)
    s.add("f", fi)
    s.connect("v.signal_out", "f.signal_in")
    df = simulate(s, progress=False)
    assert list(df.columns) == ["time", "v.signal_out", "v.fault_active", "v.signal_valid",
                                "f.signal_out", "f.fault_active", "f.signal_valid"]
    assert len(df) == 11
    np.testing.assert_allclose(df["time"], 0.5 + 0.05 * np.arange(11), rtol=0, atol=1e-12)
    assert df.attrs["units"] == {"time": "s", "v.signal_out": "m/s", "v.fault_active": "",
                                 "v.signal_valid": "", "f.signal_out": "", "f.fault_active": "",
                                 "f.signal_valid": ""}
    assert df["v.signal_out"].dtype == np.float64 and df["v.fault_active"].dtype == bool
    assert df["v.fault_active"].all() and not df["f.fault_active"].any()
    assert (df["f.signal_out"] == 1.0).all()
    assert df.attrs["timing"]["calls_per_step"] == 2 * 3 + 1


def test_progress_bar_runs(fi: Path) -> None:
    s = System(step_size=H, stop_time=0.1)
    s.add("A", fi)
    assert len(simulate(s, progress=True)) == 11


# -- errors from the FMUs --------------------------------------------------------------------

def test_fmu_error_mid_run_names_instance_time_call_and_keeps_rows(fi: Path) -> None:
    """A outputs NaN from t = 0.5; B refuses it in fmi2SetReal during the step from 0.49."""
    s = System(step_size=H, stop_time=1.0)
    s.add("A", fi, fault_type=NAN, substitute=2, start_time=0.5, signal_in=1.0)   # the raw NaN
    s.add("B", fi, fault_type=OFFSET, magnitude=2.0)
    s.connect("A.signal_out", "B.signal_in")
    with pytest.raises(FMUError) as info:
        simulate(s, progress=False)
    e = info.value
    assert (e.instance, e.call, e.status) == ("B", "fmi2SetReal", 3)
    assert e.time == pytest.approx(0.49)
    assert "B: fmi2SetReal returned fmi2Error at t = 0.49 s" in str(e)
    assert "not a finite number" in str(e)
    assert len(e.results) == 50 and e.results["time"].iloc[-1] == pytest.approx(0.49)
    assert (e.results["B.signal_out"] == 3.0).all()


def test_fmu_error_in_initialisation(fi: Path) -> None:
    s = System(step_size=H, stop_time=1.0)
    s.add("ok", fi)
    s.add("bad", fi, fault_type=99)
    with pytest.raises(FMUError) as info:
        simulate(s, progress=False)
    e = info.value
    assert (e.instance, e.call) == ("bad", "fmi2ExitInitializationMode")
    assert "fault_type = 99" in str(e) and str(e).startswith("bad: ")
    assert len(e.results) == 0 and "bad.signal_out" in e.results.columns


# -- the specification -----------------------------------------------------------------------

@pytest.mark.parametrize("source, target, message", [
    ("X.signal_out", "B.signal_in", 'no component "X" for the source'),
    ("A.signal_ot", "B.signal_in", "has no variable \"signal_ot\" (did you mean 'signal_out'"),
    ("A.signal_in", "B.signal_in", "the source A.signal_in is an input, not an output"),
    ("A.signal_out", "B.signal_out", "the target B.signal_out is an output, not an input"),
    ("A.fault_active", "B.signal_in", "type mismatch, A.fault_active is Boolean"),
    ("B.signal_out", "C.signal_in", "already has a source"),
])
def test_bad_connections_are_named(fi: Path, source: str, target: str, message: str) -> None:
    s = System(step_size=H, stop_time=1.0)
    for name in "ABC":
        s.add(name, fi)
    s.connect("A.signal_out", "C.signal_in")
    s.connect(source, target)
    with pytest.raises(SystemSpecError) as info:
        resolve(s)
    assert f'connection "{source} -> {target}"' in str(info.value)
    assert message in str(info.value)


@pytest.mark.parametrize("values, message", [
    ({"magnitud": 1.0}, "no such variable (did you mean 'magnitude'"),
    ({"fault_type": 1.5}, "1.5 (float) is not an Integer value"),
    ({"signal_out": 1.0}, "only inputs and non-constant parameters take start values"),
])
def test_bad_start_values_are_named(fi: Path, values: dict, message: str) -> None:
    s = System(step_size=H, stop_time=1.0)
    s.add("A", fi, **values)
    with pytest.raises(SystemSpecError, match="component \"A\"") as info:
        resolve(s)
    assert message in str(info.value)


INT32 = "does not fit an FMI Integer (a 32-bit int, -2147483648 .. 2147483647)"


@pytest.mark.parametrize("value, message", [
    (2**32 + 7, f"4294967303 {INT32}"),
    (2**31, f"2147483648 {INT32}"),
    (-2**31 - 1, f"-2147483649 {INT32}"),
    (True, "True (bool) is not an Integer value"),
    (7.5, "7.5 (float) is not an Integer value"),
    (7.0, "7.0 (float) is not an Integer value"),
])
def test_integer_start_values_must_fit_an_fmi_integer(fi: Path, value: object,
                                                      message: str) -> None:
    """The master passes an Integer as a C int: 2**32 + 7 would arrive as 7, so it is refused,
    naming the component, the variable and the value; the int32 extremes run."""
    s = System(step_size=H, stop_time=0.1)
    s.add("noisy", fi, fault_type=6, magnitude=1.0, seed=value)
    with pytest.raises(SystemSpecError) as info:
        simulate(s, progress=False)
    assert str(info.value) == f'component "noisy" ({fi.name}), start value "seed": {message}'
    for ok in (2**31 - 1, -2**31):
        s.component("noisy").start_values["seed"] = ok
        assert len(simulate(s, progress=False)) == 11


def test_huge_int_for_a_real_is_not_finite(fi: Path) -> None:
    s = System(step_size=H, stop_time=0.1)
    s.add("A", fi, magnitude=10**400)
    with pytest.raises(SystemSpecError, match='start value "magnitude": start value 1000'):
        resolve(s)


def test_times_must_be_whole_steps(fi: Path) -> None:
    s = System(step_size=0.03, stop_time=1.0)
    s.add("A", fi)
    with pytest.raises(SystemSpecError, match="not a whole number of steps"):
        resolve(s)


# -- untrusted FMUs --------------------------------------------------------------------------

def _link(name: str) -> tuple[zipfile.ZipInfo, bytes]:
    info = zipfile.ZipInfo(name)
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    return info, b"/etc/passwd"


@pytest.mark.parametrize("kind, message", [
    ("dotdot", 'climbs out of the archive with ".."'),
    ("absolute", "is an absolute path"),
    ("symlink", "is a symbolic link"),
    ("no-binary", "no binary for this platform"),
    ("invalid-md", 'Variable "signal_in"'),
])
def test_untrusted_fmus_are_refused_before_running(fi: Path, tmp_path: Path, kind: str,
                                                   message: str) -> None:
    bad = tmp_path / f"{kind}.fmu"
    if kind == "dotdot":
        rewrite(fi, bad, extra=((zipfile.ZipInfo("resources/../../evil.txt"), b"x"),))
    elif kind == "absolute":
        rewrite(fi, bad, extra=((zipfile.ZipInfo(str(tmp_path / "evil.txt")), b"x"),))
    elif kind == "symlink":
        rewrite(fi, bad, extra=(_link("resources/passwd"),))
    elif kind == "no-binary":
        rewrite(fi, bad, drop="binaries/")
    else:
        rewrite(fi, bad, md=lambda x: x.replace('<Real start="0" />', "<Real />", 1))
    s = System(step_size=H, stop_time=0.1)
    s.add("A", bad)
    with pytest.raises(UntrustedInputError) as info:
        simulate(s, progress=False)
    assert str(bad) in str(info.value) and message in str(info.value)
    with pytest.raises(UntrustedInputError):
        safe_extract(bad, tmp_path / "out") if kind in ("dotdot", "absolute", "symlink") \
            else check_fmu(bad)
    assert not (tmp_path / "evil.txt").exists() and not (tmp_path / "out").exists()
