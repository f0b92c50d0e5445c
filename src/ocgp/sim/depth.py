"""Depth and segmentation from a scene camera, and each object's pixels back in the world.

:class:`DepthCamera` renders with :class:`mujoco.Renderer` twice per view: depth (metres along
the camera's viewing axis, MuJoCo's linearised z-buffer) and segmentation (the geom drawn at
each pixel). :meth:`DepthCamera.object_points` back-projects the pixels of each object's geom
to world points with the pinhole model MuJoCo draws with: square pixels, focal length
``f = (H / 2) / tan(fovy / 2)`` pixels, principal point at the image centre, pixel ``(row,
col)`` centred at ``(col + 0.5, row + 0.5)``; camera axes from ``data.cam_xmat`` (columns: x
right, y up, z back, the camera looking along -z) and position ``data.cam_xpos``.

Rendering needs an OpenGL context (``MUJOCO_GL=egl`` headless); where none can be made the
constructor raises :class:`ocgp.errors.RenderUnavailableError` with one line, as
:class:`ocgp.sim.render.FrameRenderer` does.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.sim.render import FrameRenderer
from ocgp.sim.visibility import camera_id

__all__ = ["DepthCamera", "back_project", "object_points"]

Float = NDArray[np.float64]


def back_project(model: mujoco.MjModel, data: mujoco.MjData, camera: str,
                 rows: NDArray[np.intp], cols: NDArray[np.intp], depth: Float,
                 size: tuple[int, int]) -> Float:
    """``(K, 3)`` world points of pixels ``(rows, cols)`` (each ``(K,)``) at ``depth (K,)``
    metres along the viewing axis, in a ``size = (height, width)`` frame from ``camera``
    (the model of the module docstring)."""
    cam = camera_id(model, camera)
    height, width = size
    focal = 0.5 * height / math.tan(math.radians(float(model.cam_fovy[cam])) / 2.0)
    d = np.asarray(depth, dtype=np.float64)
    local = np.stack([(cols + 0.5 - 0.5 * width) * d / focal,
                      (0.5 * height - (rows + 0.5)) * d / focal,
                      -d], axis=1)
    rot = data.cam_xmat[cam].reshape(3, 3)
    out: Float = data.cam_xpos[cam] + local @ rot.T
    return out


class DepthCamera(FrameRenderer):
    """Depth and segmentation frames of one model, and the objects' points in them.

    Args:
        model: the :class:`mujoco.MjModel` to draw.
        height, width: frame size in pixels (within the model's offscreen buffer).

    Raises:
        RenderUnavailableError: no OpenGL context could be made (one line, with the reason).
    """

    def __init__(self, model: mujoco.MjModel, height: int = 480, width: int = 640) -> None:
        super().__init__(model, height=height, width=width)
        self.size = (int(height), int(width))

    def depth_and_segmentation(self, data: mujoco.MjData, camera: str,
                               ) -> tuple[Float, NDArray[np.intp]]:
        """``(H, W)`` depth (m along the viewing axis) and ``(H, W)`` geom id drawn at each
        pixel (-1: no geom, the background) of ``data`` seen from ``camera``."""
        camera_id(self.model, camera)
        renderer = self._renderer
        renderer.update_scene(data, camera=camera)
        renderer.enable_depth_rendering()
        depth = np.asarray(renderer.render(), dtype=np.float64).copy()
        renderer.disable_depth_rendering()
        renderer.enable_segmentation_rendering()
        seg = np.asarray(renderer.render()).copy()
        renderer.disable_segmentation_rendering()
        geom = np.where(seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)
        return depth, geom.astype(np.intp)

    def object_points(self, data: mujoco.MjData, camera: str,
                      object_geoms: ArrayLike) -> list[Float]:
        """World points ``(k_i, 3)`` of the pixels where each geom of ``object_geoms (N,)``
        is drawn (its visible surface; ``k_i`` is 0 for an object out of view)."""
        geoms = np.asarray(object_geoms)
        if geoms.ndim != 1 or not np.issubdtype(geoms.dtype, np.integer):
            raise InvalidInputError(f"object_geoms must be a 1-D array of geom ids; got {geoms!r}")
        depth, seg = self.depth_and_segmentation(data, camera)
        out = []
        for g in geoms:
            rows, cols = np.nonzero(seg == int(g))
            out.append(back_project(self.model, data, camera, rows, cols, depth[rows, cols],
                                    self.size))
        return out


def object_points(model: mujoco.MjModel, data: mujoco.MjData, camera: str,
                  object_geoms: ArrayLike, height: int = 480,
                  width: int = 640) -> list[Float]:
    """One-off :meth:`DepthCamera.object_points` (makes and frees a GL context; keep a
    :class:`DepthCamera` to render every step)."""
    cam = DepthCamera(model, height=height, width=width)
    try:
        return cam.object_points(data, camera, object_geoms)
    finally:
        cam.close()
