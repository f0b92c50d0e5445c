"""Routes on the planning grid: shortest paths (Dijkstra) and the edges a path checks lazily.

The end effector is a virtual node ``n`` (one past the grid's cells) linked to the cells it can
reach in a straight, checked segment; the reachable set and the paths are Dijkstra's from that
node over the usable edges. Arrays in, arrays out; no model.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import dijkstra

from ocgp.planning.base import BoolArray, FloatArray, IndexArray
from ocgp.planning.grid import PlanningGrid

__all__ = ["cost_to_go", "edge_interior", "path_edge_ids", "path_to", "reachable"]


def reachable(
    grid: PlanningGrid, edge_ok: BoolArray, starts: IndexArray, start_len: FloatArray
) -> tuple[FloatArray, IndexArray]:
    """Route lengths from the end effector over the usable edges.

    Args:
        edge_ok: ``(e,)`` usable grid edges.
        starts: ``(s,)`` cells linked to the end effector (virtual node ``n``).
        start_len: ``(s,)`` the links' lengths (m).

    Returns:
        ``dist (n,)`` (``inf`` where unreachable) and Dijkstra's predecessors ``(n + 1,)``
        (``-9999`` for none), for :func:`path_to`.
    """
    n = grid.n
    extra = (np.full(starts.size, n), starts, start_len)
    graph = grid.graph(edge_ok, grid.edge_len, extra)
    dist, pred = dijkstra(graph, directed=False, indices=n, return_predecessors=True)
    return dist[:n], pred


def cost_to_go(
    grid: PlanningGrid, edge_ok: BoolArray, weights: FloatArray, sources: IndexArray
) -> FloatArray:
    """``(n,)`` least cost from each cell to any of ``sources`` over the usable edges (``inf``
    if none is reachable, or there are no sources), with edge costs ``weights (e,)``."""
    if sources.size == 0:
        return np.full(grid.n, np.inf)
    to_goal: FloatArray = dijkstra(
        grid.graph(edge_ok, weights), directed=False, indices=sources, min_only=True
    )[: grid.n]
    return to_goal


def path_to(pred: IndexArray, cell: int, virtual: int) -> IndexArray:
    """Cells from the first after the virtual start node to ``cell``, via Dijkstra's
    predecessors ``pred``."""
    out = [cell]
    while True:
        p = int(pred[out[-1]])
        if p < 0 or p == virtual:
            break
        out.append(p)
    return np.asarray(out[::-1], dtype=np.intp)


def path_edge_ids(
    grid: PlanningGrid, ee: FloatArray, cells: IndexArray, horizon: float
) -> list[int]:
    """Ids of the edges of the path ``ee -> cells`` that start within ``horizon`` (m, along the
    path) of the end effector: the edges a lazy check samples before the path is taken."""
    pts = grid.points[cells]
    along = np.linalg.norm(pts[0] - ee) + np.concatenate(
        [[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=-1))]
    )
    m = min(int(np.searchsorted(along, horizon, side="right")), len(cells) - 1)
    return [
        grid.edge_index[(int(min(a, b)), int(max(a, b)))]
        for a, b in zip(cells[:m], cells[1 : m + 1], strict=True)
    ]


def edge_interior(
    grid: PlanningGrid, ids: IndexArray, spacing: float
) -> tuple[FloatArray, IndexArray]:
    """Points strictly inside the edges ``ids``, at most ``spacing`` apart (the ends are grid
    nodes, whose values are known already).

    Returns:
        ``points (M, 2)`` and ``owner (M,)``: the position in ``ids`` of each point's edge.
    """
    a, b = grid.points[grid.edge_a[ids]], grid.points[grid.edge_b[ids]]
    counts = np.ceil(grid.edge_len[ids] / spacing).astype(np.intp)
    inner = np.maximum(counts - 1, 0)
    owner: IndexArray = np.repeat(np.arange(ids.size), inner)
    offsets = np.concatenate([[0], np.cumsum(inner)])
    j = np.arange(owner.size) - offsets[owner] + 1
    t = (j / counts[owner])[:, None]
    points: FloatArray = a[owner] + t * (b[owner] - a[owner])
    return points, owner
