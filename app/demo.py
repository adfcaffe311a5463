"""The main job on the built-in defaults, in stages (each announced, timed and reused when up to
date): build every FMU; the vehicle loop on its physical sensors (the FMVSS 126 sine with dwell at
6.5 A with the ESP off and on; a class C road with passive dampers and the skyhook on its five
accelerometers, and the skyhook against the passive sweep); then the seed's subject: collect the
identification campaign, identify the yaw-rate sensor (with and without ay) and the modal-velocity
sensor directly from the data, score them on held-out experiments beside the two-step filters, and
package them as FMUs.  Everything goes to OUT: ``report.html`` (self-contained), ``tables/*.csv``,
``summary.md`` and ``summary.json``, the FMUs in ``fmus/``, the specs in ``specs/``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from vsensor.cosim.build import FMU_NAMES, build_or_reuse
from vsensor.cosim.run_scenario import RunResult, characteristic_amplitude, run_scenario
from vsensor.cosim.scenarios.catalog import DEG, RunOptions
from vsensor.cosim.vehicle import SkyhookMode, VehicleSetup

from .demo_sections import ceiling_section, comfort_section, esp_virtual_section, identification_section, \
    limp_home_section, package_observers
from .report import Report
from .stages import Stages

STAGES = ("build", "loop-sensors", "collect", "identify", "evaluate", "package", "esp-virtual", "limp-home", "ride",
          "report")


def _mean_aw(r: RunResult) -> float:
    return float(np.mean(list(r.metrics["result"]["a_w"].values())))


def run_demo(out: Path, quick: bool = False) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    stages = Stages(STAGES)
    report = Report(out, "vsensor demo" + (" (quick)" if quick else ""))
    lines: list[str] = ["# vsensor demo", ""]
    summary: dict[str, object] = {}
    try:
        _run(out, quick, stages, report, lines, summary)
    finally:
        (out / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
        (out / "summary.md").write_text("\n".join(lines) + "\n")
        path = report.write(stages.table())
        print(f"report: {path}")
    return out / "summary.md"


def _run(out: Path, quick: bool, stages: Stages, report: Report, lines: list[str],
         summary: dict[str, object]) -> None:
    fmus = out / "fmus"
    with stages("build", str(fmus)):
        rows = []
        for b, reused in build_or_reuse(fmus, names=list(FMU_NAMES)):   # observers: from its own specs
            print(f"{'reused' if reused else 'built'} {b.name:<20} {b.guid}  {b.path}")
            rows.append({"fmu": b.name, "guid": b.guid, "status": "reused" if reused else "built"})
        report.heading("FMUs")
        report.table("fmus", pd.DataFrame(rows), f"FMI 2.0 co-simulation FMUs of the loop in {fmus} (the "
                     "observers follow from the identified specs)")

    with stages("loop-sensors", "the loop on its physical sensors: sine with dwell, ESP off and on; a class C road"):
        A = characteristic_amplitude(VehicleSetup(), RunOptions(), fmus, out / "sis")
        print(f"characteristic amplitude A = {A / DEG:.1f} deg")
        summary["A_deg"] = A / DEG
        lines += [f"Characteristic amplitude A = {A / DEG:.1f} deg (slowly increasing steer, both ways).",
                  "", "## FMVSS 126 sine with dwell, 6.5 A, 80 km/h", "",
                  "| ESP | ratio at 1.000 s | ratio at 1.750 s | lateral displacement [m] | spin | passed |",
                  "|---|---|---|---|---|---|"]
        options, rows = RunOptions(A_deg=A / DEG), []
        for esp in (False, True):
            tag = "on" if esp else "off"
            r = run_scenario("sine-with-dwell", options, VehicleSetup(esp_enabled=esp), fmus,
                             out / f"sine_with_dwell_esp_{tag}")
            m = r.metrics["result"]
            summary[f"sine_with_dwell_esp_{tag}"] = m
            lines.append(f"| {tag} | {m['ratio_1000']:.3f} | {m['ratio_1750']:.3f} | "
                         f"{m['lateral_displacement']:.2f} | {m['spin']} | {m['passed']} |")
            rows.append({"ESP": tag, "ratio_1000": m["ratio_1000"], "ratio_1750": m["ratio_1750"],
                         "lateral_displacement_m": m["lateral_displacement"], "spin": m["spin"],
                         "passed": m["passed"]})
            print(f"sine with dwell 6.5 A, ESP {tag}: ratio 1.75 s = {m['ratio_1750']:.3f}, "
                  f"spin = {m['spin']}, passed = {m['passed']}")
        report.heading("ESP on its physical sensors: FMVSS 126 sine with dwell")
        report.paragraph(f"Characteristic amplitude A = {A / DEG:.1f} deg (slowly increasing steer, both ways); "
                         "runs at 6.5 A, 80 km/h, mu = 1.")
        report.table("sine_with_dwell", pd.DataFrame(rows), "Sine with dwell at 6.5 A: ratios (limits 0.35 and "
                     "0.20), lateral displacement at 1.07 s (limit 1.83 m)")
        for tag in ("off", "on"):
            png = out / f"sine_with_dwell_esp_{tag}" / "sine-with-dwell.png"
            if png.is_file():
                report.figure(png, f"Sine with dwell at 6.5 A, ESP {tag}")

        lines += ["", "## Ride, ISO 8608 class C, 80 km/h", "", "| dampers | Wk-RMS body acceleration [m/s2] | "
                  "RMS dynamic tyre load [N] |", "|---|---|---|"]
        for mode in (SkyhookMode.PASSIVE, SkyhookMode.ACCELEROMETERS):
            r = run_scenario("ride", RunOptions(road_class="C", speed_kmh=80.0), VehicleSetup(skyhook_mode=mode),
                             fmus, out / f"ride_C_80_{mode.name.lower()}")
            aw, load = _mean_aw(r), r.metrics["result"]["tyre_load"]["mean_dynamic"]
            summary[f"ride_{mode.name.lower()}"] = {"a_w_mean": aw, "tyre_load_mean_dynamic": load}
            lines.append(f"| {mode.name.lower()} | {aw:.3f} | {load:.0f} |")
            print(f"ride class C 80 km/h, {mode.name.lower()}: a_w = {aw:.3f} m/s2, dynamic tyre load = {load:.0f} N")

    from vsensor.identify.pipeline import ChainResult, ceiling_stage, collect_stage, evaluate_stage, identify_stage, \
        summary_json, summary_lines
    with stages("collect", "the identification campaign" + (" (quick)" if quick else "")):
        dataset = collect_stage(out, fmus, quick)
    with stages("identify", "yaw rate with and without ay, modal velocities"):
        specs = identify_stage(out, dataset)
    with stages("evaluate", "held-out test experiments, DVS against the two-step filters"):
        # the two-step baselines beside every sensor; without ay they measure the axles' kinematic yaw
        # rates only (and beat the y = [] sensor on this plant: the report says so)
        comps = evaluate_stage(out, dataset, specs, two_step=("yaw-rate", "yaw-rate-no-ay", "modal"))
        chain = ChainResult(dataset, specs, comps)
        lines += ["", *summary_lines(chain)]
        summary["identification"] = summary_json(chain)
        identification_section(report, chain, out)
        ceiling_section(report, ceiling_stage(out, fmus, quick))
    with stages("package", "the identified specs as observer FMUs"):
        observers = package_observers(report, specs, fmus)
    with stages("esp-virtual", "the ESP on the virtual yaw rate against the ESP on the sensor"):
        esp_virtual_section(report, fmus, observers["yaw-rate"], A, out / "esp_virtual", quick)
    with stages("limp-home", "yaw-rate sensor faults" + (" (short campaign)" if quick else "")):
        limp_home_section(report, fmus, {"ay": observers["yaw-rate"], "no-ay": observers["yaw-rate-no-ay"]}, A,
                          out / "limp_home", quick)
    with stages("ride", "the skyhook against the passive sweep, on accelerometers and on the virtual sensor"):
        comfort_section(report, fmus, out / "ride_study", quick, observers["modal"])
    with stages("report"):
        pass
