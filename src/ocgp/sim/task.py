"""The pushing task on top of the physics: action limit, observation noise, falls, termination.

As dm_control's ``Task`` beside its ``Physics``: :class:`PushTask` turns the physics state into
what the learner observes (true poses, noisy tip angles) and keeps the episode's ``fallen`` flags.
An object has *fallen* once its tip angle passes ``fall_angle`` or its centre of mass leaves the
table; the flag stays set until the next reset (or until that object is placed anew). There is no
goal and no reward here: those belong to the experiments that drive the environment.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Annotated, Any

import numpy as np
from numpy.typing import NDArray
from pydantic import Field
from pydantic.dataclasses import dataclass

from ocgp.sim.physics import TabletopPhysics
from ocgp.sim.validation import CONFIG, Real, validated

__all__ = ["PushTask", "TaskConfig"]


@validated
@dataclass(frozen=True, config=CONFIG)
class TaskConfig:
    """What an action may do, how observations are corrupted, and when an object has fallen.

    Attributes:
        max_step: longest end-effector displacement (m) per step; longer actions are scaled down.
        fall_angle: tip angle (rad) past which an object counts as fallen.
        obs_noise_std: standard deviation (rad) of the Gaussian noise on observed tip angles.
        terminate_on_fall: report ``terminated=True`` once any object has fallen.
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
        """Whether the episode ends: ``terminate_on_fall`` and some object has fallen."""
        return bool(self.config.terminate_on_fall and self.fallen.any())
