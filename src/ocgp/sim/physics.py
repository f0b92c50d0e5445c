"""The tabletop's physics: MuJoCo model and data, the queries the learner reads, quasi-static moves.

As dm_control splits ``Physics`` from ``Task``, :class:`TabletopPhysics` knows nothing of actions,
noise, falls or episodes (:mod:`ocgp.sim.env` adds those). It answers physics questions (poses,
tip angles, contacts, whether the scene is at rest) and performs quasi-static moves:

1. :meth:`TabletopPhysics.move_ee` sends the end effector to a target along the controller's
   smooth profile (:func:`ocgp.sim.controller.target_path`); the part of the path that stays 1 cm
   clear of every object runs at ``ee_free_speed``, the rest, the push, at ``ee_speed`` (slow
   enough that a leaning bottle follows the end effector instead of being flung past it);
2. the physics then runs until the scene is quasi-static again, i.e. every end-effector and object
   velocity is below ``settle_lin_tol`` (m/s) and ``settle_ang_tol`` (rad/s) at two consecutive
   checks, or until ``max_substeps`` substeps in all (:attr:`StepResult.converged` says which).
   Objects lying on their side (tip angle past :data:`LYING_ANGLE`) are left out of this test and
   get rolling resistance so that they come to rest where they fell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, SimulationError
from ocgp.geometry import tip_angle
from ocgp.sim.builder import build_model
from ocgp.sim.collision import capsule_gaps
from ocgp.sim.controller import MotionConfig, target_path
from ocgp.sim.peaks import TipPeaks
from ocgp.sim.scene import SceneConfig

__all__ = ["LYING_ANGLE", "LYING_ROLLING_FRICTION", "StepResult", "TabletopPhysics"]

_STATE_SIG = mujoco.mjtState.mjSTATE_INTEGRATION

LYING_ANGLE = math.radians(75.0)
"""Tip angle (rad) past which an object counts as lying on its side (past every critical angle
of the :data:`~ocgp.sim.objects.RANDOM_RANGES`, at most 64 degrees)."""

LYING_ROLLING_FRICTION = 0.02
"""Rolling friction (m) given to a lying object's contacts so that it stops rolling."""

_COS_LYING = math.cos(LYING_ANGLE)

_EE_OWNER = -2
"""Owner index of the end effector's geoms in ``TabletopPhysics._geom_owner`` (-1: the world)."""

_ARM_OWNER = -3
"""Owner index of the arm's geoms other than the pushing tool (the panda robot only)."""

F64 = NDArray[np.float64]


def _solid_geoms(model: mujoco.MjModel, i: int) -> list[int]:
    """Ids of object ``i``'s solid geoms: ``obj{i}_geom`` (a cylinder or a box), or a
    compound's ``obj{i}_geom_part0``, ``obj{i}_geom_part1``, ... (:mod:`ocgp.sim.builder`)."""
    one = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"obj{i}_geom")
    if one >= 0:
        return [int(one)]
    out: list[int] = []
    while (g := mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM,
                                  f"obj{i}_geom_part{len(out)}")) >= 0:
        out.append(int(g))
    if not out:  # pragma: no cover - the builder always names them so
        raise SimulationError(f"object {i} has no geom obj{i}_geom or obj{i}_geom_part0")
    return out


@dataclass(frozen=True)
class StepResult:
    """What one quasi-static move did: substeps run and whether the scene came to rest."""

    substeps: int
    converged: bool


class TabletopPhysics:
    """MuJoCo model and data of a tabletop scene, with physics queries and quasi-static moves.

    Args:
        scene: the bottles, the end effector and the physics settings (default
            :class:`SceneConfig`).
        motion: the end-effector speeds and the rest test (default :class:`MotionConfig`).
    """

    def __init__(
        self, scene: SceneConfig | None = None, motion: MotionConfig | None = None
    ) -> None:
        self.scene = SceneConfig() if scene is None else scene
        self.motion = MotionConfig() if motion is None else motion
        self.model = build_model(self.scene)
        self.data = mujoco.MjData(self.model)
        m = self.model
        objects = self.scene.objects
        n = self.n_objects = len(objects)
        self._obj_body = np.array([m.body(f"obj{i}").id for i in range(n)], dtype=np.intp)
        free = [m.joint(f"obj{i}_free").id for i in range(n)]
        self._obj_qadr = np.array([m.jnt_qposadr[j] for j in free], dtype=np.intp)
        self._obj_dadr = np.array([m.jnt_dofadr[j] for j in free], dtype=np.intp)
        # The peak tip angles within a step, sampled at every substep (reads qpos only).
        self.peaks = TipPeaks(self.data, self._obj_qadr + 3)
        self._heights = np.array([spec.height for spec in objects])
        self._reach = np.array([spec.radius for spec in objects]) + self.scene.ee_radius
        parts = [_solid_geoms(m, i) for i in range(n)]
        self._obj_geom = np.array([p[0] for p in parts], dtype=np.intp)
        # Every solid geom of each object (a compound has one per part; a bottle just its
        # cylinder) and the object each belongs to: what set_lying changes.
        self._solid_geom = np.array([g for p in parts for g in p], dtype=np.intp)
        self._solid_owner = np.array([i for i, p in enumerate(parts) for _ in p], dtype=np.intp)
        self._base_rolling = m.geom_friction[self._solid_geom, 2].copy()
        self.lying = np.zeros(n, dtype=bool)
        # Map geom -> object index (or -1 for the world); the robot's geoms -> _EE_OWNER (the
        # part that pushes) or _ARM_OWNER (any other link).
        body_to_obj = -np.ones(m.nbody, dtype=np.intp)
        body_to_obj[self._obj_body] = np.arange(n)
        self._geom_owner = body_to_obj[m.geom_bodyid]
        self._init_robot()
        self._state_size = mujoco.mj_stateSize(m, _STATE_SIG)
        self.substeps_total = 0
        self._bad_qacc = 0

    def _init_robot(self) -> None:
        """The floating end effector's joints and geoms (subclasses set up their robot)."""
        m = self.model
        ee_joints = [m.joint(name) for name in ("ee_x", "ee_y")]
        self._ee_qadr = np.array([m.jnt_qposadr[j.id] for j in ee_joints], dtype=np.intp)
        self._ee_dadr = np.array([m.jnt_dofadr[j.id] for j in ee_joints], dtype=np.intp)
        self._ee_body = m.body("ee").id
        self._geom_owner[m.geom_bodyid == self._ee_body] = _EE_OWNER
        # Feed-forward lead that cancels the actuator damping's lag: kp (u - x) = kv v.
        self._lead = self.scene.ee_kv / self.scene.ee_kp

    # ------------------------------------------------------------------ state
    def get_state(self) -> F64:
        """The full integration state (MuJoCo ``mjSTATE_INTEGRATION``) as a float64 vector."""
        state = np.empty(self._state_size)
        mujoco.mj_getState(self.model, self.data, state, _STATE_SIG)
        return state

    def set_state(self, state: ArrayLike) -> None:
        """Set the integration state and recompute derived quantities."""
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (self._state_size,):
            raise InvalidInputError(
                f"physics state has shape {state.shape}; expected ({self._state_size},) for this "
                "scene (was it taken from an environment with other objects?)"
            )
        mujoco.mj_setState(self.model, self.data, state, _STATE_SIG)
        mujoco.mj_forward(self.model, self.data)
        self._bad_qacc = self._bad_qacc_count()

    def _bad_qacc_count(self) -> int:
        """MuJoCo's count of bad-acceleration resets so far (zeroed by ``mj_resetData``)."""
        return int(self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)

    def reset(self, ee_xy: ArrayLike) -> StepResult:
        """Objects at their specs' placements, upright and at rest; the EE at ``ee_xy``; settle."""
        mujoco.mj_resetData(self.model, self.data)
        self._bad_qacc = self._bad_qacc_count()
        self.set_lying(np.zeros(self.n_objects, dtype=bool))
        self.data.qpos[self._ee_qadr] = ee_xy
        self.data.ctrl[:] = ee_xy
        mujoco.mj_forward(self.model, self.data)
        return self.settle()

    # ------------------------------------------------------------------ queries
    @property
    def ee_xy(self) -> F64:
        """``(2,)`` end-effector position in the table plane."""
        return self.data.qpos[self._ee_qadr].copy()

    @property
    def ee_target(self) -> F64:
        """``(2,)`` current actuator targets."""
        return self.data.ctrl[:2].copy()

    def ee_pose(self) -> F64:
        """``(7,)`` end-effector pose (identity orientation)."""
        x, y = self.data.qpos[self._ee_qadr]
        return np.array([x, y, self.scene.ee_height, 0.0, 0.0, 0.0, 1.0])

    def object_poses(self) -> F64:
        """``(N, 7)`` object base-frame poses ``[x, y, z, qx, qy, qz, qw]``."""
        q = self.data.qpos[self._obj_qadr[:, None] + np.arange(7)]
        out = np.empty((self.n_objects, 7))
        out[:, :3] = q[:, :3]
        out[:, 3:6] = q[:, 4:7]
        out[:, 6] = q[:, 3]
        return out

    def tip_angles(self) -> F64:
        """``(N,)`` true tipping angles (rad) of the objects."""
        if self.n_objects == 0:
            return np.zeros(0)
        return tip_angle(self.object_poses())

    @property
    def object_geoms(self) -> NDArray[np.intp]:
        """``(N,)`` geom ids of the objects' cylinders (a compound's first part)."""
        return self._obj_geom.copy()

    @property
    def solid_geoms(self) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """``(G,)`` ids of every solid geom of the objects (a bottle's cylinder, a box, each
        part of a compound) and ``(G,)`` the index of the object each belongs to."""
        return self._solid_geom.copy(), self._solid_owner.copy()

    def com_positions(self) -> F64:
        """``(N, 3)`` world positions of the objects' centres of mass."""
        return self.data.xipos[self._obj_body].copy()

    def axes(self) -> tuple[F64, F64]:
        """``(N, 3)`` base centres and ``(N, 3)`` top centres of the objects' axes (world)."""
        bases = self.data.xpos[self._obj_body].copy()
        up = self.data.xmat[self._obj_body][:, [2, 5, 8]]
        return bases, bases + self._heights[:, None] * up

    def off_table(self) -> NDArray[np.bool_]:
        """``(N,)`` bool: the object's centre of mass is outside the table top."""
        return ~self.scene.table.contains(self.com_positions()[:, :2])

    def contacts(self) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """``(N,)`` bool EE-object contacts and ``(N, N)`` bool object-object contacts."""
        n = self.n_objects
        ee = np.zeros(n, dtype=bool)
        pairs = np.zeros((n, n), dtype=bool)
        ncon = self.data.ncon
        if ncon:
            owners = self._geom_owner[self.data.contact.geom[:ncon]]
            a, b = owners[:, 0], owners[:, 1]
            ee[b[(a == _EE_OWNER) & (b >= 0)]] = True
            ee[a[(b == _EE_OWNER) & (a >= 0)]] = True
            both = (a >= 0) & (b >= 0)
            pairs[a[both], b[both]] = True
            pairs[b[both], a[both]] = True
        return ee, pairs

    def tracking_error(self) -> float:
        """Distance (m) of the end effector from its commanded target."""
        return float(np.hypot(*(self.ee_xy - self.ee_target)))

    def target_reachable(self) -> bool:
        """Whether the robot can reach its commanded target (the floating one always can: its
        targets are clipped to the workspace, its joint ranges)."""
        return True

    def robot_contacts(self) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """``(N,)`` bool: the tool (or floating end effector) touches object i; ``(N,)`` bool: a
        robot link other than the tool touches object i (always False for the floating robot)."""
        n = self.n_objects
        tool = np.zeros(n, dtype=bool)
        arm = np.zeros(n, dtype=bool)
        ncon = self.data.ncon
        if ncon:
            owners = self._geom_owner[self.data.contact.geom[:ncon]]
            a, b = owners[:, 0], owners[:, 1]
            for flags, code in ((tool, _EE_OWNER), (arm, _ARM_OWNER)):
                flags[b[(a == code) & (b >= 0)]] = True
                flags[a[(b == code) & (a >= 0)]] = True
        return tool, arm

    # ------------------------------------------------------------------ peak tip angles
    def reset_peak(self) -> None:
        """Start a new window for :meth:`peak_tip_angles` (at the current angles)."""
        self.peaks.reset()

    def peak_tip_angles(self) -> F64:
        """``(N,)`` largest true tip angle (rad) of each object at any physics substep since
        :meth:`reset_peak`, and at rest now (:class:`~ocgp.sim.peaks.TipPeaks`)."""
        return self.peaks.angles(self.tip_angles())

    def _robot_moving(self, lin_tol: float, ang_tol: float) -> bool:
        """Whether the floating end effector moves faster than ``lin_tol`` (m/s)."""
        return bool(np.max(np.abs(self.data.qvel[self._ee_dadr])) >= lin_tol)

    def at_rest(self) -> bool:
        """Whether the EE and every object not lying on its side move slower than the settle
        tolerances (updates which objects are lying first)."""
        qvel = self.data.qvel
        lin_tol, ang_tol = self.motion.settle_lin_tol, self.motion.settle_ang_tol
        if self._robot_moving(lin_tol, ang_tol):
            return False
        if self.n_objects == 0:
            return True
        self._update_lying()
        if self.lying.all():
            return True
        v = qvel[self._obj_dadr[~self.lying, None] + np.arange(6)]
        return bool(np.max(np.abs(v[:, :3])) < lin_tol and np.max(np.abs(v[:, 3:])) < ang_tol)

    def _gaps(self, pts: F64) -> F64:
        """``(N, k)`` gaps (m) between EE centres ``pts (k, 3)`` and the objects' capsules."""
        axis = self.data.xmat[self._obj_body][:, [2, 5, 8]] * self._heights[:, None]
        return capsule_gaps(pts, self.data.xpos[self._obj_body], axis, self._heights, self._reach)

    def clearance(self, xy: ArrayLike) -> F64:
        """``(N,)`` gap (m) between an EE at ``xy`` and each object (each bounded by the capsule
        of its radius around its axis); negative where they would overlap."""
        x, y = np.asarray(xy, dtype=np.float64)
        if self.n_objects == 0:
            return np.zeros(0)
        return self._gaps(np.array([[x, y, self.scene.ee_height]]))[:, 0]

    def clear_fraction(self, start: F64, target: F64, margin: float) -> float:
        """Fraction in [0, 1] of the straight EE path ``start -> target`` that stays ``margin``
        away from every object (each bounded by a capsule of its radius around its axis).

        Sampled every millimetre along the path; lying objects count too.
        """
        delta = np.asarray(target, dtype=np.float64) - start
        dist = float(np.hypot(delta[0], delta[1]))
        if self.n_objects == 0 or dist < 1e-12:
            return 1.0
        k = max(2, math.ceil(dist / 1e-3) + 1)
        s = np.linspace(0.0, 1.0, k)
        pts = np.empty((k, 3))
        pts[:, :2] = start + s[:, None] * delta
        pts[:, 2] = self.scene.ee_height
        blocked = np.any(self._gaps(pts) < margin, axis=0)
        if not blocked.any():
            return 1.0
        first = int(np.argmax(blocked))
        return float(s[first - 1]) if first > 0 else 0.0

    # ------------------------------------------------------------------ motion
    def _check_finite(self) -> None:
        if not np.all(np.isfinite(self.data.qpos)) or not np.all(np.isfinite(self.data.qvel)):
            raise SimulationError(
                "the physics diverged (non-finite state); lower the timestep or ee_force_limit"
            )
        bad = self._bad_qacc_count()
        if bad != self._bad_qacc:
            self._bad_qacc = bad
            raise SimulationError(
                f"MuJoCo reset the simulation after a bad acceleration at t={self.data.time:.3f} "
                "s; lower the timestep or ee_force_limit"
            )

    def settle(self, budget: int | None = None) -> StepResult:
        """Run with the current targets until at rest (two checks in a row) or for ``budget``
        substeps (default ``max_substeps``)."""
        m, d = self.model, self.data
        budget = self.motion.max_substeps if budget is None else budget
        every = self.motion.check_every
        done = 0
        calm = 0
        while done < budget:
            k = min(every, budget - done)
            for _ in range(k):  # one substep at a time, as mj_step(m, d, k) does, to sample
                mujoco.mj_step(m, d)
                self.peaks.sample()
            done += k
            if self.at_rest():
                calm += 1
                if calm >= 2:
                    break
            else:
                calm = 0
        mujoco.mj_forward(m, d)
        self.substeps_total += done
        self._check_finite()
        return StepResult(done, calm >= 2)

    def teleport_ee(self, xy: ArrayLike) -> StepResult:
        """Put the EE at ``xy`` at rest (as if lifted and set down there), then settle."""
        self.data.qpos[self._ee_qadr] = xy
        self.data.qvel[self._ee_dadr] = 0.0
        self.data.ctrl[:2] = xy
        mujoco.mj_forward(self.model, self.data)
        return self.settle()

    def _drive(self, p0: F64, p1: F64, speed: float, budget: int) -> int:
        """Step along the controller's targets for ``p0 -> p1`` at ``speed``; substeps run."""
        m, d = self.model, self.data
        ctrl = target_path(
            p0, p1, speed, m.opt.timestep, self._lead, budget, self.scene.workspace
        )
        if not len(ctrl):
            return 0
        ctrl_all = d.ctrl
        for target in ctrl:
            ctrl_all[:2] = target
            mujoco.mj_step(m, d)
            self.peaks.sample()
        d.ctrl[:2] = p1
        return len(ctrl)

    def _hold(self, target: F64) -> None:
        """Leave the actuators commanding ``target`` (the floating robot's x/y targets)."""
        self.data.ctrl[:2] = target

    def move_ee(self, target: ArrayLike, speed: float | None = None) -> StepResult:
        """Move the EE to ``target`` (``(2,)``, inside the workspace) and wait for rest.

        With ``speed`` given, the whole move runs at that average speed. By default the part of
        the path that stays 1 cm clear of every object runs at ``ee_free_speed`` and the rest (the
        push) at ``ee_speed``, each part a smooth start-stop profile.
        """
        start = self.ee_xy
        target = np.asarray(target, dtype=np.float64)
        budget = self.motion.max_substeps
        if speed is not None:
            n = self._drive(start, target, float(speed), budget)
        else:
            frac = self.clear_fraction(start, target, margin=0.01)
            free = self.motion.ee_free_speed
            if frac >= 1.0:
                n = self._drive(start, target, free, budget)
            else:
                mid = start + frac * (target - start)
                n = self._drive(start, mid, free, budget)
                n += self._drive(mid, target, self.motion.ee_speed, budget - n)
        self._hold(target)
        self.substeps_total += n
        rest = self.settle(budget - n)
        return StepResult(n + rest.substeps, rest.converged)

    def set_lying(self, lying: ArrayLike) -> None:
        """Mark objects as lying on their side: left out of the rest test, rolling resistance on.

        A bottle on its side would otherwise roll on and on (the bottles' contacts have sliding and
        torsional friction only). A lying object's contacts get MuJoCo's rolling friction
        (``condim`` 6, coefficient :data:`LYING_ROLLING_FRICTION` m), so it comes to rest where it
        fell. Objects tilted less than :data:`LYING_ANGLE` are untouched.
        """
        flags = np.asarray(lying, dtype=bool).copy()
        self.lying = flags
        m = self.model
        on = flags[self._solid_owner]
        m.geom_condim[self._solid_geom] = np.where(on, 6, 4)
        m.geom_friction[self._solid_geom, 2] = np.where(
            on, LYING_ROLLING_FRICTION, self._base_rolling
        )

    def _update_lying(self) -> None:
        q = self.data.qpos[self._obj_qadr[:, None] + np.arange(4, 6)]  # (qx, qy) of each object
        # cos(tip angle) = 1 - 2 (qx^2 + qy^2), as in ocgp.geometry.tip_angle.
        lying = 1.0 - 2.0 * np.sum(q * q, axis=1) < _COS_LYING
        if np.any(lying != self.lying):
            self.set_lying(lying)

    def place(self, i: int, x: float, y: float, yaw: float) -> None:
        """Put object ``i`` upright, at rest, base centre at ``(x, y)``, heading ``yaw``."""
        adr = self._obj_qadr[i]
        dadr = self._obj_dadr[i]
        half = 0.5 * yaw
        self.data.qpos[adr : adr + 7] = [x, y, 0.0, math.cos(half), 0.0, 0.0, math.sin(half)]
        self.data.qvel[dadr : dadr + 6] = 0.0
        self._update_lying()
        mujoco.mj_forward(self.model, self.data)
