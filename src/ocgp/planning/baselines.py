"""Reference planners for the planning experiment (paper Fig. 4).

* :class:`StraightLinePlanner` drives at the nearest goal point and ignores the objects: the
  naive baseline that pushes straight through the row of bottles.
* :class:`FullStateSafePlanner` is :class:`~ocgp.planning.safe.SafePlanner` unchanged, meant to
  run on the full-state GP instead of the object-centric composite; only its report name
  differs, so any difference in outcome is the model's.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError
from ocgp.geometry import Workspace
from ocgp.planning.base import (
    Decision,
    FloatArray,
    TippingModel,
    check_object_poses,
    check_tip_angles,
    make_decision,
)
from ocgp.planning.config import SafePlannerConfig
from ocgp.planning.constraint import Constraint
from ocgp.planning.regions import GoalRegion, check_xy
from ocgp.planning.safe import SafePlanner

__all__ = ["FullStateSafePlanner", "StraightLinePlanner"]


class StraightLinePlanner:
    """Steps ``step_size`` metres straight toward the goal's nearest inner point, every step.

    Args:
        workspace: :class:`~ocgp.geometry.Workspace` or ``(x_min, x_max, y_min, y_max)`` (m).
        goal: a :class:`GoalRegion`.
        step_size: metres per decision (> 0).
        ee_height: end-effector height (m) of the returned target poses.
        max_steps: decision budget before reporting ``stuck``.
    """

    def __init__(
        self,
        workspace: Workspace | Sequence[float],
        goal: GoalRegion,
        step_size: float = 0.02,
        ee_height: float = 0.0,
        max_steps: int = 2000,
    ) -> None:
        if not isinstance(goal, GoalRegion):
            raise InvalidInputError(
                f"goal must have contains, distance and inner_point; got {goal!r}"
            )
        step = float(step_size)
        if not (math.isfinite(step) and step > 0):
            raise InvalidInputError(f"step_size must be a finite number > 0; got {step_size!r}")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise InvalidInputError(f"max_steps must be an integer >= 1; got {max_steps!r}")
        self.workspace = Workspace.coerce(workspace)
        self.goal = goal
        self.step_size = step
        self.ee_height = float(ee_height)
        self.max_steps = max_steps
        self.name = "straight_line"
        self.reset()

    def reset(self) -> None:
        """Forget the step count."""
        self._step = 0

    def decide(
        self,
        ee_xy: ArrayLike,
        object_poses: ArrayLike | None = None,
        last_tip_angles: ArrayLike | None = None,
    ) -> Decision:
        """Next target straight toward the goal; the objects and angles are only validated."""
        t0 = time.perf_counter()
        ee = self.workspace.clip(check_xy(ee_xy, "ee_xy"))
        if object_poses is not None:
            objs = check_object_poses(object_poses)
            check_tip_angles(last_tip_angles, len(objs))
        self._step += 1

        def out(target: FloatArray, mode: str, reason: str) -> Decision:
            return make_decision(
                self.ee_height,
                target,
                mode,
                reason=reason,
                step=self._step,
                path_xy=np.vstack([ee, target]),
                elapsed_s=time.perf_counter() - t0,
            )

        if bool(self.goal.contains(ee)):
            return out(ee, "done", "the end effector is in the goal region")
        if self._step > self.max_steps:
            return out(ee, "stuck", f"decision budget max_steps={self.max_steps} exhausted")
        aim = self.workspace.clip(self.goal.inner_point(ee, 0.25 * self.step_size))
        delta = aim - ee
        length = float(np.linalg.norm(delta))
        if length < 1e-12:
            return out(ee, "stuck", "the goal cannot be approached inside the workspace")
        target = ee + delta * min(1.0, self.step_size / length)
        return out(target, "exploit", "straight toward the goal, ignoring the objects")


class FullStateSafePlanner(SafePlanner):
    """The safe planner run on the full-state GP (baseline), named ``safe_full_state``."""

    def __init__(
        self,
        model: TippingModel,
        workspace: Workspace | Sequence[float],
        goal: GoalRegion,
        config: SafePlannerConfig | None = None,
        ee_height: float = 0.0,
        constraint: Constraint | None = None,
    ) -> None:
        super().__init__(model, workspace, goal, config, ee_height, name="safe_full_state",
                         constraint=constraint)
