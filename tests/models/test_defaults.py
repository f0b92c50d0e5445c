"""GP defaults: one source (DEFAULT_GP, the experiments' 2 cm, 17 deg, 0.6 deg), values
whose squares stay finite, and fit bounds that include the values given."""

from __future__ import annotations

import math

import pytest

from ocgp.errors import InvalidInputError
from ocgp.models import DEFAULT_GP, FullStateModel, GPDefaults, ObjectCentricModel


def test_default_gp_is_the_experiments_hyperparameters():
    assert DEFAULT_GP == GPDefaults() == GPDefaults(lengthscale=0.02,
                                                    signal_std=math.radians(17.0),
                                                    noise_std=math.radians(0.6))
    for gp in (ObjectCentricModel().gp, FullStateModel(1).gp):
        assert gp.kernel.lengthscale[0] == 0.02
        assert gp.kernel.variance == pytest.approx(math.radians(17.0) ** 2, rel=1e-12)
        assert gp.noise_variance == math.radians(0.6) ** 2


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda: GPDefaults(signal_std=1e300), "GPDefaults.signal_std=1e+300 is out of range"),
        (lambda: GPDefaults(noise_std=float("nan")), "GPDefaults.noise_std=nan is out of range"),
        (lambda: GPDefaults(lengthscale=1e-300), "GPDefaults.lengthscale=1e-300 is out of"),
        (lambda: GPDefaults(signal_std="big"), "GPDefaults.signal_std must be a number"),
    ],
)
def test_values_whose_squares_overflow_are_refused(make, fragment):
    with pytest.raises(InvalidInputError) as info:
        make()
    assert fragment in str(info.value)


def test_make_gp_widens_the_fit_bounds_to_include_the_values_given():
    gp = GPDefaults(lengthscale=2.0, signal_std=10.0, noise_std=1.0).make_gp(2)
    assert gp.kernel.variance == pytest.approx(100.0) and gp.noise_variance == 1.0
    assert gp.kernel.variance_bounds[1] >= 100.0 and gp.kernel.lengthscale_bounds[1] >= 2.0
    assert gp.input_dim == 2


def test_kind_budget_and_kernel_pick_the_gp():
    from ocgp.gp import SparseOnlineGP
    from ocgp.gp.kernels import RBF, Matern32, Matern52

    assert (DEFAULT_GP.kind, DEFAULT_GP.kernel) == ("exact", "rbf")
    assert type(DEFAULT_GP.make_gp(2).kernel) is RBF
    gp = GPDefaults(kind="sparse", budget=50, kernel="matern52").make_gp(2)
    assert isinstance(gp, SparseOnlineGP) and gp.budget == 50
    assert type(gp.kernel) is Matern52 and gp.kernel.lengthscale[0] == 0.02
    assert type(GPDefaults(kernel="matern32").make_gp(3).kernel) is Matern32
    model = ObjectCentricModel(GPDefaults(kind="sparse", budget=10).make_gp(2))
    for i in range(30):  # the model takes the bounded GP beyond its budget
        model.observe([0.001 * i, 0.01, 0.1, 0, 0, 0, 1], [0, 0, 0, 0, 0, 0, 1], 0.01 * i)
    mean, var = model.predict([[0.01, 0.01, 0.1, 0, 0, 0, 1]], [0, 0, 0, 0, 0, 0, 1])
    assert model.gp.n == 30 and model.gp.sparse and var[0] >= 0
    back = ObjectCentricModel.from_arrays(model.to_arrays())  # a model file keeps its kind
    assert isinstance(back.gp, SparseOnlineGP) and back.gp.n == 30
    assert back.predict([[0.01, 0.01, 0.1, 0, 0, 0, 1]], [0, 0, 0, 0, 0, 0, 1])[1] == var


@pytest.mark.parametrize(("kwargs", "fragment"), [
    ({"kind": "fast"}, "gp.kind='fast' is not a GP kind; expected one of 'exact', 'sparse'"),
    ({"kernel": "cubic"}, "gp.kernel='cubic' is not a kernel"),
    ({"budget": 1}, "gp.budget=1 is out of range"),
])
def test_bad_kind_kernel_or_budget_is_one_line_naming_the_key(kwargs, fragment):
    with pytest.raises(InvalidInputError) as info:
        GPDefaults(**kwargs)
    assert fragment in str(info.value) and "\n" not in str(info.value)
