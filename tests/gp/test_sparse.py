"""The bounded-cost GP: the exact GP while under budget, calibrated on a long stream beyond
it, its support never over budget, and its records surviving save and load (damage refused)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp import InvalidInputError
from ocgp.gp import RBF, OnlineGP, SparseOnlineGP, gp_from_arrays
from ocgp.gp.kernels import make_kernel

NOISE = math.radians(0.6) ** 2
SIGNAL = math.radians(17.0) ** 2


def tip(X):
    """An object-frame-like tip angle: rises on one side of the object, zero far away."""
    return 0.3 * np.tanh((X[:, 0] + 0.02) / 0.02) * np.exp(-np.sum(X**2, axis=1) / 0.005)


def disc(rng, n, radius=0.1):
    r = radius * np.sqrt(rng.uniform(0, 1, n))
    t = rng.uniform(0, 2 * np.pi, n)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def stream(rng, n):
    X = disc(rng, n)
    return X, tip(X) + rng.normal(0, math.sqrt(NOISE), n)


@pytest.mark.parametrize("kernel", ["rbf", "matern52"])
def test_equals_the_exact_gp_while_under_budget(rng, kernel):
    X, y = stream(rng, 120)
    k = make_kernel(kernel, lengthscale=0.02, variance=SIGNAL)
    sparse = SparseOnlineGP(k, NOISE, budget=120)
    exact = OnlineGP(k, NOISE)
    sparse.add(X[:50], y[:50])
    exact.add(X[:50], y[:50])
    for i in range(50, 120):
        sparse.add(X[i], y[i])
        exact.add(X[i], y[i])
    assert not sparse.sparse and sparse.n == 120
    Q = np.vstack([disc(rng, 300, 0.15), rng.uniform(-0.4, 0.4, (300, 2))])
    for a, b in zip(sparse.predict(Q), exact.predict(Q), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-9, rtol=0)
    for a, b in zip(sparse.predict(Q[:20], return_cov=True),
                    exact.predict(Q[:20], return_cov=True), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-9, rtol=0)
    assert sparse.log_marginal_likelihood() == pytest.approx(exact.log_marginal_likelihood())


def test_calibrated_and_as_accurate_as_exact_on_a_long_stream(rng):
    X, y = stream(rng, 3000)
    sparse = SparseOnlineGP(RBF(0.02, SIGNAL), NOISE, budget=200)
    exact = OnlineGP(RBF(0.02, SIGNAL), NOISE)
    z, err, err_exact = [], [], []
    for i in range(3000):
        m, v = sparse.predict(X[i])
        if i >= 200 and i < 1200:
            me, _ = exact.predict(X[i])
            err_exact.append(me[0] - y[i])
            err.append(m[0] - y[i])
        exact.add(X[i], y[i]) if i < 1200 else None
        z.append((y[i] - m[0]) / math.sqrt(v[0] + NOISE))
        sparse.add(X[i], y[i])
    assert sparse.sparse and sparse.n == 3000 and sparse.n_support <= 200
    z = np.abs(np.array(z))
    assert np.mean(z[200:] < 2) >= 0.9  # 2-sigma coverage beyond the budget
    assert np.mean(z[2000:] < 2) >= 0.9  # and late in the stream
    rmse, rmse_exact = (math.sqrt(np.mean(np.square(e))) for e in (err, err_exact))
    assert rmse <= 1.1 * rmse_exact


def test_the_support_stays_within_budget_and_keeps_the_new_region(rng):
    """On a stream whose inputs keep moving, the support is replaced, never grown."""
    gp = SparseOnlineGP(RBF(0.05, 1.0), 1e-3, budget=30)
    xs = np.linspace(0, 3, 600)
    X = np.c_[xs, 0.02 * rng.normal(size=600)]
    gp.add(X, np.sin(4 * xs))
    assert gp.n == 600 and gp.n_support == 30
    assert gp.X.shape == (30, 2) and gp.X[:, 0].max() > 2.8  # it follows the data
    Q = np.c_[np.linspace(0, 3, 200), np.zeros(200)]
    m, v = gp.predict(Q)  # 30 points cannot hold 60 lengthscales: uncertain but calibrated
    assert np.all(np.abs(m - np.sin(4 * Q[:, 0])) < 2 * np.sqrt(v + 1e-3) + 0.02)
    assert np.all(v < 1.0) and np.mean(v) < 0.5
    _, v_far = gp.predict(np.c_[[-5.0], [0.0]])
    assert v_far[0] == pytest.approx(1.0)  # the prior, far from the support


def test_one_batch_across_the_budget_equals_single_adds(rng):
    X, y = stream(rng, 300)
    batch = SparseOnlineGP(RBF(0.02, SIGNAL), NOISE, budget=100)
    batch.add(X, y)
    single = SparseOnlineGP(RBF(0.02, SIGNAL), NOISE, budget=100)
    for xi, yi in zip(X, y, strict=True):
        single.add(xi, yi)
    Q = disc(rng, 200, 0.12)
    for a, b in zip(batch.predict(Q), single.predict(Q), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-9, rtol=0)  # exact phase: bordering rounds


@pytest.mark.parametrize("n", [40, 400])
def test_survives_save_and_load_in_both_phases(rng, tmp_path, n):
    X, y = stream(rng, n)
    gp = SparseOnlineGP(make_kernel("matern32", 0.02, SIGNAL), NOISE, budget=100, novelty=2.0)
    gp.add(X, y)
    path = tmp_path / "gp.npz"
    gp.save(path)
    back = SparseOnlineGP.load(path)
    assert (back.sparse, back.n, back.budget, back.novelty) == (gp.sparse, n, 100, 2.0)
    Q = disc(rng, 100, 0.12)
    for a, b in zip(back.predict(Q), gp.predict(Q), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12, rtol=0)
    again = gp_from_arrays(gp.to_arrays())
    assert isinstance(again, SparseOnlineGP)
    X2, y2 = stream(rng, 5)
    back.add(X2, y2)  # learning goes on after a load
    gp.add(X2, y2)
    np.testing.assert_allclose(back.predict(Q)[0], gp.predict(Q)[0], atol=1e-12)
    assert type(gp_from_arrays(OnlineGP(RBF(), 1e-2).to_arrays())) is OnlineGP
    # Wherever an OnlineGP is loaded (model files), a bounded one loads as itself.
    assert isinstance(OnlineGP.from_arrays(gp.to_arrays()), SparseOnlineGP)
    assert isinstance(OnlineGP.load(path), SparseOnlineGP)


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (lambda a: a.update(format=np.array("ocgp.SparseOnlineGP/9")), "newer than this ocgp"),
        (lambda a: a.update(C=a["C"] + np.triu(np.ones_like(a["C"]), 1)), "'C' is not symmetric"),
        (lambda a: a.update(C=a["C"] - 10 * np.eye(a["C"].shape[0])), "negative variance"),
        (lambda a: a.update(alpha=a["alpha"][:-1]), "'alpha' has shape"),
        (lambda a: a.update(budget=np.array(1)), "'budget' is 1"),
        (lambda a: a.update(Z=np.where(np.isnan(a["Z"]), 0, np.nan)), "expected finite"),
    ],
)
def test_a_damaged_record_is_refused_in_one_line(rng, edit, fragment):
    X, y = stream(rng, 150)
    gp = SparseOnlineGP(RBF(0.02, SIGNAL), NOISE, budget=60)
    gp.add(X, y)
    arrays = dict(gp.to_arrays())
    edit(arrays)
    with pytest.raises(InvalidInputError, match=fragment) as info:
        SparseOnlineGP.from_arrays(arrays, source="gp.npz")
    assert str(info.value).startswith("gp.npz: ") and "\n" not in str(info.value)


def test_what_needs_the_raw_data_is_refused_beyond_the_budget(rng):
    X, y = stream(rng, 50)
    gp = SparseOnlineGP(RBF(0.02, SIGNAL), NOISE, budget=20)
    gp.add(X, y)
    for call in (gp.refactor, lambda: gp.remove([0]), gp.log_marginal_likelihood,
                 gp.fit_hyperparameters):
        with pytest.raises(InvalidInputError, match="budget of 20 points filled"):
            call()
    gp.kernel.theta = np.log([SIGNAL, 0.03])
    with pytest.raises(InvalidInputError, match="hyperparameters or prior mean changed"):
        gp.predict(X[:2])


@pytest.mark.parametrize(("kwargs", "fragment"), [
    ({"budget": 1}, "gp.budget must be an integer >= 2; got 1"),
    ({"budget": 2.5}, "gp.budget must be an integer"),
    ({"novelty": 0.0}, "novelty must be a positive number"),
])
def test_bad_settings_are_one_line(kwargs, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        SparseOnlineGP(RBF(), 1e-2, **kwargs)
