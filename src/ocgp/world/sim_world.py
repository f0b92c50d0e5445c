"""ocgp's MuJoCo tabletop as a :class:`~ocgp.world.base.World`.

:class:`SimWorld` wraps a :class:`ocgp.sim.TabletopPushEnv`: :meth:`~SimWorld.step` turns an
end-effector target into the environment's action, and every moment becomes an
:class:`~ocgp.world.base.Observation` (for the learner) and a
:class:`~ocgp.world.base.Truth` (for the evaluation, through :attr:`SimWorld.evaluation`).
What only an experimenter could do to a real table (teleport the end effector, put an
object somewhere, render a camera for a figure) is on :attr:`SimWorld.controls`.

With exact perception (the default) the observation is the environment's own: true poses
with zero covariance and the simulated tip-angle sensor's noisy angles, so runs are what they
were before the World layer.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import check_xy
from ocgp.sim import TabletopPushEnv
from ocgp.world.base import Observation, Truth, WorldDescription, exact_covariance

__all__ = ["SimControls", "SimEvaluation", "SimWorld"]

Float = NDArray[np.float64]

_TRUTH_KEYS = ("tip_angles_true", "tip_angles_peak", "fallen")


class SimEvaluation:
    """The truth of a :class:`SimWorld`'s latest moment (judges and records only)."""

    def __init__(self, world: SimWorld) -> None:
        self._world = world

    def truth(self) -> Truth:
        """True poses, tip angles and peaks, falls, and the environment's other records
        (``extras``: every other ``info`` entry, and ``arm_link_poses (L + 1, 3)`` for the
        arm)."""
        world = self._world
        info = world.info
        extras: dict[str, Any] = {k: v for k, v in info.items() if k not in _TRUTH_KEYS}
        links = world.env.arm_links()
        if links is not None:
            extras["arm_link_poses"] = links
        return Truth(object_poses=world.env.physics.object_poses(),
                     tip_angles=info["tip_angles_true"], tip_peaks=info["tip_angles_peak"],
                     fallen=info["fallen"], extras=extras)

    @property
    def info(self) -> dict[str, Any]:
        """The environment's ``info`` of the latest moment, as it gave it."""
        return self._world.info


class SimControls:
    """What an experimenter may do to the simulated table: teleports and cameras. Each
    teleport returns the world's fresh observation."""

    def __init__(self, world: SimWorld) -> None:
        self._world = world

    @property
    def env(self) -> TabletopPushEnv:
        """The environment itself (renderers and snapshots)."""
        return self._world.env

    def place_ee(self, x: float, y: float) -> Observation:
        """The end effector lifted to ``(x, y)`` (see :meth:`TabletopPushEnv.place_ee`)."""
        world = self._world
        return world._take(*world.env.place_ee(x, y))

    def place_object(self, i: int, x: float, y: float, yaw: float = 0.0) -> Observation:
        """Object ``i`` put upright at ``(x, y, yaw)`` (see
        :meth:`TabletopPushEnv.place_object`)."""
        world = self._world
        return world._take(*world.env.place_object(i, x, y, yaw))

    def render_camera(self, camera: str = "oblique", red_at: float | None = None
                      ) -> NDArray[np.uint8]:
        """An RGB frame from a scene camera (needs OpenGL)."""
        return self._world.env.render_camera(camera, red_at)

    def object_pixels(self, camera: str = "oblique") -> Float:
        """``(N, 2)`` pixel positions of the objects' centres in ``camera``'s frames."""
        return self._world.env.object_pixels(camera)


class SimWorld:
    """A :class:`TabletopPushEnv` behind the World interface (module docstring).

    Args:
        env: the environment (built by the experiment from its scene).
    """

    def __init__(self, env: TabletopPushEnv) -> None:
        if not isinstance(env, TabletopPushEnv):
            raise InvalidInputError(f"env must be a TabletopPushEnv; got {type(env).__name__}")
        self.env = env
        self.obs: dict[str, Float] = {}
        self.info: dict[str, Any] = {}
        self.latest: Observation | None = None  # the latest observation (step or teleport)
        self._steps = -1
        self._description: WorldDescription | None = None
        self.evaluation = SimEvaluation(self)
        self.controls = SimControls(self)

    @property
    def description(self) -> WorldDescription:
        """Radii and heights of the bottles, the workspace and the robot's reach."""
        if self._description is None:
            env = self.env
            specs = env.object_specs
            self._description = WorldDescription(
                n_objects=env.n_objects,
                object_radii=np.array([s.radius for s in specs], dtype=np.float64),
                object_heights=np.array([s.height for s in specs], dtype=np.float64),
                workspace=env.workspace,
                robot_workspace=env.robot_workspace,
                ee_height=env.ee_height, max_step=env.max_step,
                tip_noise_std=env.obs_noise_std, ee_radius=env.scene.ee_radius,
                robot=env.robot,
                note=str(env.robot_workspace_note))
        return self._description

    def reset(self, seed: int | None = None, ee_xy: ArrayLike | None = None) -> Observation:
        """The environment reset (``ee_xy``: where the end effector starts; default the
        scene's start)."""
        options = None if ee_xy is None else {"ee_xy": tuple(check_xy(ee_xy, "ee_xy"))}
        obs, info = self.env.reset(seed=seed, options=options)
        self._steps = 0
        return self._take(obs, info)

    def step(self, target_xy: ArrayLike) -> Observation:
        """One environment step towards ``target_xy`` (its action: the target less the
        end effector's position; the environment limits and clips it)."""
        if self._steps < 0:
            raise InvalidInputError("SimWorld.step before reset(); call reset() first")
        target = check_xy(target_xy, "target_xy")
        obs, _, _, _, info = self.env.step(target - self.obs["ee_pose"][:2])
        self._steps += 1
        return self._take(obs, info)

    def _take(self, obs: dict[str, Float], info: dict[str, Any]) -> Observation:
        self.obs, self.info = obs, info
        n = self.env.n_objects
        self.latest = Observation(
            time=float(info["sim_time"]), step=self._steps, robot_pose=obs["ee_pose"],
            object_poses=obs["object_poses"], pose_cov=exact_covariance(n),
            tip_angles=obs["tip_angles"], tip_var=np.full(n, self.env.obs_noise_std ** 2),
            seen=np.ones(n, dtype=bool))
        return self.latest

    def close(self) -> None:
        """Close the environment (its renderer)."""
        self.env.close()
