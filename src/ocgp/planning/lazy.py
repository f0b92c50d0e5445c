"""Lazy edge checks (as in Lazy PRM) and the episode's memory of the edges that failed them.

The grid only tells that both ends of an edge are safe. Before a path is taken, its edges near
the end effector are sampled at ``segment_spacing``; an edge whose interior is not safe is
blocked for the episode and checked again once the end effector is near it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from ocgp.planning.base import BoolArray, FloatArray
from ocgp.planning.grid import PlanningGrid
from ocgp.planning.routes import edge_interior

__all__ = ["BlockedEdges", "UpperBound"]

UpperBound = Callable[[FloatArray], FloatArray]
"""``xy (m, 2) -> (m,)`` the model's upper bound (radians) at the objects' current poses."""


class BlockedEdges:
    """The ids of the grid edges whose interior failed the check this episode.

    Args:
        grid: the planning grid whose edges are checked.
        spacing: sample spacing (m) along an edge.
        threshold: the upper bound (radians) every sample must stay below.
    """

    def __init__(self, grid: PlanningGrid, spacing: float, threshold: float) -> None:
        self.grid = grid
        self.spacing = spacing
        self.threshold = threshold
        self.ids: set[int] = set()

    def clear(self) -> None:
        """Forget every blocked edge (a new episode)."""
        self.ids = set()

    def __bool__(self) -> bool:
        return bool(self.ids)

    def failing(self, ids: Iterable[int], upper: UpperBound) -> BoolArray:
        """``(len(ids),)`` bool: the edge's interior, sampled at ``spacing``, is not safe."""
        ids_arr = np.asarray(list(ids), dtype=np.intp)
        if ids_arr.size == 0:
            return np.zeros(0, dtype=bool)
        points, owner = edge_interior(self.grid, ids_arr, self.spacing)
        bad = np.zeros(ids_arr.size, dtype=bool)
        if owner.size == 0:
            return bad
        np.logical_or.at(bad, owner, upper(points) >= self.threshold)
        return bad

    def block(self, ids: list[int]) -> None:
        """Remember the edges ``ids`` as failed."""
        self.ids.update(ids)

    def mask(self, edge_ok: BoolArray) -> None:
        """Clear the blocked edges in the ``(e,)`` mask ``edge_ok``, in place."""
        if self.ids:
            edge_ok[np.fromiter(self.ids, dtype=np.intp)] = False

    def recheck(
        self, ee: FloatArray, edge_ok: BoolArray, radius: float, upper: UpperBound
    ) -> None:
        """Forget blocked edges that are now moot (an end unsafe: the grid excludes them
        anyway), and check again those whose midpoint is within ``radius`` of ``ee``."""
        if not self.ids:
            return
        grid = self.grid
        ids = np.fromiter(self.ids, dtype=np.intp)
        ids = ids[edge_ok[ids]]
        mid = 0.5 * (grid.points[grid.edge_a[ids]] + grid.points[grid.edge_b[ids]])
        near = np.linalg.norm(mid - ee, axis=-1) <= radius
        fails = self.failing(ids[near].tolist(), upper)
        self.ids = set(ids[~near].tolist()) | set(ids[near][fails].tolist())
