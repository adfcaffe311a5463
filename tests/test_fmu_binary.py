"""A damaged FMU binary is refused before it is loaded: from check_fmu, from
simulate() and from `vsensor run`, with a message naming the file, and the
process never dies inside the library load (each load runs in a child
process here, so a crash shows as a signal instead of taking pytest down)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest

from vsensor.cosim.elf_check import FMI2_CS_FUNCTIONS, check_shared_object, exported_functions
from vsensor.cosim.fmu_check import UntrustedInputError, check_fmu

SO = "binaries/linux64/{}.so"
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux") or os.uname().machine != "x86_64",
                                reason="the corrupt binaries are made from the x86-64 Linux build")


def rewrite_binary(src: Path, dst: Path, change: Callable[[bytes], bytes]) -> Path:
    """A copy of the FMU src at dst whose shared object is change(original)."""
    name = src.stem
    dst.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info)
            zout.writestr(info, change(data) if info.filename == SO.format(name) else data)
    return dst


def _set(data: bytes, offset: int, value: bytes) -> bytes:
    return data[:offset] + value + data[offset + len(value):]


def _hide(symbol: str) -> Callable[[bytes], bytes]:
    """Rename one exported function in the dynamic string table (as if it had not been compiled in)."""
    def change(data: bytes) -> bytes:
        at = data.index(symbol.encode() + b"\0")
        return _set(data, at + len(symbol) - 1, b"_")
    return change


CORRUPTIONS: dict[str, tuple[Callable[[bytes], bytes], str]] = {
    "truncated": (lambda d: d[: len(d) // 2], "past the end of the file"),
    "zero-length": (lambda d: b"", "the file is empty (0 bytes)"),
    "header-only": (lambda d: d[:40], "the ELF header is truncated (40 of 64 bytes)"),
    "foreign-machine": (lambda d: _set(d, 18, (183).to_bytes(2, "little")), "built for AArch64, this host is x86-64"),
    "32-bit": (lambda d: _set(d, 4, b"\x01"), "32-bit ELF file; this host loads 64-bit ELF"),
    "big-endian": (lambda d: _set(d, 5, b"\x02"), "byte order (big-endian)"),
    "not-elf": (lambda d: b"MZ" + d[2:], "no ELF magic number"),
    "executable": (lambda d: _set(d, 16, (2).to_bytes(2, "little")), "not a shared object"),
    "missing-fmi2DoStep": (_hide("fmi2DoStep"), "does not export fmi2DoStep"),
    "missing-fmi2GetFMUstate": (_hide("fmi2GetFMUstate"), "does not export fmi2GetFMUstate"),
}


@pytest.fixture(scope="module")
def injector(fmu_path) -> Path:
    return fmu_path("FaultInjector")


def _so(fmu: Path) -> bytes:
    with zipfile.ZipFile(fmu) as zf:
        return zf.read(SO.format(fmu.stem))


def test_every_built_binary_passes(fmu_dir, fmu_path, model_names):
    for name in model_names:
        assert check_shared_object(_so(fmu_path(name))) == [], name


def test_exported_functions_agree_with_nm(fmu_path, model_names, tmp_path):
    """The reader's dynamic symbol table against binutils' (an independent reader)."""
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) is not installed")
    for name in model_names:
        fmu = fmu_path(name)
        so = tmp_path / f"{name}.so"
        so.write_bytes(_so(fmu))
        out = subprocess.run([nm, "-D", "--defined-only", str(so)], capture_output=True, text=True,
                             check=True).stdout
        theirs = {line.split()[-1] for line in out.splitlines() if line.split()[1] in ("T", "W")}
        assert exported_functions(_so(fmu)) == theirs, name
        assert set(FMI2_CS_FUNCTIONS) <= theirs


@pytest.mark.parametrize("kind", CORRUPTIONS)
def test_a_damaged_binary_is_refused_naming_the_file(kind, injector, tmp_path):
    change, reason = CORRUPTIONS[kind]
    bad = rewrite_binary(injector, tmp_path / kind / "FaultInjector.fmu", change)
    with pytest.raises(UntrustedInputError) as err:
        check_fmu(bad)
    msg = str(err.value)
    assert str(bad) in msg and SO.format("FaultInjector") in msg and reason in msg, msg


# A child process: simulate() on each FMU given; prints one line per FMU, "refused" or "ran".
_SIMULATE = textwrap.dedent("""
    import sys
    from vsensor.cosim.fmu_check import UntrustedInputError
    from vsensor.cosim.master import simulate
    from vsensor.cosim.system import System
    for path in sys.argv[1:]:
        s = System(step_size=0.01, stop_time=0.1)
        s.add("fault", path)
        try:
            simulate(s, progress=None)
            print("ran", path)
        except UntrustedInputError as exc:
            assert path in str(exc), str(exc)
            print("refused", path)
""")


def _simulate_each(paths: list[Path], cwd: Path) -> list[str]:
    proc = subprocess.run([sys.executable, "-c", _SIMULATE, *map(str, paths)], capture_output=True,
                          text=True, cwd=cwd, timeout=300)
    assert proc.returncode == 0, f"the process died (return code {proc.returncode}):\n{proc.stderr[-3000:]}"
    return proc.stdout.split()[0::2]


def test_simulate_refuses_every_corruption_without_crashing(injector, tmp_path):
    bad = [rewrite_binary(injector, tmp_path / k / "FaultInjector.fmu", c) for k, (c, _) in CORRUPTIONS.items()]
    assert _simulate_each([injector, *bad], tmp_path) == ["ran"] + ["refused"] * len(bad)


def test_truncated_at_any_offset_is_refused_not_loaded(injector, tmp_path):
    """Fuzz-ish: the binary cut at offsets through the headers, every segment and the section table."""
    size = len(_so(injector))
    offsets = sorted({1, 4, 15, 16, 52, 63, 64, 120, 64 + 56 * 3, 1000, 4096, 4097, 8191,
                      *range(size // 16, size, size // 16), size - 64, size - 1})
    bad = [rewrite_binary(injector, tmp_path / str(n) / "FaultInjector.fmu", lambda d, n=n: d[:n])
           for n in offsets]
    assert _simulate_each(bad, tmp_path) == ["refused"] * len(bad)


@pytest.mark.parametrize("kind", ["truncated", "zero-length", "foreign-machine", "missing-fmi2DoStep"])
def test_vsensor_run_refuses_a_damaged_plant(kind, fmu_dir, fmu_path, tmp_path):
    fmu_path("VehiclePlant")
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    for f in fmu_dir.glob("*.fmu"):
        shutil.copy2(f, fmus / f.name)
    rewrite_binary(fmu_dir / "VehiclePlant.fmu", fmus / "VehiclePlant.fmu", CORRUPTIONS[kind][0])
    out = tmp_path / "run"
    exe = Path(sys.executable).parent / "vsensor"
    proc = subprocess.run([str(exe), "run", "straight", "--duration", "1", "--fmus", str(fmus), "--out", str(out)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode in (1, 2), f"return code {proc.returncode}:\n{proc.stderr[-3000:]}"
    assert "VehiclePlant.fmu" in proc.stderr and CORRUPTIONS[kind][1] in proc.stderr
    error = (out / "error.txt").read_text()
    assert "VehiclePlant.so" in error and CORRUPTIONS[kind][1] in error
    assert not (out / "results.parquet").exists() and not (out / "metrics.json").exists()


def test_a_damaged_archive_member_is_refused(injector, tmp_path):
    """A flipped byte inside a compressed member: the checksum check refuses the archive."""
    data = bytearray(injector.read_bytes())
    with zipfile.ZipFile(injector) as zf:
        info = zf.getinfo(SO.format("FaultInjector"))
    n, m = (int.from_bytes(data[info.header_offset + k:info.header_offset + k + 2], "little") for k in (26, 28))
    start = info.header_offset + 30 + n + m
    data[start + info.compress_size // 2] ^= 0xFF
    bad = tmp_path / "FaultInjector.fmu"
    bad.write_bytes(bytes(data))
    with pytest.raises(UntrustedInputError, match="damaged"):
        check_fmu(bad)


def test_the_binary_is_checked_again_when_it_is_loaded(injector, tmp_path):
    """The FMU replaced by a damaged one after its check, keeping size and time stamp (so the
    cached check still holds): the master checks the unpacked binary before loading it."""
    good = tmp_path / "FaultInjector.fmu"
    shutil.copy2(injector, good)
    bad = rewrite_binary(injector, tmp_path / "bad" / "FaultInjector.fmu", lambda d: d[: len(d) // 2])
    pad = good.stat().st_size - bad.stat().st_size
    assert 0 < pad < 65000
    with zipfile.ZipFile(bad, "a") as zf:
        zf.comment = b"x" * pad
    assert bad.stat().st_size == good.stat().st_size
    script = textwrap.dedent(f"""
        import os, shutil
        from vsensor.cosim.fmu_check import UntrustedInputError
        from vsensor.cosim.master import simulate
        from vsensor.cosim.system import System, resolve
        s = System(step_size=0.01, stop_time=0.1)
        s.add("fault", {str(good)!r})
        resolve(s)                                       # checked (and the check cached)
        stamp = os.stat({str(good)!r}).st_mtime_ns
        shutil.copyfile({str(bad)!r}, {str(good)!r})
        os.utime({str(good)!r}, ns=(stamp, stamp))
        try:
            simulate(s, progress=None)
        except UntrustedInputError as exc:
            assert "FaultInjector.so cannot be loaded" in str(exc), str(exc)
            print("refused")
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path,
                          timeout=300)
    assert proc.returncode == 0, f"return code {proc.returncode}:\n{proc.stderr[-3000:]}"
    assert proc.stdout.split() == ["refused"]
