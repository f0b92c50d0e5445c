"""MuJoCo tabletop: an end effector at a fixed height pushes bottles whose tip angles are read.

* :mod:`ocgp.sim.objects`: :class:`ObjectSpec` and its presets ``tipping``, ``pushing``, ``random``.
* :mod:`ocgp.sim.scene`: :class:`SceneConfig`, the scene description (bottles, workspace, end
  effector, physics settings) with one default for each.
* :mod:`ocgp.sim.builder`: the MuJoCo model: ``assets/table.xml`` plus bottles and end effector
  added with ``mujoco.MjSpec``.
* :mod:`ocgp.sim.controller`: :class:`MotionConfig` and the end effector's target profile.
* :mod:`ocgp.sim.collision`: end-effector/bottle distances (capsules, segments).
* :mod:`ocgp.sim.physics`: :class:`TabletopPhysics`: poses, contacts, tip angles, quasi-static
  moves.
* :mod:`ocgp.sim.task`: :class:`TaskConfig` and :class:`PushTask`: action limit, noise, falls.
* :mod:`ocgp.sim.peaks`: :class:`~ocgp.sim.peaks.TipPeaks`, the largest tip angles inside a step.
* :mod:`ocgp.sim.panda`, :mod:`ocgp.sim.arm_ik`, :mod:`ocgp.sim.arm_physics`,
  :mod:`ocgp.sim.reach`: the Franka Panda arm (``robot="panda"``): its model from the installed
  gymnasium-robotics assets, mink IK of its pusher rod, the physics it drives, its reach.
* :mod:`ocgp.sim.env`: :class:`TabletopPushEnv`, the gymnasium environment on physics and task;
  :mod:`ocgp.sim.keywords` maps its keyword form onto the three descriptions and
  :mod:`ocgp.sim.env_parts` builds its physics, spaces and reach per robot.
* :mod:`ocgp.sim.render`: offscreen frames from a model and its data (needs OpenGL when called).
* :mod:`ocgp.sim.validation`: pydantic checks with one-line errors, shared by the descriptions.

:class:`Workspace` is :class:`ocgp.geometry.Workspace`, re-exported.

See ``docs/sim.md`` for parameters, ranges and measured speed.
"""

from __future__ import annotations

import os as _os
import platform as _platform
import sys as _sys

from ocgp.extras import require_extras as _require_extras

GL_IMPORT_ERROR: str | None = None
"""Why MuJoCo's OpenGL backend could not be loaded (``None`` when it could)."""


def _import_mujoco() -> None:
    """Import MuJoCo so that a bad OpenGL setup costs rendering only, never the physics.

    ``import mujoco`` loads the OpenGL backend named by ``MUJOCO_GL`` and fails outright when that
    value is invalid or its library is broken. Then the import is retried with ``MUJOCO_GL=disable``
    and the reason is kept in :data:`GL_IMPORT_ERROR` for :mod:`ocgp.sim.render` to report.
    """
    global GL_IMPORT_ERROR
    _require_extras("sim", what="ocgp.sim")  # one line naming the extra, if it is missing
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

from ocgp.geometry import Workspace  # noqa: E402
from ocgp.sim.builder import build_mjcf, build_model, build_spec  # noqa: E402
from ocgp.sim.controller import MotionConfig  # noqa: E402
from ocgp.sim.env import TabletopPushEnv, TabletopState  # noqa: E402
from ocgp.sim.objects import RANDOM_RANGES, ObjectSpec, random_objects  # noqa: E402
from ocgp.sim.physics import StepResult, TabletopPhysics  # noqa: E402
from ocgp.sim.scene import DEFAULT_WORKSPACE, SceneConfig  # noqa: E402
from ocgp.sim.task import TaskConfig  # noqa: E402

__all__ = [
    "DEFAULT_WORKSPACE",
    "GL_IMPORT_ERROR",
    "RANDOM_RANGES",
    "MotionConfig",
    "ObjectSpec",
    "SceneConfig",
    "StepResult",
    "TabletopPhysics",
    "TabletopPushEnv",
    "TabletopState",
    "TaskConfig",
    "Workspace",
    "build_mjcf",
    "build_model",
    "build_spec",
    "random_objects",
]
