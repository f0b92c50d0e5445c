"""Offscreen RGB frames of the tabletop from the ``top``, ``oblique`` and ``behind`` cameras.

Rendering needs an OpenGL context; headless machines get one through EGL (``MUJOCO_GL=egl``, the
default set here when nothing else is chosen) or OSMesa. Where none can be made,
:class:`ocgp.errors.RenderUnavailableError` is raised with the reason; callers catch it and go on
(the command line prints one line and exits 0).

Command line: ``python -m ocgp.sim.render --out frame.png [--robot panda]`` writes a frame of a
5-bottle scene with the two views side by side.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError, RenderUnavailableError
from ocgp.sim.mujoco_gl import GL_IMPORT_ERROR
from ocgp.sim.objects import ObjectSpec
from ocgp.sim.physics import TabletopPhysics
from ocgp.sim.scene import Robot, SceneConfig

__all__ = ["CAMERAS", "TIP_COLOURS", "FrameRenderer", "main", "render_views", "tip_colour"]

TIP_COLOURS = np.array([
    (0.000, 0.408, 0.216),
    (0.100, 0.592, 0.312),
    (0.400, 0.741, 0.388),
    (0.646, 0.849, 0.415),
    (0.851, 0.937, 0.545),
    (1.000, 0.998, 0.745),
    (0.996, 0.878, 0.545),
    (0.991, 0.677, 0.378),
    (0.957, 0.427, 0.263),
    (0.839, 0.185, 0.153),
    (0.647, 0.000, 0.149),
])
"""matplotlib's ``RdYlGn_r`` at 0, 0.1, ..., 1: the top-view figures' tip-angle colours
(``ocgp.viz.common.TIP_CMAP``, copied here: the simulator does not import the figures)."""


def tip_colour(angles: NDArray[np.float64], threshold: float) -> NDArray[np.float64]:
    """``(N, 3)`` RGB of tip ``angles`` (rad) as the top-view figures draw them: green upright,
    yellow at half of ``threshold`` (rad), red at and past it."""
    u = np.clip(np.asarray(angles, dtype=np.float64) / threshold, 0.0, 1.0) * 10.0
    k = np.minimum(u.astype(np.intp), 9)
    frac = (u - k)[:, None]
    out: NDArray[np.float64] = TIP_COLOURS[k] * (1.0 - frac) + TIP_COLOURS[k + 1] * frac
    return out

CAMERAS = ("top", "oblique", "behind", "side")
_CLI_VIEWS = ("top", "oblique")
"""Names of the scene's cameras."""



def camera_pixels(model: mujoco.MjModel, data: mujoco.MjData, camera: str,
                  points: NDArray[np.float64], size: tuple[int, int]) -> NDArray[np.float64]:
    """``(K, 2)`` pixel coordinates ``(column, row)`` of world ``points (K, 3)`` in a frame of
    ``size = (height, width)`` from ``camera``, as the renderer draws ``data`` (its camera
    frames as they are: no forward pass); NaN for a point behind the camera."""
    if camera not in CAMERAS:
        raise InvalidInputError(f"camera={camera!r} is not a scene camera; expected {CAMERAS}")
    cam = model.camera(camera).id
    height, width = size
    rot = data.cam_xmat[cam].reshape(3, 3)  # columns: camera x (right), y (up), z (back)
    rel = (np.asarray(points, dtype=np.float64) - data.cam_xpos[cam]) @ rot
    depth = -rel[:, 2]  # the camera looks along its -z axis
    focal = 0.5 * height / np.tan(np.radians(model.cam_fovy[cam]) / 2.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        px = np.stack([0.5 * width + focal * rel[:, 0] / depth,
                       0.5 * height - focal * rel[:, 1] / depth], axis=1)
    px[depth <= 0] = np.nan
    out: NDArray[np.float64] = px
    return out


class FrameRenderer:
    """A reusable offscreen renderer for one model.

    Args:
        model: the :class:`mujoco.MjModel` to draw.
        height, width: frame size in pixels (at most 1200 x 1600, the scene's offscreen buffer).

    Raises:
        RenderUnavailableError: no OpenGL context could be made.
    """

    def __init__(self, model: mujoco.MjModel, height: int = 480, width: int = 640) -> None:
        if height > model.vis.global_.offheight or width > model.vis.global_.offwidth:
            raise InvalidInputError(
                f"frame size {height}x{width} exceeds the scene's offscreen buffer "
                f"{model.vis.global_.offheight}x{model.vis.global_.offwidth}"
            )
        self.model = model
        if GL_IMPORT_ERROR is not None:
            raise RenderUnavailableError(
                f"no OpenGL backend for offscreen rendering ({GL_IMPORT_ERROR}); install EGL or "
                "OSMesa drivers and set MUJOCO_GL=egl or MUJOCO_GL=osmesa"
            )
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as exc:  # mujoco raises several types depending on the GL backend
            backend = os.environ.get("MUJOCO_GL", "(unset)")
            raise RenderUnavailableError(
                f"no OpenGL context for offscreen rendering (MUJOCO_GL={backend}): {exc}; "
                "install EGL or OSMesa drivers, or set MUJOCO_GL=osmesa"
            ) from exc

    def render(
        self,
        data: mujoco.MjData,
        camera: str = "oblique",
        geom_rgb: dict[int, NDArray[np.float64]] | None = None,
    ) -> NDArray[np.uint8]:
        """``(H, W, 3)`` uint8 RGB frame of ``data`` seen from ``camera``; ``geom_rgb`` recolours
        geoms by id in this frame only (the model is untouched)."""
        if camera not in CAMERAS:
            raise InvalidInputError(f"camera={camera!r} is not a scene camera; expected {CAMERAS}")
        self._renderer.update_scene(data, camera=camera)
        if geom_rgb:
            scene = self._renderer.scene
            for k in range(scene.ngeom):
                geom = scene.geoms[k]
                if geom.objtype == mujoco.mjtObj.mjOBJ_GEOM and geom.objid in geom_rgb:
                    geom.rgba[:3] = geom_rgb[geom.objid]
        frame: NDArray[np.uint8] = self._renderer.render().copy()
        return frame

    def close(self) -> None:
        """Free the GL context."""
        renderer = getattr(self, "_renderer", None)
        if renderer is not None:
            renderer.close()
            self._renderer = None


def render_views(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    cameras: Sequence[str] = CAMERAS,
    height: int = 480,
    width: int = 640,
) -> dict[str, NDArray[np.uint8]]:
    """Frames ``{camera: (H, W, 3) uint8}`` of one scene state from several cameras."""
    renderer = FrameRenderer(model, height=height, width=width)
    try:
        return {camera: renderer.render(data, camera) for camera in cameras}
    finally:
        renderer.close()


def _demo_physics(n_objects: int, seed: int, robot: str = "floating") -> TabletopPhysics:
    """A row of bottles (tipping, pushing, then random ones), the first pushed to a tilt."""
    xs = np.linspace(-0.12, 0.12, n_objects) if n_objects > 1 else np.zeros(max(n_objects, 0))
    rng = np.random.default_rng(seed)
    specs = []
    for i, x in enumerate(xs):
        y = 0.06 * (-1) ** i
        if i == 0:
            specs.append(ObjectSpec.tipping(x=float(x), y=y, name="tipping"))
        elif i == 1:
            specs.append(ObjectSpec.pushing(x=float(x), y=y, name="pushing"))
        else:
            specs.append(ObjectSpec.random(rng, x=float(x), y=y, name=f"random{i}"))
    scene = SceneConfig(objects=specs, ee_start=(-0.25, 0.06), robot=cast(Robot, robot))
    if robot == "panda":
        from ocgp.sim.arm_physics import ArmPhysics

        physics: TabletopPhysics = ArmPhysics(scene)
    else:
        physics = TabletopPhysics(scene)
    physics.reset(np.array([-0.25, 0.06]))
    # Push into the first (tipping) bottle so the frame shows a tilted one.
    for _ in range(5):
        physics.move_ee(scene.workspace.clip(physics.ee_xy + np.array([0.02, 0.0])))
    return physics


def main(argv: Sequence[str] | None = None) -> int:
    """Write a frame of a 5-bottle scene (top and oblique views side by side) to ``--out``."""
    parser = argparse.ArgumentParser(prog="python -m ocgp.sim.render", description=main.__doc__)
    parser.add_argument("--out", default="frame.png", help="output PNG path")
    parser.add_argument("--objects", type=int, default=5, help="number of bottles")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--robot", choices=("floating", "panda"), default="floating")
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--width", type=int, default=640)
    args = parser.parse_args(argv)

    physics = _demo_physics(args.objects, args.seed, args.robot)
    try:
        frames = render_views(physics.model, physics.data, height=args.height, width=args.width)
    except RenderUnavailableError as exc:
        print(f"ocgp.sim.render: rendering unavailable, no frame written: {exc}", file=sys.stderr)
        return 0
    import imageio.v3 as iio

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(out, np.concatenate([frames[c] for c in _CLI_VIEWS], axis=1))
    angles = np.degrees(physics.tip_angles())
    print(f"wrote {out} ({', '.join(_CLI_VIEWS)}); "
          f"tip angles (deg): {np.round(angles, 1).tolist()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
