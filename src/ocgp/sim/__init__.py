"""MuJoCo tabletop: an end effector at a fixed height pushes bottles whose tip angles are read.

* :mod:`ocgp.sim.objects`: :class:`ObjectSpec` and its presets ``tipping``, ``pushing``, ``random``.
* :mod:`ocgp.sim.scene`: the MJCF scene built from specs (:class:`SceneConfig`, :class:`Workspace`).
* :mod:`ocgp.sim.tabletop`: :class:`TabletopPushEnv` (gymnasium) on :class:`TabletopPhysics`.
* :mod:`ocgp.sim.render`: offscreen frames (imported lazily; it needs OpenGL only when called).

See ``docs/sim.md`` for parameters, ranges and measured speed.
"""

from __future__ import annotations

from ocgp.sim.objects import RANDOM_RANGES, ObjectSpec, random_objects
from ocgp.sim.scene import SceneConfig, Workspace, build_mjcf, build_model
from ocgp.sim.tabletop import StepResult, TabletopPhysics, TabletopPushEnv, TabletopState

__all__ = [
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
