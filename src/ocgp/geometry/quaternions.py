"""Unit-quaternion arithmetic written out, for the hot paths of frame transforms.

Quaternions are scalar-last ``[qx, qy, qz, qw]``, as in :mod:`ocgp.geometry.poses` and
:class:`scipy.spatial.transform.Rotation`. These functions take quaternions that are already
unit (``check_pose`` normalises them) and batches that broadcast; they do no checking.

Why not ``Rotation``: building a ``Rotation`` object per call costs tens of microseconds,
more than the arithmetic for a few thousand poses; a planning decision transforms the same
grid for every object, thousands of times per episode. The formulas are the ones scipy uses
(the rotation matrix of the paper's Eq. for R, the Hamilton product), so the results agree
with scipy to rounding (``tests/geometry/test_quaternions.py`` checks 1e-12).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "canonical_sign",
    "quat_conjugate",
    "quat_from_axis_angle",
    "quat_multiply",
    "rotate",
    "rotation_angle",
    "z_axis",
]

Float = NDArray[np.float64]


def quat_multiply(p: Float, q: Float) -> Float:
    """Hamilton product ``p ⊗ q`` (the rotation ``q`` then ``p``) of ``(..., 4)`` quaternions."""
    px, py, pz, pw = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qx, qy, qz, qw = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    # w1 v2 + w2 v1 + v1 x v2, and w1 w2 - v1 . v2.
    out: Float = np.stack(
        [
            pw * qx + qw * px + (py * qz - pz * qy),
            pw * qy + qw * py + (pz * qx - px * qz),
            pw * qz + qw * pz + (px * qy - py * qx),
            pw * qw - px * qx - py * qy - pz * qz,
        ],
        axis=-1,
    )
    return out


def quat_conjugate(q: Float) -> Float:
    """The inverse rotation of unit quaternions ``(..., 4)``: the vector part negated."""
    out: Float = np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)
    return out


def rotate(q: Float, v: Float, inverse: bool = False) -> Float:
    """``R(q) v`` (or ``R(q)^T v``) for ``(..., 4)`` unit quaternions and ``(..., 3)`` vectors.

    ``R`` is the paper's rotation matrix of a unit quaternion, formed entry by entry.
    """
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    r00, r01, r02 = x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw)
    r10, r11, r12 = 2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw)
    r20, r21, r22 = 2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    if inverse:  # R^T v
        rows = (r00 * vx + r10 * vy + r20 * vz, r01 * vx + r11 * vy + r21 * vz,
                r02 * vx + r12 * vy + r22 * vz)
    else:
        rows = (r00 * vx + r01 * vy + r02 * vz, r10 * vx + r11 * vy + r12 * vz,
                r20 * vx + r21 * vy + r22 * vz)
    out: Float = np.stack(rows, axis=-1)
    return out


def z_axis(q: Float) -> Float:
    """``(..., 3)`` the body z axis ``R(q) e_z`` in the world: the matrix's last column."""
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out: Float = np.stack([2 * (x * z + y * w), 2 * (y * z - x * w),
                           -x * x - y * y + z * z + w * w], axis=-1)
    return out


def quat_from_axis_angle(axis: Float, angle: Float) -> Float:
    """``(..., 4)`` rotations by ``angle (...)`` radians about unit ``axis (..., 3)``."""
    half = 0.5 * np.asarray(angle, dtype=np.float64)
    out: Float = np.concatenate([axis * np.sin(half)[..., None], np.cos(half)[..., None]],
                                axis=-1)
    return out


def rotation_angle(p: Float, q: Float) -> Float:
    """``(...)`` angle (radians, in ``[0, pi]``) of the rotation taking ``p`` to ``q``.

    Computed as ``2 atan2(|vec(p* ⊗ q)|, |w(p* ⊗ q)|)``, accurate for tiny angles too (an
    arccos of the dot product would lose them).
    """
    rel = quat_multiply(quat_conjugate(p), q)
    out: Float = 2.0 * np.arctan2(np.linalg.norm(rel[..., :3], axis=-1), np.abs(rel[..., 3]))
    return out


def canonical_sign(q: Float) -> Float:
    """``(...)`` +1 or -1: the sign that makes ``q`` scipy's canonical quaternion of its
    rotation (``w > 0``; if ``w == 0`` the first non-zero of ``x, y, z`` positive)."""
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    flip = w < 0
    zero_w = w == 0
    flip = flip | (zero_w & (x < 0))
    zero_wx = zero_w & (x == 0)
    flip = flip | (zero_wx & (y < 0))
    flip = flip | (zero_wx & (y == 0) & (z < 0))
    out: Float = np.where(flip, -1.0, 1.0)
    return out
