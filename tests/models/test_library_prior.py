"""Library priors: the pooled mean's variance grows away from the library's data and stays
high where library objects disagree; far from data the prior is the from-scratch one; keys;
install, guard and drop on an object model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp.geometry import Box, pose_from_xy_yaw
from ocgp.gp import OnlineGP
from ocgp.models import DEFAULT_GP
from ocgp.models.library_prior import (
    LibraryObject,
    applied_theta,
    install_prior,
    library_key,
    meta_hyperparameters,
    pooled_prior,
)
from ocgp.models.object_centric import ObjectCentricModel
from ocgp.models.priors import physical_prior

VAR0 = DEFAULT_GP.signal_std**2
NOISE = DEFAULT_GP.noise_std**2


def _bump(X: np.ndarray, height: float, width: float = 0.03) -> np.ndarray:
    return height * np.exp(-np.sum(X**2, axis=1) / (2 * width**2))


def _objects(heights: list[float], seed: int = 0, n: int = 150,
             width: float = 0.03) -> list[LibraryObject]:
    rng = np.random.default_rng(seed)
    out = []
    for h in heights:
        X = rng.uniform(-0.05, 0.05, (n, 2))
        out.append(LibraryObject(X, _bump(X, h, width) + math.sqrt(NOISE) * rng.normal(size=n),
                                 np.zeros(n)))
    return out


def _prior_gp(objects: list[LibraryObject]) -> OnlineGP:
    gp = DEFAULT_GP.make_gp(2)
    points = pooled_prior(objects, gp.kernel, gp.noise_variance)
    if points.size:
        gp.add(points.X, points.y, noise_variance=np.maximum(points.noise - NOISE, 0.0))
    return gp


def test_variance_grows_away_from_library_data() -> None:
    gp = _prior_gp(_objects([0.2, 0.21, 0.19, 0.2, 0.205, 0.195, 0.2, 0.2]))
    ray = np.stack([np.linspace(0.0, 0.3, 31), np.zeros(31)], axis=1)
    mean, var = gp.predict(ray)
    assert var[0] < 0.1 * VAR0  # the library agrees here
    assert mean[0] == pytest.approx(0.2, abs=0.02)
    outside = ray[:, 0] >= 0.06
    assert np.all(np.diff(var[outside]) >= -1e-12)  # grows outwards, beyond the data
    assert var[-1] == pytest.approx(VAR0, rel=1e-9)  # far away: the from-scratch prior
    assert abs(mean[-1]) < 1e-9


def test_disagreeing_library_stays_uncertain() -> None:
    agree = _prior_gp(_objects([0.2] * 6))
    split = _prior_gp(_objects([0.0, 0.3, 0.0, 0.3, 0.0, 0.3]))  # tipping and sliding alike
    centre = np.zeros((1, 2))
    assert split.predict(centre)[1][0] > 0.4 * VAR0
    assert split.predict(centre)[1][0] > 10 * agree.predict(centre)[1][0]


def test_few_objects_prove_little() -> None:
    two = _prior_gp(_objects([0.2, 0.2]))
    many = _prior_gp(_objects([0.2] * 12))
    assert two.predict(np.zeros((1, 2)))[1][0] > 3 * many.predict(np.zeros((1, 2)))[1][0]
    assert _prior_gp(_objects([0.2])).n == 0  # one object: no spread, no pseudo-points


def test_prior_never_below_scratch_far_from_data() -> None:
    rng = np.random.default_rng(3)
    gp = _prior_gp(_objects([0.2] * 8))
    far = rng.uniform(0.2, 0.5, (200, 2)) * rng.choice([-1, 1], (200, 2))
    assert np.all(gp.predict(far)[1] >= VAR0 * (1 - 1e-9))


@pytest.mark.filterwarnings("ignore::ocgp.gp.FitWarning")
def test_meta_hyperparameters_and_the_variance_floor() -> None:
    gp = DEFAULT_GP.make_gp(2)
    fit = meta_hyperparameters(gp, _objects([0.05] * 4, width=0.01), prior=physical_prior())
    assert 0.005 < math.exp(fit.theta[1]) < 0.019  # the bumps' 1 cm, roughly
    assert math.exp(fit.theta[0]) < VAR0  # the data's small amplitude, free in the fit
    theta = applied_theta(fit, gp)
    assert math.exp(theta[0]) == pytest.approx(VAR0)  # the model never surer far away
    np.testing.assert_array_equal(theta[1:], fit.theta[1:])
    assert fit.n_tasks == 4
    # bumps wider than the fresh lengthscale: the fit stops at it, never beyond
    wide = meta_hyperparameters(gp, _objects([0.05] * 4, width=0.06), prior=physical_prior())
    assert math.exp(applied_theta(wide, gp)[1]) == pytest.approx(DEFAULT_GP.lengthscale)
    assert np.all(applied_theta(wide, gp)[1:-1] <= gp.kernel.theta[1:])


def test_library_keys() -> None:
    assert library_key(None, 0.041, 0.2) == "cylinder-r40-h200"
    assert library_key(None, 0.036, 0.2) == "cylinder-r40-h200"
    assert library_key(None, 0.03, 0.26) == "cylinder-r30-h260"
    assert library_key(Box((0.02, 0.03, 0.1)), 0.04, 0.2) == "box-40x60x200"


def _model() -> ObjectCentricModel:
    model = ObjectCentricModel(interaction_radius=0.1)
    model.initialise_boundary(0.12, 0.01)
    return model


def test_install_guard_and_drop() -> None:
    model = _model()
    known = model.gp.n
    # a library of objects that never tip in front of the object (x < 0, its frame)
    objs = []
    rng = np.random.default_rng(0)
    for _ in range(8):
        X = rng.uniform([-0.09, -0.03], [-0.03, 0.03], (100, 2))
        objs.append(LibraryObject(X, 1e-3 * rng.normal(size=100), np.zeros(100)))
    points = pooled_prior(objs, model.gp.kernel, model.gp.noise_variance)
    theta = model.gp.theta
    installed = install_prior(model, theta + [0.0, 0.1, 0.0], points)
    assert installed.hyperparameters
    assert installed.start == known and installed.count == points.size > 0
    obj = pose_from_xy_yaw(0.0, 0.0)
    robot = pose_from_xy_yaw(-0.06, 0.0, 0.12)
    assert model.predict(robot[None], obj)[1][0] < 0.05 * VAR0
    assert not installed.conflicts(model, robot, obj, 0.0, 4.0)
    assert installed.conflicts(model, robot, obj, math.radians(15), 4.0)  # unlike its kind
    model.observe(robot, obj, math.radians(15))
    key = model.data_key()
    installed.drop(model)
    assert model.data_key() != key
    np.testing.assert_array_equal(model.gp.theta, theta)
    fresh = _model()
    fresh.observe(robot, obj, math.radians(15))
    q = pose_from_xy_yaw(np.linspace(-0.1, 0.1, 9), np.zeros(9), 0.12)
    np.testing.assert_allclose(model.predict(q, obj)[0], fresh.predict(q, obj)[0], atol=1e-8)
    np.testing.assert_allclose(model.predict(q, obj)[1], fresh.predict(q, obj)[1], atol=1e-8)
    own = installed.own_points(model)
    assert own.X.shape == (1, 2) and own.y[0] == pytest.approx(math.radians(15))


def test_install_refuses_what_it_cannot_keep() -> None:
    from ocgp.errors import InvalidInputError
    from ocgp.models.defaults import GPDefaults

    sparse = ObjectCentricModel(GPDefaults(kind="sparse").make_gp(2))
    with pytest.raises(InvalidInputError, match="exact"):
        install_prior(sparse)
