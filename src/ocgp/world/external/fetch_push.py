"""gymnasium-robotics' ``FetchPush-v4`` and its tall-box variant as
:class:`~ocgp.world.external.world.Backend` s.

The environment is gymnasium-robotics' own ``MujocoFetchPushEnv`` (the class
``FetchPush-v4`` registers), seeded through its ``reset(seed=...)``; its step limit is the
registration's ``max_episode_steps`` (50). Read from its observation: the gripper
``observation[0:3]``, the block's position ``observation[3:6]`` and Euler angles
``observation[11:14]`` (:func:`~ocgp.world.external.frames.quat_from_intrinsic_xyz`), the
goal ``desired_goal``; success is its ``info["is_success"]`` (the block within 5 cm of the
goal, in 3-D). The gripper is blocked in this task (its action is ignored).

``fetch-tallbox`` (:class:`FetchTallBox`) replaces the 5 cm cube by a box of
``half_size`` (default 2.5 x 2.5 x 10 cm) as the model loads: the package's ``push.xml`` is
read into a ``mujoco.MjSpec``, the ``object0`` geom's size, friction (with a priority, so
that its contacts use it rather than the larger of the pair's) and mass are set, and the
model is compiled from the spec (nothing is written to disk). Its initial pose stands it
on the table, and the goal's height follows it, so the environment's 3-D success radius
holds only for a box still standing. Pushed at its foot it slides; pushed high it tips.
Needs ``gymnasium-robotics`` and ``mujoco`` (``make external``), imported when a backend is
made.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError, MissingExtraError
from ocgp.geometry import Box, Shape, Workspace
from ocgp.world.external.frames import pose_from_position_quat, quat_from_intrinsic_xyz

__all__ = ["TABLE_Z", "FetchPush", "FetchTallBox"]

Float = NDArray[np.float64]

TABLE_Z = 0.4
"""Height of the Fetch table's top (m): ``table0`` in ``push.xml``."""

ENV_ID = "FetchPush-v4"


def _fetch_class() -> Any:
    try:
        from gymnasium_robotics.envs.fetch.push import MujocoFetchPushEnv
    except ModuleNotFoundError as exc:
        raise MissingExtraError(
            f"the Fetch worlds need gymnasium-robotics ({exc.name} is not installed): "
            "run them from .venv-external (make external; docs/external.md)") from None
    return MujocoFetchPushEnv


def _step_limit() -> int:
    import gymnasium
    import gymnasium_robotics

    gymnasium.register_envs(gymnasium_robotics)
    return int(gymnasium.spec(ENV_ID).max_episode_steps or 50)


@lru_cache(maxsize=1)
def _tallbox_class() -> Any:
    """``MujocoFetchPushEnv`` whose model comes from an edited ``MjSpec`` of its own XML."""
    import mujoco

    base = _fetch_class()

    class TallBoxFetchPushEnv(base):  # type: ignore[misc, valid-type]
        """FetchPush with ``object0`` resized through ``mujoco.MjSpec`` (module docstring)."""

        box_half_size: tuple[float, float, float] = (0.025, 0.025, 0.1)
        box_friction: float = 1.0
        box_mass: float = 2.0
        initial_qpos: Any  # the joints' start (a dict, then the array the package keeps)

        def __init__(self, half_size: tuple[float, float, float],
                     friction: float, mass: float, **kwargs: Any) -> None:
            self.box_half_size = half_size
            self.box_friction = friction
            self.box_mass = mass
            super().__init__(**kwargs)

        def _initialize_simulation(self) -> None:
            # The package's own loader, with the model compiled from the edited spec.
            spec = mujoco.MjSpec.from_file(self.fullpath)
            geom = spec.geom("object0")
            geom.size = list(self.box_half_size)
            geom.friction = [self.box_friction, *geom.friction[1:]]
            geom.priority = 1  # its friction, not the larger of the pair's, in every contact
            geom.mass = self.box_mass
            self.model = spec.compile()
            self.data = mujoco.MjData(self.model)
            self._model_names = self._utils.MujocoModelNames(self.model)
            self.model.vis.global_.offwidth = self.width
            self.model.vis.global_.offheight = self.height
            qpos: dict[str, Any] = dict(self.initial_qpos)
            x, y, _, *quat = qpos["object0:joint"]
            qpos["object0:joint"] = [x, y, TABLE_Z + self.box_half_size[2], *quat]
            self._env_setup(initial_qpos=qpos)
            self.initial_time = self.data.time
            self.initial_qpos = np.copy(self.data.qpos)
            self.initial_qvel = np.copy(self.data.qvel)

    return TallBoxFetchPushEnv


class FetchPush:
    """The Fetch pushing its block (module docstring).

    Args:
        push_height: the gripper's height above the table while pushing (m; the block is
            5 cm tall, the fingers reach 1.5 cm below the gripper's site).
    """

    name = "fetch-push"
    action_scale = 0.05
    lift_z: float | None = None
    workspace = Workspace(1.05, 1.55, 0.45, 1.05)
    ee_radius = 0.02
    robot = "fetch"
    max_step = 0.05  # one action's reach: a world step is one environment step
    env_steps_per_step = 1
    object_radius = 0.025 * float(np.sqrt(2.0))
    object_height = 0.05
    object_shape: Shape = Box((0.025, 0.025, 0.025))

    def __init__(self, push_height: float = 0.015) -> None:
        self._env = self._make()
        self.push_z = TABLE_Z + float(push_height)
        self.step_limit = _step_limit()
        self.dt = float(self._env.dt)
        self._obs: dict[str, Float] = {}
        self._info: dict[str, Any] = {}
        self._start = np.zeros(2)

    def _make(self) -> Any:
        return _fetch_class()()

    def reset(self, seed: int | None) -> None:
        obs, _ = self._env.reset(seed=seed)
        self._obs, self._info = obs, {}
        self._start = np.array(obs["observation"][0:2], dtype=np.float64)

    def act(self, action: Float) -> None:
        obs, _, _, _, info = self._env.step(np.asarray(action, dtype=np.float32))
        self._obs, self._info = obs, info

    def hand(self) -> Float:
        return np.array(self._obs["observation"][0:3], dtype=np.float64)

    def command(self) -> Float:
        # the package puts the mocap on the gripper before every action: the hand's own
        # position is what an action displaces
        return self.hand()

    def command_bounds(self) -> None:
        return None  # the command is the hand itself (re-centred before every action)

    def start_xy(self) -> Float:
        return np.array(self._start)

    def gripper(self) -> float:
        return 0.0

    def object_pose(self) -> Float:
        ob = np.asarray(self._obs["observation"], dtype=np.float64)
        return pose_from_position_quat(ob[3:6], quat_from_intrinsic_xyz(ob[11:14]))

    def body_pose(self) -> Float:
        body = self._env.data.body("object0")
        w, x, y, z = body.xquat
        return pose_from_position_quat(body.xpos, [x, y, z, w])

    def goal(self) -> Float:
        return np.array(self._obs["desired_goal"], dtype=np.float64)

    def success(self) -> bool:
        return bool(self._info.get("is_success", 0.0))

    def raw_observation(self) -> dict[str, Float]:
        return {k: np.array(v) for k, v in self._obs.items()}

    def env(self) -> Any:
        return self._env

    def close(self) -> None:
        self._env.close()


class FetchTallBox(FetchPush):
    """The Fetch with a tall box in place of its block (module docstring).

    Args:
        push_height: the gripper's height above the table while pushing (m); the default
            pushes the 20 cm box 13 cm up, where it tips.
        half_size: the box's half extents (m).
        friction: its sliding friction.
        mass: its mass (kg).
    """

    name = "fetch-tallbox"
    ee_radius = 0.07
    """The gripper link above the fingers (a 12 cm wide box 5 to 17 cm above the gripper's
    site) reaches a box this tall: it is the pusher's outline here."""

    def __init__(self, push_height: float = 0.13,
                 half_size: tuple[float, float, float] = (0.025, 0.025, 0.1),
                 friction: float = 1.0, mass: float = 2.0) -> None:
        sizes = np.asarray(half_size, dtype=np.float64)
        if sizes.shape != (3,) or not np.all(np.isfinite(sizes) & (sizes > 0)):
            raise InvalidInputError(f"half_size must be 3 numbers > 0 (m); got {half_size!r}")
        for field, value in (("friction", friction), ("mass", mass)):
            if not (np.isfinite(value) and value > 0):
                raise InvalidInputError(f"{field} must be > 0; got {value!r}")
        self._box = (tuple(float(s) for s in sizes), float(friction), float(mass))
        self.object_radius = float(np.hypot(sizes[0], sizes[1]))
        self.object_height = float(2 * sizes[2])
        self.object_shape = Box(sizes)
        super().__init__(push_height)

    def _make(self) -> Any:
        half, friction, mass = self._box
        return _tallbox_class()(half_size=half, friction=friction, mass=mass)
