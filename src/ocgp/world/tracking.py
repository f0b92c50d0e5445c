"""A tracker on top of per-frame pose estimates: objects that nothing touches do not move.

A per-frame estimator (:mod:`ocgp.world.perception`) reports every object with fresh noise at
every step: a bottle standing still seems to jitter by millimetres, the learner registers its
observations against a frame that jumps, and a safe planner's bounds flip at the edge of its
safe set from one step to the next. A robot does better by fusing frames over time, as every
tracker does, where it knows that an object cannot have moved: nothing touched it.

:class:`StaticTracker` keeps, per object, a Kalman estimate of its *rest pose* in the plane
(``x, y, yaw`` of :func:`ocgp.geometry.rest_pose`: where it stands, which a bottle rocking on
its rim does not change) with a small random-walk drift per step, and fuses each new
measurement into it. An object **may have been pushed** when the end effector's move of this
step came within the object's radius, the end effector's radius and three standard deviations
of the position's uncertainty of it, or of an object that may have been pushed and stands
close enough to touch it (contact passes on, object to object). Such an object, with
``contact="fuse"`` (the default), keeps fusing with more drift (``contact_drift_m``,
``contact_drift_deg`` a step) and a tighter gate; with ``contact="restart"`` it starts over
from the measurement. Every object starts over (the estimate and covariance the perception
reports) when it

* **moved**: the measurement is further from the estimate than the gate of the chi-square
  distribution with 3 degrees of freedom (99.9 %; 99 % while it may be pushed): a fall, a
  slide; with ``confirm_steps`` above 1, only once that many measurements in a row are
  outside (one outside is set aside, the estimate predicted without it: at 1 cm of noise,
  one step in a hundred of a touched bottle would otherwise restart it from a measurement
  3 cm off, where the bounds' first-order input noise cannot see it);
* **is not seen**, without ``unseen_growth``: the perception's held estimate with its grown
  covariance passes through. With ``unseen_growth`` it keeps its tracked estimate instead:
  an object nothing can have touched does not move, unseen or not (its covariance grows by
  the drift); one the end effector may have pushed grows by ``unseen_growth`` a step;
* **was put somewhere by hand** (:meth:`StaticTracker.forget`).

Why fuse through contact: a bottle pushed from the side rocks on its rim while its rest pose
stays put, and an observation made in contact is only as useful as the frame it is
registered in. Restarting there hands the learner the raw measurement exactly where it
learns, and its contact observations then disagree by the noise times the tip's slope (0.5
deg per mm); measured in ``docs/uncertainty.md`` section 3. The risk of fusing is a slow
slide, caught by the gate only after a few steps.

**The pusher's geometry** (``contact_geometry``): the robot knows where its end effector is
to a fraction of a millimetre, and no object can overlap it. Where the fused estimate puts
the end effector's disc inside an object (its axis, at the end effector's height, nearer the
disc's centre than the two radii less ``slack_m``), the estimate is impossible: it is moved
along the line from the disc's centre to the axis until it is not (estimate projection onto
the feasible set, Simon & Chia, "Kalman filtering with state equality constraints", 2002;
the covariance is kept, the conservative choice). And where an object leans away from the
end effector (tilted more than 2 deg, within 45 deg of the line from the disc) while its
estimate stands within reach of the disc, the disc is what tips it: they touch, and the gap
between them, zero with ``slack_m`` as its standard deviation, is fused as a measurement
along the line (a Kalman update, which also shrinks the covariance there). Vision at 1 cm
of noise cannot see a bottle creep 4 mm over 25 steps of pushing; the pusher in contact
with it can. The end effector used is the one of the measurement's moment
(``latency_steps`` steps before the latest).

The output pose is the measured one moved in the plane so that its rest pose is the fused one
(tilt and height as measured: the tip angles are measured, not fused), and its covariance is
the measured one with the planar ``[dx, dy, rz]`` block replaced by the fused covariance.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import wrap_angle, yaw_of
from ocgp.geometry.poses import rest_pose_checked
from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply, rotate

__all__ = ["GATE_CHI2_3DOF", "PLANAR", "StaticTracker"]

Float = NDArray[np.float64]
Bool = NDArray[np.bool_]

PLANAR = (0, 1, 5)
"""Indices of ``x, y, yaw`` in a pose error ``[dx, dy, dz, rx, ry, rz]``."""

GATE_CHI2_3DOF = 16.266
"""The 99.9 % quantile of the chi-square distribution with 3 degrees of freedom: a
measurement further than this (squared Mahalanobis distance) from the fused estimate means
the object moved."""

GATE_CHI2_3DOF_TOUCHED = 11.345
"""The 99 % quantile, for an object the end effector may be pushing: a slide is caught a
step sooner, at the price of a restart in one step of a hundred."""

REACH_SIGMAS = 3.0

LEAN_CONTACT_RAD = math.radians(2.0)
"""Tilt above which a bottle leaning away from the end effector is taken to be touching it:
3.5 times the default tilt noise (0.57 deg a component; 0.2 % of upright bottles seem tilted
further)."""

LEAN_COS = 0.7
"""How squarely the lean must point away from the end effector (cos 45 deg)."""
"""Standard deviations of position uncertainty added to the contact distances."""


def _segment_distance(points: Float, a: Float, b: Float) -> Float:
    """``(N,)`` distance of each point ``(N, 2)`` from the segment ``a``-``b`` (``(2,)``)."""
    ab = b - a
    length2 = float(ab @ ab)
    t = np.zeros(len(points)) if length2 == 0 else np.clip((points - a) @ ab / length2, 0, 1)
    out: Float = np.linalg.norm(points - (a + t[:, None] * ab), axis=1)
    return out


class StaticTracker:
    """Fuses per-frame pose estimates of objects that nothing touched (module docstring).

    Args:
        radii: ``(N,)`` the objects' base radii (m), for their rest poses and contact
            distances.
        ee_radius: the end effector's radius (m).
        drift_m: random-walk standard deviation per step of a resting object's position
            (m): what the tracker allows for creep it cannot see.
        drift_deg: the same for its yaw (degrees).
        contact: ``"fuse"`` or ``"restart"`` an object the end effector may push.
        contact_drift_m: with ``"fuse"``, the extra drift per step of the position of an
            object the end effector may push (m).
        contact_drift_deg: the same for its yaw (degrees).
        contact_geometry: keep the estimates out of the end effector's disc (module
            docstring); needs ``ee_height``.
        ee_height: the end effector's height above the table (m).
        heights: ``(N,)`` the objects' heights (m): an end effector above an object's top
            passes over it (default: every object is taller than the end effector's height).
        slack_m: the overlap allowed before an estimate is moved (m).
        latency_steps: how many steps the measurements lag the end effector's position.
        unseen_growth: ``(m, degrees)``: an object not seen keeps its tracked estimate, whose
            position and yaw standard deviations grow by these a step when the end effector
            may have pushed it (by the drift only when it cannot have been touched); None:
            it starts over from the perception's held estimate and grown covariance.
        confirm_steps: how many measurements in a row must leave the gate before an object
            starts over (1: the first; more: a single outlier is set aside, not fused).
    """

    def __init__(self, radii: ArrayLike, ee_radius: float, drift_m: float,
                 drift_deg: float, contact: Literal["fuse", "restart"] = "fuse",
                 contact_drift_m: float = 5e-4, contact_drift_deg: float = 0.5, *,
                 contact_geometry: bool = False, ee_height: float | None = None,
                 heights: ArrayLike | None = None, slack_m: float = 1e-3,
                 latency_steps: int = 0, confirm_steps: int = 1,
                 unseen_growth: tuple[float, float] | None = None) -> None:
        self.radii = np.asarray(radii, dtype=np.float64)
        if self.radii.ndim != 1 or not np.all(np.isfinite(self.radii)) \
                or np.any(self.radii < 0):
            raise InvalidInputError(f"radii must be (N,) finite and >= 0; got {radii!r}")
        for name, value in (("ee_radius", ee_radius), ("drift_m", drift_m),
                            ("drift_deg", drift_deg)):
            if not (math.isfinite(value) and value >= 0):
                raise InvalidInputError(f"{name} must be finite and >= 0; got {value!r}")
        if contact not in ("restart", "fuse"):
            raise InvalidInputError(f"contact must be 'restart' or 'fuse'; got {contact!r}")
        self.ee_radius = float(ee_radius)
        self.drift_var = np.array([drift_m**2, drift_m**2, math.radians(drift_deg) ** 2])
        self.contact = contact
        self.contact_var = np.array([contact_drift_m**2, contact_drift_m**2,
                                     math.radians(contact_drift_deg) ** 2])
        n = self.radii.size
        self.contact_geometry = bool(contact_geometry)
        if self.contact_geometry and (ee_height is None or not math.isfinite(ee_height)):
            raise InvalidInputError(f"contact_geometry needs a finite ee_height; got "
                                    f"{ee_height!r}")
        self.ee_height = float(ee_height) if ee_height is not None else math.nan
        self.heights = (np.full(n, np.inf) if heights is None
                        else np.asarray(heights, dtype=np.float64).reshape(-1))
        if self.heights.shape != (n,) or np.any(np.isnan(self.heights)):
            raise InvalidInputError(f"heights must be {n} numbers (m); got {heights!r}")
        if not (math.isfinite(slack_m) and slack_m >= 0):
            raise InvalidInputError(f"slack_m must be finite and >= 0; got {slack_m!r}")
        self.slack_m = float(slack_m)
        if int(latency_steps) != latency_steps or latency_steps < 0:
            raise InvalidInputError(f"latency_steps must be an integer >= 0; got "
                                    f"{latency_steps!r}")
        self._ee_history: deque[Float] = deque(maxlen=int(latency_steps) + 1)
        self.projected = np.zeros(n, dtype=np.int64)  # steps moved out of the pusher
        self.contacts = np.zeros(n, dtype=np.int64)  # steps fused with a contact
        if int(confirm_steps) != confirm_steps or confirm_steps < 1:
            raise InvalidInputError(f"confirm_steps must be an integer >= 1; got "
                                    f"{confirm_steps!r}")
        self.confirm_steps = int(confirm_steps)
        self.unseen_var: Float | None = None
        if unseen_growth is not None:
            grow_m, grow_deg = (float(v) for v in unseen_growth)
            if not all(math.isfinite(v) and v >= 0 for v in (grow_m, grow_deg)):
                raise InvalidInputError(f"unseen_growth must be two finite numbers >= 0 "
                                        f"(m, deg); got {unseen_growth!r}")
            self.unseen_var = np.array([grow_m**2, grow_m**2, math.radians(grow_deg) ** 2])
        self._outside = np.zeros(n, dtype=np.int64)  # gate exceedances in a row
        self.held = np.zeros(n, dtype=np.int64)  # measurements set aside
        self.state = np.zeros((n, 3))
        self.cov = np.zeros((n, 3, 3))
        self.fused = np.zeros(n, dtype=np.int64)  # frames fused since the last restart
        self._forgotten = np.zeros(n, dtype=bool)
        self._ee: Float | None = None

    @property
    def n_objects(self) -> int:
        return int(self.radii.size)

    def _rest_planar(self, poses: Float) -> Float:
        rest = rest_pose_checked(poses, self.radii)
        return np.column_stack([rest[:, 0], rest[:, 1], yaw_of(rest)])

    def reset(self, poses: Float, cov: Float, ee_xy: Float) -> tuple[Float, Float]:
        """Start from the first measurement; returns it unchanged."""
        self._check(poses, cov)
        self.state = self._rest_planar(poses)
        self.cov = cov[:, PLANAR][:, :, PLANAR].copy()
        self.fused[:] = 0
        self._forgotten[:] = False
        self._ee = np.array(ee_xy, dtype=np.float64)
        self._ee_history.clear()
        self._ee_history.append(self._ee.copy())
        self.projected[:] = 0
        self.contacts[:] = 0
        self._outside[:] = 0
        self.held[:] = 0
        return poses, cov

    def _check(self, poses: Float, cov: Float) -> None:
        n = self.n_objects
        if poses.shape != (n, 7) or cov.shape != (n, 6, 6):
            raise InvalidInputError(f"the tracker holds {n} objects; got poses {poses.shape} "
                                    f"and cov {cov.shape}")

    def touchable(self, ee_from: Float, ee_to: Float, measured_xy: Float,
                  sigma_xy: Float) -> Bool:
        """``(N,)`` which objects the end effector's move ``ee_from -> ee_to`` may have
        pushed, directly or through objects it pushed (module docstring)."""
        reach = self.radii + self.ee_radius + REACH_SIGMAS * sigma_xy
        hit = _segment_distance(measured_xy, ee_from, ee_to) <= reach
        if not hit.any():
            return hit
        gap = np.linalg.norm(measured_xy[:, None] - measured_xy[None], axis=-1)
        touching = gap <= (self.radii[:, None] + self.radii[None]
                           + REACH_SIGMAS * np.hypot(sigma_xy[:, None], sigma_xy[None]))
        while True:  # contact passes on until no new object joins
            grown = hit | (touching & hit[None, :]).any(axis=1)
            if np.array_equal(grown, hit):
                return hit
            hit = grown

    def update(self, poses: Float, cov: Float, seen: Bool, ee_xy: Float, *,
               lifted: bool = False) -> tuple[Float, Float]:
        """Fuse one step's measurement ``poses (N, 7)``, ``cov (N, 6, 6)``; ``seen (N,)``;
        ``ee_xy (2,)`` where the end effector is now (``lifted``: it was put there by hand,
        through the air, and swept past nothing). Returns the tracked poses and
        covariances."""
        self._check(poses, cov)
        if self._ee is None:
            raise InvalidInputError("StaticTracker.update before reset")
        ee_now = np.array(ee_xy, dtype=np.float64)
        if lifted:
            self._ee = ee_now
        z = self._rest_planar(poses)
        r = cov[:, PLANAR][:, :, PLANAR]
        prior = self.cov + np.diag(self.drift_var)[None]
        sigma_xy = np.sqrt(np.maximum(prior[:, 0, 0], 0) + np.maximum(r[:, 0, 0], 0)
                           + np.maximum(prior[:, 1, 1], 0) + np.maximum(r[:, 1, 1], 0))
        unseen = ~np.asarray(seen, dtype=bool)
        restart = self._forgotten.copy()
        self._forgotten[:] = False
        where = z[:, :2]
        if self.unseen_var is not None:  # an unseen object is where it was tracked
            where = np.where(unseen[:, None], self.state[:, :2], where)
        touched = self.touchable(self._ee, ee_now, where, sigma_xy)
        if self.unseen_var is None:  # the perception's held estimate passes through
            restart |= unseen
        else:  # kept, and grown: a little if nothing can have touched it, a push if it can
            prior = prior + (unseen & touched)[:, None, None] * np.diag(self.unseen_var)[None]
        gate = np.full(len(z), GATE_CHI2_3DOF)
        if self.contact == "restart":
            restart |= touched
        else:  # a touched object may creep or slide: more drift, a tighter gate
            prior = prior + touched[:, None, None] * np.diag(self.contact_var)[None]
            gate = np.where(touched, GATE_CHI2_3DOF_TOUCHED, gate)
        self._ee = ee_now
        innov = z - self.state
        innov[:, 2] = wrap_angle(innov[:, 2])
        s = prior + r
        ok = np.linalg.det(s) > 0
        gain = np.zeros_like(s)
        d2 = np.full(len(z), np.inf)
        if ok.any():
            inv = np.linalg.inv(s[ok])
            d2[ok] = np.einsum("ni,nij,nj->n", innov[ok], inv, innov[ok])
            gain[ok] = prior[ok] @ inv
        if self.unseen_var is not None:
            gain[unseen] = 0.0  # nothing measured: predicted only
        outside = ok & (d2 > gate) & ~unseen
        self._outside = np.where(outside, self._outside + 1, 0)
        # a measurement outside the gate is set aside until confirm_steps in a row say so
        held = outside & (self._outside < self.confirm_steps) & ~restart
        restart |= ~ok | (outside & ~held)
        fuse = ~restart
        gain[held] = 0.0
        new_state = np.where(restart[:, None], z,
                             self.state + np.einsum("nij,nj->ni", gain, innov))
        new_state[:, 2] = wrap_angle(new_state[:, 2])
        eye = np.eye(3)[None]
        fused_cov = (eye - gain) @ prior
        fused_cov = 0.5 * (fused_cov + np.swapaxes(fused_cov, -1, -2))
        self.state = new_state
        self.cov = np.where(restart[:, None, None], r, fused_cov)
        self.fused = np.where(fuse & ~unseen, self.fused + 1, np.where(fuse, self.fused, 0))
        self.held += held
        self._ee_history.append(ee_now.copy())
        if self.contact_geometry:
            self._keep_out_of_pusher(poses, z, np.asarray(seen, dtype=bool), r)
        return self._output(poses, cov, z)

    def axis_at_ee_height(self, poses: Float) -> tuple[Float, Bool]:
        """``(N, 2)`` where each object's axis crosses the end effector's height, for poses
        ``(N, 7)`` (body origin on the axis, at the base), and ``(N,)`` whether the end
        effector's height is on the object at all (standing less than 60 deg from upright,
        and below its top)."""
        axis = rotate(poses[:, 3:], np.array([0.0, 0.0, 1.0]))
        up = axis[:, 2]
        along = (self.ee_height - poses[:, 2]) / np.where(up > 0.5, up, 1.0)
        point = poses[:, :2] + along[:, None] * axis[:, :2]
        on = (up > 0.5) & (along >= 0) & (along <= self.heights)
        return point, on

    def _keep_out_of_pusher(self, poses: Float, z: Float, seen: Bool, r: Float) -> None:
        """The pusher's geometry (module docstring), for each object standing where the end
        effector's height is on it: an estimate overlapping the disc by more than the
        slack is moved just out of it (projection); one leaning away from the disc while its
        estimate stands within reach of it (and is seen) is in contact with it, a measurement
        of the gap (zero, with the slack as its standard deviation) fused along the line."""
        ee = self._ee_history[0]
        measured_axis, on = self.axis_at_ee_height(poses)
        axis = measured_axis + self.state[:, :2] - z[:, :2]  # the estimate's axis
        away = axis - ee
        dist = np.linalg.norm(away, axis=1)
        usable = on & (dist > 1e-9)  # an unseen object cannot overlap the disc either
        normal = away / np.where(usable, dist, 1.0)[:, None]
        gap = dist - (self.radii + self.ee_radius)  # < 0: the disc inside the object
        inside = usable & (gap < -self.slack_m)
        if inside.any():
            self.state[inside, :2] += (-self.slack_m - gap)[inside, None] * normal[inside]
        # leaning away from the pusher, by more than the tilt's noise could make it seem
        up = rotate(poses[:, 3:], np.array([0.0, 0.0, 1.0]))
        lean = np.hypot(up[:, 0], up[:, 1])
        facing = np.einsum("ni,ni->n", up[:, :2], normal) > LEAN_COS * lean
        h = np.zeros((len(z), 3))
        h[:, :2] = normal
        var_n = np.einsum("ni,nij,nj->n", h, self.cov + r, h)
        contact = (usable & seen & ~inside & facing & (lean > math.sin(LEAN_CONTACT_RAD))
                   & (gap > self.slack_m) & (gap < REACH_SIGMAS * np.sqrt(var_n)))
        if contact.any():
            p = self.cov[contact]
            hc = h[contact]
            ph = np.einsum("nij,nj->ni", p, hc)
            gain = ph / (np.einsum("ni,ni->n", hc, ph) + self.slack_m**2)[:, None]
            self.state[contact] -= gain * gap[contact, None]
            p = p - gain[:, :, None] * ph[:, None, :]
            self.cov[contact] = 0.5 * (p + np.swapaxes(p, -1, -2))
        self.projected += inside
        self.contacts += contact

    def _output(self, poses: Float, cov: Float, z: Float) -> tuple[Float, Float]:
        """The measured poses moved so that their rest poses are the tracked ones."""
        out = poses.copy()
        out[:, :2] += self.state[:, :2] - z[:, :2]
        dyaw = wrap_angle(self.state[:, 2] - z[:, 2])
        turn = quat_from_axis_angle(np.tile([0.0, 0.0, 1.0], (len(out), 1)), dyaw)
        q = quat_multiply(turn, poses[:, 3:])
        out[:, 3:] = q / np.linalg.norm(q, axis=1, keepdims=True)
        out_cov = cov.copy()
        idx = np.asarray(PLANAR)
        out_cov[:, idx, :] = 0.0
        out_cov[:, :, idx] = 0.0
        out_cov[:, idx[:, None], idx[None, :]] = self.cov
        return out, out_cov

    def forget(self, i: int) -> None:
        """Restart object ``i`` from its next measurement (it was moved by hand)."""
        self._forgotten[int(i)] = True
