"""The modal virtual sensor from the suspension forces (identify.modal) on the modal experiments of the
default campaign, collected from the real VehiclePlant: fit on train, ridge on validation, scored on
the held-out test roads and bumps as ``vsensor evaluate`` scores (both signals high-passed at 0.2 Hz),
against the plant's truth."""

from __future__ import annotations

import numpy as np
import pytest

from vsensor.identify.collect import collect
from vsensor.identify.design import default_design
from vsensor.identify.evaluate import score_table
from vsensor.identify.linear import LinearDVS
from vsensor.identify.modal import DRIFT_CUTOFF, SLOW_TAUS, TAUS, ModalBandDVS, band_features
from vsensor.identify.output_filter import OutputFilter
from vsensor.identify.signals import MODAL
from vsensor.identify.spec import ObserverSpec, ports_of, predict
from vsensor.identify import select

TARGET = 90.0
"""The issue's target: fit >= 90 % for each output on held-out roads and bumps."""
#: what the structure reaches on the campaign's test experiments (mean over them), less a margin:
#: a regression of the estimator fails here. Scored as evaluate scores (both signals zero-phase
#: high-passed at 0.2 Hz): 79, 47, 70 % with the observer's 0.02 Hz output stage (the skyhook's
#: 0.2 Hz band, once the observer's output stage, scored 67, 42, 65 %: the phase lead of a causal
#: high-pass is an error of the zero-phase score)
FLOOR = {"heave_velocity_virtual": 74.0, "roll_rate_virtual": 42.0, "pitch_rate_virtual": 65.0}
STILL = 1e-3
"""RMS [m/s, rad/s] below which an experiment does not excite an output (as the ride study's ``Targets.still``)."""
#: the same in the skyhook's band: the estimate through the skyhook's high-pass against the truth
#: through the observer's output stage and that high-pass (74, 41, 68 %)
BAND_FLOOR = {"heave_velocity_virtual": 69.0, "roll_rate_virtual": 35.0, "pitch_rate_virtual": 63.0}


@pytest.fixture(scope="module")
def campaign(fmu_dir, tmp_path_factory):
    design = [s for s in default_design() if "modal" in s.sensors]
    return collect(tmp_path_factory.mktemp("modal_campaign"), fmu_dir, design, progress=False).dataset


@pytest.fixture(scope="module")
def fitted(campaign):
    return ModalBandDVS().fit(campaign.split("train", "validation"), MODAL)


@pytest.fixture(scope="module")
def loop_fitted(campaign):
    """Fitted in the skyhook's band alone."""
    return ModalBandDVS(fit_band="output").fit(campaign.split("train", "validation"), MODAL)


@pytest.fixture(scope="module")
def test_fits(fitted, campaign):
    table = score_table({"band": fitted.predict}, campaign.split("test"), MODAL)
    truth = table[table["reference"] == "truth"]
    fits = truth.pivot(index="experiment", columns="output", values="fit")
    print(fits.round(1).to_string())
    return fits


def test_band_features_are_the_ops_the_observer_runs():
    feats = band_features(MODAL)
    ops = {f.op for f in feats.features}
    assert ops <= {"input", "filter", "digressive", "abs", "product"}
    regressor = [f for f in feats.features if f.group != "s"]
    # per corner: stroke (less its static level), stroke rate and 6 sources x one integral per time constant
    assert len(regressor) == 4 * (2 + 6 * len(TAUS)) and TAUS[0] == 0.05 and len(SLOW_TAUS) == 5
    assert len([f for f in band_features(MODAL, SLOW_TAUS).features if f.group != "s"]) == 4 * (2 + 6 * 5)
    # nothing in the regressor reads a stroke's level: the stroke is high-passed and differentiated
    # from the steady state of the first sample before anything else uses it
    on_stroke = [f for f in feats.features if f.op == "filter" and f.args[0].startswith("stroke_")
                 and f.args[0] in {p for p in feats.ports}]
    assert len(on_stroke) == 8 and all(len(f.weights) == 4 and f.weights[3] == 1.0 for f in on_stroke)
    assert all(f.group == "s" for f in feats.features if f.op == "input" and f.args[0].startswith("stroke_"))


def test_an_offset_of_the_stroke_sensors_changes_no_estimate(fitted, campaign):
    """A stroke sensor's zero (or the static stroke of a payload) is not body motion: strokes offset by
    -8 to +25 mm give the same estimates from the first sample on."""
    e = list(campaign.split("test"))[2]
    shifted = e.data.copy()
    for corner, offset in zip(("fl", "fr", "rl", "rr"), (0.025, -0.008, 0.012, 0.004)):
        shifted[f"stroke_{corner}"] += offset
    base = fitted.predict(e)
    scale = np.abs(base).max(axis=0)
    np.testing.assert_allclose(fitted.predict(shifted) / scale, base / scale, rtol=0, atol=1e-10)


def _skyhook_band_score(predict, validation, fitted) -> float:
    """Mean over outputs of the validation RMS error in the skyhook's band over the RMS of z: the
    estimate of ``predict`` (the observer's output, its output stage included) through the skyhook's
    high-pass, the truth through the observer's output stage and that high-pass."""
    errs, zs = [], []
    for e in validation:
        k = int(round(select.SETTLE / e.sample_time))
        z = e.data[[p.column for p in MODAL.z]].to_numpy()
        errs.append((fitted._loop(z, e.sample_time) - fitted.loop_filter.apply(predict(e), e.sample_time))[k:])
        zs.append(z)
    err, z = np.vstack(errs), np.vstack(zs)
    return float(np.mean(np.sqrt(np.mean(err ** 2, axis=0)) / z.std(axis=0)))


def test_beats_the_plain_linear_form_on_validation(fitted, campaign):
    """In the skyhook's band: the plain form's estimate through the same output stage."""
    data = campaign.split("train", "validation")
    val = data.split("validation")
    plain = LinearDVS(10, 10, "raw", stride=2).fit(data, MODAL)
    band = _skyhook_band_score(fitted.predict, val, fitted)
    raw = _skyhook_band_score(lambda e: fitted.output_filter_.apply(plain.predict(e), e.sample_time), val, fitted)
    print("validation score band", band, "plain", raw, "validation fit per output", fitted.validation_fit_)
    assert band < 0.6 * raw


def test_test_fit_stays_above_its_floor(test_fits):
    mean = test_fits.mean()
    print("mean test fit", mean.round(1).to_dict())
    for output, floor in FLOOR.items():
        assert mean[output] >= floor, (output, mean[output])


def test_fit_in_the_skyhooks_band_stays_above_its_floor(fitted, campaign):
    """Against the truth through the output filter (what the skyhook's own estimate is), after the
    first settle seconds; an output the experiment hardly moves (the symmetric bump's roll) left out."""
    loop = fitted.loop_filter
    fits: dict[str, list[float]] = {p.name: [] for p in MODAL.z}
    for e in campaign.split("test"):
        k = int(round(select.SETTLE / e.sample_time))
        zhat = loop.apply(fitted.predict(e), e.sample_time)[k:]
        for j, p in enumerate(MODAL.z):
            z = loop.apply(fitted.output_filter_.apply(e.data[p.column].to_numpy(), e.sample_time), e.sample_time)[k:]
            if np.std(z) < STILL:
                continue
            fits[p.name].append(100.0 * (1.0 - np.linalg.norm(zhat[:, j] - z) / np.linalg.norm(z - z.mean())))
    mean = {n: float(np.mean(v)) for n, v in fits.items()}
    print("mean test fit in the skyhook's band", {n: round(v, 1) for n, v in mean.items()})
    for output, floor in BAND_FLOOR.items():
        assert mean[output] >= floor, (output, mean[output])


def test_a_heave_fit_in_the_scored_band_scores_higher_and_leaves_the_other_outputs_to_theirs(campaign, loop_fitted):
    """fit_band per output: heave fitted in the band evaluate scores (zero-phase) scores higher there
    than a fit in the skyhook's band alone; roll and pitch, fitted in the skyhook's band in both, stay
    close."""
    data = campaign.split("train", "validation")
    loop = loop_fitted
    mixed = ModalBandDVS(fit_band=("scored", "output", "output")).fit(data, MODAL)
    table = score_table({"mixed": mixed.predict, "loop": loop.predict}, campaign.split("test"), MODAL)
    fits = table[table["reference"] == "truth"].pivot_table(index="estimator", columns="output", values="fit")
    print("mean test fit, heave in the scored band, and all in the skyhook's band", fits.round(1).to_string())
    assert fits.loc["mixed", "heave_velocity_virtual"] > fits.loc["loop", "heave_velocity_virtual"] + 4.0
    for output in ("roll_rate_virtual", "pitch_rate_virtual"):
        assert abs(fits.loc["mixed", output] - fits.loc["loop", output]) < 3.0, output
    with pytest.raises(ValueError, match="fit_band"):
        ModalBandDVS(fit_band="zero-phase")
    with pytest.raises(ValueError, match="loop_weight"):
        ModalBandDVS(loop_weight=-1.0)
    with pytest.raises(ValueError, match="2 entries for 3 outputs"):
        ModalBandDVS(fit_band=("scored", "output")).fit(data, MODAL)


def test_the_joint_fit_keeps_the_skyhooks_band_and_gains_the_scored_one(fitted, campaign, loop_fitted):
    """The default ("joint") against the fit in the skyhook's band alone, on the held-out test
    experiments: in the skyhook's band an RMS error no more than 2 % larger, as scored no worse on any
    output and better by more than a point on the mean of the three (on the default campaign 77.1 /
    53.0 / 71.3 against 75.4 / 50.3 / 71.2 %; before the skyhook's impact gains changed the test
    pothole's currents, better by more than half a point on each)."""
    test = campaign.split("test")
    joint_band = _skyhook_band_score(fitted.predict, test, fitted)
    loop_band = _skyhook_band_score(loop_fitted.predict, test, fitted)
    table = score_table({"joint": fitted.predict, "loop": loop_fitted.predict}, test, MODAL)
    fits = table[table["reference"] == "truth"].pivot_table(index="estimator", columns="output", values="fit")
    print("test: skyhook-band score joint", joint_band, "loop", loop_band, "\n", fits.round(1).to_string())
    assert joint_band < loop_band * 1.02
    outputs = ["heave_velocity_virtual", "roll_rate_virtual", "pitch_rate_virtual"]
    for output in outputs:
        assert fits.loc["joint", output] >= fits.loc["loop", output], output
    assert fits.loc["joint", outputs].mean() > fits.loc["loop", outputs].mean() + 1.0
    assert np.isfinite(fitted.validation_fit_loop_).all() and np.isnan(loop_fitted.validation_fit_loop_).all()


def test_a_malformed_output_filter_is_refused_naming_the_field(fitted, campaign):
    from vsensor.identify.spec import SpecError
    inputs, outputs = ports_of(MODAL)
    spec = ObserverSpec(MODAL.name, MODAL.model_name, campaign.sample_time, inputs, outputs, fitted.to_structure(),
                        output_filter=fitted.output_filter_)
    d = spec.to_dict()
    for patch, field in (({"order": 0}, "output_filter.order"), ({"cutoff": -1.0}, "output_filter.cutoff"),
                         ({"cutoff": 150.0}, "output_filter.cutoff"), ({"type": "lowpass"}, "output_filter.type"),
                         ({"gain": 2.0}, "output_filter: unknown")):
        bad = {**d, "output_filter": {**d["output_filter"], **patch}}
        with pytest.raises(SpecError, match=field):
            ObserverSpec.from_dict(bad)


@pytest.mark.xfail(strict=True, reason="the 90 % target is not reached yet (see CHANGELOG: the payload and the "
                   "tyres' lateral forces act on the body without showing in strokes and currents)")
def test_each_output_reaches_the_target_on_every_test_experiment(test_fits):
    assert (test_fits.fillna(100.0) >= TARGET).all().all()


def test_spec_predict_equals_the_estimator(fitted, campaign):
    inputs, outputs = ports_of(MODAL)
    spec = ObserverSpec(MODAL.name, MODAL.model_name, campaign.sample_time, inputs, outputs, fitted.to_structure(),
                        output_filter=fitted.output_filter_)
    back = ObserverSpec.from_json(spec.to_json())
    assert back.structure["type"] == "linear"
    assert back.output_filter == OutputFilter(cutoff=DRIFT_CUTOFF)   # first-order 0.02 Hz: offset and drift
    e = list(campaign.split("test"))[0]
    out = predict(back, e)[[p.name for p in outputs]].to_numpy()
    np.testing.assert_allclose(out, fitted.predict(e), rtol=1e-12, atol=1e-12)


def test_the_modal_ceiling_fits_the_plants_own_forces(fmu_dir):
    """``identify.ceiling`` on three short rides with ideal sensors: one row per set of terms, output
    and test experiment; with the suspension forces alone heave is fitted well on a road like the
    training ones; every variant has the same mass here, so knowing it changes nothing."""
    from vsensor.identify.ceiling import OUTPUTS, REFERENCE, SETS, mean_fits, modal_ceiling
    from vsensor.identify.design import Dampers, ExperimentSpec

    def ride(name, split, seed, speed):
        return ExperimentSpec(name, "ride", (("duration", 6.0), ("road_class", "C"), ("seed", seed),
                                             ("speed", speed)), split, ("modal",), ("road",),
                              dampers=Dampers("random", 0.9, 0.4, seed))

    table = modal_ceiling(fmu_dir, [ride("a", "train", 1, 15.0), ride("b", "validation", 2, 25.0),
                                    ride("t", "test", 3, 20.0)], progress=False)
    assert len(table) == (len(SETS) + 1) * len(OUTPUTS)
    means = mean_fits(table)
    print(means.round(1).to_string())
    assert means.loc["suspension", "heave_velocity"] > 80.0
    # the reference: the truth through the skyhook's causal high-pass, scored zero-phase, is no 100 %
    assert 50.0 < means.loc[REFERENCE, "heave_velocity"] < 99.0
    np.testing.assert_allclose(means.loc["suspension + tyre forces, mass known"].to_numpy(),
                               means.loc["suspension + tyre forces"].to_numpy(), rtol=1e-9)
