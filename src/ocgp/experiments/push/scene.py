"""The table of one push episode: the object to move, its goal, where the end effector starts,
and (``scene = "bottles"``) tipping bottles around them, all drawn from the seed.

The object stands at the table's centre with a random yaw. The goal is ``push.goal_distance_m``
away in a random direction (kept 10 cm inside the table), its yaw within
``+/- push.goal_turn_deg`` of the start's. The end effector starts 15 cm behind the object, on
the side away from the goal. Bottles (:meth:`ObjectSpec.tipping <ocgp.sim.ObjectSpec.tipping>`,
each drawn around the preset as the planning scenes' are) stand :data:`BOTTLE_CLEARANCE` beyond
the pushed object's circle from the segment between start and goal, beyond their interaction
radius from the end effector's way to the object, 10 cm from each other, inside the table: as
many of ``push.bottles`` as there is room for (``metrics.json``: ``bottles``).

A scene file (``scene = "file"``, ``--scene-file PATH``; ``docs/scenes.md``) gives the scene
instead: its ``[push]`` table names the object to move and its goal pose, every other object of
the file stands around it, ``start`` is the end effector's start and its workspace bounds the
end effector (:func:`file_push_scene`). The file's ``vary`` draws the seed's objects
(``vary_object`` is the built-in scenes'); the goal is the file's for every seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ocgp.errors import InvalidInputError, SimulationError
from ocgp.experiments.open_loop.single import shape_spec
from ocgp.experiments.push.config import PushConfig
from ocgp.experiments.scene.families import vary_preset
from ocgp.geometry import Cylinder, Shape, Workspace

__all__ = ["BOTTLE_CLEARANCE", "BOTTLE_INTERACTION", "NOMINAL_CONTACT_FRICTION", "PUSH_WORKSPACE",
           "PushScene", "file_push_scene", "push_scene", "read_push_file"]

PUSH_WORKSPACE = Workspace(-0.35, 0.35, -0.25, 0.25)
BOTTLE_INTERACTION = 0.10
"""The bottles' tip model's interaction radius (m): beyond it a bottle is known unaffected;
within it, until learnt, its upper bound is above the threshold."""
BOTTLE_CLEARANCE = 0.17
"""How far (m) beyond the pushed object's circle the bottles stand from its straight way to
the goal: the end effector's ring round the object (about 3 cm) and a bottle's interaction
radius (10 cm), and 4 cm to spare."""
NOMINAL_CONTACT_FRICTION = 0.1
"""The pusher-object friction the analytic model is given as nominal: the simulator's default
``SceneConfig.ee_friction`` (a test keeps them equal), as a datasheet would give it."""


@dataclass(frozen=True)
class PushScene:
    """What :func:`push_scene` draws.

    Attributes:
        specs: the objects (``ObjectSpec``), the one to move first.
        shape: the moved object's shape (what the robot knows of it).
        start: ``(3,)`` its planar start state ``x, y, yaw``.
        goal: ``(3,)`` the goal state.
        ee_start: ``(2,)`` where the end effector starts.
        description: one line for the report.
        workspace: the end effector's bounds (a scene file's; else :data:`PUSH_WORKSPACE`).
        name: the moved object's name (in the metrics' ``object``).
    """

    specs: tuple[Any, ...]
    shape: Shape
    start: np.ndarray
    goal: np.ndarray
    ee_start: np.ndarray
    description: str
    workspace: Workspace = PUSH_WORKSPACE
    name: str = ""


def _target(cfg: PushConfig, rng: np.random.Generator, yaw: float) -> tuple[Any, Shape]:
    if cfg.object == "bottle":
        spec = (vary_preset("pushing", rng, x=0.0, y=0.0, yaw=yaw, name="bottle")
                if cfg.vary_object else _pushing(yaw))
        return spec, Cylinder(spec.radius, spec.height)
    spec = shape_spec(cfg.object, rng if cfg.vary_object else None, x=0.0, y=0.0, yaw=yaw,
                      name=cfg.object)
    return spec, spec.shape


def _pushing(yaw: float) -> Any:
    from ocgp.sim import ObjectSpec

    return ObjectSpec.pushing(x=0.0, y=0.0, yaw=yaw, name="bottle")


def push_scene(cfg: PushConfig, scene_text: str | None = None) -> PushScene:
    """The scene of ``cfg`` (module docstring), the same for the same seed and config; a file
    scene's from ``scene_text`` when given (the file's text, read already), else read from
    ``cfg.scene_file``."""
    if cfg.scene == "file":
        return file_push_scene(cfg, scene_text)
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 24]))
    yaw = float(rng.uniform(-math.pi, math.pi))
    lo, hi = cfg.push.goal_distance_m
    ws = PUSH_WORKSPACE
    for _ in range(1000):
        heading = float(rng.uniform(-math.pi, math.pi))
        dist = float(rng.uniform(lo, hi))
        gx, gy = dist * math.cos(heading), dist * math.sin(heading)
        if ws.x_min + 0.1 <= gx <= ws.x_max - 0.1 and ws.y_min + 0.1 <= gy <= ws.y_max - 0.1:
            break
    else:  # pragma: no cover - the ranges are bounded by the config
        raise SimulationError("no goal inside the table for push.goal_distance_m")
    turn = math.radians(cfg.push.goal_turn_deg)
    goal_yaw = float(math.remainder(yaw + rng.uniform(-turn, turn), 2.0 * math.pi))
    spec, shape = _target(cfg, rng, yaw)
    start = np.array([0.0, 0.0, yaw])
    goal = np.array([gx, gy, goal_yaw])
    ee_start = -0.15 * np.array([math.cos(heading), math.sin(heading)])
    specs = [spec]
    if cfg.scene == "bottles":
        specs.extend(_bottles(cfg, rng, start, goal, ee_start, shape.circumradius))
    text = (f"{cfg.object} (mass {spec.mass:.3f} kg, friction {spec.friction:.2f}) from "
            f"(0, 0, {math.degrees(yaw):.0f} deg) to ({gx:.3f}, {gy:.3f}, "
            f"{math.degrees(goal_yaw):.0f} deg), {dist:.3f} m away"
            + (f"; {len(specs) - 1} tipping bottles around" if cfg.scene == "bottles" else ""))
    return PushScene(tuple(specs), shape, start, goal, ee_start, text, name=cfg.object)


def read_push_file(cfg: PushConfig, scene_text: str | None = None) -> tuple[Any, str]:
    """The checked scene file of ``cfg`` (a :class:`~ocgp.experiments.scene.file.SceneFile`
    with a ``[push]`` table) and its text; every problem one line naming the file."""
    from ocgp.experiments.scene.catalog import scene_file_path
    from ocgp.experiments.scene.io import read_scene_file, scene_from_text

    if cfg.scene_file is None:
        raise InvalidInputError('scene = "file" needs scene_file (--scene-file PATH)')
    if scene_text is None:
        scene, scene_text = read_scene_file(scene_file_path(cfg.scene_file))
    else:
        scene = scene_from_text(scene_text, str(cfg.scene_file))
    if scene.push is None:
        raise InvalidInputError(
            f"scene file {cfg.scene_file}: push is missing: the push task needs a [push] table "
            "naming the object to move and its goal (object = NAME, goal = [x, y, yaw])")
    return scene, scene_text


def file_push_scene(cfg: PushConfig, scene_text: str | None = None) -> PushScene:
    """The push scene of a scene file (module docstring) for ``cfg.seed``: the ``[push]``
    object first, at its drawn pose, the file's other objects after it in file order."""
    scene, _ = read_push_file(cfg, scene_text)
    drawn = scene.draw(cfg.seed).specs
    index = [o.name for o in scene.objects].index(scene.push.object)
    spec = drawn[index]
    specs = (spec, *drawn[:index], *drawn[index + 1:])
    start = np.array([spec.x, spec.y, float(math.remainder(spec.yaw, 2.0 * math.pi))])
    goal = np.array(scene.push.goal, dtype=np.float64)
    goal[2] = math.remainder(goal[2], 2.0 * math.pi)
    x_min, x_max, y_min, y_max = scene.workspace
    dist = float(np.hypot(*(goal[:2] - start[:2])))
    text = (f"scene file {scene.name}: {spec.name} (mass {spec.mass:.3f} kg, friction "
            f"{spec.friction:.2f}) from ({start[0]:.3f}, {start[1]:.3f}, "
            f"{math.degrees(start[2]):.0f} deg) to ({goal[0]:.3f}, {goal[1]:.3f}, "
            f"{math.degrees(goal[2]):.0f} deg), {dist:.3f} m away; {len(specs) - 1} other "
            "objects around")
    return PushScene(specs, spec.body_shape, start, goal, np.array(scene.start, dtype=float),
                     text, Workspace(x_min, x_max, y_min, y_max), spec.name)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
    return float(np.hypot(*(p - a - t * ab)))


def _bottles(cfg: PushConfig, rng: np.random.Generator, start: np.ndarray, goal: np.ndarray,
             ee_start: np.ndarray, reach: float) -> list[Any]:
    ws = PUSH_WORKSPACE
    out: list[Any] = []
    placed: list[np.ndarray] = []
    for _ in range(5000):
        if len(out) == cfg.push.bottles:
            return out
        p = np.array([rng.uniform(ws.x_min + 0.06, ws.x_max - 0.06),
                      rng.uniform(ws.y_min + 0.06, ws.y_max - 0.06)])
        if _segment_distance(p, start[:2], goal[:2]) < reach + BOTTLE_CLEARANCE:
            continue
        if _segment_distance(p, ee_start, start[:2]) < BOTTLE_INTERACTION + 0.02:
            continue  # clear of the end effector's start and its way to the object
        if any(float(np.hypot(*(p - q))) < 0.10 for q in placed):
            continue
        placed.append(p)
        out.append(vary_preset("tipping", rng, x=float(p[0]), y=float(p[1]),
                               yaw=0.0, name=f"bottle{len(out)}"))
    return out  # as many as there is room for (metrics.json: bottles)
