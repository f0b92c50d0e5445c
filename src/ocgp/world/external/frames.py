"""The packages' pose conventions in ocgp's (world-frame ``[x, y, z, qx, qy, qz, qw]``).

* Meta-World's observation has the object's quaternion scalar-last, ``obs[7:11] = [x, y,
  z, w]`` (scipy's ``Rotation.as_quat`` of the geom's frame): ocgp's order already.
* gymnasium-robotics' Fetch observation has Euler angles ``observation[11:14] = [a, b,
  c]`` of the object's site, intrinsic x-y-z: ``R = Rx(a) Ry(b) Rz(c)``
  (``gymnasium_robotics.utils.rotations.mat2euler``; pinned by tests/external against the
  body's own quaternion).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply

__all__ = ["pose_from_position_quat", "quat_from_intrinsic_xyz"]

Float = NDArray[np.float64]

_AXES = np.eye(3)


def quat_from_intrinsic_xyz(euler: ArrayLike) -> Float:
    """``(..., 4)`` scalar-last unit quaternions of intrinsic x-y-z Euler angles
    ``(..., 3)`` (rad): the rotation ``Rx(a) Ry(b) Rz(c)``."""
    e = np.asarray(euler, dtype=np.float64)
    qx, qy, qz = (quat_from_axis_angle(np.broadcast_to(_AXES[i], e.shape), e[..., i])
                  for i in range(3))
    out: Float = quat_multiply(quat_multiply(qx, qy), qz)
    return out


def pose_from_position_quat(position: ArrayLike, quat_xyzw: ArrayLike) -> Float:
    """``(7,)`` a pose from a position ``(3,)`` and a scalar-last quaternion ``(4,)``
    (normalised: the packages' quaternions are unit only to float32 accuracy)."""
    q = np.asarray(quat_xyzw, dtype=np.float64)
    out: Float = np.concatenate([np.asarray(position, dtype=np.float64), q / np.linalg.norm(q)])
    return out
