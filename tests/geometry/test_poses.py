"""Property tests of poses, frame transforms and feature maps (paper Sec. IV)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from ocgp import InvalidPoseError, check_pose, features, from_object_frame, to_object_frame
from ocgp.geometry import pose_from_xy_yaw, rest_pose, tip_angle, yaw_of
from ocgp.geometry.poses import position_features, position_in_frame

finite = st.floats(-5.0, 5.0, allow_nan=False)
quat_component = st.floats(-1.0, 1.0, allow_nan=False)


@st.composite
def poses(draw, batch: tuple[int, ...] = ()):
    position = draw(arrays(np.float64, (*batch, 3), elements=finite))
    quat = draw(arrays(np.float64, (*batch, 4), elements=quat_component))
    norms = np.linalg.norm(quat, axis=-1, keepdims=True)
    quat = np.where(norms < 1e-3, np.array([0.0, 0.0, 0.0, 1.0]), quat)
    return np.concatenate([position, quat], axis=-1)


def same_pose(a: np.ndarray, b: np.ndarray, atol: float = 1e-9) -> bool:
    """Positions equal and quaternions equal up to sign."""
    pos = np.allclose(a[..., :3], b[..., :3], atol=atol)
    dots = np.abs(np.sum(a[..., 3:] * b[..., 3:], axis=-1))
    return pos and np.allclose(dots, 1.0, atol=atol)


@settings(max_examples=200, deadline=None)
@given(poses(), poses())
def test_round_trip_to_and_from_object_frame(robot, obj):
    local = to_object_frame(robot, obj)
    assert same_pose(from_object_frame(local, obj), check_pose(robot))


@settings(max_examples=200, deadline=None)
@given(poses(), poses(), poses())
def test_invariant_under_common_rigid_motion(robot, obj, motion):
    """Moving robot and object together leaves the object-frame robot pose unchanged."""
    moved_robot = from_object_frame(robot, motion)  # T_motion @ T_robot
    moved_obj = from_object_frame(obj, motion)
    assert same_pose(to_object_frame(moved_robot, moved_obj), to_object_frame(robot, obj), 1e-8)


@settings(max_examples=100, deadline=None)
@given(poses(batch=(4,)), poses())
def test_broadcasts_over_batches(robots, obj):
    batch = to_object_frame(robots, obj)
    assert batch.shape == (4, 7)
    for i in range(4):
        assert same_pose(batch[i], to_object_frame(robots[i], obj))


def test_matches_homogeneous_transform_of_paper(rng):
    """T_object_world @ T_world_robot computed with 4x4 matrices as in the paper's equations."""
    for _ in range(20):
        robot, obj = rng.normal(size=7), rng.normal(size=7)

        def matrix(p):
            T = np.eye(4)
            T[:3, :3] = Rotation.from_quat(p[3:]).as_matrix()
            T[:3, 3] = p[:3]
            return T

        expected = np.linalg.inv(matrix(obj)) @ matrix(robot)
        local = to_object_frame(robot, obj)
        np.testing.assert_allclose(matrix(local), expected, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(poses())
def test_pose_feature_is_sign_invariant(pose):
    flipped = pose.copy()
    flipped[3:] *= -1.0
    np.testing.assert_allclose(features(pose, "pose"), features(flipped, "pose"), atol=1e-12)


def test_pose_feature_takes_scipys_canonical_sign_of_the_checked_quaternion():
    """w >= 0; for w = 0 the first non-zero of x, y, z is positive; the values themselves are
    those of check_pose (only their sign changes)."""
    quats = np.array([[0.1, -0.2, 0.3, -0.9], [-0.6, 0.8, 0.0, 0.0], [0.0, -0.6, 0.8, 0.0],
                      [0.0, 0.0, -1.0, 0.0], [0.5, 0.5, 0.5, 0.5]])
    pose = np.concatenate([np.zeros((5, 3)), quats], axis=1)
    checked = check_pose(pose)
    feature = features(pose, "pose")[:, 3:]
    np.testing.assert_array_equal(np.abs(feature), np.abs(checked[:, 3:]))
    np.testing.assert_allclose(feature, Rotation.from_quat(quats).as_quat(canonical=True),
                               atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(poses(), poses(), st.floats(-np.pi, np.pi))
def test_axisymmetric_invariant_to_rotation_about_object_axis(robot, obj, angle):
    """Rotating the robot about the object's own z axis keeps (radial distance, height)."""
    local = to_object_frame(robot, obj)
    spin = np.array([0.0, 0.0, 0.0, 0.0, 0.0, np.sin(angle / 2), np.cos(angle / 2)])
    spun_local = from_object_frame(local, spin)  # rotate about object-frame z
    spun_world = from_object_frame(spun_local, obj)
    np.testing.assert_allclose(
        features(to_object_frame(spun_world, obj), "axisymmetric"),
        features(local, "axisymmetric"),
        atol=1e-8,
    )


def test_feature_dimensions():
    pose = pose_from_xy_yaw(0.1, 0.2, 0.3, 0.4)
    assert features(pose, "xy").shape == (2,)
    assert features(pose, "xyz").shape == (3,)
    assert features(pose, "pose").shape == (7,)
    assert features(pose[None].repeat(5, 0), "axisymmetric").shape == (5, 2)
    with pytest.raises(InvalidPoseError, match="features='polar'"):
        features(pose, "polar")


@pytest.mark.parametrize(
    ("bad", "fragment"),
    [
        (np.zeros(6), "shape (6,)"),
        (np.array([0, 0, 0, 0, 0, 0, 0.0]), "zero-norm quaternion"),
        (np.array([0, 0, np.nan, 0, 0, 0, 1.0]), "non-finite"),
        (np.array([0, 0, 0, 0, 0, 0, np.inf]), "non-finite"),
        ("abc", "not numeric"),
    ],
)
def test_bad_poses_name_the_argument(bad, fragment):
    with pytest.raises(InvalidPoseError, match="robot_pose") as info:
        to_object_frame(bad, pose_from_xy_yaw(0, 0))
    assert fragment in str(info.value)
    assert isinstance(info.value, ValueError)


def test_quaternions_are_normalised_on_entry():
    pose = np.array([1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 5.0])
    np.testing.assert_allclose(check_pose(pose)[3:], [0, 0, 0, 1])


def test_tip_angle_and_yaw():
    tilt = Rotation.from_euler("xyz", [0.3, 0.0, 1.0]).as_quat()
    pose = np.concatenate([[0, 0, 0], tilt])
    assert tip_angle(pose) == pytest.approx(0.3)
    assert yaw_of(pose_from_xy_yaw(0, 0, 0, 0.7)) == pytest.approx(0.7)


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


@given(poses(batch=(5,)), poses())
def test_position_in_frame_is_the_transforms_position_bit_for_bit(robots, obj):
    """The models' hot path skips the quaternion product for position-only features; the
    values must be the very ones the full transform gives (the behaviour baseline hashes
    them)."""
    robots, obj = check_pose(robots), check_pose(obj)
    full = to_object_frame(robots, obj, checked=True)
    position = position_in_frame(robots, obj)
    assert np.array_equal(position, full[..., :3])
    for kind in ("xy", "xyz", "axisymmetric"):
        assert np.array_equal(position_features(position, kind),
                              features(full, kind, checked=True))


def test_position_features_refuse_the_pose_map():
    with pytest.raises(InvalidPoseError, match="orientation"):
        position_features(np.zeros((1, 3)), "pose")
    with pytest.raises(InvalidPoseError, match="not a feature map"):
        position_features(np.zeros((1, 3)), "polar")
