"""How an object pose's error becomes input error of a tipping model's GP, and the outcome noise
of contact regimes.

**Pose error.** A tracked object pose comes with a covariance ``pose_cov (6, 6)`` over its
world-frame error ``e = [dx, dy, dz, rx, ry, rz]`` (metres, radians; the rotation a small
world-frame rotation vector): the true pose is ``p + e[:3]`` with the quaternion
``exp(e[3:]) ⊗ q``. A model's GP input ``x(e)`` (the robot in the object's rest frame, its
features; or the full state's object part) depends on it, so to first order its covariance is
``J pose_cov J^T`` with ``J = dx / de (d, 6)`` (:func:`input_jacobian`, central differences of
the model's own input map: the same map the model uses, the rest frame's tilt included, so
there is no second implementation to drift from it). :mod:`ocgp.gp.input_noise` then turns it
into output variance through the GP mean's slope (NIGP).

**Contact regimes** (``docs/uncertainty.md``, from the long MuJoCo stream): the scatter of a
bottle's next angle about what the GP predicts grows with how tipped it is, before the step or
after it: a tipped bottle rocks on its rim, and where it ends depends on speeds and contacts the
input does not hold. :func:`angle_noise_variance` is that law, ``a * |angle|``: extra
observation variance proportional to the regime angle, the larger of the object's tilt before
the step (from its estimated pose) and the outcome (the observed tip angle when learning, the
predicted mean when predicting an observation). Nothing of the simulator's truth is read.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import tip_angle
from ocgp.geometry.covariance import check_pose_cov
from ocgp.geometry.pose_error import perturb_poses
from ocgp.models.inputs import check_at_least

__all__ = ["angle_noise_variance", "check_pose_cov", "input_covariance", "input_jacobian",
           "perturb_pose"]

Float = NDArray[np.float64]

JACOBIAN_STEP = 1e-6
"""Central-difference step of :func:`input_jacobian` (m for positions, rad for rotations):
truncation ``O(h^2)`` and rounding ``O(1e-16 / h)`` both far below the inputs' scale (cm)."""

def check_noise_settings(input_noise: object, angle_noise: float) -> tuple[bool, float]:
    """A model's ``input_noise`` (a bool) and ``angle_noise`` (rad^2 per rad, >= 0), checked;
    else one InvalidInputError naming the setting."""
    if not isinstance(input_noise, (bool, np.bool_)):
        raise InvalidInputError(f"input_noise must be True or False; got {input_noise!r}")
    check_at_least(angle_noise, "angle_noise", 0.0, "rad^2 per rad")
    return bool(input_noise), float(angle_noise)


def perturb_pose(pose: Float, error: Float) -> Float:
    """The pose ``(7,)`` moved by the world-frame error ``error (6,)``: position plus
    ``error[:3]``, quaternion ``exp(error[3:]) ⊗ q`` (:func:`~ocgp.geometry.pose_error.
    perturb_poses` for one pose)."""
    return perturb_poses(pose, error)


def input_jacobian(inputs_of: Callable[[Float], Float], pose: Float,
                   step: float = JACOBIAN_STEP, *, batched: bool = False) -> Float:
    """``d inputs / d e`` at ``e = 0`` by central differences, ``(m, d, 6)``, where
    ``inputs_of(pose (7,)) -> (m, d)`` is a model's input map for a fixed set of robot poses
    and ``e`` the world-frame pose error of :func:`perturb_pose`. With ``batched``,
    ``inputs_of`` takes the twelve perturbed poses at once, ``(12, 7) -> (12, m, d)`` (one
    pass of array operations instead of twelve: the planner asks this of every object's grid
    cells at every decision)."""
    # rows +e_0, -e_0, +e_1, -e_1, ...: the twelve perturbed poses in one array pass
    errors = np.repeat(np.eye(6) * step, 2, axis=0) * np.tile([1.0, -1.0], 6)[:, None]
    poses = perturb_poses(pose, errors)
    if batched:
        values = inputs_of(poses)
        up, down = values[0::2], values[1::2]
    else:
        up = np.stack([inputs_of(p) for p in poses[0::2]])
        down = np.stack([inputs_of(p) for p in poses[1::2]])
    out: Float = np.moveaxis((up - down) / (2.0 * step), 0, -1)
    return out


def input_covariance(jacobian: Float, pose_cov: Float) -> Float:
    """``J pose_cov J^T`` for ``J (m, d, 6)`` and one ``pose_cov (6, 6)``: ``(m, d, d)``."""
    cov: Float = np.einsum("mdk,kl,mel->mde", jacobian, pose_cov, jacobian)
    return 0.5 * (cov + np.swapaxes(cov, -1, -2))


def angle_noise_variance(rate: float, object_poses: Float, outcomes: ArrayLike) -> Float:
    """Extra observation variance ``rate * max(tilt, |outcome|)`` (rad^2) of each observation:
    ``rate`` in rad^2 per rad, the tilt of each checked object pose ``(m, 7)`` or ``(7,)``
    before the step and each outcome (rad, ``(m,)``)."""
    tilt = np.broadcast_to(tip_angle(object_poses), np.shape(outcomes))
    out: Float = rate * np.maximum(tilt, np.abs(np.asarray(outcomes, dtype=np.float64)))
    return out
