"""MuJoCo tabletop: an end effector at a fixed height pushes bottles whose tip angles are read.

* :mod:`ocgp.sim.objects`: :class:`ObjectSpec` and its presets ``tipping``, ``pushing``, ``random``.
* :mod:`ocgp.sim.scene`: the MJCF scene built from specs (:class:`SceneConfig`, :class:`Workspace`).
* :mod:`ocgp.sim.tabletop`: :class:`TabletopPushEnv` (gymnasium) on :class:`TabletopPhysics`.
* :mod:`ocgp.sim.render`: offscreen frames (imported lazily; it needs OpenGL only when called).

See ``docs/sim.md`` for parameters, ranges and measured speed.
"""

from __future__ import annotations

import os as _os
import platform as _platform
import sys as _sys

GL_IMPORT_ERROR: str | None = None
"""Why MuJoCo's OpenGL backend could not be loaded (``None`` when it could)."""


def _import_mujoco() -> None:
    """Import MuJoCo so that a bad OpenGL setup costs rendering only, never the physics.

    ``import mujoco`` loads the OpenGL backend named by ``MUJOCO_GL`` and fails outright when that
    value is invalid or its library is broken. Then the import is retried with ``MUJOCO_GL=disable``
    and the reason is kept in :data:`GL_IMPORT_ERROR` for :mod:`ocgp.sim.render` to report.
    """
    global GL_IMPORT_ERROR
    if _platform.system() == "Linux":
        _os.environ.setdefault("MUJOCO_GL", "egl")  # headless offscreen rendering
    try:
        import mujoco  # noqa: F401
    except Exception as exc:  # noqa: BLE001 - any failure here is a GL backend problem
        GL_IMPORT_ERROR = f"MUJOCO_GL={_os.environ.get('MUJOCO_GL', '')!r}: {exc!r}"
        for name in [n for n in _sys.modules if n.startswith("mujoco.rendering")]:
            del _sys.modules[name]
        _os.environ["MUJOCO_GL"] = "disable"
        import mujoco  # noqa: F401


_import_mujoco()

from ocgp.sim.objects import RANDOM_RANGES, ObjectSpec, random_objects  # noqa: E402
from ocgp.sim.scene import SceneConfig, Workspace, build_mjcf, build_model  # noqa: E402
from ocgp.sim.tabletop import (  # noqa: E402
    StepResult,
    TabletopPhysics,
    TabletopPushEnv,
    TabletopState,
)

__all__ = [
    "GL_IMPORT_ERROR",
    "RANDOM_RANGES",
    "ObjectSpec",
    "SceneConfig",
    "StepResult",
    "TabletopPhysics",
    "TabletopPushEnv",
    "TabletopState",
    "Workspace",
    "build_mjcf",
    "build_model",
    "random_objects",
]
