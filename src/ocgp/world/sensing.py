"""One call per world step from a MuJoCo scene to a :class:`~ocgp.world.perception.PoseEstimate`.

:class:`SceneSensor` joins the three perception pieces as a :class:`PerceptionConfig` asks:

* ``estimator="truth"``: the true poses go to :class:`~ocgp.world.perception.Perception`
  (noise, latency), with ``seen`` from the ray casts of
  :func:`ocgp.sim.visibility.visible_objects` when ``occlusion`` is on (all seen otherwise);
* ``estimator="camera"``: :class:`~ocgp.world.camera.CameraEstimator` renders ``camera`` and
  fits every object; its ``(poses, cov)`` replace truth plus noise and its ``seen`` is what
  the segmentation showed (an object hidden from the camera has no pixels, so the camera
  has occlusion built in; with ``occlusion`` on, the ray casts must see it too).

With the config inactive (every default) it returns the true poses bit for bit and casts or
renders nothing. The true poses are the simulator's, read by the caller (a world's
evaluation side), never shown to the learner except through the estimate.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError
from ocgp.sim.visibility import camera_id, visible_objects
from ocgp.world.camera import CameraEstimator
from ocgp.world.perception import Perception, PerceptionConfig, PoseEstimate

__all__ = ["SceneSensor"]


class SceneSensor:
    """Perception of the objects of one MuJoCo scene, as ``config`` asks.

    Args:
        config: the ``perception.*`` options.
        model: the scene's model (``env.model``: read, never changed).
        data: the scene's data (``env.data``: read, never changed; frames as the physics
            left them after its step).
        object_geoms: ``(N,)`` the objects' cylinder geom ids (``env.physics.object_geoms``).
        radii: ``(N,)`` the objects' radii (m), for the camera's fits.
        heights: ``(N,)`` the objects' heights (m), for the camera's fits.
        seed: seed of the perception noise (its own stream).
        frame_size: ``(height, width)`` of the camera's frames (pixels).

    Raises:
        RenderUnavailableError: ``estimator="camera"`` and no OpenGL context (one line; the
            caller can say so and run with ``estimator="truth"``).
    """

    def __init__(self, config: PerceptionConfig, model: mujoco.MjModel, data: mujoco.MjData,
                 object_geoms: ArrayLike, radii: ArrayLike, heights: ArrayLike, seed: int,
                 *, frame_size: tuple[int, int] = (480, 640)) -> None:
        self.config = config
        self.model, self.data = model, data
        self.geoms = np.asarray(object_geoms, dtype=np.intp)
        n = len(self.geoms)
        try:
            camera_id(model, config.camera)
        except InvalidInputError as exc:
            raise InvalidInputError(f"perception.{exc}") from None
        self.perception = Perception(config, n, seed)
        self.camera: CameraEstimator | None = None
        if config.estimator == "camera":
            self.camera = CameraEstimator(model, data, config.camera, self.geoms, radii, heights,
                                          height=frame_size[0], width=frame_size[1])

    def _sense(self, reference: ArrayLike | None = None,
               ) -> tuple[ArrayLike | None, tuple[ArrayLike, ArrayLike] | None]:
        """``seen`` and the camera's ``measured`` (None where not asked for)."""
        cfg = self.config
        if not cfg.active:
            return None, None
        seen = (visible_objects(self.model, self.data, cfg.camera, self.geoms)
                if cfg.occlusion else None)
        if self.camera is None:
            return seen, None
        m = self.camera.estimate(reference)
        both = m.seen if seen is None else m.seen & np.asarray(seen)
        return both, m.measured

    def reset(self, true_poses: ArrayLike, *, seed: int | None = None) -> PoseEstimate:
        """The first estimate of an episode (``true_poses (N, 7)`` now; ``seed`` restarts
        the noise). The camera's first fits start from the true poses and keep their yaws
        (the scene is known at the start; the yaw of a bottle cannot be seen)."""
        seen, measured = self._sense(true_poses)
        return self.perception.reset(true_poses, seen, measured, seed=seed)

    def update(self, true_poses: ArrayLike) -> PoseEstimate:
        """The estimate after a world step (``true_poses (N, 7)`` now)."""
        seen, measured = self._sense()
        return self.perception.update(true_poses, seen, measured)

    def close(self) -> None:
        """Free the camera's GL context (if any)."""
        if self.camera is not None:
            self.camera.close()
            self.camera = None
