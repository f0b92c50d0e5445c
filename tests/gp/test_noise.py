"""The observation noise's variance and bounds are checked by name wherever they enter."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.gp import RBF, OnlineGP
from ocgp.gp.noise import check_noise_bounds, check_noise_variance


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda: check_noise_variance(0.0), "noise_variance must be positive and finite"),
        (lambda: check_noise_variance(np.inf), "got inf"),
        (lambda: check_noise_variance("big"), "noise_variance must be a positive number"),
        (lambda: check_noise_variance(1e300), "noise_variance=1e+300 is out of"),
        (lambda: check_noise_bounds((1e-8, np.inf)), "0 < low <= high"),
        (lambda: check_noise_bounds((0.1, 0.01)), "0 < low <= high"),
        (lambda: OnlineGP(RBF(), noise_variance=1e300), "noise_variance=1e+300 is out of"),
        (lambda: OnlineGP(RBF(), noise_variance_bounds=(1e-8, np.inf)), "0 < low <= high"),
    ],
)
def test_bad_noise_is_refused_by_name(make, fragment):
    with pytest.raises(InvalidInputError) as info:
        make()
    assert fragment in str(info.value)


def test_good_noise_comes_back_as_floats():
    assert check_noise_variance(np.float64(1e-3)) == 1e-3
    assert check_noise_bounds((np.float64(1e-8), 1)) == (1e-8, 1.0)
