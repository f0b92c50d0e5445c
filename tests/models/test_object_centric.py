"""The object-centric model (paper Sec. IV): data survive a rigid move of the object, the rest
frame, the interaction radius and its boundary samples, and checked settings."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from ocgp import InvalidInputError, from_object_frame, pose_from_xy_yaw, to_object_frame
from ocgp.geometry import rest_pose
from ocgp.gp import online as gp_online
from ocgp.models import DEFAULT_GP, FullStateModel, ObjectCentricModel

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
    assert far_var[0] == pytest.approx(DEFAULT_GP.signal_std ** 2)  # paper: prior far away


def test_bad_arguments_name_the_field():
    with pytest.raises(InvalidInputError, match="interaction_radius"):
        ObjectCentricModel(interaction_radius=-1.0)
    with pytest.raises(InvalidInputError, match="frame"):
        ObjectCentricModel(frame="tilted")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda: ObjectCentricModel(interaction_radius=np.inf),
         "interaction_radius must be a finite number > 0 m or None; got inf"),
        (lambda: ObjectCentricModel(object_radius=np.nan), "object_radius must be a finite"),
        (lambda: ObjectCentricModel(base_offset=np.inf), "base_offset must be a finite number m"),
        (lambda: ObjectCentricModel(interaction_radius=0.1).initialise_boundary(
            EE_Z, spacing=1e-9), "628,318,531 boundary samples (interaction radius 0.1 m, "
                                 "spacing 1e-09 m) would take the GP over its limit"),
        (lambda: ObjectCentricModel(interaction_radius=0.1).initialise_boundary(
            EE_Z, spacing=0.0), "spacing must be a finite number > 0 m"),
    ],
)
def test_numbers_that_would_become_inf_or_nan_are_refused(make, fragment):
    with pytest.raises(InvalidInputError) as info:
        make()
    assert fragment in str(info.value)


def test_boundary_samples_respect_the_gp_limit_read_when_called(monkeypatch):
    monkeypatch.setattr(gp_online, "MAX_POINTS", 60)
    with pytest.raises(InvalidInputError, match="63 boundary samples .* limit of 60 points"):
        ObjectCentricModel(interaction_radius=0.1).initialise_boundary(EE_Z)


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
    assert sigma[0] < 0.1 * DEFAULT_GP.signal_std
    assert sigma[-1] > 0.9 * DEFAULT_GP.signal_std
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


