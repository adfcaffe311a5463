"""The demo report's sections on the seed's subject: comfort against the passive sweep, the
identification table (each direct virtual sensor against the two-step and perfect-model filters),
the packaged observers; each adds its tables, figures and the claims it measured to a
:class:`~vsensor.report.Report`."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from .report import Claim, Report

#: the identify issue's targets on held-out test experiments (the seed's own in brackets)
YAW_RMS = 0.5            # deg/s
YAW_PEAK = 5.0           # % (seed: 10 %)
YAW_STRAIGHT = 1.0       # deg/s (seed: 3 deg/s)
YAW_DELAY = 1.0          # samples
NO_AY_FACTOR = 1.5       # the y = [] sensor within this factor of each figure
TWO_STEP_FACTOR = 0.5    # DVS RMS at most this fraction of the identified two-step filter's
MODAL_FIT = 90.0         # %, each output, high-passed at 0.2 Hz
OTHER_ROAD_SEED = 7      # road profiles the skyhook was not tuned on (its grid uses seed 3)


def comfort_section(report: Report, fmus: Path, work: Path, quick: bool, modal_observer: Path | None = None
                    ) -> pd.DataFrame:
    """The skyhook on its five accelerometers against a sweep of constant passive currents, and (with
    ``modal_observer``) the same skyhook on the modal virtual sensor against the accelerometer one."""
    from vsensor.cosim import ride_study as rs
    from vsensor.cosim.vehicle import Observers, SkyhookMode
    cases = [rs.road_case("C", 80.0, duration=8.0)] if quick else rs.standard_cases()
    settings = [rs.Setting("skyhook (accelerometers)")]
    if modal_observer is not None:
        cases.append(rs.rough_turn_case(duration=8.0 if quick else 15.0))
        settings.append(rs.Setting("skyhook (virtual)", SkyhookMode.EXTERNAL, observers=Observers(modal=modal_observer)))
    df = rs.study_grid(cases, fmus, work, settings, rs.passive_currents())
    tg = rs.targets(df, "skyhook (accelerometers)")
    report.heading("Comfort: the modal skyhook against the passive sweep, on accelerometers and on the virtual sensor")
    report.paragraph("Each case is run with constant damper currents from the softest to the hardest setting, "
                     "and with the semi-active modal skyhook on its five accelerometers"
                     + (" and on the modal virtual sensor (four strokes and the four currents)" if modal_observer else "")
                     + ". Targets: RMS heave velocity, roll and pitch rate each at most the best passive setting's; "
                     "ISO 2631 Wk comfort within 3 % and RMS dynamic tyre load within 5 % of the softest setting; the "
                     "virtual-sensor skyhook within 5 % of the accelerometer skyhook on each figure.")
    report.table("ride_study", df, "Ride figures per case and setting (a_w [m/s2], heave [m/s], roll and pitch "
                 "[rad/s], dynamic tyre load [N], current [A])", digits=4)
    report.table("ride_targets", tg, "The accelerometer skyhook's ratios to the passive sweep (1 = equal) and the "
                 "verdict per case")
    report.figure(rs.tradeoff_plot(df, work / "ride_tradeoff.png", "the skyhooks against the passive sweep"),
                  "Comfort against body motion: the passive sweep and the skyhooks")
    n = int(tg["passed"].sum())
    report.claim(Claim("A semi-active modal skyhook gives the comfort of the softest setting with the body "
                       "control of the hardest", "every case within the targets",
                       f"{n} of {len(tg)} cases", n == len(tg), "Comfort"))
    if not quick:
        # the same road grid on other profiles: the tuning's figures are of one realisation of each road
        df_other = rs.study_grid(rs.road_grid(seed=OTHER_ROAD_SEED), fmus, work / "other_roads", settings[:1], rs.passive_currents())
        tg_other = rs.targets(df_other, "skyhook (accelerometers)")
        report.table("ride_targets_other_roads", tg_other, "The accelerometer skyhook's ratios to the passive "
                     f"sweep on the same road classes and speeds with other road profiles (seed {OTHER_ROAD_SEED}; "
                     "the skyhook was tuned on those of seed 3)")
        m = int(tg_other["passed"].sum())
        report.claim(Claim("The same on road profiles the skyhook was not tuned on", "every case within the targets",
                           f"{m} of {len(tg_other)} cases", m == len(tg_other), "Comfort"))
    if modal_observer is not None:
        agree = rs.agreement(df, "skyhook (virtual)", "skyhook (accelerometers)")
        report.table("ride_virtual_agreement", agree, "The virtual-sensor skyhook over the accelerometer skyhook, "
                     "per figure (within: every ratio <= 1.05)")
        k = int(agree["within"].sum())
        report.claim(Claim("Four stroke sensors replace five accelerometers in the modal skyhook",
                           "every figure within 5 % of the accelerometer skyhook, every case",
                           f"{k} of {len(agree)} cases", k == len(agree), "Comfort"))
        runs = {c.name: rs.modal_velocities(c, fmus, work / "modal" / str(i), Observers(modal=modal_observer))
                for i, c in enumerate([cases[0], cases[-1]])}
        report.figure(rs.modal_velocity_plot(runs, work / "ride_modal_velocities.png",
                                             "modal velocities: true, accelerometer-based, virtual"),
                      "Modal velocities on a rough road and in a rough turn: the plant's truth, the five-accelerometer "
                      "estimate and the virtual sensor (the seed's figures 4 and 5)")
    return df


def esp_virtual_section(report: Report, fmus: Path, observer: Path, A: float, work: Path, quick: bool) -> None:
    """The ESP on the virtual yaw rate against the ESP on the sensor (the seed's figure 3)."""
    from vsensor.cosim import virtual_esp as ve
    from vsensor.cosim.vehicle import Observers
    obs = Observers(yaw_rate=observer)
    report.heading("Closed loop: the ESP on the virtual yaw rate")
    if quick:
        swd = ve.sine_with_dwell_comparison(A, fmus, obs, work / "swd", directions=(1,))
        table, logs = ve.manoeuvre_comparison(ve.standard_manoeuvres(A)[:2], fmus, obs, work / "man")
        plot = ve.comparison_plot(logs, work / "manoeuvres.png", "ESP on the sensor against the virtual sensor")
    else:
        files = ve.run_comparison(work, fmus, obs, A)
        swd, table, plot = ve.read_table(files["swd"]), ve.read_table(files["manoeuvres"]), files["plot"]
    agree = ve.sine_with_dwell_agreement(swd)
    report.table("esp_virtual_swd", agree, "FMVSS 126 sine with dwell at mu = 1: the ESP on the virtual yaw rate "
                 "against the ESP on the sensor, per steer direction and amplitude")
    report.table("esp_virtual_manoeuvres", table, "Severe manoeuvres: sensor against virtual")
    report.figure(plot, "The ESP on the yaw-rate sensor against the ESP on the virtual sensor (the seed's figure 3)")
    both = int((agree["passed_virtual"] | ~agree["passed_sensor"]).sum())
    report.claim(Claim("The ESP on the virtual yaw rate passes the sine with dwell wherever the sensor-based ESP "
                       "does", "every amplitude", f"{both} of {len(agree)}", both == len(agree), "Closed loop"))
    d = float(agree[["d_ratio_1000_points", "d_ratio_1750_points"]].abs().to_numpy().max())
    report.claim(Claim("... with the same ratios at 1.000 s and 1.750 s", "within 5 points",
                       f"largest difference {d:.2f} points", d <= 5.0, "Closed loop"))
    peak = float((agree["peak_ratio"] - 1.0).abs().max())
    report.claim(Claim("... and the same peak yaw rate", "within 10 %", f"largest difference {100 * peak:.1f} %",
                       peak <= 0.10, "Closed loop"))


def limp_home_section(report: Report, fmus: Path, observers: dict[str, Path], A: float, work: Path,
                      quick: bool) -> None:
    """Yaw-rate sensor faults: detection, false alarms, auto mode against the sensor-only ESP."""
    from vsensor.cosim import limp_home as lh
    from vsensor.cosim.vehicle import Observers
    from vsensor.cosim.virtual_esp import read_table
    # the whole campaign on two worker processes (about 1.5 min on this 2-core machine), the quick one here
    campaign = lh.quick_campaign(A) if quick else lh.Campaign()
    files = lh.limp_home(work, fmus, {k: Observers(yaw_rate=v) for k, v in observers.items()}, A, campaign,
                         workers=None if quick else 2)
    report.heading("Limp-home: yaw-rate sensor faults")
    det, free, auto = read_table(files["detection"]), read_table(files["false_alarms"]), read_table(files["auto_vs_sensor"])
    runs = read_table(files["runs"])
    report.paragraph(f"{len(runs)} fault runs and {int(free['runs'].sum())} fault-free runs "
                     f"({free['driving_time'].astype(float).mean() / 60:.1f} min of driving per observer set, "
                     f"{len(free)} set{'s' if len(free) != 1 else ''})"
                     + (". The full campaign: `vsensor limp-home --out DIR`." if quick else
                        ": the whole campaign of `vsensor limp-home`, every fault before and during five "
                        "manoeuvres at mu 1 and 0.5, with ay and with ay failed too."))
    auto_runs = runs[runs["source"] == "auto"]
    failed = auto_runs[~auto_runs["passed"].astype(bool)]
    shown = 12

    def failure(r) -> str:  # noqa: ANN001 (a row of the runs table)
        what = f"{r.fault} {r.timing} the {r.manoeuvre} at mu {float(r.friction):g} ({r.observer} observer)"
        return what + (f", the run stopped: {r.error}" if isinstance(r.error, str) and r.error else "")
    listed = [failure(r) for r in failed.head(shown).itertuples()]
    more = f" and {len(failed) - shown} more (runs.csv)" if len(failed) > shown else ""
    report.paragraph(f"Auto mode (the sensor until the monitor latches limp-home, then the virtual sensor) passed "
                     f"{len(auto_runs) - len(failed)} of {len(auto_runs)} fault runs"
                     + ("." if failed.empty else "; it failed: " + "; ".join(listed) + more + "."))
    report.table("limp_home_detection", det, "Detection per fault type (auto mode; times in s)")
    report.table("limp_home_by_fault_and_manoeuvre", read_table(files["by_fault_and_manoeuvre"]),
                 "Per fault type and manoeuvre: detected share, detection time [s], passed share")
    report.table("limp_home_false_alarms", free, "Fault-free driving: monitor alarms and the observer's valid")
    report.table("limp_home_auto_vs_sensor", auto, "Sine with dwell with the fault: auto mode against the ESP on the "
                 "faulty sensor")
    report.figure(files["plot"], "Detection of the yaw-rate sensor faults")
    big = det[det["size"].astype(float) >= 5.0]
    met = big["target_met"].astype(str).str.lower().isin(["true", "1", "1.0"])
    report.claim(Claim("A faulty yaw-rate sensor is detected quickly", "faults of 5 deg/s and more: every run "
                       "detected within 100 ms", f"{int(met.sum())} of {len(big)} fault types",
                       bool(met.all()), "Limp-home"))
    alarms = int(free["runs_with_monitor_alarm"].sum())
    report.claim(Claim("No false alarm without a fault", "0 runs with a monitor alarm",
                       f"{alarms} of {int(free['runs'].sum())} runs", alarms == 0, "Limp-home"))
    invalid = int(free["runs_with_observer_invalid"].sum())
    report.claim(Claim("... and the virtual sensor stays valid without a fault", "0 runs with the observer's valid false",
                       f"{invalid} of {int(free['runs'].sum())} runs ({free['observer_invalid_time'].sum():.1f} s)",
                       invalid == 0, "Limp-home"))
    rescued = auto[~auto["passed_sensor_only"].astype(bool)]
    ok = bool(rescued["passed_auto"].astype(bool).all()) if len(rescued) else None
    report.claim(Claim("Limp-home on the virtual sensor keeps the car stable where the faulty sensor does not",
                       "auto mode passes the sine with dwell wherever the sensor-only ESP fails",
                       f"{int(rescued['passed_auto'].astype(bool).sum())} of {len(rescued)} "
                       + (f"(friction {', '.join(f'{m:g}' for m in sorted(set(auto['friction'])))})" if len(auto) else ""),
                       ok, "Limp-home"))


def _row(comp: pd.DataFrame, prefix: str, output: str | None = None) -> pd.Series | None:
    rows = comp[comp["estimator"].str.startswith(prefix)]
    if output is not None:
        rows = rows[rows["output"] == output]
    return None if rows.empty else rows.iloc[0]


def _best(comp: pd.DataFrame, kind: str) -> pd.Series | None:
    """The two-step row with the lowest RMS among ``kind`` ("two-step" identified or "perfect-model")."""
    rows = comp[comp["estimator"].str.startswith(kind)]
    return None if rows.empty else rows.loc[rows["rms"].idxmin()]


def _two_step_claims(report: Report, comp: pd.DataFrame, factor: float, label: str) -> None:
    """The selected DVS's RMS against the best two-step filter, identified and on the exact model (the
    targets times ``factor``: 1.5 for y = [], whose two-step filters measure the axles' kinematic yaw
    rates only), when the comparison has them."""
    dvs, kf, perfect = _row(comp, "DVS"), _best(comp, "two-step"), _best(comp, "perfect-model")
    if dvs is not None and kf is not None:
        ratio, limit = dvs["rms"] / kf["rms"], TWO_STEP_FACTOR * factor
        report.claim(Claim(f"{label} beats the two-step approach (identified model + filter)",
                           f"RMS <= {limit:g} x the best identified two-step filter",
                           f"{ratio:.2f} x ({dvs['rms']:.3g} against {kf['rms']:.3g} deg/s, {kf['estimator']})",
                           bool(ratio <= limit), "Identification"))
    if dvs is not None and perfect is not None:
        report.claim(Claim("... and is no worse than a filter on the exact model",
                           "RMS <= the best perfect-model filter" + (f" x {factor:g}" if factor != 1.0 else ""),
                           f"{dvs['rms']:.3g} against {perfect['rms']:.3g} deg/s ({perfect['estimator']})",
                           bool(dvs["rms"] <= factor * perfect["rms"]), "Identification"))


def _yaw_claims(report: Report, comp: pd.DataFrame, factor: float, label: str) -> None:
    dvs = _row(comp, "DVS")
    if dvs is None:
        return
    for claim, target, value, unit in (
            ("No significant straight-line error", YAW_STRAIGHT, dvs["mean_straight"], "deg/s"),
            ("Peak error in impulsive manoeuvres", YAW_PEAK, dvs["peak_error"], "%"),
            ("RMS error", YAW_RMS, dvs["rms"], "deg/s"),
            ("No delay in impulsive manoeuvres (|median lag|)", YAW_DELAY, abs(dvs["delay"]), "samples")):
        limit = target * factor
        report.claim(Claim(f"{label}: {claim}", f"<= {limit:g} {unit}", f"{value:.3g} {unit}",
                           bool(value <= limit) if not math.isnan(value) else None, "Identification"))


def identification_section(report: Report, chain, out: Path) -> None:  # noqa: ANN001 (ChainResult)
    """The identification table of each sensor, its figures and the claims of the seed it measures."""
    report.heading("Virtual sensors identified directly from data")
    from vsensor.identify.pipeline import dataset_line
    report.paragraph(dataset_line(chain.dataset)
                     + " Scores on the held-out test experiments, against the plant's truth; rates in deg/s.")
    for name, comp in chain.comparisons.items():
        report.heading(name, 3)
        baselines = comp["estimator"].str.startswith(("two-step", "perfect-model")).any()
        report.table(f"identify_{name}", comp, f"{name}: each estimator on the test experiments: the selected "
                     "DVS first, then the best candidate of each other DVS structure"
                     + (", then the two-step filters" if baselines else "")
                     + " (rms, max, mean_straight in the unit column; peak_error %, delay samples, fit %)")
        figs = sorted((out / "identify" / name).glob("*.png"))
        for png in figs[:4]:
            report.figure(png, f"{name}: {png.stem}")
    yaw, no_ay, modal = (chain.comparisons.get(k) for k in ("yaw-rate", "yaw-rate-no-ay", "modal"))
    if yaw is not None:
        _yaw_claims(report, yaw, 1.0, "Yaw rate")
        _two_step_claims(report, yaw, 1.0, "The direct virtual sensor")
    if no_ay is not None:
        _yaw_claims(report, no_ay, NO_AY_FACTOR, "Yaw rate without ay (y = [])")
        _two_step_claims(report, no_ay, NO_AY_FACTOR, "Without ay, the direct virtual sensor")
    if modal is not None:
        for output in dict.fromkeys(modal["output"]):
            row = _row(modal, "DVS", output)
            if row is not None:
                report.claim(Claim(f"Modal velocities from four strokes and currents: {output}",
                                   f"fit >= {MODAL_FIT:g} % on every held-out road and bump (0.2 Hz high-pass)",
                                   f"min {row['fit_min']:.1f} %, mean {row['fit_mean']:.1f} %",
                                   bool(row["fit_min"] >= MODAL_FIT), "Identification"))


def ceiling_section(report: Report, table: pd.DataFrame) -> None:
    """The modal sensor's ceiling (``vsensor.identify.ceiling``): the held-out fits of each body velocity
    fitted to the plant's true forces, with ideal sensors."""
    from vsensor.identify.ceiling import REFERENCE, mean_fits
    report.heading("How far four strokes and four currents can take the modal sensor", 3)
    report.paragraph(
        "The campaign's modal experiments again with the plant's ideal sensors, each body velocity fitted by "
        "least squares on the training and validation experiments to the modal sensor's bank of integrals of "
        "the plant's true suspension forces (ideal strokes, true damper forces: what the sensor's inputs can "
        "tell at best), then with the tyres' longitudinal and lateral forces too (they act on the body through "
        "the suspension's geometry and no stroke or current sees them), then with each experiment's mass known. "
        "Mean fit on the held-out test experiments, scored as above. The last row is a reference, no estimate: "
        "the true velocities through the skyhook's own causal 0.2 Hz high-pass (the band of its accelerometer "
        "estimate), whose phase lead the zero-phase score counts as an error.")
    means = mean_fits(table)
    report.table("modal_ceiling", means.reset_index(), "mean fit [%] on the held-out test experiments", digits=1)
    if "suspension" in means.index:
        row = means.loc["suspension"]
        ref = means.loc[REFERENCE] if REFERENCE in means.index else None
        report.claim(Claim("... what four strokes and currents can give at best in this plant (its true "
                           "suspension forces, ideal sensors)", "(a ceiling, no target)",
                           " / ".join(f"{v:.1f}" for v in row) + " % (heave / roll / pitch)"
                           + ("" if ref is None else "; the truth through the skyhook's causal 0.2 Hz "
                              "high-pass scores " + " / ".join(f"{v:.1f}" for v in ref) + " %"), None,
                           "Identification"))


def package_observers(report: Report, specs: dict[str, Path], fmus: Path) -> dict[str, Path]:
    """Each spec as its observer FMU: the yaw-rate sensor with ay and the modal sensor into ``fmus``,
    the y = [] yaw-rate sensor (same model name, no ay input) into ``fmus/no_ay``."""
    from vsensor.cosim.observer_fmu import package_or_reuse
    from vsensor.identify.spec import ObserverSpec
    made, rows = {}, []
    for name, path in specs.items():
        spec = ObserverSpec.load(path)
        target = (fmus / "no_ay" if name.endswith("no-ay") else fmus) / f"{spec.model_name}.fmu"
        made[name], reused = package_or_reuse(path, target)
        rows.append({"spec": path.name, "fmu": str(target.relative_to(fmus.parent)),
                     "structure": spec.structure.get("type"), "inputs": ", ".join(p.name for p in spec.inputs),
                     "outputs": ", ".join(p.name for p in spec.outputs), "status": "reused" if reused else "packaged"})
        print(f"package {name}: {'reused' if reused else 'packaged'} {target}")
    report.heading("Observer FMUs")
    report.table("observers", pd.DataFrame(rows), "The identified virtual sensors, packaged as FMI 2.0 "
                 "co-simulation FMUs")
    return made
