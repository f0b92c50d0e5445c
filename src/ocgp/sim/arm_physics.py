"""The tabletop physics with the Panda arm pushing: joint servos driven through differential IK.

:class:`ArmPhysics` is :class:`~ocgp.sim.physics.TabletopPhysics` with the floating sphere replaced
by the arm of :mod:`ocgp.sim.panda`; the queries (poses, tip angles, contacts, rest) and the
quasi-static move keep their meaning, with the rod's tip in the sphere's place:

* ``ee_xy`` / ``ee_pose`` are the tool tip's, from forward kinematics of the physics state;
* a move ``p0 -> p1`` solves :class:`~ocgp.sim.arm_ik.ArmIK` on the arm's kinematic copy at
  waypoints every :data:`WAYPOINT_SPACING` (2 cm) along the straight tip path (each from the
  previous solution, the first from the joint targets in force), then runs the physics with
  joint targets interpolated between the waypoints' solutions along the controller's smooth
  start-stop profile (speeds capped at :data:`ARM_MAX_SPEED`), one target per substep, leading
  by the servo's damping lag (as the floating controller does) and by its inertial lag (the
  joint-space inertia's diagonal times the profile's acceleration, over the stiffness);
* the commanded tip target lives in the mocap body ``ee_target`` (part of the integration state,
  so snapshots restore it); :attr:`last_ik` is the IK result for the end of the last move.

Targets the arm cannot reach are not clipped: the IK returns the closest configuration its
limits allow and :attr:`last_ik` says how far it misses (``reachable`` False).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.sim.arm_ik import ArmIK, IKResult
from ocgp.sim.controller import MotionConfig, smoothstep
from ocgp.sim.panda import ARM_JOINTS, ARM_PREFIX, HOME_Q, SERVO_KP, SERVO_KV, mount_pose
from ocgp.sim.physics import _ARM_OWNER, _EE_OWNER, StepResult, TabletopPhysics
from ocgp.sim.scene import SceneConfig

__all__ = ["ARM_MAX_SPEED", "WAYPOINT_SPACING", "ArmPhysics"]

F64 = NDArray[np.float64]

WAYPOINT_SPACING = 0.02
"""Distance (m) between IK waypoints along a move (one per move of up to ``max_step``); between
them the joint targets are linear in the path parameter, and over 2 cm the tip then leaves the
straight line by 0.17 mm median, 0.3 mm at most (the chord error of joint-space interpolation,
measured over 200 random 2 cm moves in the reach rectangle)."""


ARM_MAX_SPEED = 0.15
"""Fastest average tip speed (m/s) of a move: the floating robot's free moves run at 0.5 m/s, whose
start-stop profile peaks at 75 m/s^2 over 2 cm, far beyond what the arm's torque limits allow
(the real Panda's Cartesian acceleration limit is 13 m/s^2); at 0.15 m/s it peaks at 7 m/s^2."""


class ArmPhysics(TabletopPhysics):
    """Tabletop physics whose robot is the Panda arm (``scene.robot == "panda"``)."""

    def __init__(self, scene: SceneConfig, motion: MotionConfig | None = None) -> None:
        super().__init__(scene, motion)
        self.ik = ArmIK(mount_pose(self.scene.start_xy), self.scene.ee_radius)
        self.last_ik: IKResult | None = None

    def _init_robot(self) -> None:
        m = self.model
        joints = [m.joint(ARM_PREFIX + name) for name in ARM_JOINTS]
        self._arm_qadr = np.array([m.jnt_qposadr[j.id] for j in joints], dtype=np.intp)
        self._arm_dadr = np.array([m.jnt_dofadr[j.id] for j in joints], dtype=np.intp)
        self._arm_ctrl = np.array(
            [m.actuator(ARM_PREFIX + name.split(":")[-1]).id for name in ARM_JOINTS],
            dtype=np.intp,
        )
        self.joint_range = np.array([j.range for j in joints])
        self._site = m.site(ARM_PREFIX + "tool_tip").id
        self._tool_geom = m.geom(ARM_PREFIX + "tool").id
        arm_bodies = [b for b in range(m.nbody) if m.body(b).name.startswith(ARM_PREFIX)]
        self._link_bodies = np.array(arm_bodies, dtype=np.intp)
        arm_geom = np.isin(m.geom_bodyid, arm_bodies)
        self._geom_owner[arm_geom] = _ARM_OWNER
        self._geom_owner[self._tool_geom] = _EE_OWNER
        self._mocap = int(m.body_mocapid[m.body("ee_target").id])
        damping = m.dof_damping[self._arm_dadr]
        # Servo lag: kp (u - q) = (kv + joint damping) qdot at constant speed; lead by it.
        self._kp = np.array(SERVO_KP)
        # Where the arm joints' diagonal entries of the joint-space inertia sit in MjData.M
        # (compressed rows: a row's diagonal is its last entry).
        self._m_diag = (m.M_rowadr + m.M_rownnz - 1)[self._arm_dadr]
        self._lead = (np.array(SERVO_KV) + damping) / self._kp
        self._vel6 = np.zeros(6)

    # ------------------------------------------------------------------ queries
    @property
    def link_positions(self) -> F64:
        """``(L + 1, 3)`` world positions (m) of the arm's link frames, base to hand, then the
        tool tip: the chain the figures and recordings draw."""
        chain: F64 = np.vstack([self.data.xpos[self._link_bodies], self.tip_position()[None]])
        return chain

    @property
    def arm_q(self) -> F64:
        """``(7,)`` arm joint positions (rad)."""
        return self.data.qpos[self._arm_qadr].copy()

    @property
    def arm_ctrl(self) -> F64:
        """``(7,)`` arm joint targets (rad) in force."""
        return self.data.ctrl[self._arm_ctrl].copy()

    def tip_position(self) -> F64:
        """``(3,)`` tool-tip position (m) from the physics state."""
        return self.data.site_xpos[self._site].copy()

    @property
    def ee_xy(self) -> F64:
        """``(2,)`` tool-tip position in the table plane."""
        return self.data.site_xpos[self._site, :2].copy()

    @property
    def ee_target(self) -> F64:
        """``(2,)`` the commanded tip target."""
        return self.data.mocap_pos[self._mocap, :2].copy()

    def ee_pose(self) -> F64:
        """``(7,)`` tool-tip pose ``[x, y, z, qx, qy, qz, qw]`` (forward kinematics; about the
        identity orientation while the rod points down, ``qw >= 0``)."""
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, self.data.site_xmat[self._site])
        if quat[0] < 0.0:
            quat = -quat
        out = np.empty(7)
        out[:3] = self.data.site_xpos[self._site]
        out[3:6] = quat[1:]
        out[6] = quat[0]
        return out

    def tracking_error(self) -> float:
        """Distance (m) of the tool tip from the commanded target (at ``ee_height``)."""
        gap = self.data.site_xpos[self._site] - self.data.mocap_pos[self._mocap]
        return float(np.linalg.norm(gap))

    def target_reachable(self) -> bool:
        """Whether the IK reached the last move's target within tolerance, off the joint limits."""
        return self.last_ik is not None and self.last_ik.reachable

    def _robot_moving(self, lin_tol: float, ang_tol: float) -> bool:
        """Whether the tool tip moves faster than ``lin_tol`` (m/s) or turns faster than
        ``ang_tol`` (rad/s)."""
        mujoco.mj_objectVelocity(
            self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self._site, self._vel6, 0
        )
        return bool(
            np.max(np.abs(self._vel6[3:])) >= lin_tol or np.max(np.abs(self._vel6[:3])) >= ang_tol
        )

    # ------------------------------------------------------------------ state changes
    def _put(self, q: F64, target_xy: F64) -> None:
        d = self.data
        d.qpos[self._arm_qadr] = q
        d.qvel[self._arm_dadr] = 0.0
        d.ctrl[self._arm_ctrl] = q
        d.mocap_pos[self._mocap] = [target_xy[0], target_xy[1], self.scene.ee_height]

    def _solve(self, q_start: F64, xy: ArrayLike) -> IKResult:
        x, y = np.asarray(xy, dtype=np.float64)
        return self.ik.solve(q_start, np.array([x, y, self.scene.ee_height]))

    def reset(self, ee_xy: ArrayLike) -> StepResult:
        """Objects at their specs' placements; the tip at ``ee_xy`` (IK from :data:`HOME_Q`)."""
        mujoco.mj_resetData(self.model, self.data)
        self._bad_qacc = self._bad_qacc_count()
        self.set_lying(np.zeros(self.n_objects, dtype=bool))
        xy = np.asarray(ee_xy, dtype=np.float64)
        self.last_ik = self._solve(HOME_Q, xy)
        self._put(self.last_ik.q, xy)
        mujoco.mj_forward(self.model, self.data)
        return self.settle()

    def teleport_ee(self, xy: ArrayLike) -> StepResult:
        """Put the tip at ``xy`` at rest (the arm lifted over and set down there), then settle."""
        xy = np.asarray(xy, dtype=np.float64)
        result = self._solve(self.arm_ctrl, xy)
        if not result.reachable:  # a long jump may end in a poor local solution: from home too
            home = self._solve(HOME_Q, xy)
            if home.error_m < result.error_m:
                result = home
        self.last_ik = result
        self._put(self.last_ik.q, xy)
        mujoco.mj_forward(self.model, self.data)
        return self.settle()

    def _drive(self, p0: F64, p1: F64, speed: float, budget: int) -> int:
        """Step along joint targets for the tip path ``p0 -> p1`` at ``speed``; substeps run."""
        m, d = self.model, self.data
        delta = p1 - p0
        dist = float(np.hypot(delta[0], delta[1]))
        if dist < 1e-9 or budget <= 0:
            return 0
        speed = min(speed, ARM_MAX_SPEED)
        n = min(budget, max(1, math.ceil(dist / (speed * m.opt.timestep))))
        k = max(1, math.ceil(dist / WAYPOINT_SPACING))
        qs = np.empty((k + 1, 7))
        qs[0] = d.ctrl[self._arm_ctrl]
        result = None
        for j in range(1, k + 1):
            result = self._solve(qs[j - 1], p0 + (j / k) * delta)
            qs[j] = result.q
        self.last_ik = result
        d.mocap_pos[self._mocap] = [p1[0], p1[1], self.scene.ee_height]
        s = np.arange(1, n + 1) / n
        u = smoothstep(s) * k  # path parameter in waypoint units
        seg = np.minimum(u.astype(np.intp), k - 1)
        frac = (u - seg)[:, None]
        slope = qs[seg + 1] - qs[seg]  # dq per waypoint unit
        targets = qs[seg] + frac * slope
        du_dt = (6.0 * s * (1.0 - s) * k / (n * m.opt.timestep))[:, None]
        targets += self._lead * du_dt * slope
        # Inertial lead: each servo also supplies its joint's share of the acceleration,
        # M_jj qdd / kp (the joint-space inertia's diagonal at the move's start).
        d2u_dt2 = (6.0 * (1.0 - 2.0 * s) * k / (n * m.opt.timestep) ** 2)[:, None]
        targets += (d.M[self._m_diag] / self._kp) * d2u_dt2 * slope
        np.clip(targets, self.joint_range[:, 0], self.joint_range[:, 1], out=targets)
        ctrl_idx = self._arm_ctrl
        for target in targets:
            d.ctrl[ctrl_idx] = target
            mujoco.mj_step(m, d)
            self.peaks.sample()
        d.ctrl[ctrl_idx] = qs[k]
        return n

    def _hold(self, target: F64) -> None:
        """The joint targets stay those of the move's end; only the commanded tip is recorded."""
        self.data.mocap_pos[self._mocap] = [target[0], target[1], self.scene.ee_height]
