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
* :mod:`ocgp.sim.mujoco_gl`: imports MuJoCo first, so that a bad OpenGL setup costs rendering
  only (the reason in :data:`GL_IMPORT_ERROR`), never the physics.
* :mod:`ocgp.sim.validation`: pydantic checks with one-line errors, shared by the descriptions.

:class:`Workspace` is :class:`ocgp.geometry.Workspace`, re-exported.

See ``docs/sim.md`` for parameters, ranges and measured speed.
"""

from __future__ import annotations

# First: MuJoCo imported with the OpenGL fallback, before any module here imports it.
from ocgp.sim.mujoco_gl import GL_IMPORT_ERROR  # isort: skip

from ocgp.geometry import Workspace
from ocgp.sim.builder import build_mjcf, build_model, build_spec
from ocgp.sim.controller import MotionConfig
from ocgp.sim.env import TabletopPushEnv, TabletopState
from ocgp.sim.objects import RANDOM_RANGES, ObjectSpec, random_objects
from ocgp.sim.physics import StepResult, TabletopPhysics
from ocgp.sim.scene import DEFAULT_WORKSPACE, SceneConfig
from ocgp.sim.task import TaskConfig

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
