"""The main job on the built-in defaults: build every FMU, then drive the
vehicle plant through an FMVSS 126 sine with dwell and write what it did."""

from __future__ import annotations

from pathlib import Path

from vsensor.cosim.build import BuildResult, build_all


def run_demo(out: Path) -> list[BuildResult]:
    out.mkdir(parents=True, exist_ok=True)
    built = build_all(out / "fmus")
    for r in built:
        print(f"built {r.name:<20} {r.guid}  {r.path}")
    return built
