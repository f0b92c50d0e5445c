"""A GP never loses its data to a bad input: non-numeric targets and inputs whose kernel terms
would overflow are refused before anything changes, and a refactor that fails (here forced,
or after hyperparameters that make the stored inputs overflow) leaves the GP exactly as it was,
for the exact and the bounded GP alike."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ocgp.errors import InvalidInputError, NumericalError
from ocgp.gp import RBF, OnlineGP, SparseOnlineGP

QUERIES = np.random.default_rng(1).normal(size=(5, 2))


def make(kind: str, n: int = 20):
    rng = np.random.default_rng(0)
    if kind == "exact":
        gp = OnlineGP(RBF(0.3), noise_variance=1e-2)
    else:  # bounded: exact below its budget, summarised above it
        gp = SparseOnlineGP(RBF(0.3), noise_variance=1e-2, budget=30 if kind == "sparse" else 10)
    gp.add(rng.normal(size=(n, 2)), rng.normal(size=n))
    return gp


def state(gp):
    mean, var = gp.predict(QUERIES)
    return gp.n, mean.copy(), var.copy()


def assert_same(before, after):
    assert before[0] == after[0]
    np.testing.assert_array_equal(before[1], after[1])
    np.testing.assert_array_equal(before[2], after[2])


KINDS = ["exact", "sparse", "summarised"]
BAD = {
    "overflowing_list": ([1e308, 0.0], 1.0),
    "overflowing_array": (np.array([1e308, 0.0]), 1.0),
    "overflowing_batch": (np.array([[0.1, 0.2], [-1e200, 0.0]]), np.array([1.0, 2.0])),
    "text_target": ([0.1, 0.2], "a"),
    "text_batch": (np.zeros((2, 2)), ["a", "b"]),
}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_point_is_refused_and_changes_nothing(kind, case):
    gp = make(kind)
    before = state(gp)
    x, y = BAD[case]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning on the way either
        with pytest.raises(InvalidInputError) as exc:
            gp.add(x, y)
    message = str(exc.value)
    assert len(message.splitlines()) == 1
    assert ("overflow" in message) if "overflowing" in case else ("not numeric" in message)
    assert_same(before, state(gp))


def test_an_exact_gp_with_a_refused_point_still_saves_and_loads(tmp_path):
    gp = make("exact")
    with pytest.raises(InvalidInputError):
        gp.add([1e308, 0.0], 1.0)
    gp.save(tmp_path / "gp.npz")
    assert_same(state(gp), state(OnlineGP.load(tmp_path / "gp.npz")))
    gp.refactor()
    assert gp.n == 20


@pytest.mark.parametrize("kind", ["exact", "sparse"])
def test_a_failing_refactor_leaves_the_gp_as_it_was(kind, monkeypatch):
    gp = make(kind)
    before = state(gp)
    calls = {"n": 0}
    real = OnlineGP._append

    def failing(self, Xb, yb):
        calls["n"] += 1
        raise NumericalError("forced failure in the middle of a refactor")

    monkeypatch.setattr(OnlineGP, "_append", failing)
    with pytest.raises(NumericalError, match="forced"):
        gp.refactor()
    monkeypatch.setattr(OnlineGP, "_append", real)
    assert calls["n"] == 1
    assert_same(before, state(gp))
    gp.add([0.5, 0.5], 0.1)  # and it keeps learning
    assert gp.n == 21


def test_hyperparameters_that_make_the_data_overflow_are_refused_whole():
    gp = OnlineGP(RBF(1.0), noise_variance=1e-2)
    gp.add(np.array([[1e130, 0.0], [0.0, 1.0], [1.0, 0.0]]), np.array([0.1, 0.2, 0.3]))
    before, theta = state(gp), gp.theta.copy()
    bad = theta.copy()
    bad[1] = np.log(1e-29)  # lengthscale 1e-29: 1e130 / 1e-29 would overflow when squared
    with pytest.raises(InvalidInputError, match="overflow"):
        gp.set_theta(bad)
    np.testing.assert_array_equal(gp.theta, theta)
    assert_same(before, state(gp))
