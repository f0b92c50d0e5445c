"""The keyword form of :class:`~ocgp.sim.env.TabletopPushEnv`: each keyword replaces one field.

``TabletopPushEnv(objects=..., workspace=..., max_step=...)`` stays as short as it always was, but
no default is repeated here: a keyword names a field of :class:`SceneConfig`, :class:`TaskConfig`
or :class:`MotionConfig`, and :func:`resolve` replaces that field of the given (or default)
description. The descriptions keep the one default of each parameter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields
from typing import Any, TypedDict

import numpy as np
from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import Workspace
from ocgp.sim.controller import MotionConfig
from ocgp.sim.objects import ObjectSpec, random_objects
from ocgp.sim.scene import SceneConfig
from ocgp.sim.task import TaskConfig

__all__ = ["Overrides", "resolve"]


class Overrides(TypedDict, total=False):
    """Keywords that replace a field of the scene, the task or the motion (same names)."""

    workspace: Workspace | Sequence[float]
    ee_start: ArrayLike | None
    ee_height: float
    ee_radius: float
    ee_mass: float
    ee_kp: float
    ee_force_limit: float
    ee_friction: float
    table_margin: float
    timestep: float
    robot: str
    goal_x: float | None
    tip_threshold: float | None
    max_step: float
    fall_angle: float
    obs_noise_std: float
    terminate_on_fall: bool
    ee_speed: float
    ee_free_speed: float
    max_substeps: int
    settle_lin_tol: float
    settle_ang_tol: float
    check_every: int


_CLASSES: tuple[type[SceneConfig] | type[TaskConfig] | type[MotionConfig], ...] = (
    SceneConfig,
    TaskConfig,
    MotionConfig,
)


def _owners() -> dict[str, type]:
    owner = {f.name: cls for cls in _CLASSES for f in fields(cls)}
    owner.pop("objects")  # its own keyword: it also takes a count of random bottles
    return owner


def resolve(
    scene: SceneConfig | None,
    task: TaskConfig | None,
    motion: MotionConfig | None,
    objects: Sequence[ObjectSpec] | ObjectSpec | int | None,
    seed: int | None,
    overrides: dict[str, Any],
) -> tuple[SceneConfig, TaskConfig, MotionConfig]:
    """The scene, task and motion with ``overrides`` (and ``objects``) put in (all validated).

    ``objects`` may be an int ``n``: ``n`` random non-overlapping bottles drawn from ``seed``.
    An unknown keyword is an :class:`InvalidInputError` that lists the known ones.
    """
    given = (scene, task, motion)
    for name, value, cls in zip(("scene", "task", "motion"), given, _CLASSES, strict=True):
        if value is not None and not isinstance(value, cls):
            raise InvalidInputError(
                f"{name} must be a {cls.__name__} or None; got {describe(value)}"
            )
    owner = _owners()
    groups: dict[type, dict[str, Any]] = {cls: {} for cls in _CLASSES}
    for key, value in overrides.items():
        if key not in owner:
            raise InvalidInputError(
                f"TabletopPushEnv got an unexpected keyword {key!r}; expected objects, seed, "
                f"scene, task, motion, render_mode, render_size or one of {sorted(owner)}"
            )
        groups[owner[key]][key] = value
    if isinstance(objects, int | np.integer) and not isinstance(objects, bool):
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        groups[SceneConfig]["objects"] = random_objects(rng, int(objects))
    elif objects is not None:
        groups[SceneConfig]["objects"] = objects
    scene = SceneConfig() if scene is None else scene
    task = TaskConfig() if task is None else task
    motion = MotionConfig() if motion is None else motion
    return (
        scene.replace(**groups[SceneConfig]) if groups[SceneConfig] else scene,
        task.replace(**groups[TaskConfig]) if groups[TaskConfig] else task,
        motion.replace(**groups[MotionConfig]) if groups[MotionConfig] else motion,
    )
