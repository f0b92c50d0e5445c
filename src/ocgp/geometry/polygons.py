"""Planar polygon arithmetic for object footprints: signed distance, support point, area and
centroid, and the outline of a union of convex polygons.

Polygons are ``(k, 2)`` float64 vertex arrays in metres, counter-clockwise, the first vertex not
repeated; they are simple (no self-intersection) but need not be convex. Every function is
vectorised over ``(m, 2)`` query points or directions. Used by :mod:`ocgp.geometry.shapes`; the
union is how a compound of boxes (an L, a T) gets one footprint without a geometry library.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError

__all__ = [
    "area",
    "centroid",
    "contains",
    "signed_distance",
    "support_point",
    "union_outline",
]

Float = NDArray[np.float64]

_TIE = 1e-9
"""Relative tolerance (of the polygon's size) below which two support values are a tie."""


def _edges(poly: Float) -> tuple[Float, Float]:
    """``(k, 2)`` edge starts and ``(k, 2)`` edge vectors of a closed polygon."""
    start = poly
    vector = np.roll(poly, -1, axis=0) - poly
    return start, vector


def area(poly: Float) -> float:
    """Signed area (m^2) by the shoelace formula: positive for a counter-clockwise polygon."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def centroid(poly: Float) -> Float:
    """``(2,)`` area centroid of a simple polygon."""
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = 0.5 * float(np.sum(cross))
    out: Float = np.array([np.sum((x + xn) * cross), np.sum((y + yn) * cross)]) / (6.0 * a)
    return out


def contains(poly: Float, points: Float) -> NDArray[np.bool_]:
    """``(m,)`` even-odd point-in-polygon test of ``(m, 2)`` points (boundary points either way)."""
    start, vector = _edges(poly)
    end = start + vector
    px, py = points[:, None, 0], points[:, None, 1]
    ay, by = start[None, :, 1], end[None, :, 1]
    crosses = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = start[None, :, 0] + (py - ay) * vector[None, :, 0] / (by - ay)
    hits = crosses & (px < x_cross)
    out: NDArray[np.bool_] = (np.count_nonzero(hits, axis=1) % 2) == 1
    return out


def signed_distance(poly: Float, points: Float) -> Float:
    """``(m,)`` Euclidean distance (m) of ``(m, 2)`` points to the polygon's boundary, negative
    inside: exact for any simple polygon, 1-Lipschitz, zero on the outline."""
    start, vector = _edges(poly)
    rel = points[:, None, :] - start[None, :, :]  # (m, k, 2)
    length2 = np.sum(vector**2, axis=-1)
    t = np.clip(np.sum(rel * vector[None], axis=-1) / length2[None], 0.0, 1.0)
    nearest = rel - t[..., None] * vector[None]
    dist = np.sqrt(np.min(np.sum(nearest**2, axis=-1), axis=1))
    out: Float = np.where(contains(poly, points), -dist, dist)
    return out


def support_point(poly: Float, directions: Float) -> Float:
    """``(m, 2)`` the polygon's point farthest along each of the ``(m, 2)`` unit directions.

    The maximiser of ``p . d`` over the polygon is a vertex of its convex hull or, when an edge
    faces ``d`` exactly (within a relative 1e-9 of the polygon's size), a whole segment: then
    the midpoint of its two end vertices, so that a box pushed square on a face tips about the
    middle of the far edge. That midpoint is on the outline unless the footprint has a notch
    along the segment (a U pushed towards its opening); it is on the tipping axis either way.
    """
    scale = float(np.max(np.abs(poly)))
    perp = np.stack([-directions[:, 1], directions[:, 0]], axis=-1)
    along = directions @ poly.T  # (m, k)
    across = perp @ poly.T
    best = np.max(along, axis=1)
    tied = along >= best[:, None] - _TIE * scale
    low = np.argmin(np.where(tied, across, np.inf), axis=1)
    high = np.argmax(np.where(tied, across, -np.inf), axis=1)
    out: Float = 0.5 * (poly[low] + poly[high])
    return out


def _clip_params(a: Float, d: Float, convex: Float, tol: float) -> list[float]:
    """Parameters ``t`` in ``[0, 1]`` where the segment ``a + t d`` enters and leaves the
    closed convex CCW polygon ``convex`` (Cyrus-Beck); empty if they do not meet."""
    t_in, t_out = 0.0, 1.0
    start, vector = _edges(convex)
    for p, e in zip(start, vector, strict=True):
        normal = np.array([e[1], -e[0]]) / float(np.hypot(*e))  # outward for CCW
        offset = float(normal @ (a - p))
        rate = float(normal @ d)
        if abs(rate) < 1e-15:
            if offset > tol:
                return []
            continue
        bound = -offset / rate
        if rate < 0.0:
            t_in = max(t_in, bound)
        else:
            t_out = min(t_out, bound)
    return [t_in, t_out] if t_in <= t_out else []


def _strictly_inside(convex: Float, point: Float, margin: float) -> bool:
    start, vector = _edges(convex)
    normals = np.stack([vector[:, 1], -vector[:, 0]], axis=-1)
    normals /= np.hypot(normals[:, 0], normals[:, 1])[:, None]
    return bool(np.all(np.sum(normals * (point - start), axis=-1) < -margin))


def union_outline(convex: Sequence[Float], name: str = "parts") -> Float:
    """The outline ``(k, 2)`` (CCW, collinear vertices dropped) of the union of convex CCW
    polygons that overlap at most along edges and form one piece without holes.

    Each edge is split where it meets the other polygons; the pieces whose outside (a point just
    beyond them) lies in no other polygon are the union's boundary, chained into one loop.
    Raises :class:`InvalidInputError` naming ``name`` when the union is several pieces, has a
    hole or only touches at a corner.
    """
    scale = max(float(np.max(np.abs(p))) for p in convex)
    tol = 1e-9 * scale
    probe = 1e-7 * scale
    starts: list[Float] = []
    ends: list[Float] = []
    for i, poly in enumerate(convex):
        start, vector = _edges(poly)
        for a, d in zip(start, vector, strict=True):
            length = float(np.hypot(*d))
            normal = np.array([d[1], -d[0]]) / length
            cuts = [0.0, 1.0]
            for j, other in enumerate(convex):
                if j != i:
                    cuts += [t for t in _clip_params(a, d, other, tol) if 0.0 < t < 1.0]
            cuts.sort()
            for t0, t1 in zip(cuts[:-1], cuts[1:], strict=True):
                if (t1 - t0) * length <= tol:
                    continue
                outside = a + 0.5 * (t0 + t1) * d + probe * normal
                if not any(_strictly_inside(other, outside, tol)
                           for j, other in enumerate(convex) if j != i):
                    starts.append(a + t0 * d)
                    ends.append(a + t1 * d)
    # one boundary piece per start point: coincident outer edges of two parts give the same
    # piece twice (dropped); two different pieces from one point are a touching corner
    begin, finish = np.array(starts), np.array(ends)
    keep: list[int] = []
    for k in range(len(begin)):
        same = [m for m in keep if np.hypot(*(begin[m] - begin[k])) <= tol]
        if not same:
            keep.append(k)
        elif np.hypot(*(finish[same[0]] - finish[k])) > tol:
            p0 = begin[k]
            raise InvalidInputError(
                f"{name} touch at a single corner near ({p0[0]:.6g}, {p0[1]:.6g}); "
                "a compound must be one piece joined along edges")
    begin, finish = begin[keep], finish[keep]
    loop = [0]
    while True:
        gaps = np.hypot(*(begin - finish[loop[-1]]).T)
        nearest = int(np.argmin(gaps))
        if gaps[nearest] > tol or nearest in loop[1:]:  # pragma: no cover - a union's
            raise InvalidInputError(f"{name} do not enclose one region")  # boundary chains
        if nearest == 0:
            break
        loop.append(nearest)
    if len(loop) != len(begin):
        raise InvalidInputError(
            f"{name} do not form one piece without holes ({len(begin)} boundary pieces, "
            f"{len(loop)} in the outer loop); join the parts along their edges")
    return _drop_collinear(begin[loop], tol)


def _drop_collinear(poly: Float, tol: float) -> Float:
    """``poly`` without the vertices that lie on the segment between their neighbours."""
    keep = np.ones(len(poly), dtype=bool)
    for i in range(len(poly)):
        prev, nxt = poly[i - 1], poly[(i + 1) % len(poly)]
        u, v = poly[i] - prev, nxt - poly[i]
        cross = u[0] * v[1] - u[1] * v[0]
        if abs(cross) <= tol * max(float(np.hypot(*u)), float(np.hypot(*v))) and u @ v > 0:
            keep[i] = False
    out: Float = poly[keep]
    return out
