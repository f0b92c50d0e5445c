"""The gated full-state baseline: the object-centric interaction prior on the full-state GP."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp import InvalidInputError, pose_from_xy_yaw
from ocgp.models import FullStateModel, boundary_count
from ocgp.models.full_state import GatedFullStateModel

EE_Z = 0.12
R = 0.10


def two_objects(dx=0.3):
    return np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(dx, 0.0)])


def test_beyond_every_radius_the_prediction_is_zero_with_zero_variance():
    objs = two_objects()
    gated = GatedFullStateModel(2, interaction_radius=R, object_radii=[0.04, 0.04])
    plain = FullStateModel(2)
    robots = pose_from_xy_yaw(np.array([0.0, 0.05, 0.15, -0.3, 0.3]),
                              np.array([0.0, 0.0, 0.0, 0.0, 0.09]), EE_Z)
    mean, var = gated.predict(robots, objs)
    p_mean, p_var = plain.predict(robots, objs)
    inside = np.array([True, True, False, False, True])
    np.testing.assert_array_equal(mean[~inside], 0.0)
    np.testing.assert_array_equal(var[~inside], 0.0)
    np.testing.assert_allclose(var[inside], p_var[inside])  # the same GP within the gate
    np.testing.assert_allclose(mean[inside], p_mean[inside])


def test_observations_beyond_the_gate_are_not_learnt():
    objs = two_objects()
    model = GatedFullStateModel(2, interaction_radius=R)
    assert model.observe(pose_from_xy_yaw(0.05, 0.0, EE_Z), objs, [0.2, 0.0])
    assert not model.observe(pose_from_xy_yaw(0.15, 0.0, EE_Z), objs, [0.0, 0.0])
    assert model.gp.n == 1 and model.n_skipped == 1
    assert model.gp.y[0] == pytest.approx(0.2)  # the largest angle, as the full-state model


def test_boundary_samples_are_the_union_boundary_of_the_circles():
    far = two_objects(0.5)  # circles apart: every circle point is known zero
    model = GatedFullStateModel(2, interaction_radius=R)
    added = model.initialise_boundary(far, EE_Z, spacing=0.01)
    assert added == 2 * boundary_count(R, 0.01) == model.gp.n
    np.testing.assert_array_equal(model.gp.y, 0.0)
    near = two_objects(0.1)  # overlapping circles: points inside the other circle are dropped
    pts = GatedFullStateModel(2, interaction_radius=R).boundary_points(near, 0.01)
    assert 0 < len(pts) < 2 * boundary_count(R, 0.01)
    d = np.hypot(pts[:, None, 0] - near[None, :, 0], pts[:, None, 1] - near[None, :, 1])
    assert np.all(d >= R * (1 - 1e-9))
    assert np.all(np.isclose(d, R).any(axis=1))  # each on some circle


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 0.25), st.floats(-np.pi, np.pi))
def test_boundary_points_lie_on_a_circle_and_outside_every_other(dx, yaw):
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0, 0.0, yaw), pose_from_xy_yaw(dx, 0.02)])
    pts = GatedFullStateModel(2, interaction_radius=R).boundary_points(objs, 0.02)
    d = np.hypot(pts[:, None, 0] - objs[None, :, 0], pts[:, None, 1] - objs[None, :, 1])
    assert np.all(d >= R * (1 - 1e-9)) and np.all(np.isclose(d, R).any(axis=1))


def test_boundary_is_refreshed_when_an_object_moves_far_enough():
    objs = two_objects()
    model = GatedFullStateModel(2, interaction_radius=R, boundary_refresh=0.02)
    n0 = model.initialise_boundary(objs, EE_Z, spacing=0.02)
    robot = pose_from_xy_yaw(0.05, 0.0, EE_Z)
    model.observe(robot, objs, [0.0, 0.0])
    assert model.gp.n == n0 + 1  # not moved: no refresh
    moved = objs.copy()
    moved[0, 0] += 0.03
    model.observe(robot, moved, [0.0, 0.0])
    assert model.gp.n > n0 + 2 and model.n_boundary > n0


def test_the_trackers_noise_alone_never_refreshes_the_boundary():
    """Noisy estimates of objects that stay put (1 cm std, the issue's coarse tracker) add one
    point a step and no boundary samples; a move beyond the noise still refreshes them."""
    rng = np.random.default_rng(0)
    objs = two_objects()
    model = GatedFullStateModel(2, interaction_radius=R, boundary_refresh=0.02)
    n0 = model.initialise_boundary(objs, EE_Z, spacing=0.02)
    cov = np.zeros((2, 6, 6))
    cov[:, 0, 0] = cov[:, 1, 1] = 0.01**2
    robot = pose_from_xy_yaw(0.05, 0.0, EE_Z)
    for _ in range(40):
        noisy = objs.copy()
        noisy[:, :2] += rng.normal(0, 0.01, (2, 2))
        model.observe(robot, noisy, [0.0, 0.0], pose_cov=cov)
    assert model.gp.n == n0 + 40 and model.n_boundary == n0
    moved = objs.copy()
    moved[0, 0] += 0.08
    model.observe(robot, moved, [0.0, 0.0], pose_cov=cov)
    assert model.n_boundary > n0


def test_initial_samples_beyond_the_gate_are_dropped_and_settings_checked():
    objs = two_objects()
    model = GatedFullStateModel(2, interaction_radius=R)
    robots = pose_from_xy_yaw(np.array([-0.25, 0.02]), np.array([0.0, 0.0]), EE_Z)
    assert model.initialise(robots, objs) == 1
    with pytest.raises(InvalidInputError, match="interaction_radius"):
        GatedFullStateModel(2, interaction_radius=0.0)
    with pytest.raises(InvalidInputError, match="object_radii"):
        GatedFullStateModel(2, interaction_radius=R, object_radii=[0.04, -1.0])


def test_round_trip_through_arrays(tmp_path):
    objs = two_objects()
    model = GatedFullStateModel(2, interaction_radius=R, object_radii=[0.04, 0.05],
                                boundary_refresh=0.03)
    model.initialise_boundary(objs, EE_Z, 0.02)
    model.observe(pose_from_xy_yaw(0.05, 0.0, EE_Z), objs, [0.1, 0.0])
    back = GatedFullStateModel.from_arrays(model.to_arrays())
    robots = pose_from_xy_yaw(np.linspace(-0.2, 0.4, 13), np.zeros(13), EE_Z)
    for a, b in zip(model.predict(robots, objs), back.predict(robots, objs), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)
    assert back.boundary_refresh == 0.03 and back.n_boundary == model.n_boundary
    with pytest.raises(InvalidInputError, match="kind"):
        FullStateModel.from_arrays(model.to_arrays())


def test_a_saved_gated_model_loads_as_one(tmp_path):
    """``load_model`` knows the gated kind, so an ``fs_gated`` model file reads back."""
    from ocgp.models import load_model

    objs = two_objects()
    model = GatedFullStateModel(2, interaction_radius=R)
    model.initialise_boundary(objs, EE_Z, 0.02)
    model.observe(pose_from_xy_yaw(0.05, 0.0, EE_Z), objs, [0.1, 0.0])
    model.save(tmp_path / "gated.npz")
    back = load_model(tmp_path / "gated.npz")
    assert type(back) is GatedFullStateModel
    robots = pose_from_xy_yaw(np.linspace(-0.2, 0.4, 7), np.zeros(7), EE_Z)
    np.testing.assert_allclose(back.predict(robots, objs)[0], model.predict(robots, objs)[0],
                               atol=1e-12)


def test_the_gates_centres_are_kept_only_for_the_same_poses_and_radii():
    from ocgp.geometry import rest_pose

    def fresh(model, poses):
        return np.stack([rest_pose(p, float(r))[:2] for p, r in zip(poses, model.object_radii,
                                                                    strict=True)])

    gated = GatedFullStateModel(2, interaction_radius=R, object_radii=[0.04, 0.05])
    tilted = two_objects()
    tilted[0, 3:] = [0.0, np.sin(0.1), 0.0, np.cos(0.1)]  # tipped: the pivot moves the centre
    first = gated.centres(tilted)
    assert np.array_equal(first, fresh(gated, tilted))
    first[:] = 99.0  # the caller's copy: the kept answer is not changed by it
    assert np.array_equal(gated.centres(tilted), fresh(gated, tilted))
    moved = tilted.copy()
    moved[1, 0] += 1e-12
    assert np.array_equal(gated.centres(moved), fresh(gated, moved))
    gated.object_radii[0] = 0.03  # changed in place: not served from the kept answer
    assert np.array_equal(gated.centres(moved), fresh(gated, moved))
