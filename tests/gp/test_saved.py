"""Saved GPs (``OnlineGP.save`` / ``load``): round trips predict identically, and every
damaged or altered record is refused in one line naming the file and the key, so that nothing
loads that would later predict NaN. Damage to the archive itself is tested with the reader,
in tests/io/test_npz.py."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from file_damage import assert_refused, drop_array, edited, nan_at, set_array
from ocgp.errors import InvalidInputError
from ocgp.gp import RBF, ConstantMean, NumericalWarning, OnlineGP


def toy_data(rng, n, d):
    X = rng.uniform(-1.0, 1.0, (n, d))
    y = np.sin(3.0 * X[:, 0]) + 0.5 * np.cos(2.0 * X.sum(axis=1)) + 0.05 * rng.normal(size=n)
    return X, y


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """A valid saved GP of 40 points in 2-D with a constant prior mean."""
    path = tmp_path_factory.mktemp("good") / "gp.npz"
    rng = np.random.default_rng(0)
    gp = OnlineGP(RBF(lengthscale=[0.3, 0.7], variance=1.2), noise_variance=2e-3,
                  prior_mean=ConstantMean(0.1))
    gp.add(rng.uniform(-1, 1, (40, 2)), rng.normal(size=40))
    gp.save(path)
    return path


def _inf_packed(arrays):
    arrays["packed"] = arrays["packed"].copy()
    arrays["packed"][7] = np.inf


GP_CASES = {
    "missing_key": (drop_array("packed"), "missing array(s) 'packed'"),
    "wrong_shape": (set_array("X", lambda a: np.zeros((a.shape[0], 3))),
                    "array 'X' has shape (40, 3); expected (n, 2)"),
    "nan": (nan_at("X", (3, 1)), "array 'X' holds nan at [3, 1]; expected finite"),
    "inf": (_inf_packed, "array 'packed' holds inf at [7]; expected finite"),
    "object_array": (set_array("y", lambda a: a.astype(object)),
                     "array 'y' holds pickled Python objects"),
    "wrong_dtype": (set_array("y", lambda a: a.astype(str)),
                    "array 'y' has dtype <U32; expected numbers"),
    "nan_hyperparameter": (set_array("noise_variance", np.array(np.nan)),
                           "array 'noise_variance' is nan; expected a finite number"),
    "altered_factor": (set_array("packed", lambda a: a * np.linspace(1.0, 1.001, a.size)),
                       "array 'packed' does not match the kernel"),
    "altered_hyperparameter": (set_array("kernel_lengthscale", lambda a: 1.5 * a),
                               "array 'packed' is not the Cholesky factor"),
    "altered_z": (set_array("z", lambda a: a + 0.01), "array 'z' does not solve L z"),
    "wrong_version": (set_array("format", np.array("ocgp.OnlineGP/5")),
                      "format ocgp.OnlineGP/5 is newer than this ocgp reads (ocgp.OnlineGP/4); "
                      "upgrade ocgp"),
}


@pytest.mark.parametrize("case", list(GP_CASES))
def test_load_refuses_a_damaged_record(good, tmp_path, case):
    edit, fragment = GP_CASES[case]
    path = edited(good, tmp_path / "gp.npz", edit)
    assert_refused(lambda: OnlineGP.load(path), path, fragment)


def test_load_refuses_a_factor_that_would_divide_by_almost_zero(good, tmp_path):
    path = edited(good, tmp_path / "gp.npz", lambda a: a["packed"].__setitem__(2, 1e-300))
    assert_refused(lambda: OnlineGP.load(path), path,
                   "diagonal entry 1 is 1e-300, below sqrt(noise_variance)")


def test_load_refuses_another_prior_mean_than_the_one_saved(good):
    assert_refused(lambda: OnlineGP.load(good, prior_mean=ConstantMean(0.5)), good,
                   "array 'resid' is not y - prior_mean(X)")


def test_load_names_a_missing_file_an_empty_one_and_a_truncated_one(good, tmp_path):
    assert_refused(lambda: OnlineGP.load(tmp_path / "none.npz"), tmp_path / "none.npz",
                   "OnlineGP file")
    (tmp_path / "empty.npz").write_bytes(b"")
    assert_refused(lambda: OnlineGP.load(tmp_path / "empty.npz"), tmp_path / "empty.npz",
                   "is empty")
    raw = good.read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(InvalidInputError) as info:
        OnlineGP.load(tmp_path / "cut.npz")
    assert str(info.value).endswith("; re-create it with OnlineGP.save")


def test_save_load_round_trip(tmp_path, rng):
    X, y = toy_data(rng, 50, 2)
    gp = OnlineGP(RBF(lengthscale=[0.3, 0.7], variance=1.2), noise_variance=2e-3,
                  prior_mean=ConstantMean(0.1))
    gp.add(X, y)
    path = tmp_path / "gp.npz"
    gp.save(path)
    loaded = OnlineGP.load(path)
    Xs = rng.uniform(-1, 1, (40, 2))
    for a, b in zip(gp.predict(Xs), loaded.predict(Xs), strict=True):
        np.testing.assert_array_equal(a, b)
    assert loaded.log_marginal_likelihood() == gp.log_marginal_likelihood()
    loaded.add(X[0] + 0.01, 0.3)  # still updatable
    gp.add(X[0] + 0.01, 0.3)
    np.testing.assert_allclose(loaded.predict(Xs)[1], gp.predict(Xs)[1], atol=1e-12)
    # No pickle anywhere in the file.
    with np.load(path, allow_pickle=False) as data:
        assert all(data[k].dtype != object for k in data)


def test_a_loaded_gp_saves_the_same_and_an_empty_one_loads(good, tmp_path):
    gp = OnlineGP.load(good)
    Xs = np.random.default_rng(3).uniform(-1, 1, (30, 2))
    gp.save(tmp_path / "again.npz")
    for a, b in zip(gp.predict(Xs), OnlineGP.load(tmp_path / "again.npz").predict(Xs),
                    strict=True):
        np.testing.assert_array_equal(a, b)
    with np.load(good) as first, np.load(tmp_path / "again.npz") as second:
        assert first.files == second.files
        for key in first.files:
            np.testing.assert_array_equal(first[key], second[key])
    empty = OnlineGP(RBF(), noise_variance=1e-2)
    empty.save(tmp_path / "empty.npz")
    assert OnlineGP.load(tmp_path / "empty.npz").n == 0


def test_custom_prior_mean_must_be_passed_to_load(tmp_path):
    gp = OnlineGP(RBF(), noise_variance=1e-2, prior_mean=lambda Z: Z[:, 0])
    gp.add([[0.0, 1.0]], [1.0])
    gp.save(tmp_path / "gp.npz")
    with pytest.raises(InvalidInputError, match="custom prior_mean"):
        OnlineGP.load(tmp_path / "gp.npz")
    OnlineGP.load(tmp_path / "gp.npz", prior_mean=lambda Z: Z[:, 0])


def test_a_gp_that_needed_jitter_round_trips(tmp_path):
    gp = OnlineGP(RBF(lengthscale=1.0), noise_variance=1e-15, noise_variance_bounds=(1e-16, 1.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumericalWarning)
        for i in range(60):
            gp.add(np.array([0.3, -0.2]) + 1e-12 * i, 1.0)
    assert gp.jitter_events > 0
    gp.save(tmp_path / "jitter.npz")
    back = OnlineGP.load(tmp_path / "jitter.npz")
    Xs = np.array([[0.3, -0.2], [0.0, 0.0]])
    for a, b in zip(gp.predict(Xs), back.predict(Xs), strict=True):
        np.testing.assert_array_equal(a, b)
