"""What a model learns about an object over one step: an :class:`Outcome`, with its name, its
dimension ``k`` (the number of GP outputs), each output's name, unit and frame.

* ``tip`` (``k = 1``, rad): the tip angle, the angle between the object's z axis and the world
  vertical (:func:`~ocgp.geometry.poses.tip_angle`), as learnt until now. It is measured (a
  sensor or a pose estimate), so :meth:`Outcome.targets` takes it as given.
* ``displacement`` (``k = 3``: ``dx``, ``dy`` in m, ``dyaw`` in rad): the object's planar
  motion over one step, expressed in the object's planar frame *before* the step (origin at
  its position, x axis along its yaw, the twist of its orientation about the world z axis:
  :func:`planar_yaw`; :func:`displacement`). It is what a push moves, and what
  a goal-directed push needs; expressed in the object's own frame it depends only on how the
  robot met the object, not on where the object stands on the table.
* ``tip+displacement`` (``k = 4``): both, the tip angle first (:func:`combine`).

:func:`get_outcome` looks one up by the names the configs use (``gp.outcome``). This module
knows nothing of GPs or models: an outcome only says what the targets are and how to compute
them from poses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry.poses import check_pose

__all__ = [
    "DISPLACEMENT",
    "OUTCOMES",
    "OUTCOME_NAMES",
    "TIP",
    "TIP_DISPLACEMENT",
    "Outcome",
    "apply_displacement",
    "combine",
    "displacement",
    "get_outcome",
    "planar_yaw",
    "wrap_angle",
]

Float = NDArray[np.float64]

_FRAME_WORLD_VERTICAL = "world-vertical"
"""The tip angle is measured from the world's z axis (no frame of the object's)."""
_FRAME_OBJECT_BEFORE = "object-before-step"
"""The object's planar frame before the step: origin at its x, y; x axis along its yaw."""


@dataclass(frozen=True)
class Outcome:
    """The quantity a model learns per object and step: ``k = dim`` GP outputs.

    Attributes:
        name: the name configs use (``"tip"``, ``"displacement"``, ``"tip+displacement"``).
        output_names: each output's name, ``(k,)`` (``"tip"``; ``"dx"``, ``"dy"``, ``"dyaw"``).
        units: each output's SI unit, ``(k,)`` (``"rad"``, ``"m"``).
        frames: the frame each output is expressed in, ``(k,)`` (``"world-vertical"``: an
            angle from the world z axis; ``"object-before-step"``: the object's planar frame
            before the step).
    """

    name: str
    output_names: tuple[str, ...]
    units: tuple[str, ...]
    frames: tuple[str, ...]

    def __post_init__(self) -> None:
        k = len(self.output_names)
        if k == 0 or len(self.units) != k or len(self.frames) != k:
            raise InvalidInputError(
                f"outcome {self.name!r} needs one unit and one frame per output; got "
                f"{k} output(s), {len(self.units)} unit(s), {len(self.frames)} frame(s)")
        if len(set(self.output_names)) != k:
            raise InvalidInputError(
                f"outcome {self.name!r} has repeated output names {self.output_names}")

    @property
    def dim(self) -> int:
        """``k``, the number of outputs (of GP targets per observation)."""
        return len(self.output_names)

    @property
    def unit(self) -> str:
        """The outputs' unit, or their units joined (``"rad, m, m, rad"``) when they differ."""
        if len(set(self.units)) == 1:
            return self.units[0]
        return ", ".join(self.units)

    @property
    def frame(self) -> str:
        """The outputs' frame, or their distinct frames joined, in order of first use."""
        return ", ".join(dict.fromkeys(self.frames))

    def targets(self, before: ArrayLike, after: ArrayLike,
                tip_angles: ArrayLike | None = None) -> Float:
        """The outcome's values for ``m`` objects over one step, ``(m, k)``.

        ``before``, ``after``: the objects' poses ``(m, 7)`` (or ``(7,)``) before and after the
        step; ``tip_angles (m,)`` (rad): the measured tip angles after it, needed when the
        outcome has a ``tip`` output (the learner learns what it measures, not the truth).
        """
        b = check_pose(before, "before")
        a = check_pose(after, "after")
        if b.shape != a.shape:
            raise InvalidInputError(f"after has shape {a.shape}; expected {b.shape} like before")
        b2, a2 = b.reshape(-1, 7), a.reshape(-1, 7)
        m = b2.shape[0]
        columns: list[Float] = []
        moved: Float | None = None
        for out in self.output_names:
            if out == "tip":
                columns.append(_check_tip_angles(tip_angles, m))
            else:
                if moved is None:
                    moved = displacement(b2, a2)
                columns.append(moved[:, _DISPLACEMENT_NAMES.index(out)])
        return np.stack(columns, axis=-1)


def _check_tip_angles(tip_angles: ArrayLike | None, m: int) -> Float:
    if tip_angles is None:
        raise InvalidInputError("tip_angles is None; the outcome has a tip output, so the "
                                f"{m} measured tip angle(s) (rad) are needed")
    try:
        arr = np.asarray(tip_angles, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(f"tip_angles is not numeric: {describe(tip_angles)}") from None
    if arr.shape != (m,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(
            f"tip_angles must be {m} finite angle(s) in rad; got {describe(tip_angles)}")
    return arr


def wrap_angle(angle: ArrayLike) -> Float:
    """``angle`` (rad) wrapped into ``(-pi, pi]``, elementwise (``-pi`` becomes ``pi``)."""
    a = np.asarray(angle, dtype=np.float64)
    out: Float = math.pi - np.mod(math.pi - a, 2.0 * math.pi)
    return out


def planar_yaw(pose: ArrayLike) -> Float:
    """The yaw (rad, in ``(-pi, pi]``) of poses ``(..., 7)``: the twist of the orientation
    about the world z axis, ``2 atan2(qz, qw)`` (the swing-twist decomposition ``q = swing
    twist`` with the swing about a horizontal axis).

    For an upright object it is :func:`~ocgp.geometry.poses.yaw_of` (the heading of its x
    axis); unlike that heading, it stays defined and continuous for a tilted or fallen object
    whose x axis points up (the heading is then undefined), failing only for an object turned
    upside down by exactly 180 degrees about a horizontal axis (``qz = qw = 0``). A common
    rotation about the world z axis by ``a`` adds ``a`` to it, whatever the tilt."""
    q = check_pose(pose, "pose")[..., 3:]
    return wrap_angle(2.0 * np.arctan2(q[..., 2], q[..., 3]))


def displacement(before: ArrayLike, after: ArrayLike) -> Float:
    """The planar motion ``[dx, dy, dyaw]`` from the ``before`` to the ``after`` pose,
    expressed in the object's planar frame before the step, ``(..., 3)`` (m, m, rad).

    For poses ``(..., 7)`` (the same shape), with ``psi`` the object's yaw
    (:func:`planar_yaw`): ``[dx, dy] = R(-psi_before) (p_after - p_before)``
    on the x, y of the positions, and ``dyaw = psi_after - psi_before`` wrapped into
    ``(-pi, pi]``. Zero for a pose that did not move; unchanged when both poses undergo the
    same rotation about the world z axis and translation (a rigid motion of the table);
    :func:`apply_displacement` composes it back onto ``before``.
    """
    b = check_pose(before, "before")
    a = check_pose(after, "after")
    if b.shape != a.shape:
        raise InvalidInputError(f"after has shape {a.shape}; expected {b.shape} like before")
    yaw_b, yaw_a = planar_yaw(b), planar_yaw(a)
    c, s = np.cos(yaw_b), np.sin(yaw_b)
    wx, wy = a[..., 0] - b[..., 0], a[..., 1] - b[..., 1]
    out: Float = np.stack([c * wx + s * wy, -s * wx + c * wy, wrap_angle(yaw_a - yaw_b)],
                          axis=-1)
    return out


def apply_displacement(x: ArrayLike, y: ArrayLike, yaw: ArrayLike,
                       moved: ArrayLike) -> Float:
    """The planar pose ``[x, y, yaw] (..., 3)`` reached from ``(x, y, yaw)`` (m, m, rad) by the
    displacement ``moved (..., 3)`` in its frame: the inverse of :func:`displacement`, with the
    yaw wrapped into ``(-pi, pi]``."""
    xs, ys, yaws = (np.asarray(v, dtype=np.float64) for v in (x, y, yaw))
    d = np.asarray(moved, dtype=np.float64)
    c, s = np.cos(yaws), np.sin(yaws)
    out: Float = np.stack([xs + c * d[..., 0] - s * d[..., 1],
                           ys + s * d[..., 0] + c * d[..., 1],
                           wrap_angle(yaws + d[..., 2])], axis=-1)
    return out


_DISPLACEMENT_NAMES = ("dx", "dy", "dyaw")

TIP = Outcome("tip", ("tip",), ("rad",), (_FRAME_WORLD_VERTICAL,))
"""The tip angle (rad), ``k = 1``: what every model learnt before outcomes existed."""
DISPLACEMENT = Outcome("displacement", _DISPLACEMENT_NAMES, ("m", "m", "rad"),
                       (_FRAME_OBJECT_BEFORE,) * 3)
"""The planar motion over one step in the object's frame before it, ``k = 3``."""


def combine(*parts: Outcome) -> Outcome:
    """One outcome of ``parts`` learnt together: their outputs in order, named
    ``"a+b"``; their output names must differ."""
    if not parts:
        raise InvalidInputError("combine() needs at least one outcome")
    return Outcome("+".join(p.name for p in parts),
                   tuple(n for p in parts for n in p.output_names),
                   tuple(u for p in parts for u in p.units),
                   tuple(f for p in parts for f in p.frames))


TIP_DISPLACEMENT = combine(TIP, DISPLACEMENT)
"""The tip angle and the displacement together, ``k = 4`` (``tip, dx, dy, dyaw``)."""

OUTCOMES: dict[str, Outcome] = {o.name: o for o in (TIP, DISPLACEMENT, TIP_DISPLACEMENT)}
"""The outcomes by the names configs use."""
OUTCOME_NAMES: tuple[str, ...] = tuple(OUTCOMES)


def get_outcome(name: object, field: str = "gp.outcome") -> Outcome:
    """The outcome called ``name`` (:data:`OUTCOME_NAMES`); else one InvalidInputError naming
    ``field`` and the value."""
    if isinstance(name, Outcome):
        return name
    if not isinstance(name, str) or name not in OUTCOMES:
        expected = ", ".join(repr(n) for n in OUTCOME_NAMES)
        raise InvalidInputError(f"{field} is {describe(name)}; expected one of {expected}")
    return OUTCOMES[name]
