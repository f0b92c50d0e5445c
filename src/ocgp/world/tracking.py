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
  slide;
* **is not seen**: the perception's held estimate with its grown covariance passes through;
* **was put somewhere by hand** (:meth:`StaticTracker.forget`).

Why fuse through contact: a bottle pushed from the side rocks on its rim while its rest pose
stays put, and an observation made in contact is only as useful as the frame it is
registered in. Restarting there hands the learner the raw measurement exactly where it
learns, and its contact observations then disagree by the noise times the tip's slope (0.5
deg per mm); measured in ``docs/uncertainty.md`` section 3. The risk of fusing is a slow
slide, caught by the gate only after a few steps.

The output pose is the measured one moved in the plane so that its rest pose is the fused one
(tilt and height as measured: the tip angles are measured, not fused), and its covariance is
the measured one with the planar ``[dx, dy, rz]`` block replaced by the fused covariance.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import wrap_angle, yaw_of
from ocgp.geometry.poses import rest_pose_checked
from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply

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
    """

    def __init__(self, radii: ArrayLike, ee_radius: float, drift_m: float,
                 drift_deg: float, contact: Literal["fuse", "restart"] = "fuse",
                 contact_drift_m: float = 5e-4, contact_drift_deg: float = 0.5) -> None:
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
        restart = ~np.asarray(seen, dtype=bool) | self._forgotten
        self._forgotten[:] = False
        touched = self.touchable(self._ee, ee_now, z[:, :2], sigma_xy)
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
        restart |= ~ok | (d2 > gate)
        fuse = ~restart
        new_state = np.where(restart[:, None], z,
                             self.state + np.einsum("nij,nj->ni", gain, innov))
        new_state[:, 2] = wrap_angle(new_state[:, 2])
        eye = np.eye(3)[None]
        fused_cov = (eye - gain) @ prior
        fused_cov = 0.5 * (fused_cov + np.swapaxes(fused_cov, -1, -2))
        self.state = new_state
        self.cov = np.where(restart[:, None, None], r, fused_cov)
        self.fused = np.where(fuse, self.fused + 1, 0)
        return self._output(poses, cov, z)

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
