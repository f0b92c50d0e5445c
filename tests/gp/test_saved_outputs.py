"""Saved GPs carry their number of outputs: a multi-output GP (format ``ocgp.OnlineGP/4``, and
the bounded GP's record around it) round-trips with its ``k`` and scales, damaged output arrays
are refused in one line, and single-output files, those written before outputs existed
(``tests/gp/data/old_*.npz``, written by ocgp at f0feb16) included, load as ``k = 1`` and are
written again byte for byte."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from file_damage import assert_refused, drop_array, edited, set_array
from ocgp.gp import RBF, OnlineGP, SparseOnlineGP

DATA = Path(__file__).parent / "data"
SCALES = np.array([1.0, 0.25, 4.0])


def data(rng, n, k):
    X = rng.uniform(-1.0, 1.0, (n, 2))
    Y = np.stack([np.sin(3.0 * X[:, 0] + j) for j in range(k)], axis=1)
    return X, Y + 0.05 * rng.normal(size=(n, k))


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    path = tmp_path_factory.mktemp("multi") / "gp.npz"
    rng = np.random.default_rng(0)
    gp = OnlineGP(RBF(lengthscale=0.4), 1e-2, n_outputs=3, output_scale=SCALES)
    gp.add(*data(rng, 25, 3))
    gp.save(path)
    return path


def test_multi_output_round_trip(good, tmp_path, rng):
    gp = OnlineGP.load(good)
    assert gp.n_outputs == 3 and gp.y.shape == (25, 3)
    np.testing.assert_array_equal(gp.output_scale, SCALES)
    with np.load(good) as arrays:
        assert str(arrays["format"]) == "ocgp.OnlineGP/4"
        assert int(arrays["n_outputs"]) == 3 and arrays["z"].shape == (25, 3)
    Xs = rng.uniform(-1, 1, (12, 2))
    gp.save(tmp_path / "again.npz")
    assert (tmp_path / "again.npz").read_bytes() == good.read_bytes()
    again = OnlineGP.load(tmp_path / "again.npz")
    for a, b in zip(gp.predict(Xs), again.predict(Xs), strict=True):
        np.testing.assert_array_equal(a, b)
    X, Y = data(rng, 3, 3)
    gp.add(X, Y)  # still updatable
    assert gp.predict(Xs)[0].shape == (12, 3)


@pytest.mark.parametrize("points", [10, 40])  # exact (under budget), then summarised
def test_bounded_multi_output_round_trip(tmp_path, rng, points):
    gp = SparseOnlineGP(RBF(lengthscale=0.4), 1e-2, budget=20, n_outputs=3,
                        output_scale=SCALES)
    gp.add(*data(rng, points, 3))
    path = tmp_path / "sparse.npz"
    gp.save(path)
    loaded = OnlineGP.load(path)  # the reader picks the bounded GP by its format
    assert isinstance(loaded, SparseOnlineGP) and loaded.n_outputs == 3
    assert loaded.sparse == (points > 20)
    Xs = rng.uniform(-1, 1, (12, 2))
    for a, b in zip(gp.predict(Xs), loaded.predict(Xs), strict=True):
        np.testing.assert_array_equal(a, b)
    X, Y = data(rng, 5, 3)
    gp.add(X, Y)
    loaded.add(X, Y)
    for a, b in zip(gp.predict(Xs), loaded.predict(Xs), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)


@pytest.mark.parametrize(("name", "key"), [("old_v1_rbf", "v1"), ("old_v2_matern", "v2"),
                                           ("old_v3_noise", "v3"), ("old_sparse", "sparse")])
def test_files_written_before_outputs_load_as_one_output_and_save_the_same(tmp_path, name,
                                                                           key):
    path = DATA / f"{name}.npz"
    gp = OnlineGP.load(path)
    assert gp.n_outputs == 1 and gp.y.ndim == 1
    with np.load(DATA / "old_expected.npz") as expected:
        mean, var = gp.predict(expected["Xs"])
        # to rounding: the expected values were written on one BLAS thread, and a sum's order
        # on several threads moves the last bit (the file itself must come back byte for byte)
        np.testing.assert_allclose(mean, expected[f"{key}_mean"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(var, expected[f"{key}_var"], rtol=0, atol=1e-12)
    gp.save(tmp_path / "again.npz")
    assert (tmp_path / "again.npz").read_bytes() == path.read_bytes()


def test_a_single_output_gp_writes_no_output_arrays(rng):
    gp = OnlineGP(RBF(lengthscale=0.4), 1e-2, n_outputs=1)
    X, Y = data(rng, 5, 1)
    gp.add(X, Y[:, 0])
    arrays = gp.to_arrays()
    assert str(arrays["format"]) == "ocgp.OnlineGP/1"
    assert "n_outputs" not in arrays and "output_scale" not in arrays


CASES = {
    "missing_n_outputs": (drop_array("n_outputs"), "missing array(s) 'n_outputs'"),
    "missing_scale": (drop_array("output_scale"), "missing array(s) 'output_scale'"),
    "one_output": (set_array("n_outputs", np.array(1)), "array 'n_outputs' is 1"),
    "scale_shape": (set_array("output_scale", np.ones(2)),
                    "array 'output_scale' has shape (2,); expected (3,)"),
    "scale_negative": (set_array("output_scale", np.array([1.0, -1.0, 1.0])),
                       "array 'output_scale' holds a scale <= 0"),
    "targets_shape": (set_array("z", lambda a: a[:, :2]),
                      "array 'z' has shape (25, 2); expected (n, 3)"),
    "altered_z": (set_array("z", lambda a: a + np.array([0.0, 0.01, 0.0])),
                  "array 'z' does not solve L z = resid (row 22, output 1"),
    "altered_y": (set_array("y", lambda a: a + np.array([0.0, 0.0, 0.5])),
                  "array 'resid' is not y - prior_mean(X) (row 24, output 2"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_load_refuses_damaged_output_arrays(good, tmp_path, case):
    edit, fragment = CASES[case]
    path = edited(good, tmp_path / "gp.npz", edit)
    assert_refused(lambda: OnlineGP.load(path), path, fragment)
