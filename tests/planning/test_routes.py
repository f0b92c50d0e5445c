"""Routes on a 4 x 3 grid: reachability from the virtual end-effector node, cost-to-go,
paths from predecessors, the edges a lazy check samples, and their interior points."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.planning import PlanningGrid, Workspace
from ocgp.planning.routes import cost_to_go, edge_interior, path_edge_ids, path_to, reachable


def small_grid() -> PlanningGrid:
    """4 x 3 nodes at x in {0, .1, .2, .3}, y in {0, .1, .2}; node k = iy * 4 + ix."""
    return PlanningGrid(Workspace(0.0, 0.3, 0.0, 0.2), 0.1, 100)


def test_reachable_and_path_from_the_end_effector():
    grid = small_grid()
    ok = grid.edge_mask(np.ones(grid.n, dtype=bool))
    dist, pred = reachable(grid, ok, np.array([0]), np.array([0.05]))
    assert dist.shape == (grid.n,) and pred.shape == (grid.n + 1,)
    assert dist[3] == pytest.approx(0.05 + 0.3)
    assert dist[11] == pytest.approx(0.05 + 0.2 * np.sqrt(2) + 0.1)
    cells = path_to(pred, 3, grid.n)
    assert cells.tolist() == [0, 1, 2, 3]
    assert path_to(pred, 0, grid.n).tolist() == [0]


def test_unsafe_cells_cut_the_graph():
    grid = small_grid()
    safe = np.ones(grid.n, dtype=bool)
    safe[[1, 5, 9]] = False  # a wall at x = 0.1
    dist, _ = reachable(grid, grid.edge_mask(safe), np.array([0]), np.array([0.0]))
    reach = np.isfinite(dist)
    assert reach.tolist() == [k % 4 == 0 for k in range(grid.n)]


def test_cost_to_go_to_the_nearest_source():
    grid = small_grid()
    ok = grid.edge_mask(np.ones(grid.n, dtype=bool))
    top = np.array([8, 9, 10, 11])
    assert cost_to_go(grid, ok, grid.edge_len, top) == pytest.approx(
        np.repeat([0.2, 0.1, 0.0], 4)
    )
    assert np.all(np.isinf(cost_to_go(grid, ok, grid.edge_len, np.zeros(0, dtype=np.intp))))
    assert cost_to_go(grid, ok, 2.0 * grid.edge_len, top)[0] == pytest.approx(0.4)


def test_path_edge_ids_stop_at_the_horizon():
    grid = small_grid()
    cells = np.array([0, 1, 2, 3])
    ee = np.array([0.0, 0.0])
    ids = path_edge_ids(grid, ee, cells, horizon=0.15)
    # Edges 0-1 and 1-2 start within 0.15 m along the path; 2-3 starts at 0.2 m.
    pairs = [(int(grid.edge_a[i]), int(grid.edge_b[i])) for i in ids]
    assert pairs == [(0, 1), (1, 2)]
    assert len(path_edge_ids(grid, ee, cells, horizon=10.0)) == 3
    assert path_edge_ids(grid, ee, np.array([2]), horizon=10.0) == []


def test_edge_interior_samples_strictly_inside_each_edge():
    grid = small_grid()
    e01 = grid.edge_index[(0, 1)]
    e05 = grid.edge_index[(0, 5)]
    pts, owner = edge_interior(grid, np.array([e01, e05]), spacing=0.03)
    # 0.1 m at 0.03 m: 4 pieces, 3 interior points; the diagonal 0.141 m: 5 pieces, 4 points.
    assert owner.tolist() == [0, 0, 0, 1, 1, 1, 1]
    assert pts[:3] == pytest.approx(np.array([[0.025, 0.0], [0.05, 0.0], [0.075, 0.0]]))
    assert pts[3:, 0] == pytest.approx(pts[3:, 1])
    coarse, none = edge_interior(grid, np.array([e01]), spacing=0.5)
    assert coarse.shape == (0, 2) and none.size == 0
