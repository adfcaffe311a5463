"""Nonlinear set membership on synthetic Lipschitz data: the bounds hold, the central estimate is
optimal, gamma and epsilon come out near the truth, and the structure round trip predicts the same."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from vsensor.identify.dataset import Dataset, Experiment
from vsensor.identify.nsm import NSMEstimator, bounds, central, estimate_gamma_epsilon, reduce_points
from vsensor.identify.signals import MODAL, YAW_RATE, YAW_RATE_NO_AY, SensorKind
from vsensor.identify.statespace import StateSpaceEstimator
from vsensor.identify.structures import from_structure

GAMMA = 2.0          # Lipschitz constant of f below: |grad f| = 2 |cos(.)| * |a| with |a| = 1
EPS = 0.05


def f(w: np.ndarray) -> np.ndarray:
    a = np.array([0.6, 0.8])
    return np.sin(2.0 * w @ a)


def data(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    w = rng.uniform(-1, 1, (n, 2))
    return w, f(w) + rng.uniform(-EPS, EPS, n)


def test_bounds_contain_the_true_function():
    w, z = data(800, 1)
    wt = np.random.default_rng(2).uniform(-1, 1, (2000, 2))
    lo, up = bounds(wt, w, z[:, None], [GAMMA], [EPS])
    truth = f(wt)
    print(f"bound half-width: median {np.median(up - lo) / 2:.3f}, max {np.max(up - lo) / 2:.3f}")
    assert np.all(lo[:, 0] <= truth + 1e-12) and np.all(truth <= up[:, 0] + 1e-12)
    # the bound tightens with more data
    w2, z2 = data(6000, 3)
    lo2, up2 = bounds(wt, w2, z2[:, None], [GAMMA], [EPS])
    assert np.all(lo2[:, 0] <= truth + 1e-12) and np.all(truth <= up2[:, 0] + 1e-12)
    assert np.median(up2 - lo2) < 0.6 * np.median(up - lo)


def test_central_estimate_is_optimal_and_interpolatory_estimates_within_twice():
    w, z = data(500, 4)
    wt = np.random.default_rng(5).uniform(-1, 1, (1000, 2))
    zc, radius = central(wt, w, z[:, None], [GAMMA], [EPS])
    lo, up = bounds(wt, w, z[:, None], [GAMMA], [EPS])
    zc, radius, lo, up = zc[:, 0], radius[:, 0], lo[:, 0], up[:, 0]
    err = np.abs(zc - f(wt))
    assert np.all(err <= radius + 1e-12)                        # the true f is one of the feasible functions
    # upper and lower bounds are themselves feasible (consistent with the data and gamma-Lipschitz), so no
    # estimate has a smaller worst case than the central one, whose worst case is the radius
    lo_d, up_d = bounds(w, w, z[:, None], [GAMMA], [EPS])
    assert np.all(np.abs(up_d[:, 0] - z) <= EPS + 1e-12) and np.all(np.abs(lo_d[:, 0] - z) <= EPS + 1e-12)
    i, j = np.random.default_rng(6).integers(0, len(wt), (2, 3000))
    dist = np.linalg.norm(wt[i] - wt[j], axis=1)
    assert np.all(np.abs(up[i] - up[j]) <= GAMMA * dist + 1e-9)
    assert np.all(np.abs(lo[i] - lo[j]) <= GAMMA * dist + 1e-9)
    nearest = z[np.argmin(np.linalg.norm(wt[:, None] - w[None], axis=2), axis=1)]
    other_worst = np.maximum(np.abs(nearest - up), np.abs(nearest - lo))
    assert np.all(other_worst >= radius - 1e-12)
    # an interpolatory estimate (the upper bound, a feasible function) errs at most twice the optimal bound
    assert np.all(np.abs(up - f(wt)) <= 2 * radius + 1e-12)
    print(f"central worst error {err.max():.3f} <= radius; nearest-neighbour worst case "
          f"{other_worst.mean():.3f} vs central {radius.mean():.3f} (mean)")


def test_gamma_and_epsilon_from_the_data_near_the_truth():
    w, z = data(20000, 7)
    gamma, eps, info = estimate_gamma_epsilon(w, z[:, None], samples=4000, neighbours=10)
    print(f"estimated gamma {gamma[0]:.2f} (true {GAMMA}), epsilon {eps[0]:.3f} (true {EPS}), {info['pairs']} pairs")
    assert 0.5 * EPS <= eps[0] <= 1.6 * EPS
    assert 0.6 * GAMMA <= gamma[0] <= 2.0 * GAMMA
    # no noise at all: epsilon goes to (nearly) zero
    _, eps0, _ = estimate_gamma_epsilon(w, f(w)[:, None], samples=4000, neighbours=10)
    assert eps0[0] < 0.2 * EPS


def test_reduced_set_covers_the_domain_and_keeps_valid_bounds():
    w, z = data(20000, 8)
    keep = reduce_points(w, z[:, None], [GAMMA], [EPS], max_points=400)
    assert len(keep) == 400 and len(np.unique(keep)) == 400
    wt = np.random.default_rng(9).uniform(-1, 1, (2000, 2))
    gap = np.min(np.linalg.norm(wt[:, None] - w[keep][None], axis=2), axis=1)
    assert gap.max() < 0.2                                   # 400 k-centres cover the square within 0.2
    lo, up = bounds(wt, w[keep], z[keep, None], [GAMMA], [EPS])
    assert np.all(lo[:, 0] <= f(wt) + 1e-12) and np.all(f(wt) <= up[:, 0] + 1e-12)


# ---- the estimator on experiments ------------------------------------------------------------------------

def _experiments(kind: SensorKind, count: int, n: int, seed: int) -> Dataset:
    """Smooth random inputs and z a nonlinear function of them plus bounded noise (per output)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        t = np.arange(n) * 0.005
        cols = {"time": t}
        ins = [p.column for p in kind.inputs]
        for c in ins:
            f1, ph = rng.uniform(0.2, 2.0), rng.uniform(0, 2 * np.pi)
            cols[c] = np.sin(2 * np.pi * f1 * t + ph) + 0.3 * np.sin(2 * np.pi * 3.1 * f1 * t)
        x = np.column_stack([cols[c] for c in ins])
        for j, p in enumerate(kind.z):
            cols[p.column] = np.tanh(x[:, j] + 0.5 * x[:, -1]) + 0.2 * x[:, 0] + rng.uniform(-0.01, 0.01, n)
        for c in kind.truth:
            cols[c] = np.zeros(n)
        data = pd.DataFrame(cols)
        out.append(Experiment(f"e{k}", data, "train", 0.005, {c: "1" for c in data.columns}))
    return Dataset(tuple(out))


@pytest.mark.parametrize("kind, prior", [(YAW_RATE, "ridge"), (MODAL, "ridge"), (MODAL, "none")])
def test_structure_round_trip_predicts_identically(kind, prior):
    ds = _experiments(kind, 3, 1500, 10)
    est = NSMEstimator(nu=1, ny=1, stride=4, prior=prior, prior_nu=3, prior_ny=3, max_points=300,
                       pool=3000, pair_samples=1000).fit(ds, kind)
    assert est.points_.shape == (300, (len(kind.u) + len(kind.y)) * 2)
    assert est.gamma_.shape == est.epsilon_.shape == (len(kind.z),)
    back = from_structure(json.loads(json.dumps(est.to_structure())))
    test = _experiments(kind, 1, 800, 11).experiments[0]
    a, ra = est.predict_bounds(test)
    b, rb = back.predict_bounds(test)
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rb, ra, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(back.predict_bound(test), rb)
    assert a.shape == (800, len(kind.z))
    truth_z = np.column_stack([test.column(p.column) for p in kind.z])
    coverage = np.mean(np.abs(a - truth_z) <= ra)
    print(f"{kind.name}/{prior}: coverage {coverage:.3f}, rms {np.sqrt(np.mean((a - truth_z) ** 2)):.4f}")
    assert coverage > 0.9


def test_a_given_base_estimator_is_the_prior():
    ds = _experiments(YAW_RATE, 3, 1200, 12)
    base = NSMEstimator(nu=0, ny=0, stride=1, prior="ridge", max_points=100, pool=2000, pair_samples=500).fit(ds, YAW_RATE)
    est = NSMEstimator(nu=0, ny=0, stride=1, prior=base, max_points=100, pool=2000, pair_samples=500).fit(ds, YAW_RATE)
    s = est.to_structure()
    assert s["prior"]["type"] == "structure" and s["prior"]["structure"]["type"] == "nsm"
    test = ds.experiments[0]
    np.testing.assert_allclose(from_structure(json.loads(json.dumps(s))).predict(test), est.predict(test), atol=1e-12)


@pytest.mark.parametrize("edit, message", [
    (lambda s: s.pop("gamma"), "missing field 'gamma'"),
    (lambda s: s.update(points=[[1.0]]), "points/values"),
    (lambda s: s["normalisation"].update(mean=[0.0]), "normalisation: mean"),
    (lambda s: s["prior"].update(type="spline"), "prior.type"),
    (lambda s: s.update(sensor="pressure"), "structure.sensor"),
    (lambda s: s.update(epsilon=["x"]), "structure.epsilon"),
])
def test_malformed_structure_names_the_field(edit, message):
    ds = _experiments(YAW_RATE, 2, 600, 13)
    s = NSMEstimator(nu=0, ny=0, stride=1, max_points=50, pool=1000, pair_samples=300).fit(ds, YAW_RATE).to_structure()
    edit(s)
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        NSMEstimator.from_structure(s)


# ---- the state-space form ------------------------------------------------------------------------------

def _state_experiments(kind: SensorKind, a: np.ndarray, b: np.ndarray, count: int = 3, n: int = 1500,
                       seed: int = 21) -> Dataset:
    """Experiments of the known discrete system x(t+1) = A x + B u (raw inputs: steering and four wheel
    speeds), its states written to the columns ``kind.states`` (yaw rate first), started at equilibrium."""
    rng = np.random.default_rng(seed)
    nx = len(kind.states)
    out = []
    for k in range(count):
        t = np.arange(n) * 0.005
        u = np.column_stack([sum(np.sin(2 * np.pi * rng.uniform(0.2, 8) * t + rng.uniform(0, 6)) for _ in range(4))
                             for _ in range(5)])
        u[:, 1:] += 60.0 + 20.0 * k
        x = np.empty((n, nx))
        x[0] = np.linalg.solve(np.eye(nx) - a, b @ u[0])
        for i in range(n - 1):
            x[i + 1] = a @ x[i] + b @ u[i]
        cols = {"time": t, **{p.column: u[:, j] for j, p in enumerate(kind.u)},
                **{c: x[:, j] for j, c in enumerate(kind.states)}, "yaw_rate": x[:, 0]}
        data = pd.DataFrame(cols)
        out.append(Experiment(f"s{k}", data, "train", 0.005, {c: "1" for c in data.columns}))
    return Dataset(tuple(out))


@pytest.mark.parametrize("kind", [YAW_RATE, YAW_RATE_NO_AY])
def test_state_space_form_recovers_a_known_system(kind):
    nx = len(kind.states)
    rng = np.random.default_rng(20)
    q, _ = np.linalg.qr(rng.normal(size=(nx, nx)))
    a = q @ np.diag([0.95, 0.9, 0.8, 0.7, 0.5][:nx]) @ q.T
    b = 0.05 * rng.normal(size=(nx, 5))
    ds = _state_experiments(kind, a, b)
    test = _state_experiments(kind, a, b, count=1, seed=22).experiments[0]
    for speeds in (1, 2):
        est = StateSpaceEstimator(speeds=speeds, inputs="raw").fit(ds, kind)
        assert len(est.speeds_) == speeds
        for i in range(speeds):
            np.testing.assert_allclose(est.A_[i], a, atol=1e-6)
            np.testing.assert_allclose(est.B_[i], b, atol=1e-6)
            np.testing.assert_allclose(est.c_[i], 0.0, atol=1e-4)
        zhat = est.predict(test)
        err = np.max(np.abs(zhat[:, 0] - test.column("yaw_rate")))
        print(f"{kind.name}, {speeds} speed(s): max |A - A_true| {np.max(np.abs(est.A_ - a)):.2e}, "
              f"observer max error {err:.2e}")
        assert zhat.shape == (len(test.data), 1) and err < 1e-5
        back = from_structure(json.loads(json.dumps(est.to_structure())))
        np.testing.assert_allclose(back.predict(test), zhat, rtol=0, atol=1e-12)


def test_state_space_observer_gain_from_python_control_is_stable():
    """With ay measured, the observer is the model with python-control's steady-state Kalman gain: a
    discrete-time system whose poles lie inside the unit circle and no slower than the model's."""
    nx = len(YAW_RATE.states)
    a = np.diag([0.999, 0.99, 0.98, 0.97, 0.96])
    a[0, 1] = a[1, 0] = 0.005
    b = 0.02 * np.random.default_rng(23).normal(size=(nx, 5))
    ds = _state_experiments(YAW_RATE, a, b, seed=24)
    est = StateSpaceEstimator(speeds=1, inputs="raw").fit(ds, YAW_RATE)
    assert est.observers_[0].isdtime() and np.all(np.abs(np.linalg.eigvals(est.AT_[0])) < 1)
    assert np.max(np.abs(np.linalg.eigvals(est.AT_[0]))) <= np.max(np.abs(np.linalg.eigvals(a))) + 1e-9


def test_state_space_form_refuses_an_unstable_observer():
    """Without ay the observer is the identified model itself: a model fitted on a slowly diverging
    system (spectral radius 1.0005) is refused, naming the scheduling point, rather than scored and run."""
    nx = len(YAW_RATE_NO_AY.states)
    a = np.diag([1.0005, 0.99, 0.98, 0.97])
    b = 0.02 * np.random.default_rng(25).normal(size=(nx, 5))
    ds = _state_experiments(YAW_RATE_NO_AY, a, b, n=1200, seed=26)
    with pytest.raises(ValueError, match=r"unstable at the scheduling point .*spectral radius 1\.000"):
        StateSpaceEstimator(speeds=1, inputs="raw").fit(ds, YAW_RATE_NO_AY)
    stable = _state_experiments(YAW_RATE_NO_AY, np.diag([0.999, 0.99, 0.98, 0.97]), b, n=1200, seed=26)
    StateSpaceEstimator(speeds=1, inputs="raw").fit(stable, YAW_RATE_NO_AY)       # the same, stable: fitted


def test_state_space_form_refuses_the_modal_sensor():
    with pytest.raises(ValueError, match="no states measured|has none"):
        StateSpaceEstimator().fit(_experiments(MODAL, 1, 100, 1), MODAL)


def test_fits_leave_the_validation_experiments_out():
    """Selection scores a candidate on the validation experiments of the dataset it was fitted on."""
    ds = _experiments(YAW_RATE, 3, 600, 30)
    mixed = Dataset(ds.experiments[:2] + (Experiment("v", ds.experiments[2].data, "validation", 0.005,
                                                     ds.experiments[2].units),))
    kw = dict(nu=0, ny=0, stride=1, max_points=80, pool=1000, pair_samples=300)
    a = NSMEstimator(**kw).fit(mixed, YAW_RATE)
    b = NSMEstimator(**kw).fit(Dataset(ds.experiments[:2]), YAW_RATE)
    np.testing.assert_array_equal(a.points_, b.points_)
    nx = len(YAW_RATE.states)
    sa = _state_experiments(YAW_RATE, 0.9 * np.eye(nx), 0.01 * np.ones((nx, 5)), count=3, n=400)
    sm = Dataset(sa.experiments[:2] + (Experiment("v", sa.experiments[2].data, "validation", 0.005,
                                                  sa.experiments[2].units),))
    np.testing.assert_array_equal(StateSpaceEstimator(speeds=1).fit(sm, YAW_RATE).A_,
                                  StateSpaceEstimator(speeds=1).fit(Dataset(sa.experiments[:2]), YAW_RATE).A_)
