"""The analytic baseline of the push task: a quasi-static pusher-slider with an ellipsoidal limit
surface, what a user without learning would write down.

The model (Goyal, Ruina and Papadopoulos 1991, "Planar sliding with dry friction", the limit
surface; its ellipsoidal approximation by Lee and Cutkosky 1991; for a point pusher, Lynch,
Maekawa and Tanie 1992, "Manipulation and active sensing by pushing using tactile feedback",
the closed form used here; the motion cone of Mason 1986 and Lynch and Mason 1996): an object
slides quasi-statically on the table under a uniform (or scaled) pressure. The friction
wrench ``(f_x, f_y, tau)`` it can bear lies on the ellipsoid
``(f_x / f_max)^2 + (f_y / f_max)^2 + (tau / m_max)^2 = 1`` and its twist is the surface's
normal, so a force ``F`` at a contact point ``r`` (object frame, origin at the centre of
friction) moves it with the twist ``V ~ (F_x, F_y, (r x F) / c^2)``, ``c = m_max / f_max``;
for a uniform pressure ``c`` is the mean distance of the footprint from its centre. The
contact point then moves with ``v_c = A F``,
``A = [[1 + r_y^2 / c^2, -r_x r_y / c^2], [-r_x r_y / c^2, 1 + r_x^2 / c^2]]``.

The pusher (the end effector's disc) presses with Coulomb friction ``mu_c``. If the force
``F = A^-1 v_p`` that makes the contact point follow the pusher's velocity ``v_p`` lies in the
friction cone (``|F . t| <= mu_c F . n``), the contact sticks and the object moves with it;
otherwise the contact slides and the force is on the cone's edge, scaled so that the contact
keeps up with the pusher along the normal. The table's friction coefficient does not enter
(quasi-statically it scales every force alike), so what can be wrong is ``mu_c`` and ``c``:
``friction_scale`` and ``pressure_scale`` multiply their nominal values (the +/-50 % cells).

:meth:`PusherSliderModel.predict_push` integrates one stroke per push, all pushes at once, in
``step`` (m) pieces of the pusher's travel in the world, and returns the displacement in the
object's frame before the push (:func:`~ocgp.geometry.outcomes.displacement`) with zero
variance: the model is sure of itself.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry.outcomes import wrap_angle
from ocgp.geometry.pushes import PushGeometry, check_pushes
from ocgp.models.push_models import check_states

__all__ = ["PusherSliderModel", "mean_radius", "twist_from_push"]

Float = NDArray[np.float64]


def mean_radius(geometry: PushGeometry, n: int = 300) -> float:
    """``c`` of a uniform pressure: the mean distance (m) of the footprint's points from the
    object's origin (the centre of friction of a uniform footprint about its centroid), over
    the centres of an ``n x n`` grid of cells on its bounding box."""
    poly = geometry.shape.footprint(128)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    xs = lo[0] + (np.arange(n) + 0.5) * (hi[0] - lo[0]) / n
    ys = lo[1] + (np.arange(n) + 0.5) * (hi[1] - lo[1]) / n
    X, Y = np.meshgrid(xs, ys)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    inside = geometry.shape.distance2d(pts) <= 0.0
    return float(np.mean(np.hypot(pts[inside, 0], pts[inside, 1])))


def twist_from_push(r: Float, n: Float, v: Float, c: float,
                    mu: float) -> Float:
    """The object twists ``(m, 3)`` (``v_x, v_y, omega`` in its frame, per unit of time of
    ``v``) for pushers at contact points ``r (m, 2)`` with inward normals ``n (m, 2)`` moving
    at ``v (m, 2)`` (module docstring: sticking inside the motion cone, sliding on its edge,
    zero when the pusher moves away from the contact)."""
    c2 = c * c
    rx, ry = r[:, 0], r[:, 1]
    a11, a12, a22 = 1.0 + ry * ry / c2, -rx * ry / c2, 1.0 + rx * rx / c2
    det = a11 * a22 - a12 * a12
    fx = (a22 * v[:, 0] - a12 * v[:, 1]) / det
    fy = (-a12 * v[:, 0] + a11 * v[:, 1]) / det
    t = np.stack([-n[:, 1], n[:, 0]], axis=-1)
    fn = fx * n[:, 0] + fy * n[:, 1]
    ft = fx * t[:, 0] + fy * t[:, 1]
    stick = np.abs(ft) <= mu * fn
    sign = np.sign(ft)
    ex = n[:, 0] + mu * sign * t[:, 0]  # the cone's edge on the side of F
    ey = n[:, 1] + mu * sign * t[:, 1]
    vcx = a11 * ex + a12 * ey
    vcy = a12 * ex + a22 * ey
    vn = v[:, 0] * n[:, 0] + v[:, 1] * n[:, 1]
    k = vn / np.where(np.abs(vcx * n[:, 0] + vcy * n[:, 1]) > 1e-12,
                      vcx * n[:, 0] + vcy * n[:, 1], 1.0)
    Fx = np.where(stick, fx, k * ex)
    Fy = np.where(stick, fy, k * ey)
    pushing = vn > 0.0
    Fx, Fy = np.where(pushing, Fx, 0.0), np.where(pushing, Fy, 0.0)
    out: Float = np.stack([Fx, Fy, (rx * Fy - ry * Fx) / c2], axis=-1)
    return out


class PusherSliderModel:
    """The quasi-static pusher-slider (module docstring).

    Args:
        geometry: the pushed shape and the pusher's radius.
        contact_friction: the nominal pusher-object friction coefficient ``mu_c``.
        friction_scale: the factor on ``mu_c`` (1 nominal; 0.5 and 1.5 the wrong cells).
        pressure_scale: the factor on ``c`` (the uniform pressure's mean radius).
        step: the pusher's travel (m) per integration step.
        noise_std: the displacement's std ``(3,)`` (m, m, rad) the scores use for its
            predictive density (the model itself predicts zero variance).
    """

    def __init__(self, geometry: PushGeometry, contact_friction: float = 0.1,
                 friction_scale: float = 1.0, pressure_scale: float = 1.0,
                 step: float = 0.002, noise_std: ArrayLike = (0.0015, 0.0015, 0.015)) -> None:
        if not isinstance(geometry, PushGeometry):
            raise InvalidInputError(f"geometry must be a PushGeometry; got "
                                    f"{describe(geometry)}")
        for name, value in (("contact_friction", contact_friction),
                            ("friction_scale", friction_scale),
                            ("pressure_scale", pressure_scale), ("step", step)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidInputError(f"{name} must be a positive number; got "
                                        f"{describe(value)}")
        self.geometry = geometry
        self.mu = float(contact_friction) * float(friction_scale)
        self.c = mean_radius(geometry) * float(pressure_scale)
        self.step = float(step)
        self.noise_variance = np.asarray(noise_std, dtype=np.float64) ** 2
        self.n_pushes = 0
        self.predict_calls = 0

    def observe_push(self, push: ArrayLike, state: ArrayLike, moved: ArrayLike) -> None:
        """Counted, not learnt: the analytic model does not change."""
        self.n_pushes += 1

    def predict_push(self, pushes: ArrayLike, states: ArrayLike) -> tuple[Float, Float]:
        """Displacements ``(m, 3)`` of ``pushes (m, 3)`` by integrating each stroke, and zero
        variances (the states are not read: the model is in the object's frame)."""
        p = check_pushes(pushes)
        check_states(states, p.shape[0])
        self.predict_calls += 1
        m = p.shape[0]
        g = self.geometry
        start, _, end = g.stroke(p)
        d0 = np.stack([np.cos(p[:, 0]), np.sin(p[:, 0])], axis=-1)
        travel = np.hypot(*(end - start).T)
        n_steps = int(math.ceil(float(np.max(travel, initial=0.0)) / self.step))
        # the object's pose in the frame it had before the push: position o, yaw th
        o = np.zeros((m, 2))
        th = np.zeros(m)
        shape, r_ee = g.shape, g.ee_radius
        h = 1e-5
        for k in range(n_steps):
            ds = np.clip(travel - k * self.step, 0.0, self.step)
            pusher = start + (k * self.step + ds)[:, None] * d0
            c, s = np.cos(th), np.sin(th)
            w = pusher - o
            q = np.stack([c * w[:, 0] + s * w[:, 1], -s * w[:, 0] + c * w[:, 1]], axis=-1)
            dist = shape.distance2d(q)
            touching = dist - r_ee <= 0.0
            if not np.any(touching):
                continue
            qi = q[touching]
            gx = shape.distance2d(qi + [h, 0.0]) - shape.distance2d(qi - [h, 0.0])
            gy = shape.distance2d(qi + [0.0, h]) - shape.distance2d(qi - [0.0, h])
            grad = np.stack([gx, gy], axis=-1)
            grad /= np.maximum(np.linalg.norm(grad, axis=1, keepdims=True), 1e-15)
            r = qi - dist[touching, None] * grad
            ci, si = c[touching], s[touching]
            dv = d0[touching] * ds[touching, None]
            v = np.stack([ci * dv[:, 0] + si * dv[:, 1], -si * dv[:, 0] + ci * dv[:, 1]],
                         axis=-1)
            # the pusher pushes as far as it has sunk into the object this step: the whole
            # step once in contact, part of it on the step it arrives (the twist is linear
            # in v, sticking or sliding)
            sunk = r_ee - dist[touching]
            vn = -np.sum(v * grad, axis=1)
            scale = np.clip(sunk / np.maximum(vn, 1e-12), 0.0, 2.0)
            tw = twist_from_push(r, -grad, v * scale[:, None], self.c, self.mu)
            o[touching, 0] += ci * tw[:, 0] - si * tw[:, 1]
            o[touching, 1] += si * tw[:, 0] + ci * tw[:, 1]
            th[touching] += tw[:, 2]
        mean = np.column_stack([o, wrap_angle(th)])
        return mean, np.zeros((m, 3))
