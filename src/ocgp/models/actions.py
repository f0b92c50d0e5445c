"""Action inputs (``gp.action_inputs``): the commanded push direction as part of a GP input.

The paper's input is where the robot is in the object's frame; its Sec. IV notes the same
representation extends to action parameters. Here the action of a step is the *commanded*
planar move of the end effector, ``target - ee`` (world x-y, m), from where it stood to the
waypoint it was sent to. Its direction ``u`` (a unit vector; a zero move has none and is
``(0, 0)``) enters the input as ``action_scale * u``:

* the object-centric model takes ``u`` in the object's frame, ``R_frame^T [u, 0]`` (x and y),
  so that turning the world, the object and the push together leaves the input as it was;
  with a symmetry reduction (:class:`~ocgp.models.outcome_map.OutcomeMap`) the direction is
  turned by the same ``-theta`` as the position, and with the ``"axisymmetric"`` features it is
  given in the radial frame of the robot's position (along and across the line to the axis);
* the full-state model takes ``u`` in the world frame (like for like: its position is
  world-frame too).

``action_scale`` (m) weighs a direction against a position under the kernel's one
lengthscale: two directions at angle ``phi`` are ``2 s sin(phi / 2)`` apart (at ``s`` = 2 cm
and the 2 cm lengthscale, opposite pushes correlate by ``exp(-2)``). The known-zero samples
(the interaction circle, the empty start region) hold for any push: they carry the zero
direction, equidistant (``s``) from every unit direction. The step length is not an input:
the open-loop probes' waypoints are evenly spaced (each stroke at most ``step`` apart).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry.quaternions import rotate

__all__ = ["ACTION_DIM", "DEFAULT_ACTION_SCALE", "action_directions", "commanded_moves",
           "directions_in_frame", "radial_directions", "towards_nearest"]

Float = NDArray[np.float64]

ACTION_DIM = 2
"""Inputs an action adds: the push direction's two planar components."""
DEFAULT_ACTION_SCALE = 0.02
"""Default ``action_scale`` (m): a direction counts as much as 2 cm of position."""
_ZERO_MOVE = 1e-9
"""Moves shorter than this (m) have no direction."""


def action_directions(moves: ArrayLike, m: int, name: str = "actions") -> Float:
    """Commanded planar moves ``(m, 2)`` (world, m; one ``(2,)`` is broadcast) as unit
    directions ``(m, 2)``; a zero move gives ``(0, 0)``. One line naming ``name`` unless
    finite with the right shape."""
    try:
        arr = np.asarray(moves, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} is not numeric: {describe(moves)}") from None
    if arr.shape == (ACTION_DIM,):
        arr = np.broadcast_to(arr, (m, ACTION_DIM))
    if arr.shape != (m, ACTION_DIM) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(
            f"{name} must be {m} finite commanded move(s) (m, 2) of the end effector in the "
            f"world x-y plane; got {describe(moves)}")
    length = np.hypot(arr[:, 0], arr[:, 1])
    out = np.zeros((m, ACTION_DIM))
    moving = length > _ZERO_MOVE
    out[moving] = arr[moving] / length[moving, None]
    return out


def commanded_moves(ee_xy: ArrayLike, target_xy: ArrayLike) -> Float:
    """The commanded move ``target - ee`` (world x-y, m) of a step, ``(2,)`` or ``(m, 2)``."""
    return np.asarray(target_xy, dtype=np.float64) - np.asarray(ee_xy, dtype=np.float64)


def directions_in_frame(directions: Float, frames: Float) -> Float:
    """World unit directions ``(m, 2)`` in the object frames ``(7,)`` or ``(m, 7)``: the x-y
    components of ``R^T [u, 0]`` (for an upright frame, ``u`` turned by minus its yaw)."""
    v = np.zeros((directions.shape[0], 3))
    v[:, :2] = directions
    q = np.broadcast_to(frames[..., 3:], (directions.shape[0], 4))
    out: Float = rotate(q, v, inverse=True)[:, :2]
    return out


def radial_directions(directions: Float, position: Float) -> Float:
    """Object-frame directions ``(m, 2)`` given in the radial frame of the planar positions
    ``(m, 2)``: along the line from the axis to the robot, and across it (the
    ``"axisymmetric"`` features' frame; at the axis, the object's own)."""
    phi = np.arctan2(position[:, 1], position[:, 0])
    c, s = np.cos(phi), np.sin(phi)
    return np.stack([c * directions[:, 0] + s * directions[:, 1],
                     -s * directions[:, 0] + c * directions[:, 1]], axis=1)


def towards_nearest(robot_xy: Float, object_xy: Float) -> Float:
    """For robot positions ``(m, 2)``, the move ``(m, 2)`` (world, m) towards the centre of
    the nearest of the objects ``(N, 2)``: the push a map of a model with action inputs
    shows at each position (zero at a centre)."""
    d = object_xy[None, :, :] - robot_xy[:, None, :]
    nearest = np.argmin(np.hypot(d[..., 0], d[..., 1]), axis=1)
    out: Float = d[np.arange(robot_xy.shape[0]), nearest]
    return out
