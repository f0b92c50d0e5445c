"""A regular grid over the workspace, its 8-connected graph, and segment sampling.

The grid is built once per planner; each decision only masks nodes (safe / possibly safe) and
re-weights edges, so the graph topology (edge list, corner cells of diagonal edges) is reused.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix

from ocgp.errors import InvalidInputError
from ocgp.planning.regions import Workspace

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
        self.xs = np.linspace(workspace.xmin, workspace.xmax, nx)
        self.ys = np.linspace(workspace.ymin, workspace.ymax, ny)
        self.dx = float(self.xs[1] - self.xs[0])
        self.dy = float(self.ys[1] - self.ys[0])
        self.resolution = max(self.dx, self.dy)
        gx, gy = np.meshgrid(self.xs, self.ys)  # (ny, nx)
        self.points = np.stack([gx.ravel(), gy.ravel()], axis=-1)
        self.n = nx * ny
        self._build_edges()

    def _build_edges(self) -> None:
        nx, ny = self.nx, self.ny
        idx = np.arange(self.n).reshape(ny, nx)
        a_parts, b_parts, ca_parts, cb_parts = [], [], [], []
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
        self.edge_a = np.concatenate(a_parts)
        self.edge_b = np.concatenate(b_parts)
        self.corner_a = np.concatenate(ca_parts)
        self.corner_b = np.concatenate(cb_parts)
        self.edge_len = np.linalg.norm(self.points[self.edge_a] - self.points[self.edge_b], axis=-1)
        self._diag = self.corner_a >= 0

    def edge_mask(self, node_ok: np.ndarray) -> np.ndarray:
        """``(e,)`` bool: both ends usable and, for a diagonal, both corner cells too."""
        ok = node_ok[self.edge_a] & node_ok[self.edge_b]
        corners = np.ones_like(ok)
        d = self._diag
        corners[d] = node_ok[self.corner_a[d]] & node_ok[self.corner_b[d]]
        return ok & corners

    def graph(
        self,
        edge_ok: np.ndarray,
        weights: np.ndarray,
        extra: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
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

    def cells_within(self, xy: np.ndarray, radius: float) -> np.ndarray:
        """Indices of the nodes within ``radius`` of ``xy`` (searched in the local window only)."""
        ws = self.workspace
        ix0 = int(max(0, math.floor((xy[0] - radius - ws.xmin) / self.dx)))
        ix1 = int(min(self.nx - 1, math.ceil((xy[0] + radius - ws.xmin) / self.dx)))
        iy0 = int(max(0, math.floor((xy[1] - radius - ws.ymin) / self.dy)))
        iy1 = int(min(self.ny - 1, math.ceil((xy[1] + radius - ws.ymin) / self.dy)))
        if ix0 > ix1 or iy0 > iy1:
            return np.zeros(0, dtype=np.intp)
        iy, ix = np.meshgrid(np.arange(iy0, iy1 + 1), np.arange(ix0, ix1 + 1), indexing="ij")
        cand = (iy * self.nx + ix).ravel()
        d = np.linalg.norm(self.points[cand] - xy, axis=-1)
        return cand[d <= radius]

    def reshape(self, values: np.ndarray) -> np.ndarray:
        """``(n,)`` node values as a ``(ny, nx)`` image (row = y index)."""
        return np.asarray(values).reshape(self.ny, self.nx)


def sample_segments(
    start: np.ndarray, ends: np.ndarray, spacing: float
) -> tuple[np.ndarray, np.ndarray]:
    """Points along the straight segments ``start -> ends[k]`` at most ``spacing`` apart.

    The start itself is excluded (the end effector is already there) and every end is included.

    Returns:
        points ``(M, 2)`` and ``offsets (k + 1,)``: segment ``k`` owns
        ``points[offsets[k]:offsets[k + 1]]``, always at least one point.
    """
    ends = np.asarray(ends, dtype=np.float64).reshape(-1, 2)
    lengths = np.linalg.norm(ends - start, axis=-1)
    counts = np.maximum(1, np.ceil(lengths / spacing - 1e-9).astype(np.intp))
    offsets = np.concatenate([[0], np.cumsum(counts)])
    seg = np.repeat(np.arange(len(ends)), counts)
    # t = j / count for j = 1..count within each segment.
    j = np.arange(offsets[-1]) - offsets[seg] + 1
    t = j / counts[seg]
    points = start + t[:, None] * (ends[seg] - start)
    return points, offsets


def segment_max(values: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """``(k,)`` maximum of ``values`` over each segment's points (see :func:`sample_segments`)."""
    if len(offsets) <= 1:
        return np.zeros(0)
    return np.maximum.reduceat(values, offsets[:-1])
