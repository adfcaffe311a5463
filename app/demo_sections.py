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


def comfort_section(report: Report, fmus: Path, work: Path, quick: bool) -> pd.DataFrame:
    """The skyhook on its five accelerometers against a sweep of constant passive currents."""
    from vsensor.cosim import ride_study as rs
    cases = [rs.road_case("C", 80.0, duration=8.0)] if quick else rs.standard_cases()
    df = rs.study_grid(cases, fmus, work, [rs.Setting("skyhook (accelerometers)")], rs.passive_currents())
    tg = rs.targets(df, "skyhook (accelerometers)")
    report.heading("Comfort: the modal skyhook against the passive sweep")
    report.paragraph("Each case is run with constant damper currents from the softest to the hardest setting, "
                     "and with the semi-active modal skyhook on its five accelerometers. Targets: RMS heave velocity, "
                     "roll and pitch rate each at most the best passive setting's; ISO 2631 Wk comfort within 3 % "
                     "and RMS dynamic tyre load within 5 % of the softest setting.")
    report.table("ride_study", df, "Ride figures per case and setting (a_w [m/s2], heave [m/s], roll and pitch "
                 "[rad/s], dynamic tyre load [N], current [A])", digits=4)
    report.table("ride_targets", tg, "The skyhook's ratios to the passive sweep (1 = equal) and the verdict per case")
    report.figure(rs.tradeoff_plot(df, work / "ride_tradeoff.png", "skyhook against the passive sweep"),
                  "Comfort against body motion: the passive sweep and the skyhook")
    n = int(tg["passed"].sum())
    report.claim(Claim("A semi-active modal skyhook gives the comfort of the softest setting with the body "
                       "control of the hardest", "every case within the targets",
                       f"{n} of {len(tg)} cases", n == len(tg), "Comfort"))
    return df


def _row(comp: pd.DataFrame, prefix: str, output: str | None = None) -> pd.Series | None:
    rows = comp[comp["estimator"].str.startswith(prefix)]
    if output is not None:
        rows = rows[rows["output"] == output]
    return None if rows.empty else rows.iloc[0]


def _best(comp: pd.DataFrame, kind: str) -> pd.Series | None:
    """The two-step row with the lowest RMS among ``kind`` ("two-step" identified or "perfect-model")."""
    rows = comp[comp["estimator"].str.startswith(kind)]
    return None if rows.empty else rows.loc[rows["rms"].idxmin()]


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
    split = chain.dataset.summary().groupby("split")["duration"].agg(["count", "sum"])
    report.paragraph("Dataset: " + ", ".join(f"{s} {int(r['count'])} experiments ({r['sum']:.0f} s)"
                                             for s, r in split.iterrows())
                     + ". Scores on the held-out test experiments, against the plant's truth; rates in deg/s.")
    for name, comp in chain.comparisons.items():
        report.heading(name, 3)
        report.table(f"identify_{name}", comp, f"{name}: each estimator on the test experiments "
                     "(rms, max, mean_straight in the unit column; peak_error %, delay samples, fit %)")
        figs = sorted((out / "identify" / name).glob("*.png"))
        for png in figs[:4]:
            report.figure(png, f"{name}: {png.stem}")
    yaw, no_ay, modal = (chain.comparisons.get(k) for k in ("yaw-rate", "yaw-rate-no-ay", "modal"))
    if yaw is not None:
        _yaw_claims(report, yaw, 1.0, "Yaw rate")
        dvs, kf, perfect = _row(yaw, "DVS"), _best(yaw, "two-step"), _best(yaw, "perfect-model")
        if dvs is not None and kf is not None:
            ratio = dvs["rms"] / kf["rms"]
            report.claim(Claim("The direct virtual sensor beats the two-step approach (identified model + filter)",
                               f"RMS <= {TWO_STEP_FACTOR:g} x the best identified two-step filter",
                               f"{ratio:.2f} x ({dvs['rms']:.3g} against {kf['rms']:.3g} deg/s, {kf['estimator']})",
                               bool(ratio <= TWO_STEP_FACTOR), "Identification"))
        if dvs is not None and perfect is not None:
            report.claim(Claim("... and is no worse than a filter on the exact model",
                               "RMS <= the best perfect-model filter",
                               f"{dvs['rms']:.3g} against {perfect['rms']:.3g} deg/s ({perfect['estimator']})",
                               bool(dvs["rms"] <= perfect["rms"]), "Identification"))
    if no_ay is not None:
        _yaw_claims(report, no_ay, NO_AY_FACTOR, "Yaw rate without ay (y = [], no two-step filter possible)")
    if modal is not None:
        for output in dict.fromkeys(modal["output"]):
            row = _row(modal, "DVS", output)
            if row is not None:
                report.claim(Claim(f"Modal velocities from four strokes and currents: {output}",
                                   f"fit >= {MODAL_FIT:g} % on every held-out road and bump (0.2 Hz high-pass)",
                                   f"min {row['fit_min']:.1f} %, mean {row['fit_mean']:.1f} %",
                                   bool(row["fit_min"] >= MODAL_FIT), "Identification"))


def package_observers(report: Report, specs: dict[str, Path], fmus: Path) -> dict[str, Path]:
    """Each spec as its observer FMU: the yaw-rate sensor with ay and the modal sensor into ``fmus``,
    the y = [] yaw-rate sensor (same model name, no ay input) into ``fmus/no_ay``."""
    from vsensor.cosim.observer_fmu import package
    from vsensor.identify.spec import ObserverSpec
    made, rows = {}, []
    for name, path in specs.items():
        spec = ObserverSpec.load(path)
        target = (fmus / "no_ay" if name.endswith("no-ay") else fmus) / f"{spec.model_name}.fmu"
        target.parent.mkdir(parents=True, exist_ok=True)
        made[name] = package(spec, target)
        rows.append({"spec": path.name, "fmu": str(target.relative_to(fmus.parent)),
                     "structure": spec.structure.get("type"), "inputs": ", ".join(p.name for p in spec.inputs),
                     "outputs": ", ".join(p.name for p in spec.outputs)})
        print(f"package {name}: {target}")
    report.heading("Observer FMUs")
    report.table("observers", pd.DataFrame(rows), "The identified virtual sensors, packaged as FMI 2.0 "
                 "co-simulation FMUs")
    return made
