"""The written-out quaternion arithmetic agrees with scipy's Rotation to 1e-12, and the pose
transforms built on it agree with a scipy implementation of the same definitions."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from ocgp.geometry import check_pose, features, rest_pose, to_object_frame, yaw_of
from ocgp.geometry.quaternions import (
    canonical_sign,
    quat_conjugate,
    quat_multiply,
    rotate,
    rotation_angle,
    z_axis,
)

component = st.floats(-1.0, 1.0, allow_nan=False)
coordinate = st.floats(-2.0, 2.0, allow_nan=False)


@st.composite
def unit_quats(draw, n: int = 5):
    q = draw(arrays(np.float64, (n, 4), elements=component))
    norms = np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(norms < 1e-3, np.array([0.0, 0.0, 0.0, 1.0]), q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


@st.composite
def pose_batches(draw, n: int = 5):
    return np.concatenate([draw(arrays(np.float64, (n, 3), elements=coordinate)),
                           draw(unit_quats(n))], axis=-1)


def same_rotation(a: np.ndarray, b: np.ndarray, atol: float = 1e-12) -> bool:
    """Quaternions equal up to sign, per row."""
    sign = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    return bool(np.allclose(a, sign * b, rtol=0, atol=atol))


@settings(max_examples=100, deadline=None)
@given(unit_quats(), unit_quats(), arrays(np.float64, (5, 3), elements=coordinate))
def test_products_and_rotations_match_scipy(p, q, v):
    rp, rq = Rotation.from_quat(p), Rotation.from_quat(q)
    assert same_rotation(quat_multiply(p, q), (rp * rq).as_quat())
    assert same_rotation(quat_conjugate(p), rp.inv().as_quat())
    np.testing.assert_allclose(rotate(p, v), rp.apply(v), rtol=0, atol=1e-12)
    np.testing.assert_allclose(rotate(p, v, inverse=True), rp.inv().apply(v), rtol=0,
                               atol=1e-12)
    np.testing.assert_allclose(z_axis(p), rp.apply([0.0, 0.0, 1.0]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(rotation_angle(p, q), (rp.inv() * rq).magnitude(), rtol=0,
                               atol=1e-7)  # arccos-free, so scipy's own value is the rougher


@settings(max_examples=100, deadline=None)
@given(unit_quats())
def test_canonical_sign_is_scipys(q):
    canonical = Rotation.from_quat(q).as_quat(canonical=True)
    assert np.allclose(q * canonical_sign(q)[:, None], canonical, rtol=0, atol=1e-12)


def test_canonical_sign_on_exact_zeros():
    q = np.array([[0.0, 0.0, -1.0, 0.0], [0.0, -0.6, 0.8, 0.0], [-1.0, 0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(canonical_sign(q), [-1.0, -1.0, -1.0])


def _scipy_rest_pose(pose: np.ndarray, radius: float, base_offset: float) -> np.ndarray:
    """The rest pose as it was written on scipy's Rotation (the reference)."""
    rot = Rotation.from_quat(pose[:, 3:])
    axis_z = rot.apply([0.0, 0.0, 1.0])
    base = pose[:, :3] - base_offset * axis_z
    cross = np.cross(axis_z, [0.0, 0.0, 1.0])
    sin_tilt = np.linalg.norm(cross, axis=1)
    tilt = np.arctan2(sin_tilt, axis_z[:, 2])
    safe = sin_tilt > 1e-12
    rotvec = np.zeros_like(cross)
    rotvec[safe] = cross[safe] / sin_tilt[safe, None] * tilt[safe, None]
    undo = Rotation.from_rotvec(rotvec)
    down = -(np.array([0.0, 0.0, 1.0]) - axis_z[:, 2:3] * axis_z)
    norm = np.linalg.norm(down, axis=1, keepdims=True)
    down = np.where(norm > 1e-12, down / np.maximum(norm, 1e-300), 0.0)
    pivot = base + radius * down
    return np.concatenate([pivot + undo.apply(pose[:, :3] - pivot), (undo * rot).as_quat()], 1)


@settings(max_examples=100, deadline=None)
@given(pose_batches(), pose_batches(1), st.floats(0.01, 0.1), st.floats(-0.1, 0.1))
def test_pose_transforms_match_scipy(robots, obj, radius, offset):
    obj = obj[0]
    rot = Rotation.from_quat(obj[3:])
    local = to_object_frame(robots, obj)
    expected_pos = rot.inv().apply(robots[:, :3] - obj[:3])
    expected_quat = (rot.inv() * Rotation.from_quat(robots[:, 3:])).as_quat()
    np.testing.assert_allclose(local[:, :3], expected_pos, rtol=0, atol=1e-12)
    assert same_rotation(local[:, 3:], expected_quat)
    np.testing.assert_array_equal(
        to_object_frame(check_pose(robots), check_pose(obj), checked=True), local)
    # The rest pose of a body turned upside down is ill-conditioned (the undo axis is the
    # direction of a vanishing cross product), so compare bodies tilted less than 150 deg.
    upright = Rotation.from_quat(robots[:, 3:]).apply([0.0, 0.0, 1.0])[:, 2] > -0.85
    rest = rest_pose(robots, radius, offset)[upright]
    ref = _scipy_rest_pose(check_pose(robots), radius, offset)[upright]
    np.testing.assert_allclose(rest[:, :3], ref[:, :3], rtol=0, atol=1e-12)
    assert same_rotation(rest[:, 3:], ref[:, 3:])
    x_axis = Rotation.from_quat(robots[:, 3:]).apply([1.0, 0.0, 0.0])
    np.testing.assert_allclose(yaw_of(robots), np.arctan2(x_axis[:, 1], x_axis[:, 0]),
                               rtol=0, atol=1e-12)
    canonical = Rotation.from_quat(robots[:, 3:]).as_quat(canonical=True)
    np.testing.assert_allclose(features(robots, "pose")[:, 3:], canonical, rtol=0, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(pose_batches(), pose_batches(1), st.sampled_from(["xy", "xyz", "pose", "axisymmetric"]))
def test_features_of_checked_poses_skip_only_the_checks(robots, obj, kind):
    local = to_object_frame(check_pose(robots), check_pose(obj[0]), checked=True)
    np.testing.assert_array_equal(features(local, kind, checked=True), features(local, kind))


def test_upright_rest_pose_is_the_pose_itself():
    """An upright object's rest pose is its pose, to the bit (the paper scene starts so)."""
    yaw = np.linspace(-3.0, 3.0, 7)
    q = np.stack([np.zeros(7), np.zeros(7), np.sin(yaw / 2), np.cos(yaw / 2)], axis=-1)
    pose = np.concatenate([np.random.default_rng(1).normal(size=(7, 3)), q], axis=-1)
    np.testing.assert_array_equal(rest_pose(pose, 0.04), check_pose(pose))
