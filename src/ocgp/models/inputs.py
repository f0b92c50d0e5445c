"""Checks shared by the tipping models: poses as ``(m, 7)`` batches, tip angles, and settings
that must be finite numbers. Each raises an InvalidInputError naming the argument."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import check_pose

__all__ = ["check_angles", "check_at_least", "check_seen", "object_batch", "robot_batch"]

Float = NDArray[np.float64]


def check_at_least(value: float | None, name: str, low: float, unit: str = "",
                   strict: bool = False) -> None:
    """Raise naming ``name`` unless ``value`` is a finite number ``>= low`` (``> low`` if
    ``strict``): an inf radius or beta would turn into inf or NaN further on."""
    try:
        number = float(value)  # type: ignore[arg-type]  # None and strings are refused here
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and (number > low if strict else number >= low)):
        bound = "" if low == -math.inf else f" {'>' if strict else '>='} {low:g}"
        raise InvalidInputError(
            f"{name} must be a finite number{bound} {unit}".rstrip() + f"; got {describe(value)}")


def check_angles(value: ArrayLike, n: int, name: str) -> Float:
    """``value`` as ``n`` finite angles (rad), ``(n,)``."""
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64)).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(
            f"{name} must be {n} finite angle(s) in radians; got {describe(arr)}"
        )
    return arr


def check_seen(value: ArrayLike | None, n: int) -> NDArray[np.bool_] | None:
    """``value`` as ``n`` booleans ``(n,)``: which objects the robot saw this step (their
    measured outcomes are measurements; an unseen object's are only its last estimate), or
    None (every object seen)."""
    if value is None:
        return None
    arr = np.asarray(value)
    if arr.shape != (n,) or arr.dtype != np.bool_:
        raise InvalidInputError(f"seen must be {n} booleans, one per object; got {describe(arr)}")
    return arr


def robot_batch(robot_poses: ArrayLike) -> Float:
    """End-effector poses checked and flattened to ``(m, 7)``."""
    return check_pose(robot_poses, "robot_poses").reshape(-1, 7)


def object_batch(object_poses: ArrayLike, n_objects: int | None = None) -> Float:
    """Object poses checked and flattened to ``(N, 7)``; ``N`` must be ``n_objects`` if given."""
    poses = check_pose(object_poses, "object_poses").reshape(-1, 7)
    if n_objects is not None and poses.shape[0] != n_objects:
        raise InvalidInputError(
            f"object_poses has {poses.shape[0]} poses; this model was built for {n_objects}"
        )
    return poses
