"""One World over another package's environment: :class:`ExternalWorld` and its
:class:`Backend`.

A backend (:mod:`~ocgp.world.external.metaworld_push`,
:mod:`~ocgp.world.external.fetch_push`) owns the package's environment and reads its
observation: the hand's position, the object's pose (from the observation vector, as a
policy would read it), the goal, and the environment's own success signal. It takes one
environment step at a time with a raw 4-D action. :class:`ExternalWorld` builds the World
on top of it, the same way for every package:

* :meth:`ExternalWorld.reset` resets the environment with the seed and drives the hand to
  the backend's start, above the table first and then down to the pushing height (those
  environment steps count: they are the robot's);
* :meth:`ExternalWorld.step` moves the hand towards ``target_xy`` at the pushing height,
  at most ``max_step`` per world step, through a
  :class:`~ocgp.world.external.controller.CartesianController`, in at most
  ``env_steps_per_step`` environment steps;
* the observation's object pose and covariance are exact (zeros) by default, or what
  :class:`~ocgp.world.perception.Perception` makes of them with ``perception.*`` noise and
  latency; the tip angle is measured from that pose;
* the truth (:attr:`ExternalWorld.evaluation`) holds the body's pose read from the
  simulator's state, the peak tip angle of each step, and in ``extras`` the environment's
  own judge: ``env_success`` (its success signal at the latest environment step),
  ``env_steps``, ``env_step_limit``, ``env_truncated`` and ``goal``. Like SimWorld's
  truth, it is for the evaluation only.

The environment's own step limit (500 for Meta-World, 50 for Fetch) is kept: once it is
reached, :meth:`ExternalWorld.step` takes no further environment step and returns the
latest observation again, with ``env_truncated`` set.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import Shape, Workspace, check_xy, tip_angle
from ocgp.world.base import Observation, Truth, WorldDescription, exact_covariance
from ocgp.world.external.controller import CartesianController
from ocgp.world.perception import Perception, PerceptionConfig, PoseEstimate

__all__ = ["Backend", "ExternalControls", "ExternalEvaluation", "ExternalTask", "ExternalWorld"]

Float = NDArray[np.float64]

_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
_SETUP_STEPS = 60  # most environment steps of each move of the reset's approach

# perception.* options that need ocgp's own scene (ray casts, rendered depth, the tracker's
# pusher geometry); the external worlds take the others
_SCENE_ONLY = {"occlusion": False, "estimator": "truth", "tracker": "none"}


class Backend(Protocol):
    """Another package's environment, read as a policy reads it (module docstring)."""

    name: str
    """The world's name (``metaworld-push``, ...)."""
    action_scale: float
    """Metres the hand's mocap moves per unit of action."""
    step_limit: int
    """The environment's own episode length (environment steps)."""
    push_z: float
    """The hand's height (m, world frame) while pushing."""
    lift_z: float | None
    """The height to cross the table at before going down (None: go straight)."""
    workspace: Workspace
    """Where the hand may be commanded."""
    object_radius: float
    """The object's base radius (m): a disc's, or a box's half diagonal."""
    object_height: float
    """The object's height (m)."""
    object_shape: Shape
    """The object's shape in its own frame (what a robot is told of it: a puck's cylinder, a
    block's box)."""
    ee_radius: float
    """The pusher's radius (m), roughly."""
    robot: str
    """The robot's name."""
    dt: float
    """Simulated seconds per environment step."""
    max_step: float
    """The default longest hand move per world step (m)."""
    env_steps_per_step: int
    """The default most environment steps per world step."""

    def reset(self, seed: int | None) -> None:
        """Reset the environment (``seed``: the package's own seeding)."""
        ...

    def act(self, action: Float) -> None:
        """One environment step with the 4-D action ``[dx, dy, dz, gripper]``."""
        ...

    def hand(self) -> Float:
        """``(3,)`` the hand's position from the latest observation."""
        ...

    def command(self) -> Float:
        """``(3,)`` the mocap's position: where the robot has commanded its hand."""
        ...

    def command_bounds(self) -> tuple[Float, Float] | None:
        """``(low, high)`` ``(3,)`` each: the box the environment clips the mocap's position
        to (None: none, or the command is the hand itself)."""
        ...

    def start_xy(self) -> Float:
        """``(2,)`` where the hand starts pushing after a reset."""
        ...

    def gripper(self) -> float:
        """The gripper action held while pushing."""
        ...

    def object_pose(self) -> Float:
        """``(7,)`` the object's pose from the latest observation."""
        ...

    def body_pose(self) -> Float:
        """``(7,)`` the object's body pose from the simulator's state (evaluation only)."""
        ...

    def goal(self) -> Float:
        """``(3,)`` the goal position the environment judges against."""
        ...

    def success(self) -> bool:
        """The environment's own success signal at the latest step (False after a reset)."""
        ...

    def raw_observation(self) -> Any:
        """The environment's latest observation, as it gave it."""
        ...

    def env(self) -> Any:
        """The package's environment object."""
        ...

    def close(self) -> None:
        """Close the environment."""
        ...


@dataclass(frozen=True)
class ExternalTask:
    """What the task tells the robot: where the object should go (from the environment's
    observation, which carries it) and when it counts as there.

    Attributes:
        goal: ``(3,)`` goal position (m, world frame).
        success_radius: distance (m) within which the environment calls it a success.
        step_limit: the environment's episode length (environment steps).
    """

    goal: Float
    success_radius: float
    step_limit: int


class ExternalEvaluation:
    """The truth of an :class:`ExternalWorld`'s latest moment (judges and records only)."""

    def __init__(self, world: ExternalWorld) -> None:
        self._world = world

    def truth(self) -> Truth:
        """The body pose from the simulator, tip angle and the step's peak, the fall, and
        the environment's judge in ``extras`` (module docstring)."""
        w = self._world
        pose = w.backend.body_pose()
        tip = float(tip_angle(pose))
        return Truth(object_poses=pose[None], tip_angles=np.array([tip]),
                     tip_peaks=np.array([max(w.peak_tip, tip)]),
                     fallen=np.array([w.fallen]),
                     extras={"env_success": w.backend.success(), "env_steps": w.env_steps,
                             "env_step_limit": w.backend.step_limit,
                             "env_truncated": w.truncated, "goal": w.backend.goal(),
                             "hand": w.backend.hand()})


class ExternalControls:
    """What a scripted expert written for the package needs: its raw observation and raw
    actions, counted against the same step limit and judged by the same truth."""

    def __init__(self, world: ExternalWorld) -> None:
        self._world = world

    @property
    def env(self) -> Any:
        """The package's environment object."""
        return self._world.backend.env()

    def raw_observation(self) -> Any:
        """The environment's latest observation, as it gave it."""
        return self._world.backend.raw_observation()

    def raw_step(self, action: ArrayLike) -> Observation:
        """One environment step with the package's own 4-D action; a world step."""
        w = self._world
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (4,) or not np.all(np.isfinite(a)):
            raise InvalidInputError(f"action must be 4 finite numbers; got {a.tolist()!r}")
        w._check_started()
        w._peak_reset()
        if not w.truncated:
            w._act(a)
        w.steps += 1
        return w._observe()


class ExternalWorld:
    """A :class:`Backend` behind the World interface (module docstring).

    Args:
        backend: the environment's adapter.
        perception: noise and latency of the pose estimate (``perception.*``; occlusion,
            the camera estimator and the tracker need ocgp's own scene and are refused).
        seed: seed of the perception's noise (its own stream; default 0).
        max_step: the longest hand move per world step (m; default the backend's).
        env_steps_per_step: the most environment steps one world step may take (default
            the backend's).
        fall_deg: tip angle (deg) beyond which the object counts as fallen.
        approach: at a reset, drive the hand to the backend's start at the pushing height
            (False: leave it where the environment's own reset put it, gripper as it was,
            for a policy written for the package).
        gain: the controller's gain (:class:`CartesianController`; 1 commands the error,
            more asks for a hand that lags its command).
    """

    def __init__(self, backend: Backend, perception: PerceptionConfig | None = None,
                 seed: int | None = None, max_step: float | None = None,
                 env_steps_per_step: int | None = None, fall_deg: float = 45.0,
                 approach: bool = True, gain: float = 1.0) -> None:
        self.backend = backend
        max_step = backend.max_step if max_step is None else max_step
        if env_steps_per_step is None:
            env_steps_per_step = backend.env_steps_per_step
        self.perception = PerceptionConfig() if perception is None else perception
        for name, allowed in _SCENE_ONLY.items():
            value = getattr(self.perception, name)
            if value != allowed:
                raise InvalidInputError(
                    f"perception.{name} = {value!r} needs ocgp's own scene; the external "
                    f"worlds take noise and latency only (perception.{name} = {allowed!r})")
        if not (isinstance(max_step, int | float) and np.isfinite(max_step) and max_step > 0):
            raise InvalidInputError(f"max_step must be > 0 (m); got {max_step!r}")
        if isinstance(env_steps_per_step, bool) or not isinstance(env_steps_per_step, int) \
                or env_steps_per_step < 1:
            raise InvalidInputError(
                f"env_steps_per_step must be an int >= 1; got {env_steps_per_step!r}")
        self.approach = bool(approach)
        self.max_step = float(max_step)
        self.env_steps_per_step = env_steps_per_step
        self.fall_angle = float(np.radians(fall_deg))
        self._seed = 0 if seed is None else int(seed)
        self.sensor: Perception | None = (Perception(self.perception, 1, self._seed)
                                          if self.perception.active else None)
        self.controller = CartesianController(backend.action_scale, gain=gain)
        self.offset: Float | None = None  # the weld's offset, mocap less hand, at rest
        self.estimate: PoseEstimate | None = None
        self.steps = -1
        self.env_steps = 0
        self.peak_tip = 0.0
        self.fallen = False
        self.latest: Observation | None = None
        self.evaluation = ExternalEvaluation(self)
        self.controls = ExternalControls(self)
        self._description: WorldDescription | None = None

    @property
    def name(self) -> str:
        """The world's name."""
        return self.backend.name

    @property
    def truncated(self) -> bool:
        """The environment's step limit is reached."""
        return self.env_steps >= self.backend.step_limit

    @property
    def description(self) -> WorldDescription:
        """The object's size, the table's workspace, the pusher's height and reach."""
        if self._description is None:
            b = self.backend
            self._description = WorldDescription(
                n_objects=1, object_radii=np.array([b.object_radius]),
                object_heights=np.array([b.object_height]), workspace=b.workspace,
                robot_workspace=b.workspace, ee_height=b.push_z, max_step=self.max_step,
                tip_noise_std=float(np.radians(self.perception.tilt_noise_deg))
                if self.sensor is not None else 0.0,
                ee_radius=b.ee_radius, robot=b.robot,
                note=f"{b.name}: the package's own environment, step limit {b.step_limit}")
        return self._description

    @property
    def task(self) -> ExternalTask:
        """The goal and the environment's success radius and step limit."""
        self._check_started()
        return ExternalTask(goal=np.array(self.backend.goal()), success_radius=0.05,
                            step_limit=self.backend.step_limit)

    def reset(self, seed: int | None = None) -> Observation:
        """Reset the environment with ``seed`` and bring the hand to its start at the
        pushing height."""
        b = self.backend
        b.reset(seed)
        self.steps, self.env_steps = 0, 0
        self.fallen = False
        self._peak_reset()
        self.offset = b.command() - b.hand()
        start = b.start_xy()
        if self.approach and b.lift_z is not None:
            self._drive(np.array([*b.hand()[:2], b.lift_z]), _SETUP_STEPS)
            self._drive(np.array([*start, b.lift_z]), _SETUP_STEPS)
        if self.approach:
            self._drive(np.array([*start, b.push_z]), _SETUP_STEPS)
        self._peak_reset()
        if self.sensor is not None:
            self.estimate = self.sensor.reset(b.object_pose()[None],
                                              seed=self._seed if seed is None else seed)
        return self._observe(fresh=False)

    def step(self, target_xy: ArrayLike) -> Observation:
        """Move the hand towards ``target_xy`` at the pushing height (at most ``max_step``,
        clipped to the workspace) and observe."""
        self._check_started()
        target = check_xy(target_xy, "target_xy")
        hand = self.backend.hand()
        move = target - hand[:2]
        length = float(np.linalg.norm(move))
        if length > self.max_step:
            move *= self.max_step / length
        ws = self.backend.workspace
        goal = np.clip(hand[:2] + move, [ws.x_min, ws.y_min], [ws.x_max, ws.y_max])
        self._peak_reset()
        self._drive(np.array([*goal, self.backend.push_z]), self.env_steps_per_step, 1)
        self.steps += 1
        return self._observe()

    def close(self) -> None:
        """Close the environment."""
        self.backend.close()

    # -- internals ---------------------------------------------------------------------

    def _check_started(self) -> None:
        if self.steps < 0:
            raise InvalidInputError(f"{type(self).__name__}.step before reset(); "
                                    "call reset() first")

    def _peak_reset(self) -> None:
        self.peak_tip = float(tip_angle(self.backend.body_pose()))

    def _act(self, action: Float) -> None:
        """One environment step (if the limit allows), tracking the tip's peak."""
        if self.truncated:
            return
        self.backend.act(action)
        self.env_steps += 1
        tip = float(tip_angle(self.backend.body_pose()))
        self.peak_tip = max(self.peak_tip, tip)
        self.fallen = self.fallen or tip > self.fall_angle

    def _drive(self, target: Float, max_env_steps: int, min_env_steps: int = 0) -> None:
        b = self.backend
        gripper = b.gripper()
        budget = min(max_env_steps, b.step_limit - self.env_steps)
        offset = self.offset if self.offset is not None else b.command() - b.hand()
        bounds = b.command_bounds()
        if bounds is not None:
            # the environment clips the mocap to its box: a command beyond it (the weld's
            # offset below Meta-World's lowest mocap height near the far edge) would never be
            # reached, and the offset never measured again there
            offset = np.clip(target + offset, bounds[0], bounds[1]) - target
        done = self.controller.drive(b.hand, b.command,
                                     lambda a: self._act(np.array([*a, gripper])), target,
                                     max(budget, 0), min_env_steps, offset)
        if done.env_steps and float(np.linalg.norm(b.command() - target - offset)) < 1e-9:
            self.offset = b.command() - b.hand()  # at rest again: the weld's offset here

    def _observe(self, fresh: bool = True) -> Observation:
        b = self.backend
        robot = np.concatenate([b.hand(), _IDENTITY])
        if self.sensor is not None:
            if fresh:
                self.estimate = self.sensor.update(b.object_pose()[None])
            est = self.estimate
            assert est is not None
            self.latest = Observation(time=self.env_steps * b.dt, step=self.steps,
                                      robot_pose=robot, object_poses=est.poses,
                                      pose_cov=est.cov, tip_angles=est.tip_angles,
                                      tip_var=est.tip_var, seen=est.seen)
        else:
            pose = b.object_pose()
            self.latest = Observation(time=self.env_steps * b.dt, step=self.steps,
                                      robot_pose=robot, object_poses=pose[None],
                                      pose_cov=exact_covariance(1),
                                      tip_angles=np.array([float(tip_angle(pose))]),
                                      tip_var=np.zeros(1), seen=np.ones(1, dtype=bool))
        return self.latest
