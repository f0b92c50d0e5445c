"""What a model's GP outputs are, and how its inputs and outputs are mapped to the
fundamental domain of an object's symmetry and back.

:class:`OutcomeMap` is the one place the models turn an :class:`~ocgp.geometry.outcomes.Outcome`
into GP targets: one output (``k = 1``, the tip angle) keeps the targets ``(n,)`` and every
number as it always was; ``k > 1`` makes them ``(n, k)`` for one multi-output GP
(:mod:`ocgp.gp.outputs`: one kernel, one shared factor).

Symmetry (``symmetry = True``): an object unchanged by a rotation ``g`` about its z axis
(:class:`~ocgp.geometry.symmetry.Symmetry`) responds to a robot at ``g p`` (its own frame) as
to one at ``p``, turned by ``g``: the tip angle is the same, the displacement ``(dx, dy)`` is
turned by ``g`` and ``dyaw`` is the same (a rotation keeps the sense of a turn). So the input's
planar position is reduced to the fundamental domain, ``p' = R(-theta) p``
(:meth:`~ocgp.geometry.symmetry.Symmetry.reduce`), the learnt ``(dx, dy)`` is turned the same
way, ``d' = R(-theta) d``, and a prediction made in the reduced frame is turned back,
``d = R(theta) d'``, its variances with it (``var dx = c^2 var dx' + s^2 var dy'``, the outputs
being independent given the data). ``theta`` is a multiple of 90 degrees for C2 and C4 (exact:
cosines and sines of 0 and +/-1) and the polar angle of ``p`` for the axial group. With
action inputs (``actions``, :mod:`ocgp.models.actions`) the input's last two entries are the
push direction in the object's plane, turned by the same ``-theta`` (the group element acts on
the whole configuration, robot and push together).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry.outcomes import TIP, Outcome, get_outcome
from ocgp.geometry.shapes import Shape
from ocgp.geometry.symmetry import Symmetry

__all__ = ["SYMMETRIC_FEATURES", "OutcomeMap", "check_targets", "outcome_names"]

Float = NDArray[np.float64]

SYMMETRIC_FEATURES = ("xy", "xyz")
"""Feature maps whose first two inputs are the robot's planar position in the object's frame,
the ones a symmetry can reduce."""

_QUARTER = 0.5 * math.pi


def check_targets(value: ArrayLike, m: int, k: int, name: str = "y") -> Float:
    """``value`` as ``m`` rows of ``k`` finite targets: ``(m,)`` for ``k = 1`` (as
    :func:`~ocgp.models.inputs.check_angles`), ``(m, k)`` otherwise."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} is not numeric: {describe(value)}") from None
    want = (m,) if k == 1 else (m, k)
    if k == 1:
        arr = np.atleast_1d(arr).reshape(-1)
    elif arr.size == m * k:
        arr = arr.reshape(want)
    if arr.shape != want or not np.all(np.isfinite(arr)):
        raise InvalidInputError(
            f"{name} must be {m} x {k} finite target(s) (one row of {k} per point); got "
            f"{describe(value)}")
    return arr


class OutcomeMap:
    """A model's outputs (an :class:`Outcome`) and, with ``symmetry``, the reduction of its
    inputs and outputs to the fundamental domain of ``shape``'s rotation group.

    Args:
        outcome: the outcome (or its name, ``gp.outcome``).
        features: the model's feature map (symmetry needs ``"xy"`` or ``"xyz"``).
        shape: the object's shape; None is the bottle cylinder (axial symmetry).
        symmetry: reduce inputs (and turn the displacement outputs) by the shape's group.
        actions: the inputs end with a planar push direction (``gp.action_inputs``), which
            the reduction turns with the position.
    """

    def __init__(self, outcome: Outcome | str = TIP, features: str = "xy",
                 shape: Shape | None = None, symmetry: bool = False,
                 actions: bool = False) -> None:
        self.outcome = get_outcome(outcome, "outcome")
        if not isinstance(symmetry, bool):
            raise InvalidInputError(f"symmetry must be true or false; got {describe(symmetry)}")
        if symmetry and features not in SYMMETRIC_FEATURES:
            raise InvalidInputError(
                f"symmetry needs features 'xy' or 'xyz' (a planar position to reduce); got "
                f"features={features!r}")
        self.symmetry = symmetry
        self.actions = bool(actions)
        self.group = Symmetry("axial") if shape is None else shape.symmetry
        names = self.outcome.output_names
        self._planar = (names.index("dx"), names.index("dy")) if "dx" in names else None

    @property
    def k(self) -> int:
        """The number of GP outputs."""
        return self.outcome.dim

    @property
    def names(self) -> tuple[str, ...]:
        """Each output's name, ``(k,)``."""
        return self.outcome.output_names

    @property
    def has_tip(self) -> bool:
        """Whether one output is the tip angle (what the planners' ``predict`` answers)."""
        return "tip" in self.names

    @property
    def active(self) -> bool:
        """Whether inputs are reduced (``symmetry`` on and a group other than ``none``)."""
        return self.symmetry and self.group.kind != "none"

    def zeros(self, m: int) -> Float:
        """``m`` known-zero targets: ``(m,)``, or ``(m, k)``."""
        return np.zeros(m) if self.k == 1 else np.zeros((m, self.k))

    def targets(self, value: ArrayLike, m: int, name: str = "y") -> Float:
        """:func:`check_targets` for this outcome."""
        return check_targets(value, m, self.k, name)

    def tip_column(self, targets: Float) -> Float:
        """The tip angles ``(m,)`` of targets ``(m,)`` / ``(m, k)`` (zeros without a tip
        output: the regime angle of the angle noise is then the object's tilt alone)."""
        if self.k == 1:
            return targets if self.has_tip else np.zeros(targets.shape[0])
        if not self.has_tip:
            return np.zeros(targets.shape[0])
        out: Float = targets[:, self.names.index("tip")]
        return out

    def tip(self, mean: Float, var: Float, what: str = "this model") -> tuple[Float, Float]:
        """The tip output ``(m,)`` of a prediction (the planners' answer); one line when the
        outcome has none."""
        if self.k == 1 and self.has_tip:
            return mean, var
        if not self.has_tip:
            raise InvalidInputError(
                f"{what} learns {self.outcome.name!r}, which has no tip output; use "
                "predict_outcome for its outputs")
        j = self.names.index("tip")
        return np.ascontiguousarray(mean[:, j]), np.ascontiguousarray(var[:, j])

    # ------------------------------------------------------------------ symmetry
    def reduce(self, X: Float) -> tuple[Float, Float | None]:
        """Inputs ``(m, d)`` with their planar position reduced, and the turn ``theta (m,)``
        (rad) each was reduced by (``p' = R(-theta) p``); ``(X, None)`` when not active."""
        if not self.active or X.shape[0] == 0:
            return X, None
        planar = X[:, :2]
        reduced = self.group.reduce(planar)
        out = X.copy()
        out[:, :2] = reduced
        theta = np.arctan2(planar[:, 1], planar[:, 0]) - np.arctan2(reduced[:, 1],
                                                                    reduced[:, 0])
        if self.group.kind != "axial":
            theta = _QUARTER * np.rint(theta / _QUARTER)
        if self.actions:  # the push direction turns with the position: u' = R(-theta) u
            c, s = self._turn(theta)
            ux, uy = X[:, -2], X[:, -1]
            out[:, -2], out[:, -1] = c * ux + s * uy, -s * ux + c * uy
        return out, theta

    def _turn(self, theta: Float) -> tuple[Float, Float]:
        c, s = np.cos(theta), np.sin(theta)
        if self.group.kind != "axial":  # exact quarter turns
            c, s = np.rint(c), np.rint(s)
        return c, s

    def to_reduced(self, targets: Float, theta: Float | None) -> Float:
        """Targets ``(m, k)`` seen in the reduced frame: ``(dx, dy)`` turned by ``-theta``."""
        if theta is None or self._planar is None:
            return targets
        i, j = self._planar
        c, s = self._turn(theta)
        out = targets.copy()
        out[:, i] = c * targets[:, i] + s * targets[:, j]
        out[:, j] = -s * targets[:, i] + c * targets[:, j]
        return out

    def from_reduced(self, mean: Float, var: Float,
                     theta: Float | None) -> tuple[Float, Float]:
        """A prediction ``(m, k)`` made in the reduced frame, turned back by ``theta``: the
        mean's ``(dx, dy)`` by ``R(theta)``, their variances as independent outputs'."""
        if theta is None or self._planar is None:
            return mean, var
        i, j = self._planar
        c, s = self._turn(theta)
        m_out, v_out = mean.copy(), var.copy()
        m_out[:, i] = c * mean[:, i] - s * mean[:, j]
        m_out[:, j] = s * mean[:, i] + c * mean[:, j]
        v_out[:, i] = c**2 * var[:, i] + s**2 * var[:, j]
        v_out[:, j] = s**2 * var[:, i] + c**2 * var[:, j]
        return m_out, v_out


def outcome_names(outcome: Outcome | str, n_objects: int) -> tuple[str, ...]:
    """The full-state GP's outputs for ``n_objects``: the scene's largest tip angle
    (``"tip"``) if the outcome has it, then each object's displacement outputs, suffixed by
    the object's index (``"dx[0]"``, ...), one object after the other."""
    out = get_outcome(outcome, "outcome")
    names: list[str] = ["tip"] if "tip" in out.output_names else []
    per_object: Sequence[str] = [n for n in out.output_names if n != "tip"]
    for i in range(n_objects):
        names.extend(f"{n}[{i}]" for n in per_object)
    return tuple(names)
