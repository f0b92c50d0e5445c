"""Saved GPs keep their kernel: every kind (RBF, Matern, sums, products, scales) loads as the
same kernel and predicts identically; plain RBF GPs are still written in format version 1, as
before other kernels existed; damaged kernel arrays are refused in one line naming the key."""

from __future__ import annotations

import numpy as np
import pytest

from file_damage import assert_refused, drop_array, edited, set_array
from ocgp.errors import InvalidInputError
from ocgp.gp import OnlineGP
from ocgp.gp.kernels import RBF, Constant, Matern32, Matern52, make_kernel
from ocgp.gp.saved import RBF_KEYS, RECORD_KEYS

KERNELS = {
    "rbf": lambda: RBF([0.3, 0.7], 1.2),
    "matern32": lambda: Matern32(0.5, 0.8),
    "matern52": lambda: Matern52([0.4, 0.9], 1.1),
    "sum": lambda: Matern52(0.5, 0.7) + RBF([0.2, 0.3], 0.2),
    "product": lambda: Matern32([0.6, 0.6], 1.0) * RBF(1.5, 1.3),
    "scaled_sum": lambda: 2.0 * (Matern52(0.5) + Constant(0.3)),
}


def _data(n=40, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 2))
    return X, np.sin(3 * X[:, 0]) + 0.1 * rng.normal(size=n)


@pytest.mark.parametrize("name", list(KERNELS))
def test_every_kernel_kind_round_trips_through_save_and_load(name, tmp_path):
    gp = OnlineGP(KERNELS[name](), noise_variance=2e-3)
    X, y = _data()
    gp.add(X, y)
    gp.save(tmp_path / "gp.npz")
    back = OnlineGP.load(tmp_path / "gp.npz")
    assert type(back.kernel) is type(gp.kernel) and repr(back.kernel) == repr(gp.kernel)
    np.testing.assert_array_equal(back.kernel.theta, gp.kernel.theta)
    np.testing.assert_array_equal(back.kernel.bounds, gp.kernel.bounds)
    Xs = np.random.default_rng(1).uniform(-1, 1, (25, 2))
    for a, b in zip(gp.predict(Xs), back.predict(Xs), strict=True):
        np.testing.assert_array_equal(a, b)
    back.add(Xs[:3], np.zeros(3))  # still updatable in O(n^2), same as the original
    gp.add(Xs[:3], np.zeros(3))
    np.testing.assert_allclose(back.predict(Xs)[1], gp.predict(Xs)[1], atol=1e-12)
    with np.load(tmp_path / "gp.npz", allow_pickle=False) as data:
        assert all(data[k].dtype != object for k in data)
        assert str(data["format"]) == ("ocgp.OnlineGP/1" if name == "rbf" else "ocgp.OnlineGP/2")


def test_a_plain_rbf_gp_is_written_exactly_as_before_kernel_kinds(tmp_path):
    """Version 1, the same keys: files of RBF GPs (every model's) stay as they were."""
    gp = OnlineGP(make_kernel("rbf", 0.3, 1.2), noise_variance=2e-3)
    gp.add(*_data())
    gp.save(tmp_path / "gp.npz")
    with np.load(tmp_path / "gp.npz") as data:
        assert set(data.files) == {"format", *RECORD_KEYS, *RBF_KEYS}


@pytest.fixture(scope="module")
def matern_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("matern") / "gp.npz"
    gp = OnlineGP(Matern52([0.4, 0.9], 1.1) + RBF(0.3, 0.2), noise_variance=2e-3)
    gp.add(*_data())
    gp.save(path)
    return path


CASES = {
    "unknown_kind": (set_array("kernel_kind", np.array("periodic")),
                     "array 'kernel_kind' is 'periodic'; expected one of"),
    "kind_not_text": (set_array("kernel_kind", np.array(3.0)),
                      "array 'kernel_kind' is array of shape (): 3.; expected one string"),
    "no_kind": (drop_array("kernel_kind"), "missing array(s) 'kernel_kind'"),
    "missing_part_array": (drop_array("kernel_0/lengthscale"),
                           "missing array 'kernel_0/lengthscale' of the sum kernel"),
    "nan_lengthscale": (set_array("kernel_0/lengthscale", np.array([np.nan, 1.0])),
                        "array 'kernel_0/lengthscale' holds nan at [0]"),
    "negative_variance": (set_array("kernel_1/variance", np.array(-1.0)),
                          "variance must be a positive finite number"),
    "part_swapped_to_rbf": (set_array("kernel_0/kind", np.array("rbf")),
                            "array 'packed' is not the Cholesky factor"),
    "altered_lengthscale": (set_array("kernel_1/lengthscale", lambda a: 1.5 * a),
                            "array 'packed' is not the Cholesky factor"),
    "bad_bounds": (set_array("kernel_0/variance_bounds", np.array([1.0, 2.0, 3.0])),
                   "do not describe a sum kernel"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_damaged_kernel_arrays_are_refused_by_key(matern_file, tmp_path, case):
    edit, fragment = CASES[case]
    path = edited(matern_file, tmp_path / "gp.npz", edit)
    assert_refused(lambda: OnlineGP.load(path), path, fragment)


def test_a_kernel_class_without_a_kind_of_its_own_is_not_saved_as_its_base(tmp_path):
    class Shifted(RBF):
        """A subclass that keeps RBF's kind: it would load as a plain RBF."""

    gp = OnlineGP(Shifted(0.5), noise_variance=1e-2)
    assert type(gp.kernel) is Shifted  # the GP's copy keeps the class (clone_with_theta)
    with pytest.raises(InvalidInputError, match="class .*Shifted cannot be saved: its kind "
                                                "'rbf' loads as another class"):
        gp.save(tmp_path / "gp.npz")
