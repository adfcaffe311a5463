"""The main job on the built-in defaults: build every FMU (reusing those whose
sources are unchanged since an earlier demo), then verify the
vehicle loop with its physical sensors: the FMVSS 126 sine with dwell at
6.5 A with the ESP off and on, and a class C road at 80 km/h with passive
dampers and with the skyhook on its five accelerometers; then the seed's
subject: collect the identification campaign, identify the yaw-rate sensor
(with and without ay) and the modal-velocity sensor directly from the data,
and score them on held-out experiments.  Everything goes to OUT (see
summary.md there)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from vsensor.cosim.build import build_or_reuse
from vsensor.cosim.run_scenario import RunResult, characteristic_amplitude, run_scenario
from vsensor.cosim.scenarios.catalog import DEG, RunOptions
from vsensor.cosim.vehicle import SkyhookMode, VehicleSetup


def _mean_aw(r: RunResult) -> float:
    return float(np.mean(list(r.metrics["result"]["a_w"].values())))


def run_demo(out: Path, quick: bool = False) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    for b, reused in build_or_reuse(out / "fmus"):
        print(f"{'reused' if reused else 'built'} {b.name:<20} {b.guid}  {b.path}")
    fmus = out / "fmus"
    A = characteristic_amplitude(VehicleSetup(), RunOptions(), fmus, out / "sis")
    print(f"characteristic amplitude A = {A / DEG:.1f} deg")
    lines = ["# vsensor demo", "", f"Characteristic amplitude A = {A / DEG:.1f} deg (slowly increasing steer, both ways).",
             "", "## FMVSS 126 sine with dwell, 6.5 A, 80 km/h", "",
             "| ESP | ratio at 1.000 s | ratio at 1.750 s | lateral displacement [m] | spin | passed |",
             "|---|---|---|---|---|---|"]
    summary: dict[str, object] = {"A_deg": A / DEG}
    options = RunOptions(A_deg=A / DEG)
    for esp in (False, True):
        r = run_scenario("sine-with-dwell", options, VehicleSetup(esp_enabled=esp), fmus,
                         out / f"sine_with_dwell_esp_{'on' if esp else 'off'}")
        m = r.metrics["result"]
        passed = m["passed"]
        summary[f"sine_with_dwell_esp_{'on' if esp else 'off'}"] = m
        lines.append(f"| {'on' if esp else 'off'} | {m['ratio_1000']:.3f} | {m['ratio_1750']:.3f} | "
                     f"{m['lateral_displacement']:.2f} | {m['spin']} | {passed} |")
        print(f"sine with dwell 6.5 A, ESP {'on' if esp else 'off'}: ratio 1.75 s = {m['ratio_1750']:.3f}, "
              f"spin = {m['spin']}, passed = {passed}")
    lines += ["", "## Ride, ISO 8608 class C, 80 km/h", "", "| dampers | Wk-RMS body acceleration [m/s2] | "
              "RMS dynamic tyre load [N] |", "|---|---|---|"]
    for mode in (SkyhookMode.PASSIVE, SkyhookMode.ACCELEROMETERS):
        r = run_scenario("ride", RunOptions(road_class="C", speed_kmh=80.0), VehicleSetup(skyhook_mode=mode),
                         fmus, out / f"ride_C_80_{mode.name.lower()}")
        aw, load = _mean_aw(r), r.metrics["result"]["tyre_load"]["mean_dynamic"]
        summary[f"ride_{mode.name.lower()}"] = {"a_w_mean": aw, "tyre_load_mean_dynamic": load}
        lines.append(f"| {mode.name.lower()} | {aw:.3f} | {load:.0f} |")
        print(f"ride class C 80 km/h, {mode.name.lower()}: a_w = {aw:.3f} m/s2, dynamic tyre load = {load:.0f} N")
    from vsensor.identify.pipeline import run_chain, summary_json, summary_lines
    chain = run_chain(out, fmus, quick=quick)
    lines += ["", *summary_lines(chain)]
    summary["identification"] = summary_json(chain)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
    report = out / "summary.md"
    report.write_text("\n".join(lines) + "\n")
    print(f"summary: {report}")
    return report
