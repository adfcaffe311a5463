"""The skyhook on the modal virtual sensor in the closed vehicle loop: the SkyhookController in
external mode fed by a real ModalVelocityObserver FMU (four strokes, four currents), against the same
skyhook on its five accelerometers; every ride figure (RMS heave velocity, roll and pitch rate, Wk
comfort, dynamic tyre load) of the virtual skyhook within 5 % of the accelerometer skyhook's. In
mode external the skyhook runs with its calibration (cosim.vehicle.EXTERNAL_SKYHOOK: the stroke
velocities by the alpha-beta tracker); without it the heave over the one-sided pothole is not within
(both without the impact gains, as the calibration was chosen; with them the pothole is a known gap).

The observer is identified here from the modal experiments of the quick campaign (collected on the
plant; train and validation splits) with the modal-band structure. The skyhook passes the external
velocities through its leaky integrators' 0.2 Hz high-pass (external_highpass, the default), as its
accelerometer estimate; without it the observer's low-frequency error (the fit leaves it to that
high-pass) reaches the law and the virtual skyhook leaves the band, which shows the test can fail."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from vsensor.cosim import ride_study as rs
from vsensor.cosim.vehicle import Observers, SkyhookMode

TOLERANCE = 0.05
CASES = {"C 80": lambda: rs.road_case("C", 80.0), "pothole": rs.pothole_case}


def _observer(data, out: Path) -> Observers:
    from vsensor.cosim.observer_fmu import package
    from vsensor.identify.modal import ModalBandDVS
    from vsensor.identify.select import Candidate, identify
    from vsensor.identify.signals import MODAL
    cand = Candidate("linear modal-band", "linear", {}, ModalBandDVS)
    spec = identify(MODAL, data, candidates=[cand], progress=False)
    package(spec, out / "ModalVelocityObserver.fmu")
    return Observers.from_dir(out)


@pytest.fixture(scope="module")
def observers(loop_fmus, tmp_path_factory) -> Observers:
    from vsensor.identify.collect import collect
    from vsensor.identify.design import default_design
    design = [e for e in default_design(quick=True) if "modal" in e.sensors and e.split != "test"]
    data = collect(tmp_path_factory.mktemp("modal_data"), loop_fmus, design, progress=False).dataset
    return _observer(data, tmp_path_factory.mktemp("observer"))


def _agreement(case: rs.RideCase, loop_fmus: Path, tmp_path: Path, observers: Observers,
               tolerance: float, virtual: dict | None = None, both: dict | None = None) -> pd.DataFrame:
    """The virtual skyhook (``virtual`` on top of ``both``) against the accelerometer one (``both``)."""
    both = both or {}
    settings = [rs.Setting("skyhook", skyhook=both),
                rs.Setting("virtual skyhook", SkyhookMode.EXTERNAL, {**both, **(virtual or {})}, observers)]
    df = rs.study(case, loop_fmus, tmp_path, settings, currents=(), progress=False)
    agree = rs.agreement(df, "virtual skyhook", "skyhook", tolerance)
    with pd.option_context("display.width", 200, "display.float_format", "{:.4g}".format):
        print(f"\n{df.to_string(index=False)}\n{agree.to_string(index=False)}")
    return agree


@pytest.mark.parametrize("name", ["C 80", pytest.param("pothole", marks=pytest.mark.xfail(
    strict=True, reason="known gap: with the impact gains the accelerometer skyhook holds the body "
    "over the pothole better than the virtual one, whose estimate errs most at the impact (here its "
    "heave about 1.09 x the accelerometer skyhook's)"))])
def test_virtual_skyhook_within_5_percent_of_the_accelerometer_skyhook(name, loop_fmus, observers, tmp_path):
    agree = _agreement(CASES[name](), loop_fmus, tmp_path, observers, TOLERANCE)
    assert agree["within"].all(), agree.to_dict("records")


def test_without_its_calibration_the_virtual_skyhook_leaves_the_band_over_the_pothole(loop_fmus, observers, tmp_path):
    """Both skyhooks without the impact gains (impact_crest_factor 0, as the calibration was chosen):
    over the pothole the virtual one with its calibration is within 5 % of the accelerometer one, with
    the accelerometer skyhook's stroke velocities (the filtered difference) it is not."""
    plain = {"impact_crest_factor": 0.0}
    ok = _agreement(CASES["pothole"](), loop_fmus, tmp_path / "calibrated", observers, TOLERANCE, both=plain)
    agree = _agreement(CASES["pothole"](), loop_fmus, tmp_path / "plain", observers, TOLERANCE,
                       {"stroke_tracker_acceleration": 0.0}, both=plain)
    assert ok["within"].all(), ok.to_dict("records")
    assert not agree["within"].all()
    assert agree["heave_velocity_ratio"].iloc[0] > 1.0 + TOLERANCE
