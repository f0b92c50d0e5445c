"""The tabletop pushing environment: :class:`TabletopPhysics` and :class:`TabletopPushEnv`.

As dm_control splits ``Physics`` from ``Task``, :class:`TabletopPhysics` owns the MuJoCo model and
data and answers physics questions (poses, tip angles, contacts, whether the scene is at rest) and
performs quasi-static end-effector moves; :class:`TabletopPushEnv` adds the gymnasium interface,
action checking, observation noise, the ``fallen`` bookkeeping and seeding.

One environment step (the paper assumes quasi-static interaction):

1. the action ``(dx, dy)`` is checked (shape ``(2,)``, finite) and clipped to length ``max_step``;
2. the end-effector target goes from the current position to ``position + (dx, dy)`` (clipped to the
   workspace) along a smooth ``3s^2 - 2s^3`` profile, updated at every physics substep, so the
   motion is a continuous push that starts and ends at rest. The part of the path that stays 1 cm
   clear of every object runs at ``ee_free_speed``; the rest, the push, at ``ee_speed`` (slow
   enough that a leaning bottle follows the end effector instead of being flung past it);
3. the physics then runs until the scene is quasi-static again, i.e. every end-effector and object
   velocity is below ``settle_lin_tol`` (m/s) and ``settle_ang_tol`` (rad/s) at two consecutive
   checks, or until ``max_substeps`` substeps in all (``info["converged"]`` says which). Objects
   lying on their side (tip angle past :data:`LYING_ANGLE`) are left out of this test and get
   rolling resistance so that they come to rest where they fell.

Tipping angle: the angle between an object's z axis and the world z axis
(:func:`ocgp.geometry.tip_angle`). An object has *fallen* once its angle passes ``fall_angle`` or
its centre of mass leaves the table; the flag stays set until the next ``reset`` (or
``place_object`` for that object).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces

from ocgp.errors import InvalidInputError, SimulationError, describe
from ocgp.geometry import tip_angle
from ocgp.sim.objects import ObjectSpec, random_objects
from ocgp.sim.scene import SceneConfig, Workspace, _check_objects, build_model

__all__ = ["StepResult", "TabletopPhysics", "TabletopPushEnv", "TabletopState"]

_STATE_SIG = mujoco.mjtState.mjSTATE_INTEGRATION

OBS_POSITION_BOUND = 10.0
"""Bound (m) of object positions in the observation space (the table is a few decimetres)."""

LYING_ANGLE = math.radians(75.0)
"""Tip angle (rad) past which an object counts as lying on its side (past every critical angle
of the :data:`~ocgp.sim.objects.RANDOM_RANGES`, at most 64 degrees)."""

LYING_ROLLING_FRICTION = 0.02
"""Rolling friction (m) given to a lying object's contacts so that it stops rolling."""

_COS_LYING = math.cos(LYING_ANGLE)


def _smoothstep(s: np.ndarray) -> np.ndarray:
    return s * s * (3.0 - 2.0 * s)


def _segment_distance(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> float:
    """Shortest distance between segments ``p0-p1`` and ``q0-q1`` in 3-D.

    Ericson, *Real-Time Collision Detection*, Sec. 5.1.9 (ClosestPtSegmentSegment).
    """
    d1 = p1 - p0
    d2 = q1 - q0
    r = p0 - q0
    a = float(d1 @ d1)
    e = float(d2 @ d2)
    f = float(d2 @ r)
    eps = 1e-15
    if a <= eps and e <= eps:
        return float(np.linalg.norm(r))
    if a <= eps:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = float(d1 @ r)
        if e <= eps:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = float(d1 @ d2)
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    return float(np.linalg.norm(p0 + d1 * s - (q0 + d2 * t)))


@dataclass(frozen=True)
class StepResult:
    """What one quasi-static move did: substeps run and whether the scene came to rest."""

    substeps: int
    converged: bool


class TabletopPhysics:
    """MuJoCo model and data of a tabletop scene, with physics queries and quasi-static moves.

    Args:
        objects: the bottles.
        config: the rest of the scene.
        ee_speed: average end-effector speed (m/s) of a move that comes near an object.
        ee_free_speed: average end-effector speed (m/s) of a move (or part) clear of objects.
        max_substeps: cap on physics substeps per move (or settle).
        settle_lin_tol: linear speed (m/s) below which a body counts as at rest.
        settle_ang_tol: angular speed (rad/s) below which a body counts as at rest.
        check_every: substeps between two rest tests.
    """

    def __init__(
        self,
        objects: list[ObjectSpec],
        config: SceneConfig,
        *,
        ee_speed: float = 0.05,
        ee_free_speed: float = 0.5,
        max_substeps: int = 400,
        settle_lin_tol: float = 2e-3,
        settle_ang_tol: float = 2e-2,
        check_every: int = 3,
    ) -> None:
        self.objects = list(objects)
        self.config = config
        self.ee_speed = float(ee_speed)
        self.ee_free_speed = float(ee_free_speed)
        self.max_substeps = int(max_substeps)
        self.settle_lin_tol = float(settle_lin_tol)
        self.settle_ang_tol = float(settle_ang_tol)
        self.check_every = int(check_every)
        self.model = build_model(self.objects, config)
        self.data = mujoco.MjData(self.model)
        m = self.model
        n = len(self.objects)
        self.n_objects = n
        self._ee_qadr = np.array(
            [m.jnt_qposadr[m.joint(name).id] for name in ("ee_x", "ee_y")], dtype=np.intp
        )
        self._ee_dadr = np.array(
            [m.jnt_dofadr[m.joint(name).id] for name in ("ee_x", "ee_y")], dtype=np.intp
        )
        self._ee_body = m.body("ee").id
        self._obj_body = np.array([m.body(f"obj{i}").id for i in range(n)], dtype=np.intp)
        self._obj_qadr = np.array(
            [m.jnt_qposadr[m.joint(f"obj{i}_free").id] for i in range(n)], dtype=np.intp
        )
        self._obj_dadr = np.array(
            [m.jnt_dofadr[m.joint(f"obj{i}_free").id] for i in range(n)], dtype=np.intp
        )
        self._obj_dofs = (self._obj_dadr[:, None] + np.arange(6)).ravel()
        self._heights = np.array([spec.height for spec in self.objects])
        self._reach = np.array([spec.radius for spec in self.objects]) + config.ee_radius
        self._obj_geom = np.array([m.geom(f"obj{i}_geom").id for i in range(n)], dtype=np.intp)
        self._base_rolling = m.geom_friction[self._obj_geom, 2].copy()
        self.lying = np.zeros(n, dtype=bool)
        # Map geom -> object index (or -1); the EE geom -> -2.
        body_to_obj = -np.ones(m.nbody, dtype=np.intp)
        body_to_obj[self._obj_body] = np.arange(n)
        body_to_obj[self._ee_body] = -2
        self._geom_owner = body_to_obj[m.geom_bodyid]
        self._state_size = mujoco.mj_stateSize(m, _STATE_SIG)
        # Feed-forward lead that cancels the actuator damping's lag: kp (u - x) = kv v.
        self._lead = config.ee_kv / config.ee_kp
        self.substeps_total = 0
        self._bad_qacc = 0

    # ------------------------------------------------------------------ state
    def get_state(self) -> np.ndarray:
        """The full integration state (MuJoCo ``mjSTATE_INTEGRATION``) as a float64 vector."""
        state = np.empty(self._state_size)
        mujoco.mj_getState(self.model, self.data, state, _STATE_SIG)
        return state

    def set_state(self, state: np.ndarray) -> None:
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

    def reset(self, ee_xy: np.ndarray) -> StepResult:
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
    def ee_xy(self) -> np.ndarray:
        """``(2,)`` end-effector position in the table plane."""
        return self.data.qpos[self._ee_qadr].copy()

    @property
    def ee_target(self) -> np.ndarray:
        """``(2,)`` current actuator targets."""
        return self.data.ctrl[:2].copy()

    def ee_pose(self) -> np.ndarray:
        """``(7,)`` end-effector pose (identity orientation)."""
        x, y = self.data.qpos[self._ee_qadr]
        return np.array([x, y, self.config.ee_height, 0.0, 0.0, 0.0, 1.0])

    def object_poses(self) -> np.ndarray:
        """``(N, 7)`` object base-frame poses ``[x, y, z, qx, qy, qz, qw]``."""
        q = self.data.qpos[self._obj_qadr[:, None] + np.arange(7)]
        out = np.empty((self.n_objects, 7))
        out[:, :3] = q[:, :3]
        out[:, 3:6] = q[:, 4:7]
        out[:, 6] = q[:, 3]
        return out

    def tip_angles(self) -> np.ndarray:
        """``(N,)`` true tipping angles (rad) of the objects."""
        if self.n_objects == 0:
            return np.zeros(0)
        return tip_angle(self.object_poses())

    def com_positions(self) -> np.ndarray:
        """``(N, 3)`` world positions of the objects' centres of mass."""
        return self.data.xipos[self._obj_body].copy()

    def off_table(self) -> np.ndarray:
        """``(N,)`` bool: the object's centre of mass is outside the table top."""
        return ~self.config.table.contains(self.com_positions()[:, :2])

    def contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """``(N,)`` bool EE-object contacts and ``(N, N)`` bool object-object contacts."""
        n = self.n_objects
        ee = np.zeros(n, dtype=bool)
        pairs = np.zeros((n, n), dtype=bool)
        ncon = self.data.ncon
        if ncon:
            owners = self._geom_owner[self.data.contact.geom[:ncon]]
            a, b = owners[:, 0], owners[:, 1]
            ee[b[(a == -2) & (b >= 0)]] = True
            ee[a[(b == -2) & (a >= 0)]] = True
            both = (a >= 0) & (b >= 0)
            pairs[a[both], b[both]] = True
            pairs[b[both], a[both]] = True
        return ee, pairs

    def at_rest(self) -> bool:
        """Whether the EE and every object not lying on its side move slower than the settle
        tolerances (updates which objects are lying first)."""
        qvel = self.data.qvel
        if np.max(np.abs(qvel[self._ee_dadr])) >= self.settle_lin_tol:
            return False
        if self.n_objects == 0:
            return True
        self._update_lying()
        if self.lying.all():
            return True
        v = qvel[self._obj_dadr[~self.lying, None] + np.arange(6)]
        return bool(
            np.max(np.abs(v[:, :3])) < self.settle_lin_tol
            and np.max(np.abs(v[:, 3:])) < self.settle_ang_tol
        )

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
        budget = self.max_substeps if budget is None else budget
        done = 0
        calm = 0
        while done < budget:
            k = min(self.check_every, budget - done)
            mujoco.mj_step(m, d, k)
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

    def _gaps(self, pts: np.ndarray) -> np.ndarray:
        """``(N, k)`` distances from EE centres ``pts (k, 3)`` to each object's axis segment,
        minus the object's radius and the EE radius (negative: the EE would overlap it)."""
        q0 = self.data.xpos[self._obj_body]  # (N, 3) base centres
        axis = self.data.xmat[self._obj_body][:, [2, 5, 8]] * self._heights[:, None]  # (N, 3)
        rel = pts[None, :, :] - q0[:, None, :]  # (N, k, 3)
        t = np.clip(np.einsum("nkd,nd->nk", rel, axis) / self._heights[:, None] ** 2, 0.0, 1.0)
        dist = np.linalg.norm(rel - t[..., None] * axis[:, None, :], axis=-1)
        return dist - self._reach[:, None]

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """``(N,)`` gap (m) between an EE at ``xy`` and each object (each bounded by the capsule
        of its radius around its axis); negative where they would overlap."""
        pts = np.array([[xy[0], xy[1], self.config.ee_height]])
        if self.n_objects == 0:
            return np.zeros(0)
        return self._gaps(pts)[:, 0]

    def teleport_ee(self, xy: np.ndarray) -> StepResult:
        """Put the EE at ``xy`` at rest (as if lifted and set down there), then settle."""
        self.data.qpos[self._ee_qadr] = xy
        self.data.qvel[self._ee_dadr] = 0.0
        self.data.ctrl[:2] = xy
        mujoco.mj_forward(self.model, self.data)
        return self.settle()

    def clear_fraction(self, start: np.ndarray, target: np.ndarray, margin: float) -> float:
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
        pts[:, 2] = self.config.ee_height
        blocked = np.any(self._gaps(pts) < margin, axis=0)
        if not blocked.any():
            return 1.0
        first = int(np.argmax(blocked))
        return float(s[first - 1]) if first > 0 else 0.0

    def _drive(self, p0: np.ndarray, p1: np.ndarray, speed: float, budget: int) -> int:
        """Move the actuator targets from ``p0`` to ``p1`` along a smoothstep at ``speed``."""
        m, d = self.model, self.data
        delta = p1 - p0
        dist = float(np.hypot(delta[0], delta[1]))
        if dist < 1e-9 or budget <= 0:
            return 0
        dt = m.opt.timestep
        n = min(budget, max(1, math.ceil(dist / (speed * dt))))
        s = np.arange(1, n + 1) / n
        pos = p0 + _smoothstep(s)[:, None] * delta
        # Lead the target by kv/kp times the profile's velocity so the damping does not make the
        # EE lag behind it (the lead is zero at both ends of the move).
        vel = (6.0 * s * (1.0 - s) / (n * dt))[:, None] * delta
        ctrl = self.config.workspace.clip(pos + self._lead * vel)
        ctrl_all = d.ctrl
        for i in range(n):
            ctrl_all[:2] = ctrl[i]
            mujoco.mj_step(m, d)
        d.ctrl[:2] = p1
        return n

    def move_ee(self, target: np.ndarray, speed: float | None = None) -> StepResult:
        """Move the EE to ``target`` (``(2,)``, inside the workspace) and wait for rest.

        With ``speed`` given, the whole move runs at that average speed. By default the part of
        the path that stays 1 cm clear of every object runs at ``ee_free_speed`` and the rest (the
        push) at ``ee_speed``, each part a smooth start-stop profile.
        """
        start = self.ee_xy
        target = np.asarray(target, dtype=np.float64)
        budget = self.max_substeps
        if speed is not None:
            n = self._drive(start, target, float(speed), budget)
        else:
            frac = self.clear_fraction(start, target, margin=0.01)
            delta = target - start
            if frac >= 1.0:
                n = self._drive(start, target, self.ee_free_speed, budget)
            else:
                mid = start + frac * delta
                n = self._drive(start, mid, self.ee_free_speed, budget)
                n += self._drive(mid, target, self.ee_speed, budget - n)
        self.data.ctrl[:2] = target
        self.substeps_total += n
        rest = self.settle(self.max_substeps - n)
        return StepResult(n + rest.substeps, rest.converged)

    def set_lying(self, lying: np.ndarray) -> None:
        """Mark objects as lying on their side: left out of the rest test, rolling resistance on.

        A bottle on its side would otherwise roll on and on (the bottles' contacts have sliding and
        torsional friction only). A lying object's contacts get MuJoCo's rolling friction
        (``condim`` 6, coefficient :data:`LYING_ROLLING_FRICTION` m), so it comes to rest where it
        fell. Objects tilted less than :data:`LYING_ANGLE` are untouched.
        """
        lying = np.asarray(lying, dtype=bool).copy()
        self.lying = lying
        m = self.model
        m.geom_condim[self._obj_geom] = np.where(lying, 6, 4)
        m.geom_friction[self._obj_geom, 2] = np.where(
            lying, LYING_ROLLING_FRICTION, self._base_rolling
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


@dataclass(frozen=True)
class TabletopState:
    """A snapshot of a :class:`TabletopPushEnv`, for :meth:`TabletopPushEnv.restore`."""

    physics: np.ndarray
    lying: np.ndarray
    fallen: np.ndarray
    rng_state: dict[str, Any]
    steps: int


class TabletopPushEnv(gymnasium.Env):
    """An end effector at a fixed height pushes bottles on a table (gymnasium API).

    Args:
        objects: the bottles, a sequence of :class:`ObjectSpec` (default: one
            :meth:`ObjectSpec.tipping` bottle at the origin), or an int ``n`` for ``n`` random
            non-overlapping bottles drawn from ``seed``.
        seed: seeds the observation noise (and random bottles); the same seed, objects and actions
            give bitwise-identical trajectories.
        ee_height: fixed height (m) of the end effector's centre above the table.
        max_step: longest end-effector displacement (m) per step; longer actions are scaled down.
        fall_angle: tip angle (rad) past which an object counts as fallen.
        obs_noise_std: standard deviation (rad) of the Gaussian noise on observed tip angles.
        workspace: end-effector bounds, a :class:`Workspace` or ``(x_min, x_max, y_min, y_max)``.
        ee_start: default end-effector position at reset (default: middle of the workspace's
            lower-x edge).
        ee_radius, ee_force_limit, ee_kp, ee_friction, table_margin, timestep: see
            :class:`SceneConfig`.
        ee_speed: average end-effector speed (m/s) while pushing (within 1 cm of an object);
            0.05 m/s keeps the tip angles within 0.3 deg of a 2.5 times slower push.
        ee_free_speed: average end-effector speed (m/s) clear of every object.
        max_substeps: cap on physics substeps per step.
        settle_lin_tol, settle_ang_tol: rest tolerances (m/s, rad/s) that end a step.
        terminate_on_fall: report ``terminated=True`` once any object has fallen.
        render_mode: ``None`` or ``"rgb_array"`` (the oblique camera).
        render_size: ``(height, width)`` of rendered frames.

    Observation (dict, float64): ``ee_pose (7,)``, ``object_poses (N, 7)``, ``tip_angles (N,)``
    (noisy). ``info``: ``tip_angles_true (N,)``, ``fallen (N,)`` bool, ``contacts (N,)`` bool
    (touching the end effector), ``object_contacts (N, N)`` bool, ``off_table (N,)`` bool,
    ``ee_target (2,)``, ``substeps``, ``converged``, ``sim_time``, ``steps``.

    Experiment helpers: :meth:`state` / :meth:`restore` (bitwise-identical continuation),
    :meth:`place_object`, :meth:`place_ee`, :meth:`render_camera`; physics queries through
    :attr:`physics` (:class:`TabletopPhysics`).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        objects: object = None,
        seed: int | None = None,
        *,
        ee_height: float = 0.12,
        max_step: float = 0.02,
        fall_angle: float = math.radians(30.0),
        obs_noise_std: float = 0.01,
        workspace: object = None,
        ee_start: object = None,
        ee_radius: float = 0.012,
        ee_force_limit: float = 20.0,
        ee_kp: float = 3000.0,
        ee_friction: float = 0.1,
        table_margin: float = 0.10,
        timestep: float = 0.005,
        ee_speed: float = 0.05,
        ee_free_speed: float = 0.5,
        max_substeps: int = 400,
        settle_lin_tol: float = 2e-3,
        settle_ang_tol: float = 2e-2,
        terminate_on_fall: bool = False,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 640),
    ) -> None:
        super().__init__()
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)):
            raise InvalidInputError(f"seed must be an int or None; got {describe(seed)}")
        ws = Workspace() if workspace is None else Workspace.coerce(workspace)
        self.config = SceneConfig(
            ee_height=ee_height,
            ee_radius=ee_radius,
            ee_mass=0.2,
            ee_kp=ee_kp,
            ee_force_limit=ee_force_limit,
            ee_friction=ee_friction,
            workspace=ws,
            table_margin=table_margin,
            timestep=timestep,
        )
        seq = np.random.SeedSequence(seed)
        if objects is None:
            specs = [ObjectSpec.tipping()]
        elif isinstance(objects, int | np.integer) and not isinstance(objects, bool):
            specs = random_objects(np.random.default_rng(seq.spawn(1)[0]), int(objects))
        else:
            specs = _check_objects(objects)
        self._check_layout(specs)
        self.object_specs: tuple[ObjectSpec, ...] = tuple(specs)
        self.n_objects = len(specs)
        self.max_step = self._positive("max_step", max_step)
        self.fall_angle = self._positive("fall_angle", fall_angle)
        self.obs_noise_std = self._non_negative("obs_noise_std", obs_noise_std)
        for name, value in (
            ("ee_speed", ee_speed),
            ("ee_free_speed", ee_free_speed),
            ("settle_lin_tol", settle_lin_tol),
            ("settle_ang_tol", settle_ang_tol),
        ):
            self._positive(name, value)
        if isinstance(max_substeps, bool) or not isinstance(max_substeps, int | np.integer):
            raise InvalidInputError(f"max_substeps must be an int; got {describe(max_substeps)}")
        if max_substeps < 1:
            raise InvalidInputError(f"max_substeps must be >= 1; got {max_substeps!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidInputError(
                f"render_mode={render_mode!r} is not supported; expected None or 'rgb_array'"
            )
        self.render_mode = render_mode
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.terminate_on_fall = bool(terminate_on_fall)
        self.physics = TabletopPhysics(
            specs,
            self.config,
            ee_speed=ee_speed,
            ee_free_speed=ee_free_speed,
            max_substeps=int(max_substeps),
            settle_lin_tol=settle_lin_tol,
            settle_ang_tol=settle_ang_tol,
        )
        default_start = np.array([ws.x_min, 0.5 * (ws.y_min + ws.y_max)])
        self.ee_start = default_start if ee_start is None else self._check_xy(ee_start, "ee_start")

        n = self.n_objects
        self.action_space = spaces.Box(
            low=-self.max_step, high=self.max_step, shape=(2,), dtype=np.float64
        )
        z = self.config.ee_height
        # The joint limits are soft (MuJoCo constraints): allow a centimetre of give.
        ee_low = np.array([ws.x_min - 0.01, ws.y_min - 0.01, z, -1.0, -1.0, -1.0, -1.0])
        ee_high = np.array([ws.x_max + 0.01, ws.y_max + 0.01, z, 1.0, 1.0, 1.0, 1.0])
        pose_low = np.tile([-OBS_POSITION_BOUND] * 3 + [-1.0] * 4, (n, 1))
        self.observation_space = spaces.Dict(
            {
                "ee_pose": spaces.Box(ee_low, ee_high, dtype=np.float64),
                "object_poses": spaces.Box(pose_low, -pose_low, dtype=np.float64),
                "tip_angles": spaces.Box(-math.pi, 2.0 * math.pi, shape=(n,), dtype=np.float64),
            }
        )
        if seed is not None:
            self._np_random, self._np_random_seed = gymnasium.utils.seeding.np_random(int(seed))
        self._fallen = np.zeros(n, dtype=bool)
        self._steps = 0
        self._renderer: Any = None
        self._last_result = StepResult(0, True)
        self._ready = False

    # ------------------------------------------------------------------ checks
    @staticmethod
    def _number(name: str, value: object) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float | np.number):
            raise InvalidInputError(f"{name} must be a number; got {describe(value)}")
        out = float(value)
        if not math.isfinite(out):
            raise InvalidInputError(f"{name} must be finite; got {out!r}")
        return out

    def _positive(self, name: str, value: object) -> float:
        out = self._number(name, value)
        if out <= 0.0:
            raise InvalidInputError(f"{name} must be > 0; got {out!r}")
        return out

    def _non_negative(self, name: str, value: object) -> float:
        out = self._number(name, value)
        if out < 0.0:
            raise InvalidInputError(f"{name} must be >= 0; got {out!r}")
        return out

    def _check_xy(self, value: object, name: str) -> np.ndarray:
        try:
            xy = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{name} must be (x, y); got {describe(value)}") from exc
        if xy.shape != (2,):
            raise InvalidInputError(f"{name} must have shape (2,) as (x, y); got shape {xy.shape}")
        if not np.all(np.isfinite(xy)):
            raise InvalidInputError(f"{name} must be finite; got {describe(xy)}")
        ws = self.config.workspace
        if not ws.contains(xy):
            raise InvalidInputError(
                f"{name}={tuple(float(v) for v in xy)} is outside the workspace "
                f"x in [{ws.x_min}, {ws.x_max}], y in [{ws.y_min}, {ws.y_max}]"
            )
        return xy

    def _check_layout(self, specs: list[ObjectSpec]) -> None:
        table = self.config.table
        for i, spec in enumerate(specs):
            if not table.contains(np.array([spec.x, spec.y])):
                raise InvalidInputError(
                    f"objects[{i}] at ({spec.x}, {spec.y}) is off the table {table.as_tuple()}"
                )
            for j in range(i):
                other = specs[j]
                gap = math.hypot(spec.x - other.x, spec.y - other.y)
                if gap < spec.radius + other.radius:
                    raise InvalidInputError(
                        f"objects[{i}] at ({spec.x}, {spec.y}) overlaps objects[{j}] at "
                        f"({other.x}, {other.y}): centres {gap:.4f} m apart, radii sum "
                        f"{spec.radius + other.radius:.4f} m"
                    )

    def _check_action(self, action: object) -> np.ndarray:
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"action must be a (dx, dy) displacement in metres; got {describe(action)}"
            ) from exc
        if a.shape != (2,):
            raise InvalidInputError(
                f"action has shape {a.shape}; expected (2,) as (dx, dy) in metres: "
                f"{describe(action)}"
            )
        if not np.all(np.isfinite(a)):
            raise InvalidInputError(f"action must be finite; got {describe(a)}")
        return a

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Objects back at their specs' placements, EE at ``options["ee_xy"]`` or ``ee_start``."""
        options = {} if options is None else dict(options)
        unknown = sorted(set(options) - {"ee_xy"})
        if unknown:
            raise InvalidInputError(
                f"reset options has unknown key {unknown[0]!r}; expected only 'ee_xy'"
            )
        ee_xy = (
            self._check_xy(options["ee_xy"], 'options["ee_xy"]')
            if options.get("ee_xy") is not None
            else self.ee_start
        )
        for i, spec in enumerate(self.object_specs):
            gap = math.hypot(spec.x - ee_xy[0], spec.y - ee_xy[1])
            if gap < spec.radius + self.config.ee_radius:
                raise InvalidInputError(
                    f"ee_xy={tuple(float(v) for v in ee_xy)} puts the end effector inside "
                    f"objects[{i}] at ({spec.x}, {spec.y}); keep it at least "
                    f"{spec.radius + self.config.ee_radius:.4f} m from the object's axis"
                )
        super().reset(seed=seed)
        self._fallen = np.zeros(self.n_objects, dtype=bool)
        self._last_result = self.physics.reset(ee_xy)
        self._steps = 0
        self._ready = True
        obs, info = self._observe()
        return obs, info

    def step(
        self, action: object
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Push the EE by ``action = (dx, dy)`` (m, clipped to ``max_step``) and wait for rest."""
        a = self._check_action(action)
        if not self._ready:
            self.reset()
        norm = float(np.hypot(a[0], a[1]))
        if norm > self.max_step:
            a = a * (self.max_step / norm)
        physics = self.physics
        target = self.config.workspace.clip(physics.ee_xy + a)
        self._last_result = physics.move_ee(target)
        self._steps += 1
        obs, info = self._observe()
        terminated = bool(self.terminate_on_fall and self._fallen.any())
        return obs, 0.0, terminated, False, info

    def _observe(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        physics = self.physics
        poses = physics.object_poses()
        true_angles = physics.tip_angles()
        off = physics.off_table()
        self._fallen = self._fallen | (true_angles > self.fall_angle) | off
        noisy = true_angles.copy()
        if self.obs_noise_std > 0.0 and self.n_objects:
            noisy += self.np_random.normal(0.0, self.obs_noise_std, size=self.n_objects)
        ee_contacts, object_contacts = physics.contacts()
        obs = {"ee_pose": physics.ee_pose(), "object_poses": poses, "tip_angles": noisy}
        info = {
            "tip_angles_true": true_angles,
            "fallen": self._fallen.copy(),
            "contacts": ee_contacts,
            "object_contacts": object_contacts,
            "off_table": off,
            "ee_target": physics.ee_target,
            "substeps": self._last_result.substeps,
            "converged": self._last_result.converged,
            "sim_time": float(physics.data.time),
            "steps": self._steps,
        }
        return obs, info

    # ------------------------------------------------------------------ experiment helpers
    @property
    def workspace(self) -> Workspace:
        """End-effector bounds."""
        return self.config.workspace

    @property
    def ee_height(self) -> float:
        """Fixed end-effector height (m)."""
        return self.config.ee_height

    @property
    def fallen(self) -> np.ndarray:
        """``(N,)`` bool: which objects have fallen since the last reset."""
        return self._fallen.copy()

    @property
    def model(self) -> mujoco.MjModel:
        """The MuJoCo model (read it; do not edit it)."""
        return self.physics.model

    @property
    def data(self) -> mujoco.MjData:
        """The MuJoCo data (read it; change it only through the environment)."""
        return self.physics.data

    def state(self) -> TabletopState:
        """A snapshot of the episode (physics, fallen flags, noise rng, step count)."""
        if not self._ready:
            self.reset()
        return TabletopState(
            physics=self.physics.get_state(),
            lying=self.physics.lying.copy(),
            fallen=self._fallen.copy(),
            rng_state=self.np_random.bit_generator.state,
            steps=self._steps,
        )

    def restore(self, state: TabletopState) -> None:
        """Return to a :meth:`state` snapshot; the continuation is bitwise identical."""
        if not isinstance(state, TabletopState):
            raise InvalidInputError(
                f"state must be a TabletopState from env.state(); got {describe(state)}"
            )
        if state.fallen.shape != (self.n_objects,):
            raise InvalidInputError(
                f"state is for {state.fallen.shape[0]} objects; this environment has "
                f"{self.n_objects}"
            )
        self._fallen = state.fallen.copy()
        self.physics.set_lying(state.lying)
        self.physics.set_state(state.physics)
        self.np_random.bit_generator.state = state.rng_state
        self._steps = state.steps
        self._ready = True

    def place_object(
        self, i: int, x: float, y: float, yaw: float = 0.0
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Move object ``i`` upright and at rest to ``(x, y, yaw)``, let the scene settle.

        Clears the object's ``fallen`` flag. Raises :class:`InvalidInputError` if the spot is off
        the table or overlaps another standing object or the end effector. Returns a fresh
        ``(observation, info)``.
        """
        if (
            isinstance(i, bool)
            or not isinstance(i, int | np.integer)
            or not 0 <= i < self.n_objects
        ):
            raise InvalidInputError(
                f"object index i must be an int in [0, {self.n_objects}); got {describe(i)}"
            )
        x = self._number("x", x)
        y = self._number("y", y)
        yaw = self._number("yaw", yaw)
        if not self._ready:
            self.reset()
        spec = self.object_specs[i]
        if not self.config.table.contains(np.array([x, y])):
            raise InvalidInputError(
                f"place_object({i}, x={x}, y={y}) is off the table {self.config.table.as_tuple()}"
            )
        data = self.physics.data
        bodies = self.physics._obj_body
        base = np.array([x, y, 0.0])
        top = np.array([x, y, spec.height])
        for j, other in enumerate(self.object_specs):
            if j == i:
                continue
            q0 = data.xpos[bodies[j]]
            q1 = q0 + other.height * data.xmat[bodies[j]][[2, 5, 8]]
            if _segment_distance(base, top, q0, q1) < spec.radius + other.radius:
                raise InvalidInputError(
                    f"place_object({i}, x={x}, y={y}) overlaps objects[{j}] at "
                    f"({q0[0]:.4f}, {q0[1]:.4f})"
                )
        ee = self.physics.ee_pose()[:3]
        if _segment_distance(base, top, ee, ee) < spec.radius + self.config.ee_radius:
            raise InvalidInputError(
                f"place_object({i}, x={x}, y={y}) overlaps the end effector at "
                f"({ee[0]:.4f}, {ee[1]:.4f}); move it away first (place_ee)"
            )
        self._fallen[i] = False
        self.physics.place(int(i), x, y, yaw)
        self._last_result = self.physics.settle()
        return self._observe()

    def place_ee(self, x: float, y: float) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Put the end effector at ``(x, y)`` directly (lifted over the objects), let it settle.

        Raises :class:`InvalidInputError` if the spot is outside the workspace or would put the
        end effector inside an object. Returns a fresh ``(observation, info)``.
        """
        xy = self._check_xy([self._number("x", x), self._number("y", y)], "place_ee (x, y)")
        if not self._ready:
            self.reset()
        gaps = self.physics.clearance(xy)
        if gaps.size and gaps.min() < 0.0:
            i = int(np.argmin(gaps))
            pose = self.physics.object_poses()[i]
            raise InvalidInputError(
                f"place_ee(x={xy[0]}, y={xy[1]}) puts the end effector inside objects[{i}] at "
                f"({pose[0]:.4f}, {pose[1]:.4f}) (overlap {-gaps[i]:.4f} m)"
            )
        self._last_result = self.physics.teleport_ee(xy)
        return self._observe()

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """An RGB frame ``(H, W, 3)`` uint8 from the oblique camera when ``render_mode`` is set.

        Raises :class:`ocgp.errors.RenderUnavailableError` when no OpenGL context can be made.
        """
        if self.render_mode is None:
            return None
        return self.render_camera("oblique")

    def render_camera(self, camera: str = "oblique") -> np.ndarray:
        """An RGB frame from camera ``"top"``, ``"oblique"`` or ``"behind"`` (needs OpenGL)."""
        from ocgp.sim.render import FrameRenderer

        if self._renderer is None:
            height, width = self.render_size
            self._renderer = FrameRenderer(self.model, height=height, width=width)
        return self._renderer.render(self.data, camera)

    def close(self) -> None:
        """Release the renderer, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
