"""The observer specs shipped with vsensor (``vsensor.identify.default_specs``) against the CURRENT
plant: the held-out test manoeuvres of the default design, collected fresh from today's
VehiclePlant and scored with ``predict`` against the plant's truth, must give the figures recorded
when the specs were identified (so they cannot go stale: a change to the plant or to the
identification that leaves them behind fails here; regenerate them with
``python -m vsensor.identify.default_specs --data DIR``), and are scored against the identify
issue's targets within a stated margin (strict xfail where the identification itself misses them).

``vsensor build`` makes YawRateObserver.fmu and ModalVelocityObserver.fmu from them.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from vsensor.cli import main
from vsensor.cosim.observer_run import run
from vsensor.identify import default_specs
from vsensor.identify.collect import collect
from vsensor.identify.design import default_design
from vsensor.identify.frontend import port_matrix
from vsensor.identify.signals import MODAL, YAW_RATE, YAW_RATE_NO_AY
from vsensor.identify.spec import predict

#: The identify issue's targets on held-out test experiments (against the plant's truth).
YAW_TARGETS = {"rms": 0.5,            # deg/s
               "peak_error": 5.0,     # % at the yaw-rate peaks of step, reversal, sine with dwell
               "mean_straight": 1.0,  # deg/s, straight at 120 km/h, also with a 0.2 % rear radius mismatch
               "delay": 1.0}          # samples
NO_AY_FACTOR = 1.5                    # y = []: within 1.5 x of each yaw-rate figure
MODAL_FIT = 90.0                      # %, each output, on held-out roads and bumps
MARGIN = 2.0
"""The shipped specs must stay within MARGIN x each target's allowance (errors at most MARGIN x the
target, modal fit error 100 - fit at most MARGIN x (100 - 90) %): a spec identified by the default
campaign on the plant of its day keeps working, one that has gone stale by more fails. The tighter
targets themselves are the identification's business (its own tests and the evaluate report)."""

STALE = {"rms": 1.10, "max": 1.25, "peak_error": 1.25, "mean_straight": 1.25}
"""Fresh figures at most these factors of the recorded ones (plus STALE_ABS) and the modal fit within
STALE_FIT points: the plant is deterministic, so an unchanged plant reproduces the record."""
STALE_ABS = {"rms": 0.02, "max": 0.1, "peak_error": 0.5, "mean_straight": 0.05}
STALE_FIT = 3.0
#: sensors whose identification misses the targets (with the margin): see the identify issue's note
BELOW_TARGET = {YAW_RATE_NO_AY.name: "the y = [] sensor's peak error in impulsive manoeuvres",
                MODAL.name: "the modal fit (payload and tyre lateral forces act on the body unseen by strokes and currents)"}


def thresholds(sensor: str) -> dict[str, float]:
    """The upper limit of each comparison figure (lower limit for the modal ``fit_min``)."""
    if sensor == MODAL.name:
        return {"fit_min": 100.0 - MARGIN * (100.0 - MODAL_FIT)}
    factor = NO_AY_FACTOR if sensor == YAW_RATE_NO_AY.name else 1.0
    return {k: MARGIN * factor * v for k, v in YAW_TARGETS.items()}


@pytest.fixture(scope="module")
def fresh(fmu_dir, tmp_path_factory):
    """The test manoeuvres, collected now from the current plant."""
    names = {n for v in default_specs.TESTS.values() for n in v}
    design = [s for s in default_design() if s.name in names]
    assert {s.name for s in design} == names
    res = collect(tmp_path_factory.mktemp("fresh"), fmu_dir, design, progress=False)
    assert not res.failed, res.failed
    return res.dataset


def _fresh_scores(sensor: str, fresh) -> pd.DataFrame:
    spec = default_specs.load(sensor)
    assert spec.sensor == sensor and spec.sample_time == pytest.approx(fresh.sample_time)
    comp = default_specs.score(spec, fresh)
    print(f"\n{sensor} ({spec.selection.get('selected')}) on the fresh test experiments:\n"
          + comp.drop(columns=["estimator"]).round(3).to_string())
    return comp


@pytest.mark.parametrize("sensor", [YAW_RATE.name, YAW_RATE_NO_AY.name, MODAL.name])
def test_shipped_spec_has_not_gone_stale(sensor, fresh):
    comp = _fresh_scores(sensor, fresh).set_index("output")
    rec = default_specs.recorded_scores(sensor).set_index("output")
    assert list(comp.index) == list(rec.index)
    for output, row in rec.iterrows():
        got = comp.loc[output]
        if sensor == MODAL.name:
            assert got["fit_min"] >= row["fit_min"] - STALE_FIT, f"{sensor} {output}: fit_min {got['fit_min']:.2f} " \
                f"against {row['fit_min']:.2f} recorded"
            continue
        for k, factor in STALE.items():
            limit = factor * abs(row[k]) + STALE_ABS[k]
            assert abs(got[k]) <= limit, f"{sensor} {output}: {k} = {got[k]:.3f}, recorded {row[k]:.3f} (limit {limit:.3f})"


@pytest.mark.parametrize("sensor", [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=f"below target: {BELOW_TARGET[n]}"))
    if n in BELOW_TARGET else n for n in (YAW_RATE.name, YAW_RATE_NO_AY.name, MODAL.name)])
def test_shipped_spec_meets_the_targets_on_the_current_plant(sensor, fresh):
    comp = _fresh_scores(sensor, fresh)
    for k, limit in thresholds(sensor).items():
        for _, row in comp.iterrows():
            got = row[k]
            ok = got >= limit if k == "fit_min" else abs(got) <= limit
            assert ok, f"{sensor} {row['output']}: {k} = {got:.3f}, limit {limit:.3f} (target with margin {MARGIN})"


def test_vsensor_build_makes_the_observers_from_the_shipped_specs(tmp_path, fresh, capsys):
    out = tmp_path / "fmus"
    assert main(["build", "--out", str(out), "--fmu", "YawRateObserver", "--fmu", "ModalVelocityObserver"]) == 0
    assert "YawRateObserver" in capsys.readouterr().out
    for name, kind in default_specs.FMUS.items():
        fmu = out / f"{name}.fmu"
        assert validate_fmu(str(fmu)) == []
        spec = default_specs.for_fmu(name)
        md = read_model_description(str(fmu))
        assert md.modelName == name and [v.name for v in md.modelVariables if v.causality == "input"] == \
            [p.name for p in spec.inputs]
        # the FMU works: it equals predict on a fresh experiment
        e = next(iter(fresh.tagged("modal" if kind is MODAL else "yaw-rate").split("test")))
        x = port_matrix(e, [p.name for p in spec.inputs], [p.column for p in spec.inputs])[:801]
        _, got, _ = run(fmu, x, spec.sample_time, 1)
        ref = predict(spec, pd.DataFrame(x, columns=[p.name for p in spec.inputs]))
        want = ref[[p.name for p in spec.outputs] + list(spec.bound_names)].to_numpy()
        assert np.max(np.abs(got - want) / np.maximum(np.abs(want).max(axis=0), 1e-300)) <= 1e-9
    # reused while unchanged
    assert main(["build", "--out", str(out), "--fmu", "YawRateObserver"]) == 0
    assert "reused YawRateObserver" in capsys.readouterr().out
