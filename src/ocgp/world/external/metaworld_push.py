"""Meta-World's ``push-v3`` as a :class:`~ocgp.world.external.world.Backend`.

The environment is Meta-World's own goal-observable ``push-v3``
(``metaworld.env_dict.ALL_V3_ENVIRONMENTS_GOAL_OBSERVABLE``), which Meta-World seeds at
construction: the seed fixes the puck's start and the goal, so a reset with a seed makes the
environment of that seed (0.3 s), and a reset without one restarts the same task. Read from
its 39-D observation: the hand ``obs[0:3]``, the puck's position ``obs[4:7]`` and its
scalar-last quaternion ``obs[7:11]``, the goal ``obs[36:39]``; success is its
``info["success"]`` (the puck within 5 cm of the goal). The hand pushes with the gripper
closed (action ``+1``): the two claws make one block. Needs ``metaworld`` (``make
external``), imported when the backend is made.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import MissingExtraError
from ocgp.geometry import Cylinder, Shape, Workspace
from ocgp.world.external.frames import pose_from_position_quat

__all__ = ["MetaWorldPush"]

Float = NDArray[np.float64]

ENV_NAME = "push-v3-goal-observable"


def _metaworld_envs() -> Any:
    try:
        from metaworld.env_dict import ALL_V3_ENVIRONMENTS_GOAL_OBSERVABLE
    except ModuleNotFoundError as exc:
        raise MissingExtraError(
            f"the world 'metaworld-push' needs metaworld ({exc.name} is not installed): "
            "run it from .venv-external (make external; docs/external.md)") from None
    return ALL_V3_ENVIRONMENTS_GOAL_OBSERVABLE


class MetaWorldPush:
    """The Sawyer pushing a puck (module docstring).

    Args:
        push_z: the hand's height while pushing (m; the claws' tips are 4.5 cm below it,
            the puck 4 cm tall).
        start_xy: where the hand goes down after a reset, in front of every puck start.
    """

    name = "metaworld-push"
    action_scale = 0.01
    lift_z: float | None = 0.2
    workspace = Workspace(-0.25, 0.25, 0.45, 0.95)
    object_radius = 0.02
    object_height = 0.04
    object_shape: Shape = Cylinder(0.02, 0.04)  # objGeom: a cylinder, half sizes 0.02, 0.02
    ee_radius = 0.015
    robot = "sawyer"
    max_step = 0.02
    env_steps_per_step = 8

    def __init__(self, push_z: float = 0.06, start_xy: tuple[float, float] = (0.0, 0.52)
                 ) -> None:
        self._classes = _metaworld_envs()
        self.push_z = float(push_z)
        self._start = np.array(start_xy, dtype=np.float64)
        self._env: Any = None
        self._seed: int | None = None
        self._obs: Float = np.zeros(39)
        self._info: dict[str, Any] = {}
        self.step_limit = 500
        self.dt = 0.0125

    def reset(self, seed: int | None) -> None:
        """A fresh environment of ``seed`` (or the same task again)."""
        if self._env is None or (seed is not None and seed != self._seed):
            if self._env is not None:
                self._env.close()
            self._env = self._classes[ENV_NAME](seed=seed)
            self._seed = seed
            self.step_limit = int(self._env.max_path_length)
            self.dt = float(self._env.dt)
        obs, _ = self._env.reset()
        self._obs, self._info = np.asarray(obs, dtype=np.float64), {}

    def act(self, action: Float) -> None:
        obs, _, _, _, info = self._env.step(np.asarray(action, dtype=np.float32))
        self._obs, self._info = np.asarray(obs, dtype=np.float64), info

    def hand(self) -> Float:
        return np.array(self._obs[0:3])

    def command(self) -> Float:
        return np.array(self._env.data.mocap_pos[0], dtype=np.float64)

    def command_bounds(self) -> tuple[Float, Float]:
        env = self._env
        return (np.array(env.mocap_low, dtype=np.float64),
                np.array(env.mocap_high, dtype=np.float64))

    def start_xy(self) -> Float:
        return np.array(self._start)

    def gripper(self) -> float:
        return 1.0

    def object_pose(self) -> Float:
        return pose_from_position_quat(self._obs[4:7], self._obs[7:11])

    def body_pose(self) -> Float:
        body = self._env.data.body("obj")
        w, x, y, z = body.xquat
        return pose_from_position_quat(body.xpos, [x, y, z, w])

    def goal(self) -> Float:
        return np.array(self._obs[36:39])

    def success(self) -> bool:
        return bool(self._info.get("success", 0.0))

    def raw_observation(self) -> Float:
        return np.array(self._obs)

    def env(self) -> Any:
        return self._env

    def close(self) -> None:
        if self._env is not None:
            self._env.close()
            self._env = None
