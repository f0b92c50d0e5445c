"""How per-object predictions become one answer per query: the composition rules.

``max_ucb`` (the paper's): each query takes the object whose upper bound ``mu + beta * sigma``
is largest, the worst case a safe planner must avoid. It is right when every object's model
knows where it has no influence (an interaction radius: 0 mean and 0 variance beyond it);
without one, a far object that has never been touched keeps its prior uncertainty everywhere,
its upper bound is the largest, and it decides the answer at queries it cannot affect.

``nearest``: each query takes the object whose frame origin is nearest to it horizontally (the
object that the end effector would touch first, under the paper's assumption that only the
robot moves the objects). A far, untrained object never decides; the price is that two objects
close together are not both considered at a query between them.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError

__all__ = ["COMPOSITIONS", "Composition", "check_composition", "compose"]

Float = NDArray[np.float64]
Composition = Literal["max_ucb", "nearest"]

COMPOSITIONS: tuple[str, ...] = ("max_ucb", "nearest")
"""The composition rules, the default (the paper's) first."""


def check_composition(value: object) -> Composition:
    """``value`` if it names a rule of :data:`COMPOSITIONS`, else an error naming it."""
    if value not in COMPOSITIONS:
        raise InvalidInputError(
            f"composition must be one of {', '.join(COMPOSITIONS)}; got {value!r}")
    return value  # type: ignore[return-value]  # checked against COMPOSITIONS just above


def compose(rule: Composition, means: Float, variances: Float, beta: float,
            queries_xy: Float, centres_xy: Float) -> tuple[Float, Float, NDArray[np.intp]]:
    """One ``(mean (m,), var (m,), source (m,))`` from per-object ``means, variances (N, m)``.

    Args:
        rule: ``"max_ucb"`` or ``"nearest"`` (see the module docstring).
        beta: the upper bound's multiplier (``max_ucb``).
        queries_xy: ``(m, 2)`` the queries' horizontal positions (m), for ``nearest``.
        centres_xy: ``(N, 2)`` the objects' frame origins (m), for ``nearest``.
    """
    if rule == "max_ucb":
        upper = means + beta * np.sqrt(variances)
        source = np.argmax(upper, axis=0)
    else:
        d2 = ((queries_xy[None, :, 0] - centres_xy[:, 0, None]) ** 2
              + (queries_xy[None, :, 1] - centres_xy[:, 1, None]) ** 2)
        source = np.argmin(d2, axis=0)
    cols = np.arange(means.shape[1])
    return means[source, cols], variances[source, cols], source
