"""Import MuJoCo so that a bad OpenGL setup costs rendering only, never the physics.

``import mujoco`` loads the OpenGL backend named by ``MUJOCO_GL`` and fails outright when that
value is invalid or its library is broken. This module, imported first by :mod:`ocgp.sim`
(so before any of its modules imports ``mujoco``), retries the import with
``MUJOCO_GL=disable`` and keeps the reason in :data:`GL_IMPORT_ERROR`, which
:mod:`ocgp.sim.render` reports when a frame is asked for. It lives beneath the package's
modules so that the renderer reads the reason without importing the package that imports it.
"""

from __future__ import annotations

import os
import platform
import sys

from ocgp.extras import require_extras

__all__ = ["GL_IMPORT_ERROR"]

GL_IMPORT_ERROR: str | None = None
"""Why MuJoCo's OpenGL backend could not be loaded (``None`` when it could)."""


def _import_mujoco() -> None:
    """Import MuJoCo, with GL disabled when its backend fails (the reason in
    :data:`GL_IMPORT_ERROR`); on Linux ``MUJOCO_GL`` defaults to ``egl`` (headless)."""
    global GL_IMPORT_ERROR
    require_extras("sim", what="ocgp.sim")  # one line naming the extra, if it is missing
    if platform.system() == "Linux":
        os.environ.setdefault("MUJOCO_GL", "egl")  # headless offscreen rendering
    try:
        import mujoco  # noqa: F401
    except Exception as exc:  # noqa: BLE001 - any failure here is a GL backend problem
        GL_IMPORT_ERROR = f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}: {exc!r}"
        for name in [n for n in sys.modules if n.startswith("mujoco.rendering")]:
            del sys.modules[name]
        os.environ["MUJOCO_GL"] = "disable"
        import mujoco  # noqa: F401


_import_mujoco()
