"""Direct virtual sensors: the linear, recursive and speed-scheduled structures, the on-line wheel-radius
correction, the observer spec and its reference ``predict``, and the selection (on small synthetic data)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from scipy import signal

from vsensor.identify import corrections as corr
from vsensor.identify import select
from vsensor.identify.dataset import Dataset, Experiment
from vsensor.identify.linear import LinearDVS
from vsensor.identify.ridge import Moments, fit as ridge_fit
from vsensor.identify.signals import YAW_RATE, YAW_RATE_NO_AY
from vsensor.identify.spec import ObserverSpec, SpecError, predict
from vsensor.identify.structures import from_structure

H = 0.005
COLUMNS = ["steering_wheel_angle_sensor", "wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr",
           "ay_sensor"]
UNITS = {"time": "s", "steering_wheel_angle_sensor": "rad", "wheel_speed_fl": "rad/s", "wheel_speed_fr": "rad/s",
         "wheel_speed_rl": "rad/s", "wheel_speed_rr": "rad/s", "ay_sensor": "m/s2", "yaw_rate_sensor": "rad/s",
         "yaw_rate": "rad/s"}


def _inputs(n: int, seed: int, speed: float = 25.0) -> pd.DataFrame:
    """Band-limited random steering and the wheel speeds and ay of a car turning with it."""
    rng = np.random.default_rng(seed)
    b, a = signal.butter(2, 2.0, fs=1 / H)
    steer = signal.lfilter(b, a, rng.normal(0, 1.0, n))
    r = signal.lfilter(*signal.butter(1, 1.5, fs=1 / H), 0.3 * steer)
    v = speed + signal.lfilter(b, a, rng.normal(0, 3.0, n))
    w = v / 0.3
    dw = 0.75 * r / 0.3
    return pd.DataFrame({"time": H * np.arange(n), "steering_wheel_angle_sensor": steer,
                         "wheel_speed_fl": w - 1.1 * dw + rng.normal(0, 0.02, n), "wheel_speed_fr": w + 1.1 * dw + rng.normal(0, 0.02, n),
                         "wheel_speed_rl": w - dw + rng.normal(0, 0.02, n), "wheel_speed_rr": w + dw + rng.normal(0, 0.02, n), "ay_sensor": v * r + rng.normal(0, 0.05, n), "yaw_rate": r})


def _experiment(name: str, split: str, data: pd.DataFrame) -> Experiment:
    return Experiment(name, data, split, H, {c: UNITS[c] for c in data.columns}, {"manoeuvre": "synthetic"},
                      tags=("yaw-rate",))


def _known_linear(n: int = 1500, seed: int = 0) -> tuple[Dataset, np.ndarray]:
    """Experiments whose yaw-rate sensor is an exact linear map of the inputs lagged 2 samples (in the
    order of the sensor's inputs: steering, four wheel speeds, ay)."""
    rng = np.random.default_rng(99)
    theta = rng.normal(0, 0.02, 6 * 3)
    exps = []
    for i, split in enumerate(("train", "train", "validation")):
        d = _inputs(n, seed + i)
        lagged = np.hstack([np.column_stack([np.r_[np.repeat(x[:1], k), x[:len(x) - k]] for k in range(3)])
                            for x in (d[c].to_numpy() for c in COLUMNS)])
        d["yaw_rate_sensor"] = lagged @ theta + 0.01
        exps.append(_experiment(f"e{i}", split, d))
    return Dataset(tuple(exps)), theta


def test_linear_recovers_known_coefficients():
    ds, theta = _known_linear()
    m = LinearDVS(nu=2, ny=2, alphas=(1e-12,)).fit(ds, YAW_RATE)
    assert m.frontend_.width == theta.size
    beta = (m.coef_ / m.frontend_.scale)[0]
    np.testing.assert_allclose(beta, theta, rtol=1e-5, atol=1e-7)
    assert m.intercept_[0] - m.frontend_.mean @ beta == pytest.approx(0.01, abs=1e-6)
    assert m.validation_rms_[0] < 1e-5     # from the moments: rounding of sums of squares


def test_ridge_picks_regularisation_on_validation():
    """Noisy target, many useless regressors: validation chooses a non-trivial alpha."""
    rng = np.random.default_rng(3)
    x, xv = rng.normal(size=(60, 40)), rng.normal(size=(2000, 40))
    beta = np.r_[1.0, np.zeros(39)]
    z, zv = x @ beta + rng.normal(0, 1, 60), xv @ beta + rng.normal(0, 1, 2000)
    r = ridge_fit(Moments.of(x, z[:, None]), Moments.of(xv, zv[:, None]), alphas=(1e-8, 1e-2, 1e-1, 1.0, 10.0))
    assert r.alpha[0] > 1e-8
    free = ridge_fit(Moments.of(x, z[:, None]), alphas=(1e-8,))
    assert Moments.of(xv, zv[:, None]).sse(r.augmented())[0] < Moments.of(xv, zv[:, None]).sse(free.augmented())[0]


@pytest.mark.parametrize("features", ["raw", "yaw"])
def test_structure_round_trip_predicts_identically(features):
    ds, _ = _known_linear(n=600)
    m = LinearDVS(nu=3, ny=1, features=features).fit(ds, YAW_RATE_NO_AY)
    back = from_structure(json.loads(json.dumps(m.to_structure())))
    e = ds["e2"]
    np.testing.assert_array_equal(back.predict(e), m.predict(e))


def _straight(n: int, rr_factor: float, seed: int = 5, speed: float = 120 / 3.6) -> pd.DataFrame:
    """Straight driving at ``speed`` with the right rear tyre's radius ``rr_factor`` times the others'
    (its wheel turns that much slower), speed noise and 0.03 rad/s quantisation."""
    rng = np.random.default_rng(seed)
    v = speed + np.cumsum(rng.normal(0, 0.002, n))
    w = np.column_stack([v / 0.3] * 4) / np.array([1.0, 1.0, 1.0, rr_factor])
    w = np.round((w + rng.normal(0, 0.02, w.shape)) / 0.03) * 0.03
    d = pd.DataFrame({"time": H * np.arange(n), "steering_wheel_angle_sensor": rng.normal(0, 0.002, n),
                      "wheel_speed_fl": w[:, 0], "wheel_speed_fr": w[:, 1], "wheel_speed_rl": w[:, 2],
                      "wheel_speed_rr": w[:, 3], "ay_sensor": rng.normal(0, 0.05, n)})
    return d


PORTS = ["steering_wheel_angle", "wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr", "ay"]


def test_radius_correction_converges_on_a_straight_run():
    c = corr.WheelRadiusCorrection()
    d = _straight(2000, 1.002)
    x = d[COLUMNS].to_numpy()
    s = c.factors(x, PORTS, H)
    assert np.all(s[: int(c.hold / H) - 1] == 1.0)        # nothing learnt before the hold time
    final = s[-1]
    print("learnt factors after 10 s:", final)
    # the right rear wheel turns 0.2 % slower than the left: its factor ~ 1.001, the left's ~ 0.999
    assert final[3] / final[2] == pytest.approx(1.002, abs=2e-4)
    assert final[1] / final[0] == pytest.approx(1.0, abs=2e-4)
    y = c.apply(x, PORTS, H)
    kin = 0.3 * (y[:, 4] - y[:, 3]) / 1.5
    assert abs(np.mean(kin[-400:])) < np.deg2rad(0.2)     # was 2.5 deg/s of kinematic yaw rate
    assert abs(np.mean(0.3 * (x[-400:, 4] - x[-400:, 3]) / 1.5)) > np.deg2rad(2.0)


def test_radius_correction_vectorised_equals_the_recursion():
    c = corr.WheelRadiusCorrection(hold=0.2, time_constant=0.3)
    d = _straight(600, 1.003)
    d.loc[200:260, "steering_wheel_angle_sensor"] = 0.1          # a steering input stops the learning
    d.loc[400:420, "wheel_speed_rl"] *= 0.95                      # a slipping wheel too
    x = d[COLUMNS].to_numpy()
    state: dict = {}
    rows = np.vstack([corr.step(c, state, row, PORTS, H) for row in x])
    np.testing.assert_allclose(c.apply(x, PORTS, H), rows, rtol=1e-12)
    g = c.condition(x, PORTS, H)
    assert not g[200:260 + int(0.2 / H)].any() and not g[400:421].any() and g[-50:].all()


def test_radius_correction_refuses_bad_parameters():
    with pytest.raises(corr.CorrectionError, match="time_constant"):
        corr.WheelRadiusCorrection(time_constant=0.0)
    with pytest.raises(corr.CorrectionError, match=r"corrections\[0\].speed_min: must be a number"):
        corr.from_dict({"type": "wheel_radius", "speed_min": "fast"}, "corrections[0]")


def _small_dataset() -> Dataset:
    exps = []
    for i, split in enumerate(("train", "train", "train", "validation", "validation")):
        d = _inputs(800, 10 + i)
        d["yaw_rate_sensor"] = d["yaw_rate"] + np.random.default_rng(i).normal(0, 0.005, len(d))
        exps.append(_experiment(f"run{i}", split, d))
    return Dataset(tuple(exps))


@pytest.fixture(scope="module")
def small_spec() -> ObserverSpec:
    cands = select.linear_candidates(YAW_RATE, orders=(2, 4))
    return select.identify(YAW_RATE, _small_dataset(), candidates=cands, progress=False)


def test_identify_selects_by_validation_and_keeps_the_table(small_spec):
    rows = small_spec.selection["candidates"]
    assert len(rows) == 4
    assert rows[0]["label"] == small_spec.selection["selected"]
    assert rows[0]["score"] == min(r["score"] for r in rows)
    table = select.candidate_table(small_spec)
    print(table.to_string())
    assert list(table["label"]) == [r["label"] for r in rows]
    assert small_spec.bound.value[0] > 0 and small_spec.training["duration"]["validation"] > 0
    assert {e["split"] for e in small_spec.training["experiments"]} == {"train", "validation"}


def _with_states(dataset: Dataset) -> Dataset:
    """The experiments with the development sensors the state-space form takes as its states."""
    out = []
    for e in dataset:
        d = e.data.copy()
        rng = np.random.default_rng(len(d))
        d["sideslip_sensor"] = signal.lfilter([0.02], [1.0, -0.98], d["ay_sensor"]) * 0.01 + rng.normal(0, 1e-4, len(d))
        d["ay_front_sensor"] = d["ay_sensor"] + rng.normal(0, 0.05, len(d))
        d["ay_rear_sensor"] = d["ay_sensor"] + rng.normal(0, 0.05, len(d))
        units = {**e.units, "sideslip_sensor": "rad", "ay_front_sensor": "m/s2", "ay_rear_sensor": "m/s2"}
        out.append(Experiment(e.name, d, e.split, e.sample_time, units, e.scenario, tags=e.tags))
    return Dataset(tuple(out))


def test_candidates_fitted_in_worker_processes_score_as_here():
    """score_candidates in two forked workers gives the estimators and scores it gives here, in the
    order of the candidates (the state-space estimator among them, which comes back without its
    python-control systems)."""
    data = _with_states(_small_dataset())
    cands = select.linear_candidates(YAW_RATE, orders=(2, 4)) + select.statespace_candidates((1,))
    val = np.vstack([select.target(e, YAW_RATE) for e in data.split("validation")])
    zscale = val.std(axis=0)
    here = select.score_candidates(cands, data, YAW_RATE, zscale, workers=1, progress=False)
    there = select.score_candidates(cands, data, YAW_RATE, zscale, workers=2, progress=False)
    assert [s.candidate.label for s in there] == [c.label for c in cands]
    for a, b in zip(here, there):
        print(f"{a.candidate.label}: {a.score:.6f} here, {b.score:.6f} in a worker {b.error}")
        assert a.error == b.error == "" and a.score == b.score and b.estimator is not None
        e = data.split("validation").experiments[0]
        np.testing.assert_array_equal(a.estimator.predict(e), b.estimator.predict(e))
        assert b.estimator.n_parameters == a.estimator.n_parameters > 0


def test_identify_structures_gives_the_best_of_each_other_structure():
    """Beside the selected spec, the best candidate of each other structure type, described as the
    selected one is and naming itself and the selection."""
    cands = (select.linear_candidates(YAW_RATE, orders=(2, 4)) + select.statespace_candidates((1,))
             + select.recursive_candidates(((2, 1),), max_nfev=2, stride=4, features="yaw"))
    spec, others = select.identify_structures(YAW_RATE, _with_states(_small_dataset()), candidates=cands,
                                              progress=False, workers=1)
    rows = {r["label"]: r for r in spec.selection["candidates"]}
    chosen = rows[spec.selection["selected"]]["structure"]
    print({label: (r["structure"], r["score"], r["error"][:60]) for label, r in rows.items()})
    assert all(r["score"] is not None for r in rows.values())
    assert set(others) == {"linear", "statespace", "recursive"} - {chosen} and len(others) == 2
    for structure, alt in others.items():
        label = alt.selection["selected"]
        assert alt.structure["type"] == structure == rows[label]["structure"]
        best_of_type = min((r for r in rows.values() if r["structure"] == structure), key=lambda r: r["score"])
        assert label == best_of_type["label"] and spec.selection["selected"] in alt.selection["note"]
        assert alt.selection["candidates"] == spec.selection["candidates"] and alt.bound.value[0] > 0
        assert ObserverSpec.from_json(alt.to_json()).structure == alt.structure


def test_the_default_search_holds_every_structure_and_the_candidates_it_had():
    """Linear, LPV, recursive, state-space and NSM forms are each fitted and scored (yaw rate; the modal
    sensor has no states measured in development, so no state-space form), beside the candidates the
    shipped specs were selected from, so their selection stands."""
    from vsensor.identify.default_specs import FOLDER
    from vsensor.identify.signals import MODAL, YAW_RATE_NO_AY
    for kind in (YAW_RATE, YAW_RATE_NO_AY, MODAL):
        cands = select.default_candidates(kind)
        want = {"linear", "recursive", "nsm"} | ({"lpv", "statespace"} if kind is not MODAL else set())
        assert {c.structure for c in cands} == want
        labels = [c.label for c in cands]
        assert len(set(labels)) == len(labels)
        shipped = ObserverSpec.load(FOLDER / f"{kind.name}.json")
        assert {r["label"] for r in shipped.selection["candidates"]} == set(labels)
        assert shipped.selection["selected"] in labels


def test_spec_json_round_trip_predicts_identically(small_spec, tmp_path):
    path = small_spec.save(tmp_path / "spec.json")
    back = ObserverSpec.load(path)
    assert back.to_dict() == json.loads(small_spec.to_json())
    data = _inputs(500, 77)
    a, b = predict(small_spec, data), predict(back, data)
    pd.testing.assert_frame_equal(a, b)
    assert list(a.columns) == ["time", "yaw_rate_virtual", "yaw_rate_bound", "valid"]
    assert a.attrs["units"]["yaw_rate_virtual"] == "rad/s"
    assert a["valid"].all()
    err = a["yaw_rate_virtual"].to_numpy() - data["yaw_rate"].to_numpy()
    assert np.sqrt(np.mean(err[100:] ** 2)) < 0.02


def test_predict_flags_inputs_outside_the_domain(small_spec):
    data = _inputs(400, 78)
    data.loc[200:, "steering_wheel_angle_sensor"] = 5.0          # far beyond any training steering
    out = predict(small_spec, data)
    assert out["valid"][:150].all() and not out["valid"][200:].any()


def test_predict_reads_port_names_or_columns_and_names_a_missing_one(small_spec):
    data = _inputs(300, 79)
    renamed = data.rename(columns={"steering_wheel_angle_sensor": "steering_wheel_angle", "ay_sensor": "ay"})
    pd.testing.assert_frame_equal(predict(small_spec, data), predict(small_spec, renamed))
    with pytest.raises(ValueError, match="'ay'"):
        predict(small_spec, data.drop(columns=["ay_sensor"]))


@pytest.mark.parametrize("path, value, message", [
    (("format",), "other", "format"),
    (("version",), 99, "version"),
    (("sample_time",), "5 ms", "sample_time"),
    (("inputs", 0, "unit"), 3, r"inputs\[0\].unit"),
    (("inputs", 1, "min"), "low", r"inputs\[1\].min"),
    (("outputs",), [], "outputs"),
    (("corrections", 0, "time_constant"), -1.0, "time_constant"),
    (("corrections", 0, "type"), "magic", r"corrections\[0\].type"),
    (("structure", "type"), "os.system", "structure.type"),
    (("structure", "coefficients"), [[1.0]], r"structure.coefficients\[0\]"),
    (("structure", "lags"), "many", "structure.lags"),
    (("structure", "features", 0, "op"), "eval", "op 'eval'"),
    (("structure", "normalisation", "scale"), [0.0], "structure.normalisation.scale"),
    (("domain", "min"), [0.0], "domain.min"),
    (("domain", "names", 0), "no_such_feature", "domain.names: 'no_such_feature'"),
    (("bound", "value"), [-1.0], "bound.value"),
])
def test_malformed_spec_errors_name_the_field(small_spec, path, value, message):
    d = json.loads(small_spec.to_json())
    node = d
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(SpecError, match=message):
        ObserverSpec.from_json(json.dumps(d))


def test_spec_refuses_non_json_and_nan():
    with pytest.raises(SpecError, match="JSON"):
        ObserverSpec.from_json("{not json")
    with pytest.raises(SpecError, match="NaN"):
        ObserverSpec.from_json('{"format": NaN}')


def _arx_dataset(a: tuple[float, ...], noise: float, n: int = 1500) -> tuple[Dataset, np.ndarray]:
    """Output-error system: zhat_t = sum_j a_j zhat_{t-j} + theta . [steer_t, w_fl_t, ...] + 0.02, z = zhat + noise."""
    theta = np.array([0.05, 0.004, -0.003, 0.002, -0.001])
    den = np.r_[1.0, -np.asarray(a)]
    exps = []
    for i, split in enumerate(("train", "train", "validation")):
        d = _inputs(n, 40 + i)
        x = d[COLUMNS[:5]].to_numpy() @ theta + 0.02
        zi = signal.lfilter_zi([1.0], den) * x[0]
        zt = signal.lfilter([1.0], den, x, zi=zi)[0]
        d["yaw_rate_sensor"] = zt + np.random.default_rng(i).normal(0, noise, n)
        d["yaw_rate"] = zt
        exps.append(_experiment(f"arx{i}", split, d))
    return Dataset(tuple(exps)), theta


def test_recursive_form_recovers_a_known_output_error_system():
    from vsensor.identify.recursive import RecursiveDVS
    ds, theta = _arx_dataset((1.2, -0.5), noise=0.002)
    m = RecursiveDVS(nu=0, ny=0, nz=2, alphas=(1e-10,), stride=1, max_nfev=30).fit(ds, YAW_RATE_NO_AY)
    ee = RecursiveDVS(nu=0, ny=0, nz=2, alphas=(1e-10,), output_error=False).fit(ds, YAW_RATE_NO_AY)
    print("ar, output error:", m.ar_[0], "equation error:", ee.ar_[0], "poles:", m.poles()[0])
    np.testing.assert_allclose(m.ar_[0], [1.2, -0.5], atol=0.05)
    assert np.max(np.abs(ee.ar_[0] - [1.2, -0.5])) > 0.2      # equation error is biased by the noise on z
    assert (m.coef_ / m.frontend_.scale)[0, 0] == pytest.approx(theta[0], rel=0.05)   # steering
    assert np.all(np.abs(m.poles()[0]) < 1)
    e = ds["arx2"]
    err = m.predict(e)[:, 0] - e.column("yaw_rate")
    assert np.sqrt(np.mean(err ** 2)) < 0.1 * np.std(e.column("yaw_rate"))
    back = from_structure(json.loads(json.dumps(m.to_structure())))
    np.testing.assert_array_equal(back.predict(e), m.predict(e))


def test_recursive_refuses_an_unstable_structure():
    from vsensor.identify.recursive import RecursiveDVS
    ds, _ = _arx_dataset((0.5,), noise=0.0, n=400)
    s = RecursiveDVS(nu=1, ny=0, nz=1, max_nfev=3).fit(ds, YAW_RATE_NO_AY).to_structure()
    s["ar"] = [[1.01]]
    with pytest.raises(ValueError, match=r"structure.ar\[0\]: the autoregressive part is unstable"):
        from_structure(s)


def test_lpv_recovers_speed_dependent_coefficients():
    """z = (0.2 + 0.01 v) steer: coefficients affine in speed, which the linear form cannot express."""
    from vsensor.identify.lpv import LpvDVS
    exps = []
    for i, (split, v) in enumerate([("train", 15.0), ("train", 35.0), ("train", 25.0), ("validation", 30.0)]):
        d = _inputs(800, 60 + i, speed=v)
        speed = 0.15 * (d["wheel_speed_rl"] + d["wheel_speed_rr"])
        d["yaw_rate_sensor"] = (0.2 + 0.01 * speed) * d["steering_wheel_angle_sensor"]
        exps.append(_experiment(f"v{i}", split, d))
    ds = Dataset(tuple(exps))
    lpv = LpvDVS(nu=0, ny=0, schedules=(("speed", (10.0, 40.0)),), alphas=(1e-10,)).fit(ds, YAW_RATE_NO_AY)
    lin = LinearDVS(nu=0, ny=0, alphas=(1e-10,)).fit(ds, YAW_RATE_NO_AY)
    e = ds["v3"]
    z = e.column("yaw_rate_sensor")
    e_lpv = np.sqrt(np.mean((lpv.predict(e)[:, 0] - z) ** 2))
    e_lin = np.sqrt(np.mean((lin.predict(e)[:, 0] - z) ** 2))
    print(f"validation RMS: lpv {e_lpv:.2e}, linear {e_lin:.2e}")
    assert e_lpv < 1e-4 * np.std(z) and e_lin > 10 * e_lpv
    back = from_structure(json.loads(json.dumps(lpv.to_structure())))
    np.testing.assert_allclose(back.predict(e), lpv.predict(e), rtol=0, atol=1e-12)
    two = LpvDVS(nu=1, ny=0, schedules=(("speed", 2), ("slip", (0.0, 0.02)))).fit(ds, YAW_RATE_NO_AY)
    assert len(two.to_structure()["coefficients"][0]) == 4
    np.testing.assert_array_equal(from_structure(two.to_structure()).predict(e), two.predict(e))


def test_lpv_standstill_reads_zero_at_rest_and_leaves_the_fit_above_its_lowest_knot():
    """``standstill``: the same fit, with a zero vertex at 0 m/s: at rest the estimate is 0, from the
    lowest fitted knot up it is the fit without it, below it fades in proportion to the speed; the
    structure round-trips, and a schedule without the speed is refused."""
    from vsensor.identify.lpv import LpvDVS
    exps = []
    for i, (split, v) in enumerate([("train", 15.0), ("train", 35.0), ("validation", 30.0)]):
        d = _inputs(800, 80 + i, speed=v)
        d["yaw_rate_sensor"] = d["yaw_rate"] + 0.01
        exps.append(_experiment(f"v{i}", split, d))
    ds = Dataset(tuple(exps))
    sched = (("speed", (10.0, 40.0)), ("slip", (0.0, 0.02)))
    plain = LpvDVS(nu=2, ny=0, schedules=sched).fit(ds, YAW_RATE_NO_AY)
    still = LpvDVS(nu=2, ny=0, schedules=sched, standstill=True).fit(ds, YAW_RATE_NO_AY)
    assert [list(k) for k in still.knots_] == [[0.0, 10.0, 40.0], [0.0, 0.02]]
    assert still.coef_.shape[1] == 6 and not still.coef_[:, :2].any() and not still.intercept_[:, :2].any()
    e = ds["v2"]
    np.testing.assert_array_equal(still.predict(e), plain.predict(e))          # all above 10 m/s
    # the same drive slowed down: at rest 0, at half the lowest knot half of the fitted estimate there
    d = e.data.copy()
    for c in ("wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr"):
        d[c] = d[c] * 0.0
    assert np.abs(still.predict(d)).max() == 0.0 and np.abs(plain.predict(d)).max() > 0.0
    slow = e.data.copy()
    ratio = 5.0 / (0.15 * (slow["wheel_speed_rl"] + slow["wheel_speed_rr"]))
    for c in ("wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr"):
        slow[c] = slow[c] * ratio                                                 # 5 m/s, the same slip
    # below the lowest knot the plain fit holds that knot's vertex; at half its speed the faded
    # estimate is half of it on the same regressor
    np.testing.assert_allclose(still.predict(slow), 0.5 * plain.predict(slow), rtol=1e-9, atol=1e-12)
    back = from_structure(json.loads(json.dumps(still.to_structure())))
    np.testing.assert_array_equal(back.predict(slow), still.predict(slow))
    with pytest.raises(ValueError, match="standstill needs the speed schedule"):
        LpvDVS(schedules=(("slip", 2),), standstill=True)


def test_feature_ops_and_their_errors():
    from vsensor.identify.features import Feature, FeatureError, FeatureSet
    fs = FeatureSet(("a", "b"), (Feature("b", "input", ("b",)), Feature("d", "linear", ("a", "b"), (1.0, -1.0)),
                                 Feature("m", "abs", ("d",)), Feature("r", "ratio", ("m", "b"), (0.5,)),
                                 Feature("p", "product", ("d", "r"))))
    x = np.array([[1.0, 3.0], [2.0, 0.1]])
    np.testing.assert_allclose(fs.evaluate(x), [[3, -2, 2, 2 / 3, -4 / 3], [0.1, 1.9, 1.9, 3.8, 7.22]])
    with pytest.raises(FeatureError, match="'ratio' needs one weight"):
        Feature("r", "ratio", ("m", "b"))
    with pytest.raises(FeatureError, match="are not features defined before it"):
        FeatureSet(("a",), (Feature("p", "product", ("a", "a")),))


@pytest.mark.parametrize("weights", [(0.9, 1.0, -1.0), (0.6, 80.0, -80.0), (0.99, 0.005, 0.0), (-0.3, 0.4, 0.2)])
def test_a_filter_starts_at_rest_or_in_the_steady_state_of_its_first_sample(weights):
    """``f_t = a f_{t-1} + b0 g_t + b1 g_{t-1}``: from ``f_{-1} = g_{-1} = 0``, or (fourth weight 1) from
    ``g_{-1} = g_0`` and ``f_{-1}`` its steady response: a high-pass or a derivative then reads 0 at
    the first sample whatever the level of g, and a constant level changes nothing after it either."""
    from vsensor.identify.features import Feature, FeatureSet
    a, b0, b1 = weights
    g = 0.03 + np.random.default_rng(2).normal(0.0, 1e-3, 200)
    for start in (0.0, 1.0):
        fs = FeatureSet(("g",), (Feature("g", "input", ("g",)),
                                 Feature("f", "filter", ("g",), weights + (start,))))
        got = fs.evaluate(g[:, None])[:, 1]
        f_prev, g_prev = ((b0 + b1) / (1 - a) * g[0], g[0]) if start else (0.0, 0.0)
        want = []
        for v in g:
            f_prev = a * f_prev + b0 * v + b1 * g_prev
            g_prev = v
            want.append(f_prev)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    if b0 + b1 == 0:    # no gain at DC: with the steady start, a level added to g changes nothing
        fs = FeatureSet(("g",), (Feature("g", "input", ("g",)), Feature("f", "filter", ("g",), weights + (1.0,))))
        np.testing.assert_allclose(fs.evaluate(g[:, None] + 0.5)[:, 1], fs.evaluate(g[:, None])[:, 1], atol=1e-12)


def test_a_filter_start_other_than_rest_or_steady_is_refused_naming_the_feature():
    from vsensor.identify.features import Feature, FeatureError
    with pytest.raises(FeatureError, match="feature 'f'.*optionally a fourth, its start"):
        Feature("f", "filter", ("g",), (0.5, 1.0, -1.0, 0.5))
    with pytest.raises(FeatureError, match="feature 'f'.*three weights"):
        Feature("f", "filter", ("g",), (0.5, 1.0, -1.0, 1.0, 0.0))


# ---- the reference offset read at standstill ---------------------------------------------------------

def test_reference_offset_is_read_at_standstill_and_taken_from_z():
    """A run standing still (wheels at rest) shows the yaw-rate sensor's offset; identify takes it from z
    and records it, so the estimate has no offset where the car drives straight."""
    offset = np.deg2rad(0.5)
    exps = list(_small_dataset())
    exps = [_experiment(e.name, e.split, e.data.assign(yaw_rate_sensor=e.data["yaw_rate_sensor"] + offset))
            for e in exps]
    rest = _inputs(400, 77).assign(wheel_speed_fl=0.0, wheel_speed_fr=0.0, wheel_speed_rl=0.0, wheel_speed_rr=0.0,
                                   steering_wheel_angle_sensor=0.0, ay_sensor=0.0, yaw_rate=0.0)
    rest["yaw_rate_sensor"] = offset + np.random.default_rng(4).normal(0, 0.002, len(rest))
    ds = Dataset(tuple(exps) + (_experiment("rest", "train", rest),))
    value, n = select.reference_offset(ds, YAW_RATE)
    assert n == len(rest) and value[0] == pytest.approx(offset, abs=3e-4)
    spec = select.identify(YAW_RATE, ds, candidates=select.linear_candidates(YAW_RATE, orders=(2,))[:1],
                           progress=False)
    assert spec.training["reference_offset"]["value"][0] == pytest.approx(offset, abs=3e-4)
    e = ds["run4"]
    err = predict(spec, e)["yaw_rate_virtual"].to_numpy() - e.column("yaw_rate")
    assert abs(np.mean(err[100:])) < 0.1 * offset


# ---- the targets on the real plant (a small campaign) -------------------------------------------------

def _plant_design():
    from vsensor.identify import excitation as ex
    from vsensor.identify.design import KMH, ExperimentSpec, Variant, _args
    yaw = ("yaw-rate",)

    def rs(name, v, seed, split, radius=(1.0, 1.0, 1.0, 1.0)):
        return ExperimentSpec(name, "random_steer", _args(speed=v * KMH, ay_rms=1.5, duration=12.0, seed=seed,
                                                          friction=1.0), split, yaw, ("random",),
                              Variant(radius_factor=radius))
    return [rs("rs_60", 60, 21, "train", (1.0, 1.003, 0.998, 1.0)), rs("rs_110", 110, 22, "train"),
            rs("rs_140", 140, 24, "train", (0.998, 1.0, 1.0, 1.003)), rs("rs_90", 90, 23, "validation"),
            ExperimentSpec("step_60_5", "step_steer", _args(angle=ex.steer_for_ay(5.0, 60 * KMH), speed=60 * KMH),
                           "train", yaw, ("impulsive",)),
            ExperimentSpec("reversal_100_3", "reversal_steer",
                           _args(angle=ex.steer_for_ay(3.0, 100 * KMH), speed=100 * KMH), "validation", yaw,
                           ("impulsive",)),
            ExperimentSpec("straight_100", "straight", _args(speed=100 * KMH, duration=6.0), "train", yaw,
                           ("straight",), Variant(radius_factor=(1.0, 1.0, 1.004, 1.0))),
            ExperimentSpec("test_step_80_4", "step_steer", _args(angle=ex.steer_for_ay(4.0, 80 * KMH), speed=80 * KMH),
                           "test", yaw, ("impulsive", "step")),
            ExperimentSpec("test_straight_120_rr+0.2%", "straight", _args(speed=120 * KMH, duration=10.0), "test", yaw,
                           ("straight",), Variant(radius_factor=(1.0, 1.0, 1.0, 1.002)))]


@pytest.fixture(scope="module")
def plant_spec(fmu_path, tmp_path_factory):
    """A small campaign of the real plant and the yaw-rate spec (speed- and slip-scheduled, an order
    small enough for its minute of training data) identified from it."""
    from vsensor.identify.collect import collect
    from vsensor.identify.lpv import LpvDVS
    fmu_dir = fmu_path("VehiclePlant").parent
    fmu_path("Driver"), fmu_path("EspController")
    res = collect(tmp_path_factory.mktemp("dvs_plant"), fmu_dir, _plant_design(), progress=False)
    assert not res.failed, res.failed
    cand = select.Candidate("lpv yaw speed x2 slip x2 nu=10", "lpv", {},
                            lambda: LpvDVS(10, 10, (("speed", 2), ("slip", 2)), "yaw", stride=2))
    return res.dataset, select.identify(YAW_RATE, res.dataset, candidates=[cand], progress=False)


def test_yaw_rate_targets_on_held_out_plant_runs(plant_spec):
    """Issue targets on the held-out runs against the plant's truth: straight at 120 km/h with a 0.2 %
    radius difference no run had (mean error <= 1 deg/s), step steer (peak error <= 5 %, RMS <= 0.5
    deg/s, delay within one sample)."""
    from vsensor.identify.scores import score
    ds, spec = plant_spec
    step, straight = ds["test_step_80_4"], ds["test_straight_120_rr+0.2%"]
    D = np.rad2deg(1.0)

    def figures(e):
        return score(predict(spec, e)["yaw_rate_virtual"].to_numpy(), e.column("yaw_rate"), e.sample_time,
                     steering=e.column("steering_wheel_angle_sensor"), impulsive=True, min_spread=np.deg2rad(1.0))
    s, st = figures(straight), figures(step)
    print(f"straight 120 km/h rr +0.2 %: mean error {s.mean_straight * D:.3f} deg/s; step: RMS {st.rms * D:.3f} "
          f"deg/s, peak error {100 * st.peak_error:.2f} %, delay {st.delay:.2f} samples")
    assert s.mean_straight * D <= 1.0
    assert st.peak_error <= 0.05
    assert st.rms * D <= 0.5
    assert abs(st.delay) <= 1.0


def test_the_signed_axle_slip_says_which_axle_runs_slower():
    """axle_slip: negative when a front wheel is braked (the front axle slower), positive for a rear
    one, zero when every wheel rolls alike; its magnitude is the unsigned slip schedule's."""
    from vsensor.identify.features import yaw_features
    from vsensor.identify.lpv import SIGNED_SLIP, with_axle_slip
    feats = with_axle_slip(yaw_features(YAW_RATE))
    order = [p.name for p in YAW_RATE.inputs]
    rows = {"rolling": (0.0, 50.0, 50.0, 50.0, 50.0, 0.0), "front braked": (0.0, 30.0, 50.0, 50.0, 50.0, 0.0),
            "rear braked": (0.0, 50.0, 50.0, 50.0, 30.0, 0.0)}
    assert order == ["steering_wheel_angle", "wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl",
                     "wheel_speed_rr", "ay"]
    values = feats.evaluate(np.array(list(rows.values())))
    signed, unsigned = values[:, feats.names.index(SIGNED_SLIP)], values[:, feats.names.index("slip")]
    assert signed[0] == 0.0 and signed[1] < 0.0 < signed[2]
    np.testing.assert_allclose(np.abs(signed), unsigned)
    np.testing.assert_allclose(signed[1], -20.0 / 180.0)


def test_the_yaw_bank_is_in_the_regressor_at_lag_zero_with_unit_gain():
    """``yaw-bank``: the turn features and a first-order low-pass of unit DC gain per source and time
    constant, each in the regressor at its current sample (group ``b``), and not in the validity domain."""
    from vsensor.identify.features import YAW_BANK_TAUS, Feature, FeatureError, FeatureSet, yaw_features
    from vsensor.identify.frontend import Frontend
    for k in (YAW_RATE, YAW_RATE_NO_AY):
        plain, banked = yaw_features(k), yaw_features(k, bank=True)
        lows = [f for f in banked.features if f.group == "b"]
        sources = {f.args[0] for f in lows}
        assert sources == {"steer_speed", "steering_wheel_angle", "rear_difference", "front_difference"}
        assert len(lows) == len(sources) * len(YAW_BANK_TAUS)
        assert tuple(f.name for f in banked.features[:len(plain.features)]) == plain.names
        front = Frontend.for_kind(k, banked, 4, 4)
        lags = dict(zip(banked.names, front.lags))
        assert all(lags[f.name] == 0 for f in lows)
        plain_width = Frontend.for_kind(k, plain, 4, 4).width
        assert lags["steer_speed"] == 4 and front.width == plain_width + len(lows)
        # a constant input: every low-pass settles on its source's value (unit gain), the slowest last
        x = np.tile([0.05, 70.0, 70.5, 69.8, 70.3, 2.0][:len(banked.ports)], (2000, 1))
        f = banked.evaluate(x)
        for low in lows:
            i, j = banked.names.index(low.name), banked.names.index(low.args[0])
            np.testing.assert_allclose(f[-1, i], f[-1, j], rtol=1e-3)
            np.testing.assert_allclose(f[0, i], f[0, j], rtol=1e-12)    # started in the first sample's steady state
        x[1000:] *= 1.1                                     # a step: the slowest low-pass follows last
        f = banked.evaluate(x)
        slow = [banked.names.index(lo.name) for lo in lows if lo.args[0] == "steer_speed"]
        src = banked.names.index("steer_speed")
        lag = f[1010, slow] - f[999, slow]
        assert np.all(np.diff(lag) < 0) and 0 < lag[-1] < lag[0] < f[1010, src] - f[999, src]
    with pytest.raises(FeatureError, match="group 'q' must be 'u', 'y', 'b' or 's'"):
        Feature("g", "input", ("g",), group="q")
    with pytest.raises(FeatureError, match="group 'b' holds unit-gain first-order low-passes only"):
        Feature("g", "input", ("g",), group="b")
    with pytest.raises(FeatureError, match="group 'b' holds unit-gain"):
        Feature("f", "filter", ("g",), (0.9, 0.005, 0.0), group="b")      # a leaky integral
    low = Feature("f", "filter", ("g",), (0.9, 0.1, 0.0, 1.0), group="b")
    assert FeatureSet(("g",), (Feature("g", "input", ("g",), group="s"), low)).lags(5, 3) == (-1, 0)


def test_a_spec_on_the_yaw_bank_predicts_from_its_json_and_keeps_the_bank_out_of_its_domain():
    """The low-pass terms are in the spec's front end (lag 0) and the spec predicts the same after a
    JSON round trip; the validity domain holds their sources, not them: a steady turn longer than any
    in training takes a low-pass beyond its training range while its source stays inside."""
    cand = select.Candidate("linear yaw-bank nu=3", "linear", {}, lambda: LinearDVS(nu=3, ny=3, features="yaw-bank"))
    spec = select.identify(YAW_RATE, _small_dataset(), candidates=[cand], progress=False)
    feats = spec.structure["features"]
    lows = [f["name"] for f in feats if f["group"] == "b"]
    assert len(lows) == 4 * 5
    assert not set(lows) & set(spec.domain.names) and {"steer_speed", "rear_difference"} <= set(spec.domain.names)
    lags = dict(zip([f["name"] for f in feats], spec.structure["lags"]))
    assert {lags[n] for n in lows} == {0}
    back = ObserverSpec.from_json(spec.to_json())
    e = _small_dataset().experiments[3]
    pd.testing.assert_frame_equal(predict(back, e), predict(spec, e))
    # a steady turn held for 15 s at the training sample of the largest rear wheel-speed difference:
    # every source stays in the domain, the low-passes settle where no training low-pass reached
    train = pd.concat([x.data for x in _small_dataset().split("train")], ignore_index=True)
    row = train.loc[(train["wheel_speed_rr"] - train["wheel_speed_rl"]).idxmax()]
    steady = pd.DataFrame({c: np.full(3000, row[c]) for c in train.columns})
    steady["time"] = H * np.arange(3000)
    held = _experiment("steady", "test", steady)
    lp = spec.estimator().feature_matrix(held)[:, [f["name"] for f in feats].index("low_pass_rear_difference_0.8")]
    lp_train = np.concatenate([spec.estimator().feature_matrix(x)[:, [f["name"] for f in feats].index(
        "low_pass_rear_difference_0.8")] for x in _small_dataset().split("train")])
    assert lp[-1] > lp_train.max() + spec.domain.margin * np.ptp(lp_train)     # a box of it would not hold it
    assert predict(spec, held)["valid"].all()


@pytest.mark.parametrize("structure", ["linear", "lpv"])
def test_named_feature_filters_follow_the_data_sample_time(structure):
    """Data logged at 10 ms: the yaw-bank's low-passes of a fitted estimator have the poles
    exp(-h / tau) of that sampling (a 5 ms discretisation would give each twice its time constant)."""
    import dataclasses

    from vsensor.identify.features import YAW_BANK_TAUS
    from vsensor.identify.lpv import LpvDVS
    slow = Dataset(tuple(dataclasses.replace(e, data=e.data.iloc[::2].reset_index(drop=True), sample_time=2 * H)
                         for e in _small_dataset()))
    est = (LinearDVS(nu=2, ny=2, features="yaw-bank") if structure == "linear"
           else LpvDVS(nu=2, ny=2, features="yaw-bank")).fit(slow, YAW_RATE)
    lows = [f for f in est.frontend_.features.features if f.group == "b"]
    assert len(lows) == 4 * len(YAW_BANK_TAUS)
    poles = sorted({round(f.weights[0], 12) for f in lows})
    np.testing.assert_allclose(poles, sorted(np.exp(-2 * H / np.asarray(YAW_BANK_TAUS))), rtol=1e-12)
