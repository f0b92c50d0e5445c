"""A regular grid over the workspace, its 8-connected graph, and segment sampling.

The grid is built once per planner; each decision only masks nodes (safe / possibly safe) and
re-weights edges, so the graph topology (edge list, corner cells of diagonal edges) is reused.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse import csr_matrix

from ocgp.errors import InvalidInputError
from ocgp.geometry import Workspace
from ocgp.planning.base import BoolArray, FloatArray, IndexArray

__all__ = ["PlanningGrid", "segment_max", "sample_segments"]


class PlanningGrid:
    """``nx * ny`` points covering ``workspace`` (edges included), at most ``max_points`` of them.

    Node ``k = iy * nx + ix`` sits at ``(xs[ix], ys[iy])``. If ``resolution`` would give more than
    ``max_points`` nodes it is coarsened until it does not; ``resolution`` is then the actual
    (largest) spacing.

    Attributes:
        points: ``(n, 2)`` node coordinates.
        edge_a, edge_b: ``(e,)`` node indices of the 8-neighbour edges (each edge once).
        edge_len: ``(e,)`` edge lengths in metres.
        corner_a, corner_b: ``(e,)`` for a diagonal edge the two cells it cuts between, ``-1``
            for axis-aligned edges. A diagonal edge is usable only if both corners are.
        edge_index: ``{(a, b): edge id}`` for the node pair ``a < b`` of every edge.
    """

    def __init__(self, workspace: Workspace, resolution: float, max_points: int) -> None:
        width, height = workspace.size
        if max_points < 4:
            raise InvalidInputError(f"max_points must be >= 4; got {max_points}")
        res = float(resolution)
        while True:
            nx = max(2, int(math.ceil(width / res - 1e-9)) + 1)
            ny = max(2, int(math.ceil(height / res - 1e-9)) + 1)
            if nx * ny <= max_points:
                break
            res *= 1.05
        self.workspace = workspace
        self.nx, self.ny = nx, ny
        self.xs: FloatArray = np.linspace(workspace.x_min, workspace.x_max, nx)
        self.ys: FloatArray = np.linspace(workspace.y_min, workspace.y_max, ny)
        self.dx = float(self.xs[1] - self.xs[0])
        self.dy = float(self.ys[1] - self.ys[0])
        self.resolution = max(self.dx, self.dy)
        gx, gy = np.meshgrid(self.xs, self.ys)  # (ny, nx)
        self.points: FloatArray = np.stack([gx.ravel(), gy.ravel()], axis=-1)
        self.n = nx * ny
        self._build_edges()

    def _build_edges(self) -> None:
        """The 8-neighbour edge list, each edge's corner cells, lengths and index by node pair."""
        nx, ny = self.nx, self.ny
        idx = np.arange(self.n).reshape(ny, nx)
        a_parts: list[IndexArray] = []
        b_parts: list[IndexArray] = []
        ca_parts: list[IndexArray] = []
        cb_parts: list[IndexArray] = []
        # Offsets (dy, dx): right, up, up-right, up-left; together every 8-neighbour pair once.
        for oy, ox in ((0, 1), (1, 0), (1, 1), (1, -1)):
            ys = slice(0, ny - oy)
            xs = slice(max(0, -ox), nx - max(0, ox))
            a = idx[ys, xs]
            b = idx[oy:ny, max(0, ox) : nx - max(0, -ox)] if oy else idx[ys, ox:]
            a_parts.append(a.ravel())
            b_parts.append(b.ravel())
            if oy and ox:
                # The two cells sharing the square crossed by the diagonal a-b.
                ca_parts.append((a + ox).ravel())
                cb_parts.append((a + oy * nx).ravel())
            else:
                ca_parts.append(np.full(a.size, -1))
                cb_parts.append(np.full(a.size, -1))
        self.edge_a: IndexArray = np.concatenate(a_parts)
        self.edge_b: IndexArray = np.concatenate(b_parts)
        self.corner_a: IndexArray = np.concatenate(ca_parts)
        self.corner_b: IndexArray = np.concatenate(cb_parts)
        self.edge_len: FloatArray = np.linalg.norm(
            self.points[self.edge_a] - self.points[self.edge_b], axis=-1
        )
        self._diag = self.corner_a >= 0
        self.edge_index: dict[tuple[int, int], int] = {
            (int(min(a, b)), int(max(a, b))): i
            for i, (a, b) in enumerate(zip(self.edge_a, self.edge_b, strict=True))
        }

    def edge_mask(self, node_ok: BoolArray) -> BoolArray:
        """``(e,)`` bool: both ends usable and, for a diagonal, both corner cells too."""
        ok = node_ok[self.edge_a] & node_ok[self.edge_b]
        corners = np.ones_like(ok)
        d = self._diag
        corners[d] = node_ok[self.corner_a[d]] & node_ok[self.corner_b[d]]
        mask: BoolArray = ok & corners
        return mask

    def graph(
        self,
        edge_ok: BoolArray,
        weights: FloatArray,
        extra: tuple[IndexArray, IndexArray, FloatArray] | None = None,
    ) -> csr_matrix:
        """Sparse ``(n + 1, n + 1)`` graph of the usable edges (node ``n`` is a virtual node).

        ``extra = (a, b, w)`` adds edges, typically from the virtual node to the cells the end
        effector can reach in a straight, checked segment. Use with ``directed=False``.
        """
        a, b, w = self.edge_a[edge_ok], self.edge_b[edge_ok], weights[edge_ok]
        if extra is not None:
            a = np.concatenate([a, extra[0]])
            b = np.concatenate([b, extra[1]])
            w = np.concatenate([w, extra[2]])
        # csgraph drops zero weights as non-edges; a tiny floor keeps coincident nodes linked.
        w = np.maximum(w, 1e-12)
        size = self.n + 1
        return csr_matrix((w, (a, b)), shape=(size, size))

    def cells_within(self, xy: FloatArray, radius: float) -> IndexArray:
        """Indices of the nodes within ``radius`` of ``xy`` (searched in the local window only)."""
        ws = self.workspace
        ix0 = int(max(0, math.floor((xy[0] - radius - ws.x_min) / self.dx)))
        ix1 = int(min(self.nx - 1, math.ceil((xy[0] + radius - ws.x_min) / self.dx)))
        iy0 = int(max(0, math.floor((xy[1] - radius - ws.y_min) / self.dy)))
        iy1 = int(min(self.ny - 1, math.ceil((xy[1] + radius - ws.y_min) / self.dy)))
        if ix0 > ix1 or iy0 > iy1:
            return np.zeros(0, dtype=np.intp)
        iy, ix = np.meshgrid(np.arange(iy0, iy1 + 1), np.arange(ix0, ix1 + 1), indexing="ij")
        cand = (iy * self.nx + ix).ravel()
        d = np.linalg.norm(self.points[cand] - xy, axis=-1)
        within: IndexArray = cand[d <= radius]
        return within

    def reshape(self, values: ArrayLike) -> np.ndarray:
        """``(n,)`` node values as a ``(ny, nx)`` image (row = y index); the dtype is kept."""
        return np.asarray(values).reshape(self.ny, self.nx)


def sample_segments(
    start: FloatArray, ends: ArrayLike, spacing: float
) -> tuple[FloatArray, IndexArray]:
    """Points along the straight segments ``start -> ends[k]`` at most ``spacing`` apart.

    The start itself is excluded (the end effector is already there) and every end is included.

    Returns:
        points ``(M, 2)`` and ``offsets (k + 1,)``: segment ``k`` owns
        ``points[offsets[k]:offsets[k + 1]]``, always at least one point.
    """
    tips = np.asarray(ends, dtype=np.float64).reshape(-1, 2)
    lengths = np.linalg.norm(tips - start, axis=-1)
    counts = np.maximum(1, np.ceil(lengths / spacing - 1e-9).astype(np.intp))
    offsets: IndexArray = np.concatenate([[0], np.cumsum(counts)])
    seg = np.repeat(np.arange(len(tips)), counts)
    # t = j / count for j = 1..count within each segment.
    j = np.arange(offsets[-1]) - offsets[seg] + 1
    t = j / counts[seg]
    points: FloatArray = start + t[:, None] * (tips[seg] - start)
    return points, offsets


def segment_max(values: FloatArray, offsets: IndexArray) -> FloatArray:
    """``(k,)`` maximum of ``values`` over each segment's points (see :func:`sample_segments`)."""
    if len(offsets) <= 1:
        return np.zeros(0)
    out: FloatArray = np.maximum.reduceat(values, offsets[:-1])
    return out
