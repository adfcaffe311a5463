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
from vsensor.identify.modal import ModalBandDVS, band_features
from vsensor.identify.output_filter import OutputFilter
from vsensor.identify.signals import MODAL
from vsensor.identify.spec import ObserverSpec, ports_of, predict
from vsensor.identify import select

TARGET = 90.0
"""The issue's target: fit >= 90 % for each output on held-out roads and bumps."""
#: what the structure reaches on the campaign's test experiments (mean over them), less a margin:
#: a regression of the estimator fails here
FLOOR = {"heave_velocity_virtual": 79.0, "roll_rate_virtual": 50.0, "pitch_rate_virtual": 78.0}


@pytest.fixture(scope="module")
def campaign(fmu_dir, tmp_path_factory):
    design = [s for s in default_design() if "modal" in s.sensors]
    return collect(tmp_path_factory.mktemp("modal_campaign"), fmu_dir, design, progress=False).dataset


@pytest.fixture(scope="module")
def fitted(campaign):
    return ModalBandDVS().fit(campaign.split("train", "validation"), MODAL)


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
    # per corner: stroke, stroke rate and 6 sources x 5 time constants
    assert len(regressor) == 4 * (2 + 6 * 5)


def _validation_score(estimator, validation) -> float:
    """Mean over outputs of the high-passed validation RMS error over the RMS of z (select's criterion)."""
    e = np.vstack(select.validation_errors(estimator, validation, MODAL))
    z = np.vstack([e_.data[[p.column for p in MODAL.z]].to_numpy() for e_ in validation])
    return float(np.mean(np.sqrt(np.mean(e ** 2, axis=0)) / z.std(axis=0)))


def test_beats_the_plain_linear_form_on_validation(fitted, campaign):
    data = campaign.split("train", "validation")
    val = data.split("validation")
    plain = LinearDVS(10, 10, "raw", stride=2).fit(data, MODAL)
    band, raw = _validation_score(fitted, val), _validation_score(plain, val)
    print("validation score band", band, "plain", raw, "validation fit per output", fitted.validation_fit_)
    assert band < 0.6 * raw


def test_test_fit_stays_above_its_floor(test_fits):
    mean = test_fits.mean()
    print("mean test fit", mean.round(1).to_dict())
    for output, floor in FLOOR.items():
        assert mean[output] >= floor, (output, mean[output])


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
    assert back.output_filter == OutputFilter()          # the skyhook's first-order 0.2 Hz high-pass
    e = list(campaign.split("test"))[0]
    out = predict(back, e)[[p.name for p in outputs]].to_numpy()
    np.testing.assert_allclose(out, fitted.predict(e), rtol=1e-12, atol=1e-12)
