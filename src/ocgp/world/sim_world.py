"""ocgp's MuJoCo tabletop as a :class:`~ocgp.world.base.World`.

:class:`SimWorld` wraps a :class:`ocgp.sim.TabletopPushEnv`: :meth:`~SimWorld.step` turns an
end-effector target into the environment's action, and every moment becomes an
:class:`~ocgp.world.base.Observation` (for the learner) and a
:class:`~ocgp.world.base.Truth` (for the evaluation, through :attr:`SimWorld.evaluation`).
What only an experimenter could do to a real table (teleport the end effector, put an
object somewhere, render a camera for a figure) is on :attr:`SimWorld.controls`.

With exact perception (the default) the observation is the environment's own: true poses
with zero covariance and the simulated tip-angle sensor's noisy angles, so runs are what they
were before the World layer. With any ``perception.*`` option set
(:class:`~ocgp.world.perception.PerceptionConfig`), a
:class:`~ocgp.world.sensing.SceneSensor` turns every moment's true poses into the estimate
the robot sees (noise, latency, occlusion by ray casts, or the camera estimator) and the tip
angles come from the estimated poses. The camera needs OpenGL: where none can be made the
world says so in one line (:attr:`SimWorld.perception_note`) and perceives with
``estimator = "truth"`` and the other options as asked.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, RenderUnavailableError
from ocgp.geometry import check_xy
from ocgp.sim import TabletopPushEnv
from ocgp.world.base import Observation, Truth, WorldDescription, exact_covariance
from ocgp.world.perception import PerceptionConfig, PoseEstimate
from ocgp.world.tracking import StaticTracker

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
        return world._take(*world.env.place_ee(x, y), lifted=True)

    def place_object(self, i: int, x: float, y: float, yaw: float = 0.0) -> Observation:
        """Object ``i`` put upright at ``(x, y, yaw)`` (see
        :meth:`TabletopPushEnv.place_object`)."""
        world = self._world
        if world.tracker is not None:
            world.tracker.forget(i)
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
        perception: what the robot's perception adds to the truth (default: nothing).
        seed: seed of the perception's noise (its own stream; default 0).
    """

    def __init__(self, env: TabletopPushEnv, perception: PerceptionConfig | None = None,
                 seed: int | None = None) -> None:
        if not isinstance(env, TabletopPushEnv):
            raise InvalidInputError(f"env must be a TabletopPushEnv; got {type(env).__name__}")
        self.env = env
        self.perception = PerceptionConfig() if perception is None else perception
        self.perception_note = ""
        self.sensor: Any = None
        self.estimate: PoseEstimate | None = None
        self.tracker: StaticTracker | None = None
        self.tracked: tuple[Float, Float] | None = None
        if self.perception.active:
            self.sensor = self._sensor(0 if seed is None else int(seed))
        if self.sensor is not None and self.perception.tracker == "static":
            self.tracker = StaticTracker(
                [s.radius for s in env.object_specs], env.scene.ee_radius,
                self.perception.tracker_drift_m, self.perception.tracker_drift_deg,
                self.perception.tracker_contact, self.perception.tracker_contact_drift_m,
                self.perception.tracker_contact_drift_deg,
                contact_geometry=self.perception.tracker_contact_geometry,
                ee_height=env.ee_height, heights=[s.height for s in env.object_specs],
                slack_m=self.perception.tracker_contact_slack_m,
                latency_steps=self.perception.latency_steps,
                confirm_steps=self.perception.tracker_confirm_steps,
                unseen_growth=(self.perception.unseen_growth_m,
                               self.perception.unseen_growth_deg))
        self.obs: dict[str, Float] = {}
        self.info: dict[str, Any] = {}
        self.latest: Observation | None = None  # the latest observation (step or teleport)
        self._steps = -1
        self._description: WorldDescription | None = None
        self.evaluation = SimEvaluation(self)
        self.controls = SimControls(self)

    def _sensor(self, seed: int) -> Any:
        """The scene's sensor; the camera's, or, without OpenGL, the truth's (and the note
        saying so)."""
        from dataclasses import replace

        from ocgp.world.sensing import SceneSensor

        env = self.env
        specs = env.object_specs
        args = (env.model, env.data, env.physics.object_geoms, [s.radius for s in specs],
                [s.height for s in specs], seed)
        try:
            return SceneSensor(self.perception, *args)
        except RenderUnavailableError as exc:
            self.perception_note = (f"perception.estimator = \"camera\" needs OpenGL ({exc}); "
                                    "perceiving with estimator = \"truth\" and the other "
                                    "options as set")
            self.perception = replace(self.perception, estimator="truth")
            if not self.perception.active:  # the camera was all that was asked: exact poses,
                return None                 # and the simulated tip sensor, as without it
            return SceneSensor(self.perception, *args)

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
        if self.sensor is not None:  # a reset with a seed restarts the perception's noise
            self.estimate = self.sensor.reset(obs["object_poses"], seed=seed)
            if self.tracker is not None:
                self.tracked = self.tracker.reset(self.estimate.poses, self.estimate.cov,
                                                  obs["ee_pose"][:2])
        return self._take(obs, info, fresh=False)

    def step(self, target_xy: ArrayLike) -> Observation:
        """One environment step towards ``target_xy`` (its action: the target less the
        end effector's position; the environment limits and clips it)."""
        if self._steps < 0:
            raise InvalidInputError("SimWorld.step before reset(); call reset() first")
        target = check_xy(target_xy, "target_xy")
        obs, _, _, _, info = self.env.step(target - self.obs["ee_pose"][:2])
        self._steps += 1
        return self._take(obs, info)

    def _take(self, obs: dict[str, Float], info: dict[str, Any], fresh: bool = True,
              lifted: bool = False) -> Observation:
        """The observation of this moment; with perception, from a fresh estimate (a step or
        a teleport: one sensor update each; at a reset, the one :meth:`reset` made), through
        the tracker if there is one (``lifted``: the end effector was put down by hand)."""
        self.obs, self.info = obs, info
        n = self.env.n_objects
        if self.sensor is not None:
            if fresh:
                self.estimate = self.sensor.update(obs["object_poses"])
            est = self.estimate
            assert est is not None
            poses, cov = est.poses, est.cov
            if self.tracker is not None:
                if fresh:
                    self.tracked = self.tracker.update(est.poses, est.cov, est.seen,
                                                       obs["ee_pose"][:2], lifted=lifted)
                assert self.tracked is not None
                poses, cov = self.tracked
            self.latest = Observation(
                time=float(info["sim_time"]), step=self._steps, robot_pose=obs["ee_pose"],
                object_poses=poses, pose_cov=cov, tip_angles=est.tip_angles,
                tip_var=est.tip_var, seen=est.seen)
            return self.latest
        self.latest = Observation(
            time=float(info["sim_time"]), step=self._steps, robot_pose=obs["ee_pose"],
            object_poses=obs["object_poses"], pose_cov=exact_covariance(n),
            tip_angles=obs["tip_angles"], tip_var=np.full(n, self.env.obs_noise_std ** 2),
            seen=np.ones(n, dtype=bool))
        return self.latest

    def close(self) -> None:
        """Close the environment (its renderer) and the sensor (its camera)."""
        if self.sensor is not None:
            self.sensor.close()
        self.env.close()
