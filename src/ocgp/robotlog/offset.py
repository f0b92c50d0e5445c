"""The object frame's offset from the logged pose.

ocgp's object frame (``docs/robot_logs.md``, "Frames") has its origin at the centre of the
object's base, where it stands on the table, and its z axis along the object's axis: the
rest frame pivots about the base rim from there. A tracker often reports another point (a
marker on the cap, the centroid of a point cloud). ``--object-offset X,Y,Z`` gives where the
base centre sits in the logged pose's own frame, in metres: the object frame is the logged
pose composed with that translation, ``T_world_object = T_world_logged @ Trans(offset)``
(the orientation is unchanged). A marker on the cap of a 20 cm bottle: ``0,0,-0.2``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import from_object_frame
from ocgp.robotlog.schema import Floats, RobotLog

__all__ = ["MAX_OFFSET_M", "apply_object_offset", "check_offset", "offset_poses"]

MAX_OFFSET_M = 2.0
"""An offset longer than this (m) is not a point on a tabletop object."""


def check_offset(offset: ArrayLike | None) -> Floats | None:
    """``offset`` as ``(3,)`` float64 metres, None for none or a zero offset; an
    InvalidInputError naming the value if it is not 3 finite numbers within
    :data:`MAX_OFFSET_M`."""
    if offset is None:
        return None
    try:
        arr = np.asarray(offset, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        arr = np.zeros(0)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"object offset is {describe(offset)}; expected x, y, z in m "
                                "(3 finite numbers)")
    if float(np.linalg.norm(arr)) > MAX_OFFSET_M:
        raise InvalidInputError(f"object offset {arr.tolist()} is longer than {MAX_OFFSET_M:g} "
                                "m; give it in metres, in the logged pose's frame")
    return None if not np.any(arr) else arr


def offset_poses(poses: ArrayLike, offset: ArrayLike | None) -> Floats:
    """Object frames ``(..., 7)`` of logged poses ``(..., 7)``: each pose composed with the
    translation ``offset`` (its own frame, m); the poses unchanged for no offset."""
    arr = np.asarray(poses, dtype=np.float64)
    off = check_offset(offset)
    if off is None:
        return arr.copy()
    local = np.array([*off, 0.0, 0.0, 0.0, 1.0])
    out: Floats = from_object_frame(local, arr)
    return out


def apply_object_offset(log: RobotLog, offset: ArrayLike | None) -> RobotLog:
    """``log`` with every object pose moved to the object frame (:func:`offset_poses`); the
    same log for no offset."""
    if check_offset(offset) is None:
        return log
    return RobotLog(log.t.copy(), log.ee_poses.copy(), offset_poses(log.object_poses, offset),
                    log.values.copy(), log.object_names, log.attribute, log.object_radii,
                    log.source, log.pairing, object_shapes=log.object_shapes)
