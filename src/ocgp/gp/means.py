"""Prior means of the GP: zero (the paper's naive prior), a constant, or any callable.

A prior mean maps inputs ``X (n, d)`` to ``m(X) (n,)``; the GP learns the residual
``y - m(X)``. The two dataclasses here are the ones a saved GP can write down; any other
callable must be passed again when a GP is loaded.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["ConstantMean", "PriorMean", "ZeroMean"]

PriorMean = Callable[[NDArray[np.float64]], NDArray[np.float64]]
"""A prior mean: inputs ``(n, d)`` to means ``(n,)``."""


@dataclass(frozen=True)
class ZeroMean:
    """The paper's naive prior ``mu_p(x) = 0``: the robot moves without affecting the object."""

    def __call__(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.zeros(X.shape[0])


@dataclass(frozen=True)
class ConstantMean:
    """A constant prior mean ``mu_p(x) = value``; serialisable, unlike an arbitrary callable."""

    value: float

    def __call__(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.full(X.shape[0], float(self.value))
