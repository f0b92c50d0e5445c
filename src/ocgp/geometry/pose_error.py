"""Small world-frame errors of object poses: applying them, and the points of an error ellipse.

A tracked pose comes with a covariance ``pose_cov (6, 6)`` over its world-frame error
``e = [dx, dy, dz, rx, ry, rz]`` (metres, radians; the rotation a small world-frame rotation
vector): the true pose is ``p + e[:3]`` with the quaternion ``exp(e[3:]) ⊗ q``
(:func:`perturb_poses`). :func:`ellipse_errors` gives the errors on the boundary of the
``margin``-sigma ellipse ``e^T pose_cov^-1 e = margin^2`` along each principal direction and,
in the horizontal plane, along the diagonals between the two position directions: the poses a
robust bound checks besides the estimate (:mod:`ocgp.planning.robust`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply

__all__ = ["ellipse_errors", "perturb_poses"]

Float = NDArray[np.float64]

RANK_TOLERANCE = 1e-12
"""A principal direction whose variance is below this fraction of the largest (after scaling
every axis to its own unit) counts as exact and gets no points."""


def perturb_poses(poses: ArrayLike, errors: ArrayLike) -> Float:
    """Poses ``(..., 7)`` moved by world-frame errors ``(..., 6)`` (broadcast against each
    other): position plus ``e[:3]``, quaternion ``exp(e[3:]) ⊗ q``."""
    p = np.asarray(poses, dtype=np.float64)
    e = np.asarray(errors, dtype=np.float64)
    shape = np.broadcast_shapes(p.shape[:-1], e.shape[:-1])
    p = np.broadcast_to(p, (*shape, 7))
    e = np.broadcast_to(e, (*shape, 6))
    angle = np.linalg.norm(e[..., 3:], axis=-1)
    safe = np.where(angle > 0, angle, 1.0)
    axis = np.where((angle > 0)[..., None], e[..., 3:] / safe[..., None], [0.0, 0.0, 1.0])
    out = np.empty((*shape, 7))
    out[..., :3] = p[..., :3] + e[..., :3]
    out[..., 3:] = quat_multiply(quat_from_axis_angle(axis, angle), p[..., 3:])
    return out


PLANAR_AXES = (0, 1, 5)
"""The error components ``x, y, yaw`` of a pose on a table (indices into ``[dx, dy, dz, rx,
ry, rz]``)."""


def ellipse_errors(pose_cov: ArrayLike, margin: float,
                   axes: tuple[int, ...] = PLANAR_AXES) -> Float:
    """Errors ``(S, N, 6)`` on the ``margin``-sigma ellipse of the marginal over ``axes`` of
    each of ``N`` covariances ``(N, 6, 6)`` (the other components zero): ``±margin`` times each
    column of the marginal's square root ``D V sqrt(Lambda)`` (its principal directions, each
axis scaled to its own unit ``D`` first), then the four
    diagonals ``±(c_x ± c_y) / sqrt 2`` of the two directions that move the position in x and
    y the most (where a tipping model's answer changes fastest). ``S`` is the same for every
    object (a direction an object lacks, because its pose is exact along it, gives it the
    zero error), and ``S = 0`` when every covariance is zero there.

    The default ``axes`` are the planar ones: a pusher on a table meets an object where its
    position and heading put it; the height is known from the table and a tilt error of the
    tracker's size moves the object's rest frame by well under a millimetre."""
    full = np.asarray(pose_cov, dtype=np.float64)
    n = full.shape[0]
    idx = np.asarray(axes, dtype=np.intp)
    cov = full[:, idx[:, None], idx[None, :]]
    d = idx.size
    # Scale each axis to unit variance before the eigendecomposition so that metres and
    # radians do not decide which directions count as exact.
    scale = np.sqrt(np.maximum(np.einsum("nii->ni", cov), 0.0))
    unit = np.where(scale > 0, scale, 1.0)
    corr = cov / (unit[:, :, None] * unit[:, None, :])
    vals, vecs = np.linalg.eigh(0.5 * (corr + np.swapaxes(corr, -1, -2)))
    vals = np.maximum(vals, 0.0)
    top = vals.max(axis=1, keepdims=True)
    keep = vals > RANK_TOLERANCE * np.where(top > 0, top, 1.0)
    keep &= top > 0
    # The columns of the square root: sqrt(lambda) v, back in each axis' unit.
    roots = unit[:, :, None] * vecs * np.sqrt(vals)[:, None, :] * keep[:, None, :]
    if not keep.any():
        return np.zeros((0, n, 6))
    cols = np.zeros((d, n, 6))  # direction k of every object, as a full error
    cols[..., idx] = np.moveaxis(roots, -1, 0)
    used = cols[np.flatnonzero(keep.any(axis=0))]
    errors = [margin * used, -margin * used]
    planar = np.linalg.norm(cols[..., :2], axis=-1)  # (d, N) how far each moves x, y
    if int(keep.sum(axis=1).max()) >= 2:
        order = np.argsort(-planar, axis=0, kind="stable")[:2]  # (2, N)
        pick = np.arange(n)
        first, second = cols[order[0], pick], cols[order[1], pick]
        for a, b in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            errors.append((margin / np.sqrt(2.0)) * (a * first + b * second)[None])
    return np.concatenate(errors, axis=0)
