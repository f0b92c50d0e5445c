"""Reading and writing scene files (:mod:`ocgp.experiments.scene.file` has the format and
the types): TOML text <-> :class:`~ocgp.experiments.scene.file.SceneFile`, every value checked
on the way in (:mod:`ocgp.experiments.scene.checks`), so that a bad file is one line naming the
file, the object, the field and the value; ``scene_from_text(scene_to_toml(s)) == s``.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import fields
from pathlib import Path
from typing import Any

from ocgp.errors import InvalidInputError
from ocgp.experiments.scene.checks import (
    OBJECT_REQUIRED,
    TOP_REQUIRED,
    Fields,
    check_placement,
    check_push,
    check_variation,
)
from ocgp.experiments.scene.file import VARIED, PushTarget, SceneFile, SceneObject, Variation
from ocgp.experiments.scene.spec import PlanningScene
from ocgp.geometry import shape_from_dict, shape_to_dict
from ocgp.io.limits import CONFIG_BYTES, check_depth, depth_error, read_text

__all__ = ["MAX_OBJECTS", "file_from_scene", "read_scene_file", "scene_from_data",
           "scene_from_text", "scene_to_data", "scene_to_toml"]

MAX_OBJECTS = 64
"""The most objects a scene file may hold (each is a GP of its own in the ``oc`` model)."""


# ------------------------------------------------------------------------------ reading
def read_scene_file(path: str | Path) -> tuple[SceneFile, str]:
    """The scene file at ``path`` checked, and its text (what a run directory records).
    Every problem is one :class:`InvalidInputError` line naming the file."""
    text = read_text(path, "scene file", CONFIG_BYTES)
    return scene_from_text(text, str(path)), text


def scene_from_text(text: str, source: str = "(text)") -> SceneFile:
    """The scene file ``text`` (TOML) checked; errors name ``source``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError(f"scene file {source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise depth_error(text, f"scene file {source}", InvalidInputError) from None
    check_depth(data, f"scene file {source}")
    return scene_from_data(data, source)


def scene_from_data(data: Any, source: str = "(text)") -> SceneFile:
    """The scene of plain data (a parsed TOML table) checked; errors name ``source``."""
    top = Fields(data, source, "", TOP_REQUIRED,
                 ("name", "start", "workspace", "goal", "objects", "push"))
    name = top.text("name")
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
        top.fail("name", "is not a name of letters, digits, '_', '.' or '-' (it names the "
                         "run's scene and its directory)")
    ws = Fields(top.table("workspace"), source, "workspace",
                ("x_min", "x_max", "y_min", "y_max"))
    workspace = (ws.number("x_min", "m"), ws.number("x_max", "m"), ws.number("y_min", "m"),
                 ws.number("y_max", "m"))
    goal = Fields(top.table("goal"), source, "goal", ("x_min",))
    start = top.pair("start", "m")
    items = top.array_of_tables("objects", MAX_OBJECTS)
    objects = tuple(_object(item, i, source) for i, item in enumerate(items))
    push = _push(top.table("push"), objects, source) if "push" in top.data else None
    scene = SceneFile(name, objects, workspace, start, goal.number("x_min", "m"), push)
    check_placement(scene, source)
    check_push(scene, source)
    return scene


def _push(data: Any, objects: tuple[SceneObject, ...], source: str) -> PushTarget:
    """The ``[push]`` table: ``object`` (a name of the file's objects; default the first)
    and ``goal = [x, y, yaw]`` (m, m, rad)."""
    table = Fields(data, source, "push", ("goal",), ("object", "goal"))
    name = table.text("object", objects[0].name)
    names = [o.name for o in objects]
    if name not in names:
        table.fail("object", f"is none of the file's objects ({', '.join(map(repr, names))})")
    goal = table.raw("goal")
    if (not isinstance(goal, list) or len(goal) != 3
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in goal)
            or not all(math.isfinite(v) for v in goal)):
        table.fail("goal", "is not a list of three finite numbers [x, y, yaw] (m, m, rad)")
    return PushTarget(name, (float(goal[0]), float(goal[1]), float(goal[2])))


def _object(data: Any, i: int, source: str) -> SceneObject:
    where = f"objects[{i}]"
    if isinstance(data, dict) and isinstance(data.get("name"), str):
        where = f"objects[{i}] ({data['name']!r})"
    obj = Fields(data, source, where, OBJECT_REQUIRED,
                 ("name", "label", "shape", *VARIED, "vary"))
    name = obj.text("name", f"object{i}")
    try:
        shape = shape_from_dict(obj.raw("shape"), f"{where}.shape")
    except InvalidInputError as exc:
        raise InvalidInputError(f"scene file {source}: {exc}") from None
    units = {"x": "m", "y": "m", "yaw": "rad", "mass": "kg", "friction": "", "com_height": "m"}
    bounds = {"mass": ("gt", 0.0), "friction": ("ge", 0.0), "com_height": ("gt", 0.0)}
    values = {k: obj.number(k, units[k], bound=bounds.get(k),
                            default=0.0 if k == "yaw" else None) for k in VARIED}
    vary_data = obj.raw("vary", {})
    jitter = Fields(vary_data, source, f"{where}.vary", (), VARIED)
    vary = Variation(**{k: jitter.number(k, units[k], bound=("ge", 0.0), default=0.0)
                        for k in VARIED})
    made = SceneObject(name=name, shape=shape, label=obj.text("label", ""), vary=vary, **values)
    check_variation(made, where, source)
    return made


# ------------------------------------------------------------------------------ writing
def scene_to_data(scene: SceneFile) -> dict[str, Any]:
    """``scene`` as plain data (TOML-ready): what :func:`scene_from_data` reads back."""
    ws = scene.workspace
    objects = []
    for obj in scene.objects:
        item: dict[str, Any] = {"name": obj.name}
        if obj.label:
            item["label"] = obj.label
        item["shape"] = shape_to_dict(obj.shape)
        item.update({k: getattr(obj, k) for k in VARIED})
        jitter = {f.name: getattr(obj.vary, f.name) for f in fields(obj.vary)
                  if getattr(obj.vary, f.name) > 0.0}
        if jitter:
            item["vary"] = jitter
        objects.append(item)
    data: dict[str, Any] = {
        "name": scene.name, "start": list(scene.start),
        "workspace": dict(zip(("x_min", "x_max", "y_min", "y_max"), ws, strict=True)),
        "goal": {"x_min": scene.goal_x}, "objects": objects}
    if scene.push is not None:
        data["push"] = {"object": scene.push.object, "goal": list(scene.push.goal)}
    return data


def scene_to_toml(scene: SceneFile) -> str:
    """``scene`` as the text of a scene file (``scene_from_text`` of it equals ``scene``)."""
    import tomli_w

    return tomli_w.dumps(scene_to_data(scene))


def file_from_scene(scene: PlanningScene, name: str | None = None) -> SceneFile:
    """A drawn scene (of a built-in family, say ``make_scene("paper", 3)``) as a scene file
    without variation: every seed of it draws these objects (to edit one by hand)."""
    objects = []
    for spec, label in zip(scene.specs, scene.kinds, strict=True):
        objects.append(SceneObject(
            name=spec.name, shape=spec.body_shape, mass=float(spec.mass),
            friction=float(spec.friction), com_height=float(spec.com_height), x=float(spec.x),
            y=float(spec.y), yaw=float(spec.yaw), label=label))
    made = SceneFile(name or scene.name.replace("/", "-"), tuple(objects),
                     tuple(float(v) for v in scene.workspace),  # type: ignore[arg-type]
                     (float(scene.start_xy[0]), float(scene.start_xy[1])),
                     float(scene.goal_x))
    return made

