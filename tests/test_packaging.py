"""`pip wheel .` on the checkout, as a user's `pip install .` builds it: no
setuptools warning, every C source and model description in the wheel, the
licence as an SPDX expression and the version of vsensor.__version__."""

from __future__ import annotations

import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import vsensor

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(not (ROOT / "pyproject.toml").is_file(), reason="not run from a checkout")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "-v", "--no-deps", "-w", str(out), str(ROOT)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return next(out.glob("vsensor-*.whl")), proc.stdout + proc.stderr


def test_the_build_has_no_warnings(wheel):
    # setuptools' warnings are classes (SetuptoolsDeprecationWarning, BuildBackendWarning, ...);
    # pip's own "WARNING:" lines are about the machine's index configuration, not the project.
    warnings = [line for line in wheel[1].splitlines() if re.search(r"Warning\b", line)]
    assert not warnings, "\n".join(warnings)


def test_the_wheel_holds_every_source_and_model_description(wheel):
    names = set(zipfile.ZipFile(wheel[0]).namelist())
    expected = {f"vsensor/fmu_src/{p.relative_to(ROOT / 'fmu_src').as_posix()}"
                for p in (ROOT / "fmu_src").rglob("*")
                if p.is_file() and p.suffix in (".c", ".h", ".py") and "__pycache__" not in p.parts}
    expected |= {f"vsensor/fmu_src/{p.relative_to(ROOT / 'fmu_src').as_posix()}"
                 for p in (ROOT / "fmu_src").glob("*/resources/**/*") if p.is_file()}
    expected |= {f"vsensor/modelDescription/{p.name}" for p in (ROOT / "modelDescription").iterdir()
                 if p.suffix in (".xml", ".md", ".py")}
    assert len(expected) > 20
    assert expected <= names, sorted(expected - names)


def test_the_metadata_has_the_spdx_licence_and_the_package_version(wheel):
    with zipfile.ZipFile(wheel[0]) as zf:
        meta = zf.read(next(n for n in zf.namelist() if n.endswith(".dist-info/METADATA"))).decode()
    assert "License-Expression: BSD-3-Clause" in meta.splitlines()
    assert f"Version: {vsensor.__version__}" in meta.splitlines()
