"""Locality in batched prediction: only training (or support) points within a cut-off distance
of a query contribute to it.

:func:`cutoff_radius` finds, for a kernel that decays with distance, the radius beyond which
``|k(x, x')|`` stays below a tolerance. It probes the kernel along every coordinate axis and
every diagonal direction on a geometric grid of radii (1e-9 to 1e9 input units), which is
exact for stationary kernels of a (scaled) distance, with or without ARD, and for their sums,
products and scales; a kernel that does not decay (a constant part) has no radius (None),
and callers then predict densely.

:class:`NeighbourIndex` holds a KD-tree (:class:`scipy.spatial.cKDTree`) over the points and
answers which queries have any point within the radius (the others get the prior exactly up
to the tolerance) and, for queries grouped into cells of the input space, which points lie
within the radius of a cell. The tolerance is chosen by the callers so that what is dropped
changes a mean or a variance by far less than 1e-9 (see ``docs/bounded_gp.md``).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ocgp.gp.kernels import Kernel

__all__ = ["NeighbourIndex", "cutoff_radius", "kernel_tolerance"]

Float = NDArray[np.float64]
Int = NDArray[np.intp]

_RADII = np.geomspace(1e-9, 1e9, 721)  # probe radii, ratio 1.06 between neighbours
_MAX_DIAGONAL_DIM = 4  # beyond this many input dims, probe the axes only


def kernel_tolerance(kernel: Kernel, noise_variance: float, points: int) -> float:
    """The kernel value below which a point may be dropped from a prediction over ``points``
    training or support points: ``1e-11 * noise_variance / (variance * points)`` times the
    kernel variance. Dropping a set ``F`` of points changes a mean ``k^T alpha`` by at most
    ``|k_F| |alpha|_1`` and a variance ``k^T K_y^{-1} k`` by at most about
    ``2 |k_F| |k| / noise_variance``; with ``|k| <= sqrt(points) variance`` both stay below
    about 1e-11 for the targets and scales of this project (checked in the tests to 1e-9)."""
    var = kernel.variance
    return 1e-11 * var * min(1.0, noise_variance / (var * max(points, 1)))


def cutoff_radius(kernel: Kernel, d: int, tolerance: float) -> float | None:
    """Smallest probed radius beyond which ``|k(0, r u)| <= tolerance`` along every probed
    direction ``u`` (axes and diagonals), or None when the kernel never falls that low."""
    directions = [np.eye(d)[j] for j in range(d)]
    if d <= _MAX_DIAGONAL_DIM:
        for signs in itertools.product((1.0, -1.0), repeat=d):
            if signs[0] > 0 and d > 1:
                directions.append(np.array(signs) / math.sqrt(d))
    origin = np.zeros((1, d))
    radius = 0.0
    for u in directions:
        values = np.abs(kernel(origin, _RADII[:, None] * u[None, :])[0])
        above = np.nonzero(values > tolerance)[0]
        if above.size == 0:
            continue
        last = int(above[-1])
        if last + 1 >= _RADII.size:
            return None
        radius = max(radius, float(_RADII[last + 1]))
    return radius


class NeighbourIndex:
    """A KD-tree over ``points (n, d)`` with a cut-off ``radius``.

    Args:
        points: the training or support inputs (copied by the tree).
        radius: the cut-off distance (input units).
    """

    def __init__(self, points: Float, radius: float) -> None:
        self.radius = float(radius)
        self.tree = cKDTree(points)

    def near(self, X: Float) -> NDArray[np.bool_]:
        """Which queries ``X (m, d)`` have a point within the radius ``(m,)``."""
        dist, _ = self.tree.query(X, k=1, distance_upper_bound=self.radius)
        out: NDArray[np.bool_] = np.isfinite(dist)
        return out

    def cells(self, X: Float, target: int = 64) -> list[tuple[Int, Int]]:
        """Queries ``X (m, d)`` grouped into cells of side about the radius / 2 (at most
        ``target`` cells along the widest axis), each with the points within the radius of
        any of its queries: ``[(query indices, point indices), ...]``, sorted indices."""
        if X.shape[0] == 0:
            return []
        lo = X.min(axis=0)
        span = float(np.max(X.max(axis=0) - lo))
        side = max(self.radius / 2.0, span / target, 1e-12)
        keys = np.floor((X - lo) / side).astype(np.int64)
        _, inverse = np.unique(keys, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        order = np.argsort(inverse, kind="stable")
        bounds = np.flatnonzero(np.diff(inverse[order])) + 1
        out: list[tuple[Int, Int]] = []
        for queries in np.split(order, bounds):
            cell = X[queries]
            centre = 0.5 * (cell.min(axis=0) + cell.max(axis=0))
            reach = self.radius + float(np.max(np.linalg.norm(cell - centre, axis=1)))
            points = np.asarray(self.tree.query_ball_point(centre, reach), dtype=np.intp)
            if points.size:
                out.append((queries, np.sort(points)))
        return out
