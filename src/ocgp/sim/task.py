"""The pushing task on top of the physics: action limit, observation noise, falls, reward.

As dm_control's ``Task`` beside its ``Physics``: :class:`PushTask` turns the physics state into
what the learner observes (true poses, noisy tip angles) and keeps the episode's ``fallen`` flags.
An object has *fallen* once its tip angle passes ``fall_angle`` or its centre of mass leaves the
table; the flag stays set until the next reset (or until that object is placed anew).

:meth:`PushTask.judge` gives the gymnasium reward and termination of a step, the planning
experiments' success rule (:mod:`ocgp.experiments.plan.episode`) for one step:

* *failure* (reward -1, terminated): some object's true tip angle went above ``tip_threshold``
  (default: the fall angle) at any moment of the step (its peak, as the experiments judge), or
  an object has fallen and ``terminate_on_fall`` is set;
* *success* (reward +1, terminated, ``info["is_success"]``): otherwise, once the end effector's
  x is at or beyond the scene's ``goal_x`` (the goal half-plane; no goal when it is ``None``);
* else reward 0, not terminated.

The experiments read neither (they judge whole episodes from their records).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Annotated, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray
from pydantic import Field
from pydantic.dataclasses import dataclass

from ocgp.sim.physics import TabletopPhysics
from ocgp.sim.validation import CONFIG, Real, validated

__all__ = ["Outcome", "PushTask", "TaskConfig"]


@validated
@dataclass(frozen=True, config=CONFIG)
class TaskConfig:
    """What an action may do, how observations are corrupted, and when an object has fallen.

    Attributes:
        max_step: longest end-effector displacement (m) per step; longer actions are scaled down.
        fall_angle: tip angle (rad) past which an object counts as fallen.
        obs_noise_std: standard deviation (rad) of the Gaussian noise on observed tip angles.
        terminate_on_fall: report ``terminated=True`` (a failure) once any object has fallen.
        tip_threshold: tip angle (rad) whose excess ends the episode as a failure; ``None``
            (default): the fall angle.
    """

    max_step: Annotated[
        Real, Field(gt=0.0, allow_inf_nan=False, description="longest move per step (m)")
    ] = 0.02
    fall_angle: Annotated[
        Real, Field(gt=0.0, allow_inf_nan=False, description="fallen past this angle (rad)")
    ] = math.radians(30.0)
    obs_noise_std: Annotated[
        Real, Field(ge=0.0, allow_inf_nan=False, description="tip-angle noise std (rad)")
    ] = 0.01
    terminate_on_fall: Annotated[
        bool, Field(strict=True, description="end the episode when an object falls")
    ] = False
    tip_threshold: Annotated[
        Real | None,
        Field(gt=0.0, allow_inf_nan=False, description="failure past this angle (rad)"),
    ] = None

    def replace(self, **overrides: Any) -> TaskConfig:
        """A copy with some fields replaced (validated); unknown field names are an error."""
        return dataclasses.replace(self, **overrides)


class PushTask:
    """Observations and fall bookkeeping of one episode on ``n_objects`` bottles."""

    def __init__(self, config: TaskConfig, n_objects: int) -> None:
        self.config = config
        self.n_objects = n_objects
        self.fallen = np.zeros(n_objects, dtype=bool)

    def reset(self) -> None:
        """A new episode: nothing has fallen."""
        self.fallen = np.zeros(self.n_objects, dtype=bool)

    def clip_action(self, action: NDArray[np.float64]) -> NDArray[np.float64]:
        """``action (2,)`` scaled down to length ``max_step`` if it is longer."""
        norm = float(np.hypot(action[0], action[1]))
        if norm > self.config.max_step:
            return action * (self.config.max_step / norm)
        return action

    def observe(
        self, physics: TabletopPhysics, rng: np.random.Generator
    ) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        """The observation and the task's part of ``info``; latches newly fallen objects.

        Observation: ``ee_pose (7,)``, ``object_poses (N, 7)``, ``tip_angles (N,)`` (the true
        angles plus N(0, ``obs_noise_std``^2) noise from ``rng``). ``info``:
        ``tip_angles_true``, ``fallen``, ``contacts`` (touching the end effector),
        ``object_contacts (N, N)``, ``off_table``.
        """
        poses = physics.object_poses()
        true_angles = physics.tip_angles()
        off = physics.off_table()
        self.fallen = self.fallen | (true_angles > self.config.fall_angle) | off
        noisy = true_angles.copy()
        if self.config.obs_noise_std > 0.0 and self.n_objects:
            noisy += rng.normal(0.0, self.config.obs_noise_std, size=self.n_objects)
        ee_contacts, object_contacts = physics.contacts()
        obs = {"ee_pose": physics.ee_pose(), "object_poses": poses, "tip_angles": noisy}
        info = {
            "tip_angles_true": true_angles,
            "fallen": self.fallen.copy(),
            "contacts": ee_contacts,
            "object_contacts": object_contacts,
            "off_table": off,
        }
        return obs, info

    @property
    def terminated(self) -> bool:
        """Whether a fall ends the episode: ``terminate_on_fall`` and some object has fallen."""
        return bool(self.config.terminate_on_fall and self.fallen.any())

    @property
    def threshold(self) -> float:
        """The tip angle (rad) whose excess is a failure: ``tip_threshold`` or the fall angle."""
        t = self.config.tip_threshold
        return self.config.fall_angle if t is None else float(t)

    def judge(
        self, ee_xy: NDArray[np.float64], peak_angles: NDArray[np.float64], goal_x: float | None
    ) -> Outcome:
        """The step's reward and termination (see the module): ``ee_xy`` where the end effector
        came to rest, ``peak_angles (N,)`` the largest true tip angles during the step."""
        exceeded = bool(self.n_objects) and bool(np.max(peak_angles) > self.threshold)
        if exceeded or self.terminated:
            return Outcome(-1.0, True, False)
        if goal_x is not None and float(ee_xy[0]) >= goal_x:
            return Outcome(1.0, True, True)
        return Outcome(0.0, False, False)


class Outcome(NamedTuple):
    """A step's reward, whether it ends the episode, and whether it ends it in success."""

    reward: float
    terminated: bool
    success: bool
