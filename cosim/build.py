"""Build the vsensor FMUs: FMI 2.0 co-simulation archives with a Linux binary
compiled by the system C compiler (warnings are errors) and the sources that
let any other platform compile its own (a source FMU); and repackaging a built
FMU (:func:`packaged_driver`: the Driver with a scenario's tables inside)."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata, resources
from pathlib import Path
from typing import TYPE_CHECKING

import fmpy
from fmpy.validation import validate_fmu

from .model_description import (load_source, render_model_description, render_vars_header,
                                render_vars_source)

if TYPE_CHECKING:
    from .scenarios.spec import Scenario
    from .system import Value

#: Every FMU vsensor builds, in dependency-free order.
FMU_NAMES = ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector")
#: The observer FMUs `vsensor build` also makes, from the specs shipped in vsensor.identify.default_specs.
OBSERVER_NAMES = ("YawRateObserver", "ModalVelocityObserver")
BUILD_NAMES = FMU_NAMES + OBSERVER_NAMES

CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
          "-fvisibility=hidden")


class BuildError(RuntimeError):
    """An FMU could not be built; the message names the FMU and the step."""


@dataclass(frozen=True)
class BuildResult:
    name: str
    path: Path
    guid: str


def fmu_source_dir() -> Path:
    """fmu_src/ (installed as package data)."""
    return Path(str(resources.files("vsensor.fmu_src")))


def fmi_headers_dir() -> Path:
    """The FMI 2.0 headers shipped with fmpy (not copied into sources/)."""
    return Path(fmpy.__file__).parent / "c-code"


def available_models() -> list[str]:
    """The FMUs whose model code and source model description are present."""
    from .model_description import source_dir
    return [n for n in FMU_NAMES
            if (fmu_source_dir() / n / "model.c").is_file() and (source_dir() / f"{n}.xml").is_file()]


def buildable_models() -> list[str]:
    """What ``vsensor build`` makes by default: the available FMUs and each observer whose default
    spec ships with the package."""
    from vsensor.identify import default_specs
    return available_models() + [n for n in OBSERVER_NAMES if default_specs.path(default_specs.FMUS[n]).is_file()]


def _model_files(name: str) -> list[Path]:
    model_dir = fmu_source_dir() / name
    if not (model_dir / "model.c").is_file():
        raise BuildError(f"{name}: no model code in {model_dir} (model.c is missing)")
    common = sorted((fmu_source_dir() / "common").glob("*.[ch]"))
    own = sorted(model_dir.glob("*.[ch]"))
    names = [p.name for p in common + own]
    clash = {n for n in names if names.count(n) > 1}
    if clash:
        raise BuildError(f"{name}: source file names {sorted(clash)} appear in common/ and {name}/")
    return common + own


def stage_sources(name: str, sources_dir: Path) -> tuple[str, str]:
    """Write the FMU's sources/ folder; return (guid, modelDescription.xml)."""
    files = _model_files(name)
    sources_dir.mkdir(parents=True, exist_ok=True)
    for f in files:
        shutil.copy2(f, sources_dir / f.name)
    c_files = sorted([f.name for f in files if f.suffix == ".c"] + ["model_vars.c"])
    src = load_source(name)
    guid, xml = render_model_description(src, c_files)
    (sources_dir / "model_vars.h").write_text(render_vars_header(src, guid))
    (sources_dir / "model_vars.c").write_text(render_vars_source(src))
    return guid, xml


def compile_binary(name: str, sources_dir: Path, out_so: Path, cc: str | None = None) -> None:
    """Compile sources/*.c into the shared library out_so."""
    compiler = cc or os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not compiler:
        raise BuildError(f"{name}: no C compiler found (set CC or install gcc)")
    out_so.parent.mkdir(parents=True, exist_ok=True)
    cmd = [compiler, *CFLAGS, f"-I{sources_dir}", f"-I{fmi_headers_dir()}", "-o", str(out_so),
           *sorted(str(p) for p in sources_dir.glob("*.c")), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"{name}: compilation failed ({' '.join(cmd)}):\n{proc.stderr}")


def build_fmu(name: str, out_dir: str | os.PathLike[str], cc: str | None = None) -> Path:
    """Build <out_dir>/<name>.fmu and return its path (an observer from its shipped default spec)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if name in OBSERVER_NAMES:
        from vsensor.identify import default_specs
        from .observer_fmu import package
        return package(default_specs.for_fmu(name), out_dir / f"{name}.fmu", cc)
    with tempfile.TemporaryDirectory(prefix=f"vsensor-{name}-") as tmp:
        root = Path(tmp)
        guid, xml = stage_sources(name, root / "sources")
        (root / "modelDescription.xml").write_text(xml)
        compile_binary(name, root / "sources", root / "binaries" / fmpy.platform / f"{name}.so", cc)
        resources_dir = fmu_source_dir() / name / "resources"
        if resources_dir.is_dir():
            shutil.copytree(resources_dir, root / "resources")
        target = out_dir / f"{name}.fmu"
        write_archive(name, root, target)
    return target


def write_archive(name: str, root: Path, target: Path) -> None:
    """Zip the staged FMU folder ``root`` into ``target`` (written only when it validates)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.parent / f".{target.name}.part"
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
        for p in sorted(root.rglob("*")):
            if p.is_file():
                zf.write(p, p.relative_to(root).as_posix())
    problems = validate_fmu(str(partial))
    if problems:
        partial.unlink()
        raise BuildError(f"{name}: the built FMU does not validate: " + "; ".join(problems))
    partial.replace(target)


def build_all(out_dir: str | os.PathLike[str], names: list[str] | None = None,
              cc: str | None = None) -> list[BuildResult]:
    """Build every buildable FMU (or those named) into out_dir."""
    results = []
    for name in names or buildable_models():
        path = build_fmu(name, out_dir, cc)
        results.append(BuildResult(name, path, read_guid(path)))
    return results


def read_guid(fmu: Path) -> str:
    return fmpy.read_model_description(str(fmu)).guid



# -- reuse: an FMU is rebuilt only when what it is built from changed -----------------------------

def _compiler_identity(cc: str | None) -> str:
    compiler = cc or os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or ""
    try:
        version = subprocess.run([compiler, "--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        version = ""
    return f"{compiler}\n{version}"


def build_inputs_hash(name: str, cc: str | None = None) -> str:
    """SHA-256 of everything the FMU is built from: its model code, the common code, the source
    model descriptions (its own, shared parameter groups, units), the generator and build code, the FMI headers' fmpy and the compiler."""
    from . import model_description
    h = hashlib.sha256()
    code = "Observer" if name in OBSERVER_NAMES else name
    files = [p for d in (fmu_source_dir() / "common", fmu_source_dir() / code) for p in sorted(d.rglob("*"))
             if p.is_file() and "__pycache__" not in p.parts]
    if name in OBSERVER_NAMES:   # the spec and what turns it into the model description and the resource
        from vsensor.identify import default_specs, observer_resource
        from . import observer_fmu
        files += [default_specs.path(default_specs.FMUS[name]), Path(observer_fmu.__file__),
                  Path(observer_resource.__file__)]
    # every source description: the model's own, the parameter groups it includes, units.xml
    files += sorted(model_description.source_dir().glob("*.xml"))
    files += [Path(__file__), Path(model_description.__file__)]
    for p in files:
        h.update(f"{p.parent.name}/{p.name}\0".encode())
        h.update(p.read_bytes() if p.is_file() else b"<missing>")
    try:
        package = metadata.version("vsensor")
    except metadata.PackageNotFoundError:
        package = "unknown"
    h.update(f"vsensor {package}\0fmpy {fmpy.__version__}\0{_compiler_identity(cc)}".encode())
    return h.hexdigest()


def _file_hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def build_or_reuse(out_dir: str | os.PathLike[str], names: list[str] | None = None,
                   cc: str | None = None) -> list[tuple[BuildResult, bool]]:
    """Like build_all, but an FMU already in out_dir is reused (True beside it) when the hash of
    its inputs recorded in <name>.fmu.build.json matches and the FMU is the one recorded."""
    out_dir = Path(out_dir)
    done = []
    for name in names or buildable_models():
        target = out_dir / f"{name}.fmu"
        reuse = make_or_reuse(target, build_inputs_hash(name, cc), lambda: build_fmu(name, out_dir, cc))
        done.append((BuildResult(name, target, read_guid(target)), reuse))
    return done


def make_or_reuse(target: Path, inputs: str, make: Callable[[], object]) -> bool:
    """Keep ``target`` when ``<target>.build.json`` records ``inputs`` (the hash of what it is made
    from) and the file is the one recorded; else ``make()`` it and record both. True when reused."""
    record = target.with_name(target.name + ".build.json")
    try:
        if json.loads(record.read_text()) == {"inputs": inputs, "fmu": _file_hash(target)}:
            return True
    except (OSError, ValueError):
        pass
    record.unlink(missing_ok=True)
    make()
    record.write_text(json.dumps({"inputs": inputs, "fmu": _file_hash(target)}, indent=1))
    return False


def packaged_driver(driver_fmu: Path, scenario: Scenario, dest: Path) -> tuple[Path, dict[str, Value]]:
    """A copy of Driver.fmu with the scenario's tables in its resources folder,
    where the Driver finds them with its String parameters left empty (so a
    System exported to SSP carries its scenario, and tools that cannot set
    String parameters, such as fmpy.ssp.simulate_ssp, still run it).
    Returns the FMU and the Driver parameters that remain."""
    dest.mkdir(parents=True, exist_ok=True)
    tables = scenario.write_tables(dest / "tables")
    target = dest / "Driver.fmu"
    with zipfile.ZipFile(driver_fmu) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as out:
        for info in src.infolist():
            if not info.filename.startswith("resources/"):
                out.writestr(info, src.read(info))
        for path in tables.values():
            out.write(path, f"resources/{Path(path).name}")
    return target, {"steering_mode": 1 if scenario.steering_mode == "path" else 0}
