"""Locality in batched prediction: only training (or support) points within a cut-off distance
of a query contribute to it.

:func:`cutoff_radius` finds, for a kernel that decays with distance, the radius beyond which
``|k(x, x')|`` stays below a tolerance. It probes the kernel along every coordinate axis and
every diagonal direction on a geometric grid of radii (1e-9 to 1e9 input units), which is
exact for stationary kernels of a (scaled) distance, with or without ARD, and for their sums,
products and scales; a kernel that does not decay (a constant part) has no radius (None),
and callers then predict densely.

:func:`cached_cutoff_radius` gives the same radius, bit for bit, without probing again each
time the tolerance changes (it does with every added point, :func:`kernel_tolerance`). The
probes depend on the kernel and ``d`` only; the tolerance only picks where along them the
kernel last exceeds it. So the probes are made once per kernel (its saved description and
``theta``) and ``d`` and reduced to :func:`decay_profile`, ``S[i]``, the largest ``|k|`` of
any probed direction at the ``i``-th probe radius or beyond. ``S`` does not increase, and
``S[i] > tol`` exactly when some direction exceeds ``tol`` at radius ``i`` or beyond, so the
number ``c`` of ``i`` with ``S[i] > tol`` is one more than the last probe any direction
exceeds ``tol`` at: the radius is probe ``c`` (0 when ``c = 0``, None when ``c`` is the
number of probes), which is what the direct search returns (NaN values count as below, as
there). The last 256 profiles are kept (6 kB each).

:class:`NeighbourIndex` answers which queries have any point within the radius (the others get
the prior exactly up to the tolerance) and, for queries grouped into cells of the input space,
which points lie within the radius of a cell. The tolerance is chosen by the callers so that
what is dropped changes a mean or a variance by far less than 1e-9 (see
``docs/bounded_gp.md``). Its answers are those of a KD-tree (:class:`scipy.spatial.cKDTree`)
over the points, whatever the dimension; see :class:`NeighbourIndex` for how it avoids
building that tree in many dimensions.
"""

from __future__ import annotations

import itertools
import math
import threading
from collections import OrderedDict

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ocgp.gp.kernels import Kernel

__all__ = ["NeighbourIndex", "cached_cutoff_radius", "cutoff_radius", "decay_profile",
           "kernel_tolerance", "radius_from_profile"]

Float = NDArray[np.float64]
Int = NDArray[np.intp]

_RADII = np.geomspace(1e-9, 1e9, 721)  # probe radii, ratio 1.06 between neighbours
_MAX_DIAGONAL_DIM = 4  # beyond this many input dims, probe the axes only
_PROFILE_MEMO = 256  # decay profiles kept by cached_cutoff_radius

_TREE_MAX_DIM = 8  # up to this many input dims, near() asks the KD-tree directly
_SCREEN_MAX_DIM = 10_000  # the screen's error bounds below hold far beyond any d used here
_BAND = 1e-9  # relative width, on squared distances, of the band around r^2 left to the tree
_BLOCK_ELEMENTS = 1 << 15  # query-by-point block of the screen's product (256 kB: fastest)
_PRODUCT_MAX = 1_000_000  # queries x points above which the screen asks a small KD-tree
_EPS = float(np.finfo(np.float64).eps)
_TINY = 1e-290  # absolute slack for products that underflow

_profiles: OrderedDict[tuple[object, ...], Float] = OrderedDict()
_profiles_lock = threading.Lock()


def kernel_tolerance(kernel: Kernel, noise_variance: float, points: int) -> float:
    """The kernel value below which a point may be dropped from a prediction over ``points``
    training or support points: ``1e-11 * noise_variance / (variance * points)`` times the
    kernel variance. Dropping a set ``F`` of points changes a mean ``k^T alpha`` by at most
    ``|k_F| |alpha|_1`` and a variance ``k^T K_y^{-1} k`` by at most about
    ``2 |k_F| |k| / noise_variance``; with ``|k| <= sqrt(points) variance`` both stay below
    about 1e-11 for the targets and scales of this project (checked in the tests to 1e-9)."""
    var = kernel.variance
    return 1e-11 * var * min(1.0, noise_variance / (var * max(points, 1)))


def _directions(d: int) -> list[Float]:
    """The probed unit directions in ``d`` dims: the axes, and the diagonals (one of each
    pair of opposites) up to :data:`_MAX_DIAGONAL_DIM` dims."""
    directions = [np.eye(d)[j] for j in range(d)]
    if d <= _MAX_DIAGONAL_DIM:
        for signs in itertools.product((1.0, -1.0), repeat=d):
            if signs[0] > 0 and d > 1:
                directions.append(np.array(signs) / math.sqrt(d))
    return directions


def _probe(kernel: Kernel, u: Float) -> Float:
    """``|k(0, r u)|`` at every probe radius ``r`` ``(len(_RADII),)``."""
    origin = np.zeros((1, u.size))
    values: Float = np.abs(kernel(origin, _RADII[:, None] * u[None, :])[0])
    return values


def cutoff_radius(kernel: Kernel, d: int, tolerance: float) -> float | None:
    """Smallest probed radius beyond which ``|k(0, r u)| <= tolerance`` along every probed
    direction ``u`` (axes and diagonals), or None when the kernel never falls that low.
    (The direct search; :func:`cached_cutoff_radius` gives the same without probing anew.)"""
    radius = 0.0
    for u in _directions(d):
        values = _probe(kernel, u)
        above = np.nonzero(values > tolerance)[0]
        if above.size == 0:
            continue
        last = int(above[-1])
        if last + 1 >= _RADII.size:
            return None
        radius = max(radius, float(_RADII[last + 1]))
    return radius


def decay_profile(kernel: Kernel, d: int) -> Float:
    """``S (len(_RADII),)``: the largest ``|k(0, r_j u)|`` over the probed directions ``u``
    and probe radii ``j >= i``, NaN taken as ``-inf`` (non-increasing; module docstring)."""
    peak = np.full(_RADII.size, -np.inf)
    for u in _directions(d):
        values = _probe(kernel, u)
        peak = np.maximum(peak, np.where(np.isnan(values), -np.inf, values))
    profile: Float = np.maximum.accumulate(peak[::-1])[::-1].copy()
    return profile


def radius_from_profile(profile: Float, tolerance: float) -> float | None:
    """The radius :func:`cutoff_radius` returns for ``tolerance``, read off a
    :func:`decay_profile` (module docstring)."""
    count = int(np.count_nonzero(profile > tolerance))
    if count >= _RADII.size:
        return None
    return float(_RADII[count]) if count else 0.0


def _classes(kernel: Kernel) -> tuple[object, ...]:
    """The kernel's class and those of its parts, recursively: a subclass that keeps its
    parent's ``kind`` (and so its saved description) may still compute other values."""
    parts: tuple[Kernel, ...] = getattr(kernel, "parts", ())
    return (type(kernel), tuple(_classes(p) for p in parts))


def _kernel_key(kernel: Kernel, d: int) -> tuple[object, ...]:
    """What a kernel's values depend on: its class tree (:func:`_classes`), its saved
    description (kind, parts, values) and its log hyperparameters as bytes (the description
    holds their exponentials). A kernel whose values depend on state outside these (an
    instance attribute it does not save) would share a profile it should not."""
    items = tuple((name, v.dtype.str, v.shape, v.tobytes())
                  for name, v in sorted(kernel.to_dict().items()))
    return (_classes(kernel), items, kernel.theta_key, int(d))


def cached_cutoff_radius(kernel: Kernel, d: int, tolerance: float) -> float | None:
    """:func:`cutoff_radius`, equal bit for bit, from a profile kept per kernel and ``d``
    (the last :data:`_PROFILE_MEMO`): about 10 us instead of probing ``d`` or more
    directions again (milliseconds in 22 dims)."""
    key = _kernel_key(kernel, d)
    with _profiles_lock:
        profile = _profiles.get(key)
        if profile is not None:
            _profiles.move_to_end(key)
    if profile is None:
        profile = decay_profile(kernel, d)
        with _profiles_lock:
            _profiles[key] = profile
            while len(_profiles) > _PROFILE_MEMO:
                _profiles.popitem(last=False)
    return radius_from_profile(profile, tolerance)


class NeighbourIndex:
    """Points ``(n, d)`` with a cut-off ``radius``: which queries are near them.

    Every answer is the one a :class:`scipy.spatial.cKDTree` over the points gives: ``near``
    says whether ``tree.query(x, k=1, distance_upper_bound=radius)`` finds a point, ``cells``
    uses ``tree.query_ball_point``. The tree is built when first needed. Up to
    :data:`_TREE_MAX_DIM` dims ``near`` asks it directly. In more, a KD-tree prunes little
    and costs a build per added point and about a brute-force search per query, so ``near``
    screens the queries first (:meth:`_screen`): it finds each query's least squared
    distance to the points, ``D``, with an error bound ``e``, from one matrix product per
    block of queries over only the coordinates the queries differ in (the full-state model's
    queries share every object coordinate: 2 of 22 dims vary), those they share folded into
    a per-point offset, and points too far in those alone dropped. A query with
    ``D < r^2 (1 - 1e-9) - e`` has a point within ``r`` by far more than any rounding of the
    tree's own distances (at most about ``(d + depth) eps`` relative), so the tree finds one;
    one with ``D > r^2 (1 + 1e-9) + e`` has none the tree could accept. Only a query in that
    thin band between is asked of the tree (built then, once), so the answers are equal bit
    for bit, not merely close; in practice no query falls in the band and no tree is built.

    Args:
        points: the training or support inputs (copied).
        radius: the cut-off distance (input units).
    """

    def __init__(self, points: Float, radius: float) -> None:
        self.radius = float(radius)
        self.points: Float = np.array(points, dtype=np.float64)
        self._tree: cKDTree | None = None
        self._screened = bool(self.points.ndim == 2 and self.points.shape[0] > 0
                              and _TREE_MAX_DIM < self.points.shape[1] <= _SCREEN_MAX_DIM
                              and np.all(np.isfinite(self.points)))

    @property
    def tree(self) -> cKDTree:
        """The KD-tree over the points, built on first use."""
        if self._tree is None:
            self._tree = cKDTree(self.points)
        return self._tree

    def _tree_near(self, X: Float) -> NDArray[np.bool_]:
        dist, _ = self.tree.query(X, k=1, distance_upper_bound=self.radius)
        out: NDArray[np.bool_] = np.isfinite(dist)
        return out

    def near(self, X: Float) -> NDArray[np.bool_]:
        """Which queries ``X (m, d)`` have a point within the radius ``(m,)``."""
        X = np.asarray(X, dtype=np.float64)
        if not (self._screened and X.ndim == 2 and X.shape[0] > 0
                and X.shape[1] == self.points.shape[1] and np.all(np.isfinite(X))):
            return self._tree_near(X)  # what the tree says, or the error it raises
        near, unsure = self._screen(X)
        if np.any(unsure):
            near[unsure] = self._tree_near(X[unsure])
        return near

    def _screen(self, X: Float) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """``(near, unsure)`` for queries ``X (m, d)``: near by a margin, and in the band left
        to the tree (class docstring); the rest are far by a margin.

        Error bound: with ``q = x_V``, ``p = p_V`` (the varying coordinates) and ``o`` the
        point's squared distance over the shared ones, the computed ``|q|^2 + (|p|^2 + o) -
        2 q.p`` differs from the exact squared distance by at most about ``(3 d + 10) eps``
        times ``|q|^2 + |p|^2 + o`` (every dot product and sum of ``k`` terms, in any order
        or with fused multiply-adds, errs by at most ``k eps`` relative to the sum of
        magnitudes); ``e`` takes ``8 (d + 8) eps`` times the largest such sum, plus a tiny
        absolute part for underflow. NaN or overflow leaves a query unsure (the tree
        decides)."""
        P = self.points
        r2 = self.radius * self.radius
        shared = np.all(X == X[0], axis=0)
        with np.errstate(over="ignore", invalid="ignore"):
            offset = np.sum((P[:, shared] - X[0, shared]) ** 2, axis=1)
        keep = np.flatnonzero(offset <= r2 * (1.0 + _BAND))  # the rest: far from all
        if keep.size == 0:
            nothing = np.zeros(X.shape[0], dtype=bool)
            return nothing, nothing.copy()
        with np.errstate(over="ignore", invalid="ignore"):
            if X.shape[0] * keep.size > _PRODUCT_MAX:
                best, scale = self._least_by_tree(X[:, ~shared], P[keep][:, ~shared],
                                                  offset[keep], r2)
            else:
                best, scale = self._least(X[:, ~shared], P[keep][:, ~shared], offset[keep])
            slack = 8.0 * (P.shape[1] + 8) * _EPS * scale + _TINY
            near = best < r2 * (1.0 - _BAND) - slack
            far = best > r2 * (1.0 + _BAND) + slack
        unsure: NDArray[np.bool_] = ~(near | far)
        return near, unsure

    @staticmethod
    def _least(Q: Float, Pv: Float, offset: Float) -> tuple[Float, float]:
        """Each query's least ``|q - p|^2 + offset_p`` over the points, as
        ``|q|^2 + min_p (|p|^2 + offset_p - 2 q.p)`` (one matrix product per block of
        queries), and the largest ``|q|^2 + |p|^2 + offset_p`` (the error bound's scale)."""
        Q = np.ascontiguousarray(Q)
        pn = np.einsum("ij,ij->i", Pv, Pv) + offset
        qn = np.einsum("ij,ij->i", Q, Q)
        PvT = np.ascontiguousarray(-2.0 * Pv.T)
        m = Q.shape[0]
        best = np.empty(m)
        rows = max(1, _BLOCK_ELEMENTS // Pv.shape[0])
        for start in range(0, m, rows):
            block = Q[start : start + rows] @ PvT
            block += pn
            best[start : start + rows] = block.min(axis=1)
        best += qn
        return best, float(np.max(qn)) + float(np.max(pn))

    @staticmethod
    def _least_by_tree(Q: Float, Pv: Float, offset: Float, r2: float) -> tuple[Float, float]:
        """:meth:`_least` from a KD-tree over the points in the varying coordinates plus one,
        ``sqrt(offset)`` (the queries 0 there), so that its squared distances are the full
        ones up to rounding; a query with nothing within ``r^2 (1 + 4 band)`` gets ``inf``."""
        Pa = np.column_stack([Pv, np.sqrt(offset)])
        Qa = np.column_stack([Q, np.zeros(Q.shape[0])])
        bound = math.sqrt(r2 * (1.0 + 4.0 * _BAND))
        dist, _ = cKDTree(Pa).query(Qa, k=1, distance_upper_bound=bound)
        scale = float(np.max(np.einsum("ij,ij->i", Q, Q))) + float(np.max(
            np.einsum("ij,ij->i", Pa, Pa)))
        best: Float = dist * dist
        return best, scale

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
        tree = self.tree
        for queries in np.split(order, bounds):
            cell = X[queries]
            centre = 0.5 * (cell.min(axis=0) + cell.max(axis=0))
            reach = self.radius + float(np.max(np.linalg.norm(cell - centre, axis=1)))
            points = np.asarray(tree.query_ball_point(centre, reach), dtype=np.intp)
            if points.size:
                out.append((queries, np.sort(points)))
        return out
