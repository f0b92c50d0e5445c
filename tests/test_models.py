"""Object-centric, full-state and composite tipping models (paper Sec. IV and V)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from ocgp import InvalidInputError, from_object_frame, pose_from_xy_yaw, to_object_frame
from ocgp.geometry import rest_pose, tip_angle
from ocgp.models import (
    FullStateModel,
    GPDefaults,
    MultiObjectModel,
    ObjectCentricModel,
    initial_robot_poses,
    load_model,
)

EE_Z = 0.1


def true_tip(local_xy: np.ndarray) -> np.ndarray:
    """A synthetic tipping response: grows as the robot pushes into the object from -x."""
    x, y = local_xy[..., 0], local_xy[..., 1]
    return 0.4 / (1 + np.exp(-(x + 0.05) / 0.008)) * np.exp(-0.5 * (y / 0.03) ** 2)


def probe(model, obj_pose, rng, n=150):
    """Robot poses around the object, observed with the synthetic response."""
    local = np.column_stack([rng.uniform(-0.12, 0.0, n), rng.uniform(-0.06, 0.06, n)])
    local_poses = pose_from_xy_yaw(local[:, 0], local[:, 1], EE_Z)
    world = from_object_frame(local_poses, obj_pose)
    for pose, xy in zip(world, local, strict=True):
        model.observe(pose, obj_pose, float(true_tip(xy)))
    return world


def test_object_centric_generalises_after_relocation_where_full_state_cannot(rng):
    """The paper's central claim on a known response: data survive a rigid move of the object."""
    before = pose_from_xy_yaw(0.2, 0.3, 0.0, 0.3)
    after = pose_from_xy_yaw(-0.25, 0.1, 0.0, 2.0)
    oc = ObjectCentricModel()
    fs = FullStateModel(n_objects=1)
    local = np.column_stack([rng.uniform(-0.12, 0.0, 200), rng.uniform(-0.06, 0.06, 200)])
    world = from_object_frame(pose_from_xy_yaw(local[:, 0], local[:, 1], EE_Z), before)
    for pose, xy in zip(world, local, strict=True):
        y = float(true_tip(xy))
        oc.observe(pose, before, y)
        fs.observe(pose, before[None], [y])
    test_local = np.column_stack([rng.uniform(-0.1, -0.02, 100), rng.uniform(-0.04, 0.04, 100)])
    truth = true_tip(test_local)
    queries = from_object_frame(pose_from_xy_yaw(test_local[:, 0], test_local[:, 1], EE_Z), after)
    oc_mean, oc_var = oc.predict(queries, after)
    fs_mean, fs_var = fs.predict(queries, after[None])
    oc_rmse = np.sqrt(np.mean((oc_mean - truth) ** 2))
    fs_rmse = np.sqrt(np.mean((fs_mean - truth) ** 2))
    assert oc_rmse < 0.02
    assert fs_rmse > 4 * oc_rmse
    assert np.sqrt(oc_var).mean() < 0.25 * np.sqrt(fs_var).mean()


@settings(max_examples=25, deadline=None)
@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(-np.pi, np.pi))
def test_predictions_unchanged_when_robot_and_object_move_together(dx, dy, dyaw):
    rng = np.random.default_rng(0)
    obj = pose_from_xy_yaw(0.1, -0.2, 0.0, 0.5)
    model = ObjectCentricModel()
    probe(model, obj, rng, n=40)
    queries = from_object_frame(
        pose_from_xy_yaw(rng.uniform(-0.1, 0.0, 30), rng.uniform(-0.05, 0.05, 30), EE_Z), obj
    )
    motion = pose_from_xy_yaw(dx, dy, 0.0, dyaw)
    moved_obj = from_object_frame(obj, motion)
    moved_queries = from_object_frame(queries, motion)
    m1, v1 = model.predict(queries, obj)
    m2, v2 = model.predict(moved_queries, moved_obj)
    np.testing.assert_allclose(m1, m2, atol=1e-9)
    np.testing.assert_allclose(v1, v2, atol=1e-9)


def test_rest_frame_undoes_tilt_about_the_base_pivot():
    upright = pose_from_xy_yaw(0.3, -0.1, 0.0, 1.1)
    radius = 0.035
    for direction, angle in [(0.0, 0.3), (2.0, 0.6), (-1.3, 0.05)]:
        pivot = upright[:3] + radius * np.array([np.cos(direction), np.sin(direction), 0.0])
        axis = np.cross([0.0, 0.0, 1.0], [np.cos(direction), np.sin(direction), 0.0])
        tilt = Rotation.from_rotvec(axis * angle)
        tipped = np.concatenate([pivot + tilt.apply(upright[:3] - pivot),
                                 (tilt * Rotation.from_quat(upright[3:])).as_quat()])
        assert tip_angle(tipped) == pytest.approx(angle)
        rest = rest_pose(tipped, radius)
        np.testing.assert_allclose(rest[:3], upright[:3], atol=1e-12)
        assert abs(np.dot(rest[3:], upright[3:])) == pytest.approx(1.0, abs=1e-12)


def test_tipped_object_is_seen_in_its_rest_frame():
    """A bottle held tipped: the robot's rest-frame position is where it pushed from upright."""
    radius = 0.04
    pivot = np.array([radius, 0.0, 0.0])
    tilt = Rotation.from_rotvec([0.0, 0.3, 0.0])
    tipped = np.concatenate([pivot + tilt.apply(-pivot), tilt.as_quat()])
    robot = pose_from_xy_yaw(-0.02, 0.0, EE_Z)
    rest_model = ObjectCentricModel(frame="rest", object_radius=radius)
    literal = ObjectCentricModel(frame="pose", object_radius=radius)
    np.testing.assert_allclose(rest_model.local_poses(robot, tipped)[0, :3], [-0.02, 0, EE_Z],
                               atol=1e-12)
    assert not np.allclose(literal.local_poses(robot, tipped)[0, :3], [-0.02, 0, EE_Z],
                           atol=1e-3)


def test_interaction_radius_gates_learning_and_prediction(rng):
    obj = pose_from_xy_yaw(0.0, 0.0)
    model = ObjectCentricModel(interaction_radius=0.1)
    assert model.observe(pose_from_xy_yaw(-0.05, 0.0, EE_Z), obj, 0.2)
    assert not model.observe(pose_from_xy_yaw(-0.3, 0.0, EE_Z), obj, 0.0)
    assert model.gp.n == 1 and model.n_skipped == 1
    mean, var = model.predict(pose_from_xy_yaw([-0.3, 0.5, -0.06], [0.0, 0.2, 0.0], EE_Z), obj)
    np.testing.assert_array_equal(mean[:2], 0.0)
    np.testing.assert_array_equal(var[:2], 0.0)  # beyond the radius: known unaffected
    assert var[2] > 0 and mean[2] > 0.1
    plain = ObjectCentricModel()
    _, far_var = plain.predict(pose_from_xy_yaw(-0.3, 0.0, EE_Z), obj)
    assert far_var[0] == pytest.approx(GPDefaults().signal_std ** 2)  # paper: prior far away


def test_composition_picks_the_largest_upper_bound():
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(1.0, 0.0)])
    multi = MultiObjectModel.build(2, beta=2.0)
    # Object 0: well known, moderate angle near x = -0.05; object 1: unknown there (prior).
    for _ in range(5):
        multi.models[0].observe(pose_from_xy_yaw(-0.05, 0.0, EE_Z), objs[0], 0.1)
    query = pose_from_xy_yaw([-0.05, 0.95], [0.0, 0.0], EE_Z)
    means, variances = multi.predict_each(query, objs)
    upper = means + 2.0 * np.sqrt(variances)
    pred = multi.predict(query, objs)
    np.testing.assert_array_equal(pred.source, np.argmax(upper, axis=0))
    cols = np.arange(2)
    np.testing.assert_allclose(pred.mean, means[pred.source, cols])
    np.testing.assert_allclose(pred.var, variances[pred.source, cols])
    # With beta = 0 the composition is by mean alone: object 0's 0.1 beats object 1's prior 0.
    multi.beta = 0.0
    assert multi.predict(query[:1], objs).source[0] == 0


def test_proximity_gating_and_far_thinning():
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.5, 0.0)])
    multi = MultiObjectModel.build(2, update_radius=0.15, far_keep_every=3)
    robot = pose_from_xy_yaw(-0.05, 0.0, EE_Z)
    masks = [multi.observe(robot, objs, [0.05, 0.0]) for _ in range(9)]
    assert all(m[0] for m in masks)  # near object always learns
    assert sum(m[1] for m in masks) == 3  # far zero-angle samples thinned 1 in 3
    assert multi.models[0].gp.n == 9 and multi.models[1].gp.n == 3
    # A far object with a non-zero angle (moved by something else) is not taught.
    assert not multi.observe(robot, objs, [0.05, 0.2])[1]
    ungated = MultiObjectModel.build(2)
    assert ungated.observe(robot, objs, [0.05, 0.0]).all()


def test_full_state_target_is_the_largest_angle_and_inputs_stack_objects():
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.5, 0.1)])
    fs = FullStateModel(n_objects=2, object_state="xy")
    assert fs.input_dim == 6
    robot = pose_from_xy_yaw(0.1, 0.2, EE_Z)
    np.testing.assert_allclose(fs.inputs(robot, objs)[0], [0.1, 0.2, 0.0, 0.0, 0.5, 0.1])
    fs.observe(robot, objs, [0.1, 0.3])
    assert fs.gp.y[0] == pytest.approx(0.3)
    assert FullStateModel(n_objects=2, object_state="pose").input_dim == 2 + 14
    with pytest.raises(InvalidInputError, match="built for 2"):
        fs.predict(robot, objs[:1])


def test_initialisation_adds_zero_samples_in_the_empty_region(rng):
    poses = initial_robot_poses(rng, (0.0, -0.3), (0.1, 0.05), 20, EE_Z)
    assert poses.shape == (20, 7)
    assert np.all(np.abs(poses[:, 0]) <= 0.1) and np.all(np.abs(poses[:, 1] + 0.3) <= 0.05)
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.2, 0.0)])
    multi = MultiObjectModel.build(2)
    np.testing.assert_array_equal(multi.initialise(poses, objs), [20, 20])
    mean, var = multi.models[0].predict(poses[:3], objs[0])
    np.testing.assert_allclose(mean, 0.0, atol=1e-3)
    assert np.all(var < 1e-3)


def test_save_and_load_every_model_kind(tmp_path, rng):
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.3, 0.0)])
    multi = MultiObjectModel.build(2, beta=1.5, update_radius=0.2, interaction_radius=0.12)
    fs = FullStateModel(n_objects=2)
    for _ in range(20):
        robot = pose_from_xy_yaw(*rng.uniform(-0.1, 0.4, 2), EE_Z)
        angles = rng.uniform(0, 0.2, 2)
        multi.observe(robot, objs, angles)
        fs.observe(robot, objs, angles)
    queries = pose_from_xy_yaw(rng.uniform(-0.1, 0.4, 30), rng.uniform(-0.1, 0.1, 30), EE_Z)
    for model in (multi, fs, multi.models[0]):
        path = tmp_path / f"{type(model).__name__}.npz"
        model.save(path)
        loaded = load_model(path)
        assert type(loaded) is type(model)
        args = (queries, objs[0]) if isinstance(model, ObjectCentricModel) else (queries, objs)
        for a, b in zip(model.predict(*args), loaded.predict(*args), strict=True):
            np.testing.assert_array_equal(a, b)
    with pytest.raises(InvalidInputError, match="does not exist"):
        load_model(tmp_path / "missing.npz")


def test_bad_arguments_name_the_field():
    with pytest.raises(InvalidInputError, match="interaction_radius"):
        ObjectCentricModel(interaction_radius=-1.0)
    with pytest.raises(InvalidInputError, match="frame"):
        ObjectCentricModel(frame="tilted")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="tip_angles"):
        MultiObjectModel.build(2).observe(pose_from_xy_yaw(0, 0, EE_Z),
                                          np.stack([pose_from_xy_yaw(0, 0)] * 2), [0.1])
    with pytest.raises(InvalidInputError, match="beta"):
        MultiObjectModel.build(2, beta=-1.0)


def test_object_frame_input_is_the_paper_transform():
    obj = pose_from_xy_yaw(0.4, 0.2, 0.0, 0.8)
    robot = pose_from_xy_yaw(0.3, 0.25, EE_Z)
    model = ObjectCentricModel(frame="pose")
    np.testing.assert_allclose(model.local_poses(robot, obj)[0], to_object_frame(robot, obj))


def test_boundary_samples_open_the_interaction_circle_from_outside():
    """With the ring of known zeros, uncertainty grows smoothly inward from the radius."""
    obj = pose_from_xy_yaw(0.3, 0.1, 0.0, 0.7)
    model = ObjectCentricModel(interaction_radius=0.1)
    added = model.initialise_boundary(EE_Z, spacing=0.01)
    assert added == 63
    radii = np.array([0.099, 0.09, 0.07, 0.04])
    local = pose_from_xy_yaw(-radii, 0.0, EE_Z)
    _, var = model.predict(from_object_frame(local, obj), obj)
    sigma = np.sqrt(var)
    assert np.all(np.diff(sigma) > 0)  # more uncertain the deeper inside
    assert sigma[0] < 0.1 * GPDefaults().signal_std
    assert sigma[-1] > 0.9 * GPDefaults().signal_std
    with pytest.raises(InvalidInputError, match="interaction_radius"):
        ObjectCentricModel().initialise_boundary(EE_Z)


def test_frame_cache_follows_settings_and_is_not_shared():
    tipped = np.array([0.01, 0.0, 0.005, 0.0, np.sin(0.15), 0.0, np.cos(0.15)])
    model = ObjectCentricModel(frame="rest", object_radius=0.04)
    first = model.object_frame(tipped)
    first[0] += 1.0  # a caller's change must not leak into later answers
    np.testing.assert_allclose(model.object_frame(tipped), rest_pose(tipped, 0.04))
    model.object_radius = 0.03
    np.testing.assert_allclose(model.object_frame(tipped), rest_pose(tipped, 0.03))
    model.frame = "pose"
    np.testing.assert_allclose(model.object_frame(tipped)[3:], tipped[3:] / np.linalg.norm(
        tipped[3:]))


def test_fitting_skips_objects_known_only_from_boundary_samples(rng):
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.5, 0.0)])
    multi = MultiObjectModel.build(2, interaction_radius=0.1)
    multi.initialise_boundary(EE_Z)
    for _ in range(12):
        xy = rng.uniform([-0.08, -0.03], [-0.04, 0.03])
        multi.observe(pose_from_xy_yaw(*xy, EE_Z), objs, [0.05, 0.0])
    assert multi.models[1].n_observed == 0 and multi.models[1].gp.n > 10
    results = multi.fit_hyperparameters()
    assert results[0] is not None and results[1] is None
