"""One push, in the frame of the object it pushes: the action of the push-to-pose task.

A push is ``a = (angle, offset, depth)`` in the object's planar frame (origin at its position,
x axis along its yaw): the end effector travels along the direction ``d = (cos angle, sin
angle)`` on the line ``p(t) = offset n + t d``, ``n = (-sin angle, cos angle)`` the line's
normal, from ``standoff`` before the point where its disc first touches the footprint to
``depth`` (m) past it. So a push is known by where and how the robot meets the object, not by
where the object stands on the table, and the displacement it causes
(:func:`~ocgp.geometry.outcomes.displacement`, in the same frame) is a function of ``a``
alone for a quasi-static object: what the object-centric push model learns.

:class:`PushGeometry` answers, for one shape and end-effector radius, where a push meets the
object (the contact distance along the line, the contact point on the footprint and its
inward normal), which offsets meet it at all (the footprint's extent across the direction),
and a push's stroke in the object's frame or in the world. Contacts come from a table over
angles and offsets computed once (:attr:`PushGeometry.resolution`), interpolated bilinearly,
so that a planner can ask for thousands of pushes at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry.shapes import Shape

__all__ = ["PUSH_DIM", "PUSH_NAMES", "PushGeometry", "check_pushes", "densify", "path_length",
           "push_paths", "straight_clear", "to_object", "to_world"]

Float = NDArray[np.float64]

PUSH_DIM = 3
"""The number of push parameters: ``angle`` (rad), ``offset`` (m), ``depth`` (m)."""
PUSH_NAMES = ("angle", "offset", "depth")


def check_pushes(pushes: ArrayLike, name: str = "pushes") -> Float:
    """``pushes`` as finite float64 ``(m, 3)`` (a single ``(3,)`` becomes ``(1, 3)``)."""
    try:
        arr = np.asarray(pushes, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} is not numeric: {describe(pushes)}") from None
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != PUSH_DIM or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} has shape {arr.shape}; expected finite (m, 3) as "
                                "[angle (rad), offset (m), depth (m)]")
    return arr


def to_world(states: ArrayLike, points: ArrayLike) -> Float:
    """Object-frame points ``(m, 2)`` of objects at planar states ``(m, 3)`` (``x, y, yaw``)
    in the world frame."""
    s, p = np.asarray(states, dtype=np.float64), np.asarray(points, dtype=np.float64)
    c, si = np.cos(s[..., 2]), np.sin(s[..., 2])
    out: Float = np.stack([s[..., 0] + c * p[..., 0] - si * p[..., 1],
                           s[..., 1] + si * p[..., 0] + c * p[..., 1]], axis=-1)
    return out


def to_object(states: ArrayLike, points: ArrayLike) -> Float:
    """World points ``(m, 2)`` in the frames of objects at planar states ``(m, 3)``."""
    s, p = np.asarray(states, dtype=np.float64), np.asarray(points, dtype=np.float64)
    c, si = np.cos(s[..., 2]), np.sin(s[..., 2])
    wx, wy = p[..., 0] - s[..., 0], p[..., 1] - s[..., 1]
    out: Float = np.stack([c * wx + si * wy, -si * wx + c * wy], axis=-1)
    return out


@dataclass
class PushGeometry:
    """Where pushes meet one shape (module docstring).

    Args:
        shape: the pushed object's shape (its object frame).
        ee_radius: the end effector's radius (m).
        standoff: how far before contact a stroke starts (m).
        resolution: ``(angles, offsets)`` of the contact table.
        offset_fraction: the part of the footprint's extent across a direction that a push
            may aim at (1: up to its edges; less keeps contacts off the corners).
    """

    shape: Shape
    ee_radius: float
    standoff: float = 0.02
    resolution: tuple[int, int] = (144, 49)
    offset_fraction: float = 0.8
    _table: dict[str, Float] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("ee_radius", "standoff"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidInputError(f"{name} must be a positive length (m); got "
                                        f"{describe(value)}")
        if not 0.0 < self.offset_fraction <= 1.0:
            raise InvalidInputError(f"offset_fraction must be in (0, 1]; got "
                                    f"{describe(self.offset_fraction)}")
        self._build()

    # ----------------------------------------------------------------- the table
    def _build(self) -> None:
        n_angle, n_off = self.resolution
        poly = self.shape.footprint(128)
        angles = np.linspace(-math.pi, math.pi, n_angle + 1)
        normals = np.stack([-np.sin(angles), np.cos(angles)], axis=-1)
        hi = np.max(normals @ poly.T, axis=1)  # extent along +n
        lo = np.min(normals @ poly.T, axis=1)  # along -n (negative)
        u = np.linspace(-1.0, 1.0, n_off)
        offsets = 0.5 * (hi + lo)[:, None] + 0.5 * (hi - lo)[:, None] * u[None] \
            * self.offset_fraction
        reach = self.shape.circumradius + self.ee_radius + 0.01
        ts = np.arange(-reach, reach + 1e-12, 2e-3)
        d = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
        pts = (offsets[:, :, None, None] * normals[:, None, None, :]
               + ts[None, None, :, None] * d[:, None, None, :])
        dist = self.shape.distance2d(pts.reshape(-1, 2)).reshape(pts.shape[:3])
        gap = dist - self.ee_radius
        touching = gap <= 0.0
        first = np.argmax(touching, axis=2)
        if not np.all(touching.any(axis=2)):  # pragma: no cover - offsets inside the extent
            raise InvalidInputError("a push within the footprint's extent met nothing")
        i0 = np.maximum(first - 1, 0)
        g0 = np.take_along_axis(gap, i0[..., None], axis=2)[..., 0]
        g1 = np.take_along_axis(gap, first[..., None], axis=2)[..., 0]
        frac = np.where(g0 > g1, g0 / np.maximum(g0 - g1, 1e-15), 0.0)
        t_contact = ts[i0] + frac * (ts[first] - ts[i0])
        for _ in range(2):  # Newton steps on the gap along the line (slope ~ -d . n_face)
            centre = offsets[..., None] * normals[:, None] + t_contact[..., None] * d[:, None]
            g = self.shape.distance2d(centre.reshape(-1, 2)).reshape(t_contact.shape) \
                - self.ee_radius
            probe = centre + 1e-4 * d[:, None]
            g2 = self.shape.distance2d(probe.reshape(-1, 2)).reshape(t_contact.shape) \
                - self.ee_radius
            slope = (g2 - g) / 1e-4
            step = np.where(slope < -1e-3, -g / np.where(slope < -1e-3, slope, 1.0), 0.0)
            t_contact = t_contact + np.clip(step, -2e-3, 2e-3)
        centre = offsets[..., None] * normals[:, None] + t_contact[..., None] * d[:, None]
        # the contact point: the footprint's point nearest the disc's centre, along the
        # distance's gradient (central differences)
        h = 1e-5
        flat = centre.reshape(-1, 2)
        gx = (self.shape.distance2d(flat + [h, 0.0]) - self.shape.distance2d(flat - [h, 0.0]))
        gy = (self.shape.distance2d(flat + [0.0, h]) - self.shape.distance2d(flat - [0.0, h]))
        grad = np.stack([gx, gy], axis=-1)
        grad /= np.maximum(np.linalg.norm(grad, axis=-1, keepdims=True), 1e-15)
        gap_c = self.shape.distance2d(flat)
        point = flat - gap_c[:, None] * grad
        self._table = {
            "angles": angles, "lo": lo, "hi": hi, "u": u,
            "t": t_contact, "point": point.reshape(centre.shape),
            "normal": (-grad).reshape(centre.shape),  # inward, the push force's direction
        }

    @property
    def reach(self) -> float:
        """Radius (m) of the circle about the object's origin that the end effector keeps
        outside when it goes round the object: the circumradius, its radius and 1.5 cm."""
        return float(self.shape.circumradius + self.ee_radius + 0.015)

    def offset_range(self, angles: ArrayLike) -> tuple[Float, Float]:
        """The offsets ``(low, high)`` (m) that meet the object for push directions
        ``angles (m,)``: the footprint's extent across the direction times
        ``offset_fraction``, about its middle."""
        a = np.asarray(angles, dtype=np.float64)
        lo = np.interp(a, self._table["angles"], self._table["lo"])
        hi = np.interp(a, self._table["angles"], self._table["hi"])
        mid, half = 0.5 * (hi + lo), 0.5 * (hi - lo) * self.offset_fraction
        return mid - half, mid + half

    def clip(self, pushes: ArrayLike, depth_range: tuple[float, float]) -> Float:
        """``pushes (m, 3)`` with the angle wrapped into ``[-pi, pi)``, the offset clipped to
        :meth:`offset_range` and the depth to ``depth_range`` (m)."""
        p = check_pushes(pushes).copy()
        p[:, 0] = np.mod(p[:, 0] + math.pi, 2.0 * math.pi) - math.pi
        lo, hi = self.offset_range(p[:, 0])
        p[:, 1] = np.clip(p[:, 1], lo, hi)
        p[:, 2] = np.clip(p[:, 2], depth_range[0], depth_range[1])
        return p

    def _lookup(self, pushes: Float, key: str) -> Float:
        tab = self._table
        angles = tab["angles"]
        n_angle = angles.size - 1
        a = np.mod(pushes[:, 0] + math.pi, 2.0 * math.pi) - math.pi
        fa = (a - angles[0]) / (angles[1] - angles[0])
        i = np.clip(np.floor(fa).astype(int), 0, n_angle - 1)
        wa = fa - i
        lo, hi = self.offset_range(a)
        mid, half = 0.5 * (hi + lo), np.maximum(0.5 * (hi - lo), 1e-12)
        u = np.clip((pushes[:, 1] - mid) / half, -1.0, 1.0)
        n_u = tab["u"].size
        fu = (u + 1.0) * 0.5 * (n_u - 1)
        j = np.clip(np.floor(fu).astype(int), 0, n_u - 2)
        wu = fu - j
        v = tab[key]
        if v.ndim == 2:
            v = v[..., None]
        w00 = ((1 - wa) * (1 - wu))[:, None]
        w10 = (wa * (1 - wu))[:, None]
        w01 = ((1 - wa) * wu)[:, None]
        w11 = (wa * wu)[:, None]
        out: Float = (w00 * v[i, j] + w10 * v[i + 1, j] + w01 * v[i, j + 1]
                      + w11 * v[i + 1, j + 1])
        return out

    # ----------------------------------------------------------------- the answers
    def contact_distance(self, pushes: ArrayLike) -> Float:
        """``(m,)`` the distance ``t`` (m) along each push's line at which the end effector's
        disc first touches the footprint (the line's closest point to the origin is at 0)."""
        p = check_pushes(pushes)
        return self._lookup(p, "t")[:, 0]

    def contact(self, pushes: ArrayLike) -> tuple[Float, Float]:
        """``(points (m, 2), normals (m, 2))``: where each push first meets the footprint
        and the footprint's inward normal there (the direction of a frictionless push's
        force), object frame."""
        p = check_pushes(pushes)
        normal = self._lookup(p, "normal")
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-15)
        return self._lookup(p, "point"), normal

    def stroke(self, pushes: ArrayLike) -> tuple[Float, Float, Float]:
        """``(start, touch, end)``, each ``(m, 2)`` in the object frame: where the end
        effector starts (``standoff`` before contact), where its disc first touches, and
        where the stroke ends (``depth`` past contact)."""
        p = check_pushes(pushes)
        d = np.stack([np.cos(p[:, 0]), np.sin(p[:, 0])], axis=-1)
        n = np.stack([-d[:, 1], d[:, 0]], axis=-1)
        t = self.contact_distance(p)
        base = p[:, 1:2] * n
        return (base + (t - self.standoff)[:, None] * d, base + t[:, None] * d,
                base + (t + p[:, 2])[:, None] * d)


def push_paths(geometry: PushGeometry, ee_xy: ArrayLike, states: ArrayLike,
               pushes: ArrayLike, n_arc: int = 10, longer: ArrayLike = False,
               shortcut: float | None = None) -> Float:
    """The end effector's world path ``(m, n_arc + 4, 2)`` for each push: from ``ee_xy
    (m, 2)`` out along the ray from the object's origin to the circle of radius
    :attr:`PushGeometry.reach` (or as far out as it already is), round that circle the
    shorter way (``longer (m,)`` true: the other way) to the ray through the stroke's start,
    in to the start, and along the stroke to its end. The object is at ``states (m, 3)``;
    the circle keeps the end effector clear of it (the objects' footprints are star-shaped
    about their origins, as boxes, L shapes and cylinders are), so only the stroke touches
    it.

    With ``shortcut`` (a clearance, m), a path whose straight segment from ``ee_xy`` to the
    stroke's start keeps the end effector's disc that far clear of the footprint
    (:func:`straight_clear`) goes along that segment instead (its ``n_arc`` points evenly
    on it): after a stroke the end effector is behind the object, and the next stroke from
    about the same side needs no way round it.
    """
    s = np.asarray(states, dtype=np.float64).reshape(-1, 3)
    ee = np.asarray(ee_xy, dtype=np.float64).reshape(-1, 2)
    p = check_pushes(pushes)
    start, _, end = geometry.stroke(p)
    start_w, end_w = to_world(s, start), to_world(s, end)
    centre = s[:, :2]
    rel = ee - centre
    radius = np.maximum(np.hypot(rel[:, 0], rel[:, 1]), geometry.reach)
    a0 = np.arctan2(rel[:, 1], rel[:, 0])
    rel_s = start_w - centre
    a1 = np.arctan2(rel_s[:, 1], rel_s[:, 0])
    turn = np.mod(a1 - a0 + math.pi, 2.0 * math.pi) - math.pi
    other = np.broadcast_to(np.asarray(longer, dtype=bool), turn.shape)
    turn = np.where(other, turn - np.copysign(2.0 * math.pi, turn), turn)
    r_end = np.maximum(np.hypot(rel_s[:, 0], rel_s[:, 1]), geometry.reach)
    f = np.linspace(0.0, 1.0, n_arc)
    arc_a = a0[:, None] + turn[:, None] * f[None]
    arc_r = radius[:, None] + (r_end - radius)[:, None] * f[None]
    arc = centre[:, None] + arc_r[..., None] * np.stack([np.cos(arc_a), np.sin(arc_a)], -1)
    if shortcut is not None:
        straight = straight_clear(geometry, ee, s, start_w, shortcut)
        if np.any(straight):
            line = ee[:, None] + (start_w - ee)[:, None] * f[None, :, None]
            arc = np.where(straight[:, None, None], line, arc)
    out: Float = np.concatenate([ee[:, None], arc, start_w[:, None], start_w[:, None],
                                 end_w[:, None]], axis=1)
    return out


def straight_clear(geometry: PushGeometry, ee_xy: ArrayLike, states: ArrayLike,
                   targets: ArrayLike, clearance: float, n: int = 16) -> NDArray[np.bool_]:
    """``(m,)`` whether the end effector's disc, moved straight from ``ee_xy (m, 2)`` to
    ``targets (m, 2)`` (world), stays ``clearance`` (m) clear of the footprint of the object
    at ``states (m, 3)`` at ``n`` points along the segment and at both of its ends."""
    ee = np.asarray(ee_xy, dtype=np.float64).reshape(-1, 2)
    tg = np.asarray(targets, dtype=np.float64).reshape(-1, 2)
    s = np.asarray(states, dtype=np.float64).reshape(-1, 3)
    if not (math.isfinite(clearance) and clearance >= 0):
        raise InvalidInputError(f"clearance must be a length >= 0 (m); got "
                                f"{describe(clearance)}")
    f = np.linspace(0.0, 1.0, max(int(n), 2))
    pts = ee[:, None] + (tg - ee)[:, None] * f[None, :, None]  # (m, n, 2)
    local = to_object(np.repeat(s, f.size, axis=0), pts.reshape(-1, 2))
    gap = geometry.shape.distance2d(local).reshape(ee.shape[0], f.size) - geometry.ee_radius
    out: NDArray[np.bool_] = np.all(gap >= clearance, axis=1)
    return out


def path_length(paths: ArrayLike) -> Float:
    """``(m,)`` the length (m) of each polyline of ``paths (m, k, 2)``."""
    p = np.asarray(paths, dtype=np.float64)
    out: Float = np.hypot(*np.moveaxis(np.diff(p, axis=-2), -1, 0)).sum(axis=-1)
    return out


def densify(path: ArrayLike, spacing: float) -> Float:
    """The polyline ``path (k, 2)`` with points added so that no piece exceeds ``spacing``
    (m), repeated points dropped: the waypoints an end effector limited to ``spacing`` per step
    follows."""
    pts = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    out = [pts[0]]
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        length = float(np.hypot(*(b - a)))
        if length < 1e-9:
            continue
        n = int(math.ceil(length / spacing))
        out.extend(a + (b - a) * (i / n) for i in range(1, n + 1))
    return np.array(out)
