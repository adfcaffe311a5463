"""Shared fixtures: the real FMUs, built once per test session, and an FMI
logger that records what the FMU reports."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import vsensor  # noqa: F401  (first: one BLAS thread per test worker, see vsensor/__init__.py)
import pytest
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy import extract, read_model_description

from vsensor.cosim.build import BuildError, available_models, build_fmu


_BUILD_ERRORS: dict[str, str] = {}


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Every FMU whose sources exist, built into one folder (a failed build is
    reported by the tests of that FMU, not by every test)."""
    out = tmp_path_factory.mktemp("fmus")
    for name in available_models():
        try:
            build_fmu(name, out)
        except BuildError as exc:
            _BUILD_ERRORS[name] = str(exc)
    return out


#: The observer FMUs, packaged from example specs (random coefficients, no data needed) for the
#: conformance tests: model name -> (sensor, structure).
OBSERVERS = {"YawRateObserver": ("yaw-rate", "lpv"), "ModalVelocityObserver": ("modal", "recursive")}


#: the FMUs of the vehicle loop (vsensor.cosim.vehicle)
LOOP_FMUS = ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector")


@pytest.fixture(scope="session")
def loop_fmus(fmu_dir: Path, fmu_path: Callable[[str], Path]) -> Path:
    """The folder holding the vehicle loop's FMUs (each checked to have built)."""
    for name in LOOP_FMUS:
        fmu_path(name)
    return fmu_dir


@pytest.fixture(scope="session")
def fmu_path(fmu_dir: Path) -> Callable[[str], Path]:
    def get(name: str) -> Path:
        if name in OBSERVERS:
            from vsensor.cosim.observer_fmu import example_spec, package
            p = fmu_dir / "observers" / f"{name}.fmu"
            if not p.is_file():
                package(example_spec(*OBSERVERS[name]), p)
            return p
        if name in _BUILD_ERRORS:
            pytest.fail(f"{name}.fmu did not build:\n{_BUILD_ERRORS[name]}")
        p = fmu_dir / f"{name}.fmu"
        if not p.is_file():
            pytest.skip(f"{name}.fmu has no sources yet")
        return p
    return get


class LogRecorder:
    """fmi2CallbackFunctions whose logger keeps (status, category, message)."""

    def __init__(self) -> None:
        self.messages: list[tuple[int, str, str]] = []
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger

    def _log(self, env, instance, status, category, message) -> None:  # noqa: ANN001
        self.messages.append((int(status), category.decode(), message.decode().replace("%%", "%")))

    def text(self) -> str:
        return "\n".join(m for _, _, m in self.messages)


class Loaded:
    """An extracted FMU that can make FMU2Slave instances with a LogRecorder."""

    def __init__(self, path: Path, unzipdir: Path) -> None:
        self.path = path
        self.unzipdir = unzipdir
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}

    def slave(self, name: str = "inst", logging_on: bool = False) -> tuple[FMU2Slave, LogRecorder]:
        log = LogRecorder()
        fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(self.unzipdir),
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        fmu.instantiate(callbacks=log.callbacks, loggingOn=logging_on)
        fmu._vsensor_log = log  # keep the callback alive as long as the instance
        return fmu, log


@pytest.fixture(scope="session")
def load_fmu(fmu_path: Callable[[str], Path], tmp_path_factory: pytest.TempPathFactory
             ) -> Callable[[str], Loaded]:
    cache: dict[str, Loaded] = {}

    def get(name: str) -> Loaded:
        if name not in cache:
            p = fmu_path(name)
            d = tmp_path_factory.mktemp(f"unzip-{name}")
            extract(str(p), str(d))
            cache[name] = Loaded(p, d)
        return cache[name]
    return get


@pytest.fixture(scope="session")
def model_names() -> list[str]:
    return available_models()


def copy_fmu(src: Path, dst_dir: Path) -> Path:
    dst_dir.mkdir(parents=True, exist_ok=True)
    return Path(shutil.copy2(src, dst_dir / src.name))


@pytest.fixture(scope="session")
def log_recorder() -> type[LogRecorder]:
    return LogRecorder
