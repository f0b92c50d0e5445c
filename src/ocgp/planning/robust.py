"""A safety bound that holds over the objects' pose uncertainty, not only at the estimate.

A tracker reports each object's pose with a covariance. The robot may then be a few
millimetres closer to an object than it believes, and a bound checked only at the estimated
poses can pass a step that tips the object past the threshold: what the learnt model knows is
right, only the place it is asked about is wrong. With ``safe.pose_margin = c > 0`` the planner
instead asks the model at every pose set ``P + E_s`` of :func:`robust_pose_sets`, the estimate
and the points of each object's ``c``-sigma error ellipse
(:func:`~ocgp.geometry.pose_error.ellipse_errors`), and keeps for each queried position the
answer whose upper bound ``mu + beta * sigma`` is largest (:func:`worst_of`). For per-object
models composed by the largest upper bound, this is every object's own worst case over its
points, whatever the others do (a maximum of maxima); the full-state model is asked at the same
joint pose sets. Nothing here knows the model: it sees poses and answers, as the planner does.

Why sampled points, not a gradient: near an object the upper bound rises through its
``sigma`` into space the model has not seen, which is not linear over a few millimetres; the
model's answer at the ellipse's points is exact, its linearisation would not be.

What it does not do (measured, ``docs/uncertainty.md`` section 3): it guards the place a
model is asked about, not what the model learnt. With raw 3 mm poses the observations made in
contact are themselves misregistered and the learnt mean is wrong; a margin of 2 sigma then
keeps the robot from every bottle and 1 sigma still lets the wrong mean through. The static
tracker (``perception.tracker``) that keeps the learner's frame still is what holds there.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ocgp.geometry.covariance import check_pose_cov
from ocgp.geometry.pose_error import ellipse_errors, perturb_poses
from ocgp.planning.base import FloatArray

__all__ = ["check_pose_cov", "robust_pose_sets", "worst_of"]


def robust_pose_sets(object_poses: FloatArray, pose_cov: FloatArray, margin: float,
                     near: NDArray[np.bool_] | None = None) -> FloatArray:
    """``(S, N, 7)`` the object poses moved to each point of their ``margin``-sigma error
    ellipses (the estimate itself not included; ``S = 0`` for exact poses). With ``near``
    ``(N,)``, only those objects move; the others keep their estimate in every set (a model
    that keeps per-object answers, :class:`~ocgp.planning.base.GridModel`, then recomputes
    only the moved ones)."""
    cov = pose_cov if near is None else np.where(near[:, None, None], pose_cov, 0.0)
    errors = ellipse_errors(cov, margin)
    return perturb_poses(object_poses[None], errors)


def worst_of(means: FloatArray, stds: FloatArray, beta: float) -> tuple[FloatArray, FloatArray]:
    """Per column, the ``(mean, std)`` of the row ``(S, m)`` whose ``mean + beta * std`` is
    largest (the first on ties): ``(m,)`` each."""
    pick = np.argmax(means + beta * stds, axis=0)
    cols = np.arange(means.shape[1])
    return means[pick, cols], stds[pick, cols]
