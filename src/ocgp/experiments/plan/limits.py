"""The episode's side of what its planner limits (``displacement_bound``): what the planner is
told after each step, what the episode records, and what its metrics add.

A tip-limited episode (the default) passes the observed tip angles to the planner, records
nothing new and adds no metric, so its ``data.npz`` and ``metrics.json`` are as they always
were. With ``displacement_bound`` (:func:`~ocgp.experiments.plan.models.plan_constraint`) the
planner is given each object's last observed outcome over the step (from the estimated poses
before and after it, zero before the first), the records gain ``moved_true (N,)`` per row (how
far each object truly moved, planar, m) and the metrics the bound's own
(:func:`displacement_outcome`). A planner without a model (``straight``) is judged by the
bound all the same.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ocgp.planning import Constraint

__all__ = ["BLIND_MARGIN_M", "StepLimits", "blind_contacts", "displacement_outcome"]


BLIND_MARGIN_M = 0.01
"""How far (m) beyond touching, plus three standard deviations of its position, an unseen
object counts as one the end effector may be pushing (:func:`blind_contacts`)."""


def blind_contacts(tips: np.ndarray, ee_xy: np.ndarray, object_poses: np.ndarray,
                   pose_cov: np.ndarray, seen: np.ndarray, radii: np.ndarray, ee_radius: float,
                   threshold: float) -> np.ndarray:
    """The tip angles ``(N,)`` the planner is told when some objects went unseen: an unseen
    object the end effector may be touching (its estimate within ``radii + ee_radius`` plus
    :data:`BLIND_MARGIN_M` plus three standard deviations of its x-y position) counts as at
    ``threshold`` (rad), so the planner's retreat rule backs away from it. Its reported angle
    is only its last estimate, and the end effector may be pushing it blind (an occluded
    bottle was pushed from 3.5 to 10.8 deg in 9 steps while its stale 0.8 deg kept the rule
    quiet). Objects farther away are left as reported (counting every unseen one within the
    interaction radius made the robot retreat from its neighbours all the time: 7 of 18
    clutter scenes at 10 deg against 13)."""
    sigma = np.sqrt(np.maximum(np.maximum(pose_cov[:, 0, 0], pose_cov[:, 1, 1]), 0.0))
    reach = np.asarray(radii, dtype=np.float64) + ee_radius + BLIND_MARGIN_M + 3.0 * sigma
    dist = np.hypot(object_poses[:, 0] - ee_xy[0], object_poses[:, 1] - ee_xy[1])
    blind = (dist <= reach) & ~np.asarray(seen, dtype=bool)
    if not blind.any():
        return tips
    out = np.array(tips, dtype=np.float64)
    out[blind] = np.maximum(out[blind], threshold)
    return out


def displacement_outcome(data: dict[str, np.ndarray], bound: float | None,
                         reached: bool) -> dict[str, Any]:
    """With a ``displacement_bound`` (m; None: nothing, the metrics of a tip-limited episode):
    ``displacement_bound_mm``, ``max_displacement_mm`` (the farthest any object truly moved
    in one step, planar, from ``moved_true (T, N)``), ``displacement_violations`` (steps in
    which one moved farther than the bound) and ``success_displacement`` (the goal
    ``reached`` with no such step). ``success`` stays the tip angle's."""
    if bound is None or "moved_true" not in data:
        return {}
    moved = np.asarray(data["moved_true"], dtype=np.float64)
    steps = moved.max(axis=1) if moved.size else np.zeros(0)
    violations = int(np.sum(steps > bound))
    return {
        "displacement_bound_mm": round(1e3 * bound, 3),
        "max_displacement_mm": round(1e3 * float(steps.max(initial=0.0)), 3),
        "displacement_violations": violations,
        "success_displacement": reached and violations == 0,
    }


class StepLimits:
    """What a planning episode does for its planner's constraint, step by step.

    Args:
        bound: ``displacement_bound`` (m) or None.
        constraint: the planner's :class:`~ocgp.planning.Constraint` (None: a planner without
            one, or the tip angle's, which is given the observed angles as always).
        n_objects: the scene's objects.
    """

    def __init__(self, bound: float | None, constraint: Constraint | None,
                 n_objects: int) -> None:
        self.bound = bound
        self.constraint = None if constraint is None or constraint.reads_tip else constraint
        self.last = (np.zeros((n_objects, self.constraint.outcome.dim))
                     if self.constraint is not None else None)

    def observed(self, tip_angles: np.ndarray) -> np.ndarray:
        """What the planner's ``decide`` is given: the observed tip angles ``(N,)``, or each
        object's last observed outcome ``(N, k)`` for another constraint."""
        return tip_angles if self.last is None else self.last

    def stepped(self, before: np.ndarray, after: np.ndarray, tip_angles: np.ndarray) -> None:
        """After a step: the outcome observed between the estimated poses ``before`` and
        ``after`` it ``(N, 7)`` (and the measured angles), for the next decision."""
        if self.constraint is not None:
            self.last = self.constraint.outcome.targets(before, after, tip_angles)

    def records(self, before_true: np.ndarray | None, now_true: np.ndarray) -> dict[str, Any]:
        """The row's records: ``moved_true (N,)`` with a bound (zeros for the start row,
        ``before_true`` None), nothing without."""
        if self.bound is None:
            return {}
        if before_true is None:
            return {"moved_true": np.zeros(len(now_true))}
        return {"moved_true": np.hypot(now_true[:, 0] - before_true[:, 0],
                                       now_true[:, 1] - before_true[:, 1])}

    def metrics(self, data: dict[str, np.ndarray], reached: bool) -> dict[str, Any]:
        """:func:`displacement_outcome` of the episode's records."""
        return displacement_outcome(data, self.bound, reached)
