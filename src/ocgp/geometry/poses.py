"""Poses, world <-> object frame transforms, and object-centric feature maps.

A pose is ``[x, y, z, qx, qy, qz, qw]`` (quaternion scalar-last, as in the paper's Eq. for R and
in :class:`scipy.spatial.transform.Rotation`). Batches are ``(..., 7)``. Transforms are named by
their frames: ``T_world_object`` maps object coordinates to world coordinates, so the robot pose
in the object frame is ``T_object_world @ T_world_robot`` (the paper's Sec. IV transform
equations).

The arithmetic is written out (:mod:`ocgp.geometry.quaternions`) rather than going through
scipy's ``Rotation`` objects: the planner transforms its grid into every object's frame at
every decision, and building ``Rotation`` objects cost more than the arithmetic. The results
agree with scipy to rounding (1e-12, tested).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidPoseError, describe
from ocgp.geometry.quaternions import (
    canonical_sign,
    quat_conjugate,
    quat_from_axis_angle,
    quat_multiply,
    rotate,
    z_axis,
)

__all__ = [
    "FEATURE_DIMS",
    "check_pose",
    "features",
    "feature_dim",
    "from_object_frame",
    "pose_from_xy_yaw",
    "position_features",
    "position_in_frame",
    "rest_pose",
    "rest_pose_checked",
    "tip_angle",
    "to_object_frame",
    "yaw_of",
]

_NORM_EPS = 1e-12

Float = NDArray[np.float64]


def check_pose(pose: ArrayLike, name: str = "pose") -> Float:
    """Validate a pose or batch of poses and return float64 ``(..., 7)`` with unit quaternions.

    Raises :class:`InvalidPoseError` naming ``name`` for a wrong shape, non-finite values or a
    zero-norm quaternion.
    """
    try:
        arr = np.asarray(pose, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidPoseError(
            f"{name} is not numeric ({describe(pose)}); expected (..., 7) as "
            "[x, y, z, qx, qy, qz, qw]"
        ) from exc
    if arr.ndim == 0 or arr.shape[-1] != 7:
        raise InvalidPoseError(
            f"{name} has shape {arr.shape}; expected (..., 7) as [x, y, z, qx, qy, qz, qw]"
        )
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise InvalidPoseError(
            f"{name} has a non-finite value at index {tuple(int(i) for i in bad)}: "
            f"{describe(arr)}"
        )
    norms = np.linalg.norm(arr[..., 3:], axis=-1, keepdims=True)
    if np.any(norms < _NORM_EPS):
        bad = np.argwhere(norms[..., 0] < _NORM_EPS)[0]
        raise InvalidPoseError(
            f"{name} has a zero-norm quaternion at batch index {tuple(int(i) for i in bad)}: "
            f"{describe(arr)}"
        )
    out = arr.copy()
    out[..., 3:] /= norms
    return out


def _compose(pose_a: Float, pose_b: Float, invert_a: bool) -> Float:
    """``T_a @ T_b`` (or ``T_a^-1 @ T_b``) for broadcastable ``(..., 7)`` unit-quaternion poses."""
    shape = np.broadcast_shapes(pose_a.shape[:-1], pose_b.shape[:-1])
    qa, qb = pose_a[..., 3:], pose_b[..., 3:]
    if invert_a:
        position = rotate(qa, pose_b[..., :3] - pose_a[..., :3], inverse=True)
        quat = quat_multiply(quat_conjugate(qa), qb)
    else:
        position = rotate(qa, pose_b[..., :3]) + pose_a[..., :3]
        quat = quat_multiply(qa, qb)
    out: Float = np.concatenate([np.broadcast_to(position, (*shape, 3)),
                                 np.broadcast_to(quat, (*shape, 4))], axis=-1)
    return out


def to_object_frame(robot_pose: ArrayLike, object_pose: ArrayLike, *,
                    checked: bool = False) -> Float:
    """The robot pose expressed in the object's frame: ``T_object_world @ T_world_robot``.

    Args:
        robot_pose: ``(..., 7)`` robot (end-effector) pose(s) in the world frame.
        object_pose: ``(..., 7)`` object pose(s) in the world frame; broadcasts with robot_pose.
        checked: both are float64 arrays from :func:`check_pose` already (unit quaternions):
            skip the checks (the models' hot path, which validated them once).

    Returns:
        ``(..., 7)`` robot pose(s) in the object frame, unit quaternions.
    """
    if checked:
        return _compose(np.asarray(object_pose), np.asarray(robot_pose), invert_a=True)
    robot = check_pose(robot_pose, "robot_pose")
    obj = check_pose(object_pose, "object_pose")
    return _compose(obj, robot, invert_a=True)


def position_in_frame(robot_pose: Float, object_pose: Float) -> Float:
    """``(..., 3)`` the position part of :func:`to_object_frame` for checked poses, bit for
    bit: what every feature map but ``"pose"`` reads, without the quaternion product the
    orientation would cost (the models' hot path)."""
    out: Float = rotate(object_pose[..., 3:], robot_pose[..., :3] - object_pose[..., :3],
                        inverse=True)
    return out


def from_object_frame(robot_pose_in_object: ArrayLike, object_pose: ArrayLike) -> Float:
    """Inverse of :func:`to_object_frame`: ``T_world_object @ T_object_robot``."""
    robot = check_pose(robot_pose_in_object, "robot_pose_in_object")
    obj = check_pose(object_pose, "object_pose")
    return _compose(obj, robot, invert_a=False)


def pose_from_xy_yaw(x: ArrayLike, y: ArrayLike, z: ArrayLike = 0.0,
                     yaw: ArrayLike = 0.0) -> Float:
    """Poses at ``(x, y, z)`` rotated by ``yaw`` radians about world z; broadcasts, ``(..., 7)``."""
    xs, ys, zs, yaws = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (x, y, z, yaw)))
    half = 0.5 * yaws
    zeros = np.zeros_like(half)
    out: Float = np.stack([xs, ys, zs, zeros, zeros, np.sin(half), np.cos(half)], axis=-1)
    return out


def tip_angle(pose: ArrayLike) -> Float:
    """Angle (radians) between the body's z axis and the world z axis, for ``(..., 7)`` poses."""
    arr = check_pose(pose, "pose")
    qx, qy = arr[..., 3], arr[..., 4]
    # z component of R @ e_z is 1 - 2(qx^2 + qy^2) (paper's Eq. for R, last row/column).
    cos_angle = np.clip(1.0 - 2.0 * (qx**2 + qy**2), -1.0, 1.0)
    out: Float = np.arccos(cos_angle)
    return out


def rest_pose(object_pose: ArrayLike, radius: float, base_offset: float = 0.0) -> Float:
    """The upright pose a tilted cylinder-like object would stand in, ``(..., 7)``.

    A bottle pushed at its side tips about the lowest point of its base rim (the pivot). Undoing
    the tilt about that pivot gives the pose it stood in before tipping, and returns to when
    released. Expressing the robot in this *rest frame* keeps the learnt map a function of where
    the robot is relative to where the object stands; the tilted frame itself would map every
    tip angle to the same contact point on the object's side.

    Args:
        object_pose: ``(..., 7)`` object pose(s) in the world frame.
        radius: base radius of the object (m): where on the rim the pivot lies.
        base_offset: distance (m) from the body origin down its z axis to the base plane.
    """
    pose = check_pose(object_pose, "object_pose")
    return rest_pose_checked(pose, radius, base_offset)


def rest_pose_checked(pose: Float, radius: ArrayLike, base_offset: ArrayLike = 0.0) -> Float:
    """:func:`rest_pose` of poses ``(..., 7)`` already checked by :func:`check_pose`; ``radius``
    and ``base_offset`` are numbers or one per pose ``(...)`` (several objects at once)."""
    radius = np.asarray(radius, dtype=np.float64)[..., None]
    base_offset = np.asarray(base_offset, dtype=np.float64)[..., None]
    quat = pose[..., 3:]
    axis_z = z_axis(quat)  # body z axis in world, (..., 3)
    base = pose[..., :3] - base_offset * axis_z
    # Minimal rotation taking the body axis back to world z: axis u x e_z, angle = tilt.
    cross = np.stack([axis_z[..., 1], -axis_z[..., 0], np.zeros_like(axis_z[..., 0])], axis=-1)
    sin_tilt = np.hypot(axis_z[..., 0], axis_z[..., 1])
    tilt = np.arctan2(sin_tilt, axis_z[..., 2])
    safe = sin_tilt > 1e-12
    unit = np.where(safe[..., None], cross / np.where(safe, sin_tilt, 1.0)[..., None], 0.0)
    undo = quat_from_axis_angle(unit, np.where(safe, tilt, 0.0))
    # Lowest rim point: from the base centre, the in-plane direction pointing most downward.
    down = axis_z[..., 2:3] * axis_z
    down[..., 2] -= 1.0  # -(e_z - (u . e_z) u)
    down_norm = np.linalg.norm(down, axis=-1, keepdims=True)
    down = np.where(down_norm > 1e-12, down / np.maximum(down_norm, 1e-300), 0.0)
    pivot = base + radius * down
    position = pivot + rotate(undo, pose[..., :3] - pivot)
    out: Float = np.concatenate([position, quat_multiply(undo, quat)], axis=-1)
    return out


def yaw_of(pose: ArrayLike) -> Float:
    """Heading (radians) of the body's x axis projected on the world x-y plane, ``(...)``."""
    arr = check_pose(pose, "pose")
    x_axis = rotate(arr[..., 3:], np.array([1.0, 0.0, 0.0]))
    out: Float = np.arctan2(x_axis[..., 1], x_axis[..., 0])
    return out


def _feat_xy(p: Float) -> Float:
    return p[..., :2].copy()


def _feat_xyz(p: Float) -> Float:
    return p[..., :3].copy()


def _feat_pose(p: Float) -> Float:
    # The sign scipy's canonical form picks (w >= 0, then the first non-zero of x, y, z
    # positive), so that q and -q, one rotation, give one feature; applied to the checked
    # quaternion itself, whose values scipy would renormalise in their last bit.
    quat = p[..., 3:]
    sign = canonical_sign(quat)
    out: Float = np.concatenate([p[..., :3], quat * sign[..., None]], axis=-1)
    return out


def _feat_axisymmetric(p: Float) -> Float:
    radial = np.hypot(p[..., 0], p[..., 1])
    out: Float = np.stack([radial, p[..., 2]], axis=-1)
    return out


_FEATURES: dict[str, Callable[[Float], Float]] = {
    "xy": _feat_xy,
    "xyz": _feat_xyz,
    "pose": _feat_pose,
    "axisymmetric": _feat_axisymmetric,
}

FEATURE_DIMS: dict[str, int] = {"xy": 2, "xyz": 3, "pose": 7, "axisymmetric": 2}
"""GP input dimension of each named feature map."""


def feature_dim(kind: str) -> int:
    """Input dimension of the feature map ``kind``."""
    _check_kind(kind)
    return FEATURE_DIMS[kind]


def _check_kind(kind: str) -> None:
    if kind not in _FEATURES:
        raise InvalidPoseError(
            f"features={kind!r} is not a feature map; expected one of {sorted(_FEATURES)}"
        )


def position_features(position: Float, kind: str) -> Float:
    """``(..., d)`` GP inputs of the feature maps that read only the position, from robot
    positions ``(..., 3)`` in the object's frame (:func:`position_in_frame`): the same values
    :func:`features` gives for the full poses. ``"pose"`` needs the orientation and is
    refused."""
    _check_kind(kind)
    if kind == "pose":
        raise InvalidPoseError("features='pose' reads the orientation; use features()")
    return _FEATURES[kind](position)


def features(pose_in_object: ArrayLike, kind: str = "xy", *, checked: bool = False) -> Float:
    """Map ``(..., 7)`` robot poses in an object's frame to ``(..., d)`` GP inputs.

    ``"xy"`` and ``"xyz"``: the position components; ``"pose"``: position and the
    sign-canonicalised quaternion (q and -q give one feature); ``"axisymmetric"``: (radial distance
    from the object's z axis, height along it), for bodies symmetric about their own z axis.
    ``checked``: the poses are finite float64 ``(..., 7)`` with non-zero quaternions already
    (a transform of checked poses); the validation is skipped, the quaternion still
    normalised exactly as :func:`check_pose` does, so the features are the same.
    """
    _check_kind(kind)
    if not checked:
        return _FEATURES[kind](check_pose(pose_in_object, "pose_in_object"))
    pose = np.asarray(pose_in_object, dtype=np.float64)
    if kind == "pose":  # the only map that reads the quaternion
        pose = pose.copy()
        pose[..., 3:] /= np.linalg.norm(pose[..., 3:], axis=-1, keepdims=True)
    return _FEATURES[kind](pose)
