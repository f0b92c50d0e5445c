"""Lazy edge checks: which edges fail, and what the episode remembers of them."""

from __future__ import annotations

import numpy as np

from ocgp.planning import PlanningGrid, Workspace
from ocgp.planning.lazy import BlockedEdges

H = 0.2


def small_grid() -> PlanningGrid:
    """4 x 3 nodes at x in {0, .1, .2, .3}, y in {0, .1, .2}; node k = iy * 4 + ix."""
    return PlanningGrid(Workspace(0.0, 0.3, 0.0, 0.2), 0.1, 100)


def ridge(xy: np.ndarray) -> np.ndarray:
    """Upper bound 1 rad in a 1 cm band around x = 0.15 on the bottom row, 0 elsewhere."""
    return np.where((np.abs(xy[:, 0] - 0.15) < 0.01) & (xy[:, 1] < 0.05), 1.0, 0.0)


def test_failing_finds_the_edges_whose_interior_is_unsafe():
    grid = small_grid()
    blocked = BlockedEdges(grid, spacing=0.005, threshold=H)
    ids = [grid.edge_index[(0, 1)], grid.edge_index[(1, 2)], grid.edge_index[(5, 6)]]
    assert blocked.failing(ids, ridge).tolist() == [False, True, False]
    assert blocked.failing([], ridge).shape == (0,)
    calls = []
    coarse = BlockedEdges(grid, spacing=1.0, threshold=H)  # no interior point: no query
    assert coarse.failing(ids, lambda xy: calls.append(xy) or ridge(xy)).tolist() == [False] * 3
    assert calls == []


def test_blocked_edges_are_masked_rechecked_and_forgotten():
    grid = small_grid()
    blocked = BlockedEdges(grid, spacing=0.005, threshold=H)
    assert not blocked
    e12, e89 = grid.edge_index[(1, 2)], grid.edge_index[(8, 9)]
    blocked.block([e12, e89])
    assert blocked
    ok = np.ones(len(grid.edge_a), dtype=bool)
    blocked.mask(ok)
    assert not ok[e12] and not ok[e89] and ok.sum() == len(ok) - 2
    # Near the end effector e12 is checked again (still failing); e89 is far and kept unchecked.
    ee = np.array([0.15, 0.0])
    all_ok = np.ones(len(grid.edge_a), dtype=bool)
    blocked.recheck(ee, all_ok, radius=0.05, upper=ridge)
    assert blocked.ids == {e12, e89}
    # The ridge is gone: e12 passes and is forgotten.
    blocked.recheck(ee, all_ok, radius=0.05, upper=lambda xy: np.zeros(len(xy)))
    assert blocked.ids == {e89}
    # An edge with an unsafe end is moot: the grid excludes it anyway.
    no_e89 = all_ok.copy()
    no_e89[e89] = False
    blocked.recheck(ee, no_e89, radius=0.05, upper=ridge)
    assert blocked.ids == set()
    blocked.block([e12])
    blocked.clear()
    assert not blocked
