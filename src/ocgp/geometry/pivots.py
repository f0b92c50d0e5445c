"""The rest frame of a tilted object of any shape: :func:`ocgp.geometry.rest_pose` with the
cylinder's rim pivot replaced by the shape's own (:meth:`ocgp.geometry.shapes.Shape.pivot`).

A tilted object leans on the point of its base edge that lies lowest: the support point of its
footprint in the direction, within the base plane, that points most downward. Undoing the tilt
about that pivot gives the pose it stood in. For a :class:`~ocgp.geometry.shapes.Cylinder` the
result equals :func:`~ocgp.geometry.rest_pose` with its radius (to rounding, tested); a box
tilted onto an edge turns back about that edge, whichever point of it the pivot is.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.geometry.poses import check_pose
from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply, rotate, z_axis
from ocgp.geometry.shapes import Shape

__all__ = ["shape_rest_pose", "shape_rest_pose_checked"]

Float = NDArray[np.float64]


def shape_rest_pose(object_pose: ArrayLike, shape: Shape, base_offset: float = 0.0) -> Float:
    """The upright pose ``(..., 7)`` that the object of ``shape`` at ``object_pose``
    ``(..., 7)`` (world frame) stands in once its tilt is undone about its base pivot.

    ``base_offset``: distance (m) from the body origin down its z axis to the base plane (0 for
    the shapes' own frames, whose origin is on the base).
    """
    return shape_rest_pose_checked(check_pose(object_pose, "object_pose"), shape, base_offset)


def shape_rest_pose_checked(pose: Float, shape: Shape, base_offset: float = 0.0) -> Float:
    """:func:`shape_rest_pose` of poses already checked by :func:`ocgp.geometry.check_pose`."""
    batch = pose.shape[:-1]
    flat = pose.reshape(-1, 7)
    quat = flat[:, 3:]
    axis_z = z_axis(quat)
    base = flat[:, :3] - base_offset * axis_z
    # the minimal rotation taking the body axis back to world z, as rest_pose
    cross = np.stack([axis_z[:, 1], -axis_z[:, 0], np.zeros(len(flat))], axis=-1)
    sin_tilt = np.hypot(axis_z[:, 0], axis_z[:, 1])
    tilt = np.arctan2(sin_tilt, axis_z[:, 2])
    safe = sin_tilt > 1e-12
    unit = np.where(safe[:, None], cross / np.where(safe, sin_tilt, 1.0)[:, None], 0.0)
    undo = quat_from_axis_angle(unit, np.where(safe, tilt, 0.0))
    # world "down" in the body frame: its x-y part is the base-plane direction of the lean
    down_body = rotate(quat, np.array([0.0, 0.0, -1.0]), inverse=True)
    planar = np.where(safe[:, None], down_body[:, :2], 0.0)
    pivot = base + rotate(quat, shape.pivot(planar))
    position = pivot + rotate(undo, flat[:, :3] - pivot)
    out: Float = np.concatenate([position, quat_multiply(undo, quat)], axis=-1)
    return out.reshape(*batch, 7)
