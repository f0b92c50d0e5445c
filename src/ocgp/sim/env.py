"""The gymnasium environment: an end effector at a fixed height pushes bottles on a table.

:class:`TabletopPushEnv` joins a :class:`~ocgp.sim.physics.TabletopPhysics` (MuJoCo, queries,
quasi-static moves) and a :class:`~ocgp.sim.task.PushTask` (noise, falls) behind the gymnasium API:
it declares the spaces, checks actions and reset options, seeds the noise, and offers the
experiments' helpers (snapshots, placing objects and the end effector, frames).

One step: the action ``(dx, dy)`` is checked (shape ``(2,)``, finite), scaled down to length
``max_step`` and the target clipped to the workspace; the physics moves the end effector there and
waits for rest (see :mod:`ocgp.sim.physics`); the task then reads the observation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, Unpack

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import Workspace, check_xy
from ocgp.sim.collision import segment_distance
from ocgp.sim.controller import MotionConfig
from ocgp.sim.env_parts import (
    OBS_POSITION_BOUND,
    make_physics,
    observation_space,
    robot_reach,
)
from ocgp.sim.keywords import Overrides, resolve
from ocgp.sim.objects import ObjectSpec
from ocgp.sim.physics import StepResult
from ocgp.sim.scene import SceneConfig, check_in_workspace
from ocgp.sim.task import PushTask, TaskConfig

__all__ = ["OBS_POSITION_BOUND", "TabletopPushEnv", "TabletopState"]

Obs = dict[str, NDArray[np.float64]]
Info = dict[str, Any]


@dataclass(frozen=True)
class TabletopState:
    """A snapshot of a :class:`TabletopPushEnv`, for :meth:`TabletopPushEnv.restore`."""

    physics: NDArray[np.float64]
    lying: NDArray[np.bool_]
    fallen: NDArray[np.bool_]
    rng_state: dict[str, Any]
    steps: int


class TabletopPushEnv(gymnasium.Env[dict[str, Any], NDArray[np.float64]]):
    """An end effector at a fixed height pushes bottles on a table (gymnasium API).

    Args:
        scene: the bottles, workspace, end effector and physics settings (default
            :class:`SceneConfig`: one tipping bottle at the origin).
        seed: seeds the observation noise (and random bottles); the same seed, scene and actions
            give bitwise-identical trajectories.
        task: action limit, noise and falls (default :class:`TaskConfig`).
        motion: end-effector speeds and the rest test (default :class:`MotionConfig`).
        objects: replaces the scene's bottles: a sequence of :class:`ObjectSpec`, or an int ``n``
            for ``n`` random non-overlapping bottles drawn from ``seed``.
        render_mode: ``None`` or ``"rgb_array"`` (the oblique camera).
        render_size: ``(height, width)`` of rendered frames.
        **overrides: any field of :class:`SceneConfig`, :class:`TaskConfig` or
            :class:`MotionConfig` by name (``workspace=``, ``max_step=``, ...), replacing the
            one in ``scene``, ``task`` or ``motion``; ``robot="floating" | "panda"`` picks the
            robot (the Panda arm: :mod:`ocgp.sim.arm_physics`).

    Observation (dict, float64): ``ee_pose (7,)``, ``object_poses (N, 7)``, ``tip_angles (N,)``
    (noisy). ``info``: ``tip_angles_true (N,)``, ``fallen (N,)`` bool, ``contacts (N,)`` bool
    (touching the end effector), ``object_contacts (N, N)`` bool, ``off_table (N,)`` bool,
    ``ee_target (2,)``, ``substeps``, ``converged``, ``sim_time``, ``steps``, ``ik_error_m``
    (tip distance from the commanded target), ``reachable``, ``tool_contacts (N,)``,
    ``arm_contacts (N,)`` (links other than the tool) and ``tip_angles_peak (N,)`` (largest true
    angle at any substep of the step); ``step`` adds ``is_success``. ``robot_workspace`` is
    where the robot's tip can go.

    Reward and termination (:meth:`ocgp.sim.task.PushTask.judge`): -1 and ``terminated`` when
    a true tip angle went above ``tip_threshold`` (default: the fall angle) during the step, or
    an object fell with ``terminate_on_fall``; else +1, ``terminated`` and ``is_success`` once
    the end effector is at ``x >= goal_x`` (the scene's goal; ``None``: none); else 0. An
    episode that runs out of steps is truncated by gymnasium's ``TimeLimit`` (registered id).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scene: SceneConfig | None = None,
        seed: int | None = None,
        *,
        task: TaskConfig | None = None,
        motion: MotionConfig | None = None,
        objects: Sequence[ObjectSpec] | ObjectSpec | int | None = None,
        render_mode: Literal["rgb_array"] | None = None,
        render_size: tuple[int, int] = (480, 640),
        **overrides: Unpack[Overrides],
    ) -> None:
        super().__init__()
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)):
            raise InvalidInputError(f"seed must be an int or None; got {describe(seed)}")
        self.scene, task_config, self.motion = resolve(
            scene, task, motion, objects, seed, dict(overrides)
        )
        self.task = PushTask(task_config, len(self.scene.objects))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidInputError(
                f"render_mode={render_mode!r} is not supported; expected None or 'rgb_array'"
            )
        self.render_mode = render_mode
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.physics = make_physics(self.scene, self.motion)
        self._robot_workspace: Workspace | None = None
        self._robot_workspace_note = ""
        self.ee_start = self.scene.start_xy
        self.action_space = spaces.Box(
            low=-self.max_step, high=self.max_step, shape=(2,), dtype=np.float64
        )
        self.observation_space = observation_space(self.scene)
        # A spec that rebuilds this environment (gymnasium.make(env.spec, render_mode=...)):
        # the environment checker makes one per render mode from it.
        self.spec = EnvSpec(
            id="ocgp/TabletopPush-v0",
            entry_point="ocgp.sim.env:TabletopPushEnv",
            kwargs={
                "scene": self.scene,
                "seed": seed,
                "task": task_config,
                "motion": self.motion,
                "render_size": self.render_size,
            },
        )
        if seed is not None:
            self._np_random, self._np_random_seed = gymnasium.utils.seeding.np_random(int(seed))
        self._steps = 0
        self._renderer: Any = None
        self._last_result = StepResult(0, True)
        self._ready = False
        self._inside = True

    # ------------------------------------------------------------------ the description
    @property
    def object_specs(self) -> tuple[ObjectSpec, ...]:
        """The bottles, in environment order."""
        return tuple(self.scene.objects)

    @property
    def n_objects(self) -> int:
        """Number of bottles."""
        return len(self.scene.objects)

    @property
    def workspace(self) -> Workspace:
        """End-effector bounds."""
        return self.scene.workspace

    @property
    def robot(self) -> str:
        """``"floating"`` or ``"panda"``."""
        return self.scene.robot

    @property
    def robot_workspace(self) -> Workspace:
        """Where the robot's tip can go: the workspace for the floating robot; for the arm, the
        largest rectangle of the workspace it reaches at push height (IK checks on a grid,
        :mod:`ocgp.sim.reach`, computed on first use and cached per geometry)."""
        self._compute_reach()
        assert self._robot_workspace is not None
        return self._robot_workspace

    @property
    def robot_workspace_note(self) -> str:
        """One sentence on :attr:`robot_workspace`, for reports."""
        self._compute_reach()
        return self._robot_workspace_note

    def arm_links(self) -> NDArray[np.float64] | None:
        """``(L + 1, 3)`` world positions (m) of the arm's link frames, base to hand, and the
        tool tip, now; None for the floating robot (it has no links)."""
        links = getattr(self.physics, "link_positions", None)
        return None if links is None else np.array(links, dtype=np.float64)

    def _compute_reach(self) -> None:
        if self._robot_workspace is None:
            self._robot_workspace, self._robot_workspace_note = robot_reach(self.scene)

    @property
    def ee_height(self) -> float:
        """Fixed end-effector height (m)."""
        return self.scene.ee_height

    @property
    def max_step(self) -> float:
        """Longest end-effector displacement (m) per step."""
        return self.task.config.max_step

    @property
    def fall_angle(self) -> float:
        """Tip angle (rad) past which an object counts as fallen."""
        return self.task.config.fall_angle

    @property
    def obs_noise_std(self) -> float:
        """Standard deviation (rad) of the noise on observed tip angles."""
        return self.task.config.obs_noise_std

    @property
    def fallen(self) -> NDArray[np.bool_]:
        """``(N,)`` bool: which objects have fallen since the last reset."""
        return self.task.fallen.copy()

    @property
    def model(self) -> mujoco.MjModel:
        """The MuJoCo model (read it; do not edit it)."""
        return self.physics.model

    @property
    def data(self) -> mujoco.MjData:
        """The MuJoCo data (read it; change it only through the environment)."""
        return self.physics.data

    # ------------------------------------------------------------------ checks
    def _check_xy(self, value: ArrayLike, name: str) -> NDArray[np.float64]:
        xy = check_xy(value, name)
        return check_in_workspace(self.workspace, xy, name)

    @staticmethod
    def _number(name: str, value: float) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float | np.number):
            raise InvalidInputError(f"{name} must be a number; got {describe(value)}")
        out = float(value)
        if not math.isfinite(out):
            raise InvalidInputError(f"{name} must be finite; got {out!r}")
        return out

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[
        Obs, Info
    ]:
        """Objects back at their specs' placements, EE at ``options["ee_xy"]`` or ``ee_start``."""
        options = {} if options is None else dict(options)
        unknown = sorted(set(options) - {"ee_xy"})
        if unknown:
            raise InvalidInputError(
                f"reset options has unknown key {unknown[0]!r}; expected only 'ee_xy'"
            )
        ee_xy = (
            self._check_xy(options["ee_xy"], 'options["ee_xy"]')
            if options.get("ee_xy") is not None
            else self.ee_start
        )
        reach = self.scene.ee_radius
        for i, spec in enumerate(self.object_specs):
            gap = math.hypot(spec.x - ee_xy[0], spec.y - ee_xy[1])
            if gap < spec.circumradius + reach:  # the radius for a cylinder
                raise InvalidInputError(
                    f"ee_xy={tuple(float(v) for v in ee_xy)} puts the end effector inside "
                    f"objects[{i}] at ({spec.x}, {spec.y}); keep it at least "
                    f"{spec.circumradius + reach:.4f} m from the object's axis"
                )
        super().reset(seed=seed)
        self.task.reset()
        self._last_result = self.physics.reset(ee_xy)
        self.physics.reset_peak()
        self._inside = True
        self._steps = 0
        self._ready = True
        return self._observe()

    def step(self, action: ArrayLike) -> tuple[Obs, float, bool, bool, Info]:
        """Push the EE by ``action = (dx, dy)`` (m, clipped to ``max_step``) and wait for rest."""
        a = check_xy(action, "action (dx, dy)")  # one-line errors; the env stays usable
        if not self._ready:
            self.reset()
        a = self.task.clip_action(a)
        physics = self.physics
        wanted = physics.ee_xy + a
        target = self.workspace.clip(wanted)
        self._inside = bool(self.workspace.contains(wanted))
        physics.reset_peak()
        self._last_result = physics.move_ee(target)
        self._steps += 1
        obs, info = self._observe()
        outcome = self.task.judge(obs["ee_pose"][:2], info["tip_angles_peak"], self.scene.goal_x)
        info["is_success"] = outcome.success
        return obs, outcome.reward, outcome.terminated, False, info

    def _observe(self) -> tuple[Obs, Info]:
        physics = self.physics
        obs, info = self.task.observe(physics, self.np_random)
        tool, arm = physics.robot_contacts()
        error = physics.tracking_error()
        reachable = self._inside and physics.target_reachable()
        info.update(
            ee_target=physics.ee_target,
            substeps=self._last_result.substeps,
            converged=self._last_result.converged,
            sim_time=float(physics.data.time),
            steps=self._steps,
            ik_error_m=error,
            reachable=bool(reachable),
            tool_contacts=tool,
            arm_contacts=arm,
            tip_angles_peak=physics.peak_tip_angles(),
        )
        return obs, info

    # ------------------------------------------------------------------ experiment helpers
    def state(self) -> TabletopState:
        """A snapshot of the episode (physics, fallen flags, noise rng, step count)."""
        if not self._ready:
            self.reset()
        return TabletopState(
            physics=self.physics.get_state(),
            lying=self.physics.lying.copy(),
            fallen=self.task.fallen.copy(),
            rng_state=dict(self.np_random.bit_generator.state),
            steps=self._steps,
        )

    def restore(self, state: TabletopState) -> None:
        """Return to a :meth:`state` snapshot; the continuation is bitwise identical."""
        if not isinstance(state, TabletopState):
            raise InvalidInputError(
                f"state must be a TabletopState from env.state(); got {describe(state)}"
            )
        if state.fallen.shape != (self.n_objects,):
            raise InvalidInputError(
                f"state is for {state.fallen.shape[0]} objects; this environment has "
                f"{self.n_objects}"
            )
        self.task.fallen = state.fallen.copy()
        self.physics.set_lying(state.lying)
        self.physics.set_state(state.physics)
        self.np_random.bit_generator.state = state.rng_state
        self._steps = state.steps
        self.physics.reset_peak()
        self._ready = True

    def place_object(self, i: int, x: float, y: float, yaw: float = 0.0) -> tuple[Obs, Info]:
        """Move object ``i`` upright and at rest to ``(x, y, yaw)``, let the scene settle.

        Clears the object's ``fallen`` flag. Raises :class:`InvalidInputError` if the spot is off
        the table or overlaps another standing object or the end effector. Returns a fresh
        ``(observation, info)``.
        """
        n = self.n_objects
        if isinstance(i, bool) or not isinstance(i, int | np.integer) or not 0 <= i < n:
            raise InvalidInputError(
                f"object index i must be an int in [0, {n}); got {describe(i)}"
            )
        x, y, yaw = self._number("x", x), self._number("y", y), self._number("yaw", yaw)
        if not self._ready:
            self.reset()
        spec = self.object_specs[i]
        table = self.scene.table
        if not table.contains(np.array([x, y])):
            raise InvalidInputError(
                f"place_object({i}, x={x}, y={y}) is off the table {table.as_tuple()}"
            )
        base = np.array([x, y, 0.0])
        top = np.array([x, y, spec.height])
        bases, tops = self.physics.axes()
        for j, other in enumerate(self.object_specs):
            if j != i and segment_distance(base, top, bases[j], tops[j]) < (
                spec.circumradius + other.circumradius
            ):
                raise InvalidInputError(
                    f"place_object({i}, x={x}, y={y}) overlaps objects[{j}] at "
                    f"({bases[j][0]:.4f}, {bases[j][1]:.4f})"
                )
        ee = self.physics.ee_pose()[:3]
        if segment_distance(base, top, ee, ee) < spec.circumradius + self.scene.ee_radius:
            raise InvalidInputError(
                f"place_object({i}, x={x}, y={y}) overlaps the end effector at "
                f"({ee[0]:.4f}, {ee[1]:.4f}); move it away first (place_ee)"
            )
        self.task.fallen[i] = False
        self.physics.place(int(i), x, y, yaw)
        self.physics.reset_peak()
        self._last_result = self.physics.settle()
        return self._observe()

    def place_ee(self, x: float, y: float) -> tuple[Obs, Info]:
        """Put the end effector at ``(x, y)`` directly (lifted over the objects), let it settle.

        Raises :class:`InvalidInputError` if the spot is outside the workspace or would put the
        end effector inside an object. Returns a fresh ``(observation, info)``.
        """
        xy = self._check_xy([self._number("x", x), self._number("y", y)], "place_ee (x, y)")
        if not self._ready:
            self.reset()
        gaps = self.physics.clearance(xy)
        if gaps.size and gaps.min() < 0.0:
            i = int(np.argmin(gaps))
            pose = self.physics.object_poses()[i]
            raise InvalidInputError(
                f"place_ee(x={xy[0]}, y={xy[1]}) puts the end effector inside objects[{i}] at "
                f"({pose[0]:.4f}, {pose[1]:.4f}) (overlap {-gaps[i]:.4f} m)"
            )
        self.physics.reset_peak()
        self._inside = True
        self._last_result = self.physics.teleport_ee(xy)
        return self._observe()

    # ------------------------------------------------------------------ rendering
    def render(self) -> NDArray[np.uint8] | None:
        """An RGB frame ``(H, W, 3)`` uint8 from the oblique camera when ``render_mode`` is set.

        Raises :class:`ocgp.errors.RenderUnavailableError` when no OpenGL context can be made.
        """
        if self.render_mode is None:
            return None
        return self.render_camera("oblique")

    def render_camera(self, camera: str = "oblique",
                      red_at: float | None = None) -> NDArray[np.uint8]:
        """An RGB frame from camera ``"top"``, ``"oblique"``, ``"behind"`` or ``"side"`` (wide
        enough for the arm) (needs OpenGL). Each bottle is drawn in the top-view figures'
        colour of its tip angle: green upright, red at ``red_at`` (rad; the planner's threshold,
        as the top views have it) or, by default, at the fall angle."""
        from ocgp.sim.render import FrameRenderer, tip_colour

        if red_at is not None and not (np.isfinite(red_at) and red_at > 0):
            raise InvalidInputError(f"red_at must be a positive angle (rad); got {red_at!r}")
        if self._renderer is None:
            height, width = self.render_size
            self._renderer = FrameRenderer(self.model, height=height, width=width)
        rgb = tip_colour(self.physics.tip_angles(), self.fall_angle if red_at is None else red_at)
        geoms, owners = self.physics.solid_geoms  # a compound's every part
        colours = {int(g): rgb[i] for g, i in zip(geoms, owners, strict=True)}
        frame: NDArray[np.uint8] = self._renderer.render(self.data, camera, colours)
        return frame

    def object_pixels(self, camera: str = "oblique") -> NDArray[np.float64]:
        """``(N, 2)`` pixel coordinates ``(column, row)`` of each bottle's centre in a
        :meth:`render_camera` frame from ``camera`` (NaN behind the camera), so that figures can
        label the rendered bottles with their indices."""
        from ocgp.sim.render import camera_pixels

        return camera_pixels(self.model, self.data, camera,
                             self.data.geom_xpos[self.physics.object_geoms], self.render_size)

    def close(self) -> None:
        """Release the renderer, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
