"""Frames of an external world for figures and the docs (needs OpenGL: ``MUJOCO_GL=egl``).

:func:`render_frame` renders the package's scene as it is now, through ``mujoco.Renderer``
on the environment's own model and data: a named camera of the scene, or the free camera
of the world's backend (:data:`VIEWS`), which looks at the table from the robot's side.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError, RenderUnavailableError
from ocgp.world.external.world import ExternalWorld

__all__ = ["VIEWS", "render_frame"]

VIEWS: dict[str, dict[str, Any]] = {
    "metaworld-push": {"lookat": (0.0, 0.72, 0.05), "distance": 0.75, "azimuth": 125.0,
                       "elevation": -30.0},
    "fetch-push": {"lookat": (1.3, 0.75, 0.45), "distance": 1.5, "azimuth": 160.0,
                   "elevation": -35.0},
    "fetch-tallbox": {"lookat": (1.3, 0.75, 0.48), "distance": 1.5, "azimuth": 160.0,
                      "elevation": -30.0},
}
"""Each world's default free camera (MuJoCo's ``lookat``, ``distance``, ``azimuth``,
``elevation``)."""


def render_frame(world: ExternalWorld, camera: str | None = None, width: int = 480,
                 height: int = 360) -> NDArray[np.uint8]:
    """``(height, width, 3)`` an RGB frame of ``world`` now (``camera``: a camera of the
    scene by name; default the world's free camera of :data:`VIEWS`)."""
    import mujoco

    env = world.controls.env
    model, data = env.model, env.data
    if camera is not None and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA,
                                                camera) < 0:
        raise InvalidInputError(f"camera must name a camera of the {world.name} scene; "
                                f"got {camera!r}")
    width = min(int(width), int(model.vis.global_.offwidth))
    height = min(int(height), int(model.vis.global_.offheight))
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # no GL context: one line, as SimWorld's camera says it
        raise RenderUnavailableError(f"no OpenGL context for {world.name} ({exc}); "
                                     "set MUJOCO_GL=egl or osmesa") from None
    try:
        if camera is None:
            view = mujoco.MjvCamera()
            spec = VIEWS[world.name]
            view.lookat[:] = spec["lookat"]
            view.distance, view.azimuth = spec["distance"], spec["azimuth"]
            view.elevation = spec["elevation"]
            renderer.update_scene(data, camera=view)
        else:
            renderer.update_scene(data, camera=camera)
        frame: NDArray[np.uint8] = np.array(renderer.render())
    finally:
        renderer.close()
    return frame
