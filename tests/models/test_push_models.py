"""The push models: the object-centric GP answers a push the same wherever the object stands,
the full-state GP does not; both equal their GP on their inputs; the known-zero ring."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box
from ocgp.geometry.pushes import PushGeometry
from ocgp.models.push_models import FullStatePushModel, ObjectCentricPushModel, PushGPSettings
from ocgp.planning.push_mpc import PushModel

G = PushGeometry(Box((0.04, 0.03, 0.08)), 0.012)
PUSH = np.array([0.0, 0.01, 0.03])
MOVED = np.array([0.03, -0.001, -0.15])


def test_object_centric_predictions_do_not_depend_on_where_the_object_stands() -> None:
    model = ObjectCentricPushModel(G)
    model.observe_push(PUSH, [0.0, 0.0, 0.0], MOVED)
    states = np.array([[0.0, 0.0, 0.0], [0.2, -0.1, 2.0]])
    mean, var = model.predict_push(np.repeat(PUSH[None], 2, 0), states)
    np.testing.assert_allclose(mean[0], mean[1], atol=1e-15)
    np.testing.assert_allclose(mean[0], MOVED, rtol=0.01)
    assert np.all(var[0] < 0.01 * PushGPSettings().output_std ** 2)
    assert isinstance(model, PushModel)


def test_full_state_predictions_change_when_the_object_moved() -> None:
    model = FullStatePushModel(G)
    model.initialise([0.0, 0.0, 0.0])
    model.observe_push(PUSH, [0.0, 0.0, 0.0], MOVED)
    mean, var = model.predict_push(np.repeat(PUSH[None], 2, 0),
                                   [[0.0, 0.0, 0.0], [0.2, -0.1, 2.0]])
    np.testing.assert_allclose(mean[0], MOVED, rtol=0.01)
    assert np.all(np.abs(mean[1]) < 0.1 * np.abs(MOVED))  # a new input: back to the prior
    assert np.all(var[1] > 0.5 * PushGPSettings().output_std ** 2)


@pytest.mark.parametrize("cls", [ObjectCentricPushModel, FullStatePushModel])
def test_a_model_is_its_gp_on_its_inputs(cls) -> None:
    model = cls(G)
    if cls is FullStatePushModel:
        model.initialise([0.05, 0.0, 0.3])
    rng = np.random.default_rng(0)
    for _ in range(5):
        push = np.array([rng.uniform(-math.pi, math.pi), 0.0, rng.uniform(0.005, 0.04)])
        model.observe_push(push, [0.05, 0.0, 0.3], rng.normal(0, 0.01, 3))
    pushes = np.column_stack([rng.uniform(-3, 3, 7), np.zeros(7), np.full(7, 0.02)])
    states = np.tile([0.05, 0.0, 0.3], (7, 1))
    mean, var = model.predict_push(pushes, states)
    ref_mean, ref_var = model.gp.predict(model.inputs(pushes, states))
    np.testing.assert_array_equal(mean, ref_mean)
    np.testing.assert_array_equal(var, ref_var)
    assert model.n_pushes == 5 and model.predict_calls == 1


def test_the_zero_ring_says_a_stroke_that_ends_at_contact_moves_nothing() -> None:
    model = ObjectCentricPushModel(G)
    ring = model.zero_pushes()
    assert ring.shape == (48, 3) and np.all(ring[:, 2] == 0.0)
    mean, var = model.predict_push(ring, np.zeros((48, 3)))
    assert np.all(np.abs(mean) < 1e-12)
    assert np.all(var < 0.01 * PushGPSettings().output_std ** 2)
    deep = ring.copy()
    deep[:, 2] = 0.04
    assert np.all(model.predict_push(deep, np.zeros((48, 3)))[1] > var)


def test_bad_observations_are_one_line() -> None:
    model = ObjectCentricPushModel(G)
    with pytest.raises(InvalidInputError, match="moved must be 3 finite numbers"):
        model.observe_push(PUSH, [0, 0, 0], [1.0, 2.0])
    with pytest.raises(InvalidInputError, match=r"states has shape \(1, 3\); expected finite "
                                                r"\(2, 3\)"):
        model.predict_push(np.zeros((2, 3)), np.zeros((1, 3)))
    with pytest.raises(InvalidInputError, match="lengthscale must be a positive number"):
        PushGPSettings(lengthscale=0.0)


def test_with_symmetry_a_box_push_teaches_its_half_turned_image() -> None:
    model = ObjectCentricPushModel(G, symmetry=True)
    plain = ObjectCentricPushModel(G)
    for m in (model, plain):
        m.observe_push(PUSH, [0.0, 0.0, 0.0], MOVED)
    image = np.array([[PUSH[0] + math.pi, PUSH[1], PUSH[2]]])
    mean, var = model.predict_push(image, np.zeros((1, 3)))
    np.testing.assert_allclose(mean[0], MOVED * [-1, -1, 1], rtol=0.01)  # turned by pi
    assert np.all(var[0] < plain.predict_push(image, np.zeros((1, 3)))[1][0])
    same, _ = model.predict_push(PUSH[None], np.zeros((1, 3)))
    np.testing.assert_allclose(same[0], plain.predict_push(PUSH[None], np.zeros((1, 3)))[0][0],
                               atol=1e-3 * 0.03)


def test_a_rectangle_s_pushes_on_one_face_are_reduced_together() -> None:
    """The reduction's edge lies along the box's diagonal: pushes on the -y face (directions
    about +90 deg, between the corners' angles) are all kept or all turned, never split (the
    first edge, at +-90 deg, split them: a push at 89 deg stayed, one at 91 deg became -89)."""
    model = ObjectCentricPushModel(G, symmetry=True)
    corner = math.atan2(0.03, 0.04)
    for centre in (0.0, 0.5 * math.pi, math.pi, -0.5 * math.pi):
        half = corner if centre in (0.0, math.pi) else 0.5 * math.pi - corner
        a = centre + np.linspace(-0.95, 0.95, 21) * half
        turns = model.turns(np.column_stack([a, np.zeros_like(a), np.full_like(a, 0.02)]))
        assert np.all(turns == turns[0]), centre
        reduced = a - turns
        assert np.all((reduced > corner - math.pi) & (reduced <= corner))
    images = np.array([[0.3, 0.01, 0.02], [0.3 + math.pi, 0.01, 0.02]])
    turns = model.turns(images)
    assert math.isclose(images[0, 0] - turns[0], images[1, 0] - turns[1], abs_tol=1e-12)


def test_a_bottle_is_the_same_from_every_side() -> None:
    from ocgp.geometry import Cylinder

    model = ObjectCentricPushModel(PushGeometry(Cylinder(0.04, 0.2), 0.012), symmetry=True)
    model.observe_push([0.0, 0.0, 0.03], [0, 0, 0], [0.03, 0.0, 0.0])
    mean, _ = model.predict_push([[1.0, 0.0, 0.03]], np.zeros((1, 3)))
    np.testing.assert_allclose(mean[0], [0.03 * math.cos(1.0), 0.03 * math.sin(1.0), 0.0],
                               atol=1e-3)


@pytest.mark.parametrize("cls", [ObjectCentricPushModel, FullStatePushModel])
def test_per_depth_a_push_teaches_every_depth_in_proportion(cls) -> None:
    settings = PushGPSettings(per_depth=True)
    model = cls(G, settings)
    assert model.zero_pushes().shape == (0, 3)  # depth 0 moves nothing by construction
    assert model.gp.n == 0 and model.input_dim == cls.feature_dim - 1
    if cls is FullStatePushModel:
        model.initialise([0.0, 0.0, 0.0])
    model.observe_push(PUSH, [0.0, 0.0, 0.0], MOVED)
    depths = np.array([0.0, 0.01, 0.03, 0.06])
    pushes = np.column_stack([np.zeros(4), np.full(4, PUSH[1]), depths])
    mean, var = model.predict_push(pushes, np.zeros((4, 3)))
    np.testing.assert_allclose(mean[2], MOVED, rtol=0.01)  # the depth it saw
    np.testing.assert_allclose(mean, np.outer(depths / PUSH[2], mean[2]), atol=1e-15)
    np.testing.assert_allclose(var, np.outer((depths / PUSH[2]) ** 2, var[2]), atol=1e-20)
    ref_mean, ref_var = model.gp.predict(model.inputs(pushes, np.zeros((4, 3))))
    ratio = depths[:, None] / settings.input_scale
    np.testing.assert_allclose(mean, ratio * np.asarray(ref_mean), atol=1e-15)
    np.testing.assert_allclose(var, ratio**2 * np.asarray(ref_var), atol=1e-20)
    plain = cls(G)  # depth in the input: a deeper stroke it has not seen is back at the prior
    if cls is FullStatePushModel:
        plain.initialise([0.0, 0.0, 0.0])
    plain.observe_push(PUSH, [0.0, 0.0, 0.0], MOVED)
    assert plain.predict_push(pushes[3:], np.zeros((1, 3)))[1][0, 0] > 10 * var[3, 0]


def test_per_depth_refuses_to_learn_a_push_of_no_depth() -> None:
    model = ObjectCentricPushModel(G, PushGPSettings(per_depth=True))
    with pytest.raises(InvalidInputError, match="push depth must be positive"):
        model.observe_push([0.0, 0.0, 0.0], [0, 0, 0], [0.0, 0.0, 0.0])
    assert model.gp.n == 0 and model.n_pushes == 0


def test_fit_after_fits_ard_hyperparameters_from_the_nth_push() -> None:
    settings = PushGPSettings(per_depth=True, fit_after=4)
    model = ObjectCentricPushModel(G, settings)
    theta0 = model.gp.theta.copy()
    assert theta0.size == 1 + 3 + 1  # variance, one lengthscale per input, noise
    rng = np.random.default_rng(1)
    for k in range(6):
        angle = rng.uniform(-math.pi, math.pi)
        offset = rng.uniform(-0.01, 0.01)
        depth = rng.uniform(0.01, 0.04)
        turn = -5.0 * offset * depth / 0.03  # the turn varies with the offset only
        model.observe_push([angle, offset, depth], [0, 0, 0],
                           [depth * math.cos(angle), depth * math.sin(angle), turn])
        assert model.fits == max(0, k + 2 - 4)
        if k < 3:
            np.testing.assert_array_equal(model.gp.theta, theta0)
    assert not np.array_equal(model.gp.theta, theta0)
    lengthscales = np.exp(model.gp.theta[1:4])
    assert np.all((lengthscales >= 0.1 - 1e-9) & (lengthscales <= 10.0 + 1e-9))
    with pytest.raises(InvalidInputError, match="fit_after must be an integer >= 0"):
        PushGPSettings(fit_after=-1)
    with pytest.raises(InvalidInputError, match="per_depth must be true or false"):
        PushGPSettings(per_depth=1)  # type: ignore[arg-type]


@pytest.mark.parametrize("cls", [ObjectCentricPushModel, FullStatePushModel])
@pytest.mark.parametrize("per_depth", [False, True])
def test_the_prior_mean_moves_the_object_along_the_push_until_it_learns(cls, per_depth
                                                                         ) -> None:
    settings = PushGPSettings(per_depth=per_depth, mean_gain=0.8, zero_angles=0)
    model = cls(G, settings)
    if cls is FullStatePushModel:
        model.initialise([0.0, 0.0, 0.0])
    pushes = np.array([[0.5, 0.0, 0.02], [-2.0, 0.01, 0.04]])
    states = np.zeros((2, 3))
    mean, _ = model.predict_push(pushes, states)
    expected = 0.8 * pushes[:, 2:3] * np.column_stack([np.cos(pushes[:, 0]),
                                                       np.sin(pushes[:, 0]), np.zeros(2)])
    np.testing.assert_allclose(mean, expected, atol=1e-15)
    # what a push did beyond the prior is learnt: the same push is then predicted as seen
    model.observe_push(PUSH, [0.0, 0.0, 0.0], MOVED)
    mean, _ = model.predict_push(PUSH[None], np.zeros((1, 3)))
    np.testing.assert_allclose(mean[0], MOVED, rtol=0.02, atol=1e-4)
    plain = cls(G, PushGPSettings(per_depth=per_depth, zero_angles=0))
    if cls is FullStatePushModel:
        plain.initialise([0.0, 0.0, 0.0])
    assert np.allclose(plain.predict_push(pushes, states)[0], 0.0)
    with pytest.raises(InvalidInputError, match=r"mean_gain must be a number in \[0, 2\]"):
        PushGPSettings(mean_gain=-1.0)


def test_with_symmetry_the_prior_mean_is_the_same() -> None:
    settings = PushGPSettings(per_depth=True, mean_gain=1.0)
    pushes = np.array([[0.3, 0.0, 0.03], [0.3 + math.pi, 0.0, 0.03], [2.0, 0.01, 0.02]])
    a = ObjectCentricPushModel(G, settings, symmetry=True).predict_push(pushes, np.zeros((3, 3)))
    b = ObjectCentricPushModel(G, settings).predict_push(pushes, np.zeros((3, 3)))
    np.testing.assert_allclose(a[0], b[0], atol=1e-12)
