"""Plant + observer FMU in open loop in the fmpy master (``vsensor.cosim.observer_loop``): the
observer fed live from the plant's sensor outputs reproduces ``predict`` on the logged signals, and
so the identify metrics, on test manoeuvres of the default design; the loop itself is the campaign's
(the logged experiment equals what ``vsensor collect`` stores); a delayed (Jacobi) coupling is the
same observer one step late."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from vsensor.cosim.observer_fmu import example_spec, package
from vsensor.cosim.observer_loop import max_relative_error, one_step_delay, run_open_loop
from vsensor.identify import default_specs
from vsensor.identify.collect import collect
from vsensor.identify.dataset import Dataset
from vsensor.identify.design import default_design
from vsensor.identify.evaluate import comparison, score_table
from vsensor.identify.signals import kind

RTOL = 1e-9
CASES = {  # observer -> test manoeuvres of the default design
    "yaw-rate": ("test_step_80_4", "test_straight_120_rr+0.2%"),
    "modal": ("test_bump_60", "test_ride_C_60"),
    "nsm-example": ("test_reversal_80_4",),
}
DESIGN = {s.name: s for s in default_design()}


@pytest.fixture(scope="module")
def observers(tmp_path_factory):
    out = tmp_path_factory.mktemp("loop_observers")
    made = {}
    for case in CASES:
        spec = example_spec("yaw-rate", "nsm", 5) if case == "nsm-example" else default_specs.load(case)
        made[case] = (spec, package(spec, out / case / f"{spec.model_name}.fmu"))
    return made


@pytest.mark.parametrize("case, experiment", [(c, e) for c, es in CASES.items() for e in es])
def test_open_loop_observer_equals_predict_and_the_identify_metrics(case, experiment, observers, fmu_dir, tmp_path):
    spec, fmu = observers[case]
    run = run_open_loop(DESIGN[experiment], spec, fmu, fmu_dir, tmp_path / "tables")
    err = max_relative_error(run, spec)
    print(f"{case} {experiment}: max relative error FMU in the loop vs predict {err}")
    assert max(err.values()) <= RTOL, err
    assert np.array_equal(run.fmu["valid"].to_numpy(bool), run.reference["valid"].to_numpy(bool))
    # the identify metrics of the in-loop FMU are those of predict on the logged signals
    k = kind(spec.sensor)
    outs = [p.name for p in spec.outputs]
    table = score_table({"fmu": lambda e: run.fmu[outs].to_numpy(), "predict": lambda e: run.reference[outs].to_numpy()},
                        Dataset((run.experiment,)), k)
    comp = comparison(table, "truth").set_index(["estimator", "output"])
    print(comp.round(4).to_string())
    for col in ("rms", "max", "peak_error", "mean_straight", "delay", "fit_min"):
        a, b = comp.loc["fmu"][col].to_numpy(float), comp.loc["predict"][col].to_numpy(float)
        assert np.allclose(a, b, rtol=1e-6, atol=1e-9, equal_nan=True), (col, a, b)


def test_the_observer_does_not_change_the_loop(observers, fmu_dir, tmp_path):
    """With the observer attached, the logged experiment is the one ``vsensor collect`` stores."""
    spec, fmu = observers["yaw-rate"]
    name = "test_step_80_4"
    run = run_open_loop(DESIGN[name], spec, fmu, fmu_dir, tmp_path / "tables")
    stored = next(iter(collect(tmp_path / "data", fmu_dir, [DESIGN[name]], progress=False).dataset))
    cols = [c for c in stored.data.columns if c in run.experiment.data.columns]
    assert len(cols) > 40
    pd.testing.assert_frame_equal(run.experiment.data[cols], stored.data[cols], check_exact=True)


def test_a_delayed_coupling_is_one_step_late(observers, fmu_dir, tmp_path):
    """A Jacobi master feeds the observer the outputs of the previous communication point (and 0
    over the first step): its estimates are predict's one step late, once the start is forgotten."""
    spec, fmu = observers["nsm-example"]
    run = run_open_loop(DESIGN["test_reversal_80_4"], spec, fmu, fmu_dir, tmp_path / "tables", coupling="jacobi")
    now, early = one_step_delay(run, spec, skip=200)
    print(f"jacobi: max relative error as run {now:.3g}, one step earlier {early:.3g}")
    assert early <= RTOL < now
