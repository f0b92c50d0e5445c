"""Questions to a fitted model about one scene: which objects, where they are, and what the
model predicts there (what ``ocgp predict`` prints and ``ocgp report`` maps).

A scene is the objects' poses at one moment, with the values observed then (if known) and the
end-effector path up to it. It comes from a log row (:func:`scene_at_row`), from the metadata
a model file keeps of its log's last row (:func:`scene_from_metadata`), or from poses given
(:func:`scene_of_poses`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError
from ocgp.geometry import check_pose
from ocgp.models import Model, MultiObjectModel, ObjectCentricModel
from ocgp.robotlog.schema import DEFAULT_ATTRIBUTE, Floats, RobotLog, is_angle_attribute

__all__ = [
    "Scene",
    "ScenePrediction",
    "check_scene",
    "display_units",
    "model_object_names",
    "n_objects_of",
    "predict_scene",
    "scene_at_row",
    "scene_from_metadata",
    "scene_of_poses",
    "with_identity_orientation",
]


@dataclass(frozen=True)
class Scene:
    """Objects at one moment.

    Attributes:
        object_poses: ``(N, 7)`` poses (m, world frame).
        values: ``(N,)`` the attribute observed then, or None if unknown.
        ee_path: ``(k, 2)`` end-effector x-y path (m) up to then (``k`` may be 0).
        description: where the scene comes from, for titles (``as at row 9 of ep.csv``).
    """

    object_poses: Floats
    values: Floats | None
    ee_path: Floats
    description: str


class ScenePrediction(NamedTuple):
    """What a model predicts at ``m`` end-effector poses in one scene of ``N`` objects.

    ``mean``, ``var`` ``(m,)``: the composite (or only) mean and latent variance, in the
    attribute's units (rad for angles). ``source`` ``(m,)``: index of the object with the
    largest upper bound, None for a model without objects of its own (full state).
    ``each_mean``, ``each_var`` ``(N, m)``: every object's own, for multi-object models.
    """

    mean: Floats
    var: Floats
    source: np.ndarray | None
    each_mean: Floats | None
    each_var: Floats | None


def n_objects_of(model: Model) -> int:
    """How many objects ``model`` describes (an :class:`ObjectCentricModel`: one)."""
    return int(getattr(model, "n_objects", 1))


def model_object_names(model: Model, meta: Mapping[str, Any]) -> list[str]:
    """The object names a model file's metadata gives, or ``obj0``, ``obj1``, ... when it
    gives none (or a number that does not match the model)."""
    n = n_objects_of(model)
    names = meta.get("object_names")
    return list(names) if names and len(names) == n else [f"obj{i}" for i in range(n)]


def display_units(attribute: str = DEFAULT_ATTRIBUTE) -> tuple[float, str]:
    """Factor from the attribute's units to the shown ones and the shown unit: degrees for
    an angle (rad inside), ``(1.0, "")`` for any other attribute (its own units)."""
    if is_angle_attribute(attribute):
        return 180.0 / math.pi, "deg"
    return 1.0, ""


def predict_scene(model: Model, robot_poses: ArrayLike, object_poses: ArrayLike
                  ) -> ScenePrediction:
    """``model``'s prediction at ``robot_poses (m, 7)`` with the objects at
    ``object_poses (N, 7)``; multi-object models also give every object's own."""
    objects = np.asarray(object_poses, dtype=np.float64)
    if isinstance(model, MultiObjectModel):
        each_mean, each_var = model.predict_each(robot_poses, objects)
        pred = model.predict(robot_poses, objects)
        return ScenePrediction(pred.mean, pred.var, pred.source, each_mean, each_var)
    if isinstance(model, ObjectCentricModel):
        objects = objects[0]  # one object: predict takes its pose (7,)
    mean, var = model.predict(robot_poses, objects)[:2]
    return ScenePrediction(mean, var, None, None, None)


def with_identity_orientation(poses: Sequence[Sequence[float]]) -> Floats:
    """``(N, 7)`` poses from rows of 7 numbers or of 3 (``x, y, z``: identity orientation)."""
    return np.array([p if len(p) == 7 else [*p, 0.0, 0.0, 0.0, 1.0] for p in poses],
                    dtype=np.float64)


def scene_of_poses(object_poses: ArrayLike, description: str,
                   ee_path: ArrayLike | None = None) -> Scene:
    """A scene of given object poses ``(N, 7)``, values unknown; ``ee_path (k, 2)``
    optional."""
    path = np.zeros((0, 2)) if ee_path is None else np.asarray(ee_path, dtype=np.float64)
    return Scene(np.asarray(object_poses, dtype=np.float64), None, path, description)


def scene_at_row(log: RobotLog, row: int, label: str | None = None) -> Scene:
    """The scene at 1-based data ``row`` of ``log`` (negative counts from the end), with the
    end-effector path up to it; ``label`` names the log in the description (default its
    source)."""
    k = log.row(row)
    return Scene(log.object_poses[k], log.values[k], log.ee_poses[: k + 1, :2],
                 f"as at row {k + 1} of {label if label is not None else log.source}")


def scene_from_metadata(meta: Mapping[str, Any]) -> Scene | None:
    """The last row's scene a model file keeps of its log (:func:`ocgp.robotlog.save_model`),
    or None if it keeps none."""
    if "object_poses" not in meta:
        return None
    poses = np.asarray(meta["object_poses"], dtype=np.float64).reshape(-1, 7)
    values = (np.asarray(meta.get("values"), dtype=np.float64).reshape(-1)
              if "values" in meta else None)
    path = np.asarray(meta.get("ee_path", np.zeros((0, 2))), dtype=np.float64)
    return Scene(poses, values, path,
                 f"as at the last row of {meta.get('log', 'the fitted log')}")


def check_scene(scene: Scene, model: Model, names: Sequence[str], name: str = "object_poses"
                ) -> Scene:
    """``scene`` with its poses checked (:func:`ocgp.geometry.check_pose`, as ``name``) and
    as many objects as ``model`` has (``names``: the model's, for the message)."""
    n = n_objects_of(model)
    count = scene.object_poses.shape[0] if scene.object_poses.ndim else 0
    if count != n:
        raise InvalidInputError(f"{name} has {count} pose(s); the model has {n} "
                                f"object(s) ({', '.join(names)})")
    return Scene(check_pose(scene.object_poses, name), scene.values, scene.ee_path,
                 scene.description)
