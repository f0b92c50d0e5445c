"""Differential inverse kinematics of the Panda's tool tip with mink, on a kinematic arm copy.

:class:`ArmIK` owns its own ``MjModel``/``MjData`` (the arm at its mount plus the table plane), so
solving never touches the physics data. One :meth:`ArmIK.solve` iterates mink's QP (solver
``daqp``) from a start configuration towards a Cartesian target of the tool tip:

* a ``FrameTask`` on the site ``tool_tip``: position at the target, orientation "rod pointing
  down" (:data:`TOOL_DOWN`: the tip frame aligned with the world, i.e. the rod's axis along world
  z with the tip at its lower end, the hand's heading fixed);
* a ``PostureTask`` towards :data:`~ocgp.sim.panda.HOME_Q` with a small cost (it picks one of
  the arm's redundant solutions and keeps the elbow up);
* ``ConfigurationLimit`` (joint ranges, kept a little inside), ``VelocityLimit`` (the Panda's
  joint speed limits per iteration step) and ``CollisionAvoidanceLimit`` between the links from
  the forearm on and the table plane (at least 3 cm apart).

The result says where the tip got (forward kinematics), how far from the target, and whether the
target counts as *reachable*: error below ``tolerance`` with no joint pressed against its limit.
A target out of reach is never moved: the solution is the closest configuration the tasks and
limits allow, and the error says by how much it misses.
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from ocgp.sim.panda import ARM_JOINTS, ARM_PREFIX, HOME_Q, Mount, arm_spec

__all__ = ["TOOL_DOWN", "ArmIK", "IKResult", "VELOCITY_LIMITS"]

F64 = NDArray[np.float64]

TOOL_DOWN = np.eye(3)
"""Target rotation of the tool-tip frame in the world: identity (the site's z runs up the rod from
the tip, so the rod points down; its x along world +x fixes the hand's heading)."""

VELOCITY_LIMITS = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
"""The Panda's joint speed limits (rad/s, Franka's published constants)."""

_TABLE_CLEARANCE = 0.03
"""Closest distance (m) the IK lets a link come to the table plane."""

_LIMIT_MARGIN = 1e-3
"""A joint within this distance (rad) of a range end counts as pressed against its limit."""


@dataclass(frozen=True)
class IKResult:
    """One IK solution.

    Attributes:
        q: ``(7,)`` joint configuration (rad), always inside the joint ranges.
        tip: ``(3,)`` tool-tip position (m) at ``q`` (forward kinematics).
        error_m: distance (m) from ``tip`` to the target.
        tilt: angle (rad) between the rod and the vertical at ``q``.
        at_limit: some joint lies within 1 mrad of a range end.
        reachable: ``error_m <= tolerance`` and not ``at_limit``.
        iterations: QP iterations used.
    """

    q: F64
    tip: F64
    error_m: float
    tilt: float
    at_limit: bool
    reachable: bool
    iterations: int


class ArmIK:
    """mink IK of the tool tip on a kinematic copy of the arm mounted at ``mount``.

    Args:
        mount: the arm's base pose on the table plane.
        tool_radius: the rod's radius (m), as in the physics model.
        tolerance: largest tip error (m) that counts as reached.
        max_iterations: cap on QP iterations per :meth:`solve`.
        dt: integration step (s) of one iteration (scales the velocity limits).
    """

    def __init__(
        self,
        mount: Mount,
        tool_radius: float,
        tolerance: float = 1e-3,
        max_iterations: int = 60,
        dt: float = 0.02,
    ) -> None:
        spec = mujoco.MjSpec()
        spec.worldbody.add_geom(
            name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2.0, 2.0, 0.1]
        )
        frame = spec.worldbody.add_frame(pos=[mount.x, mount.y, 0.0], quat=mount.quat_wxyz)
        spec.attach(arm_spec(tool_radius), frame=frame, prefix=ARM_PREFIX)
        self.model = spec.compile()
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.dt = float(dt)
        m = self.model
        self.configuration = mink.Configuration(m)
        self._site = ARM_PREFIX + "tool_tip"
        self.frame_task = mink.FrameTask(
            frame_name=self._site, frame_type="site", position_cost=1.0, orientation_cost=0.5,
            lm_damping=1e-3,
        )
        self.posture_task = mink.PostureTask(m, cost=1e-3)
        self.posture_task.set_target(HOME_Q)
        names = [ARM_PREFIX + name for name in ARM_JOINTS]
        self.range = np.array([m.joint(name).range for name in names])
        # Collision geoms of the elbow and beyond (link 4 on, the rod included): the links that
        # can come down towards the table.
        first = m.body(ARM_PREFIX + "panda0_link4").id
        self._link_geoms = [
            g for g in range(m.ngeom) if m.geom_contype[g] and m.geom_bodyid[g] >= first
        ]
        self.limits: list[mink.Limit] = [
            mink.ConfigurationLimit(m, gain=0.95, min_distance_from_limits=_LIMIT_MARGIN / 2),
            mink.VelocityLimit(m, dict(zip(names, VELOCITY_LIMITS, strict=True))),
            mink.CollisionAvoidanceLimit(
                m,
                [(self._link_geoms, ["table"])],
                minimum_distance_from_collisions=_TABLE_CLEARANCE,
                collision_detection_distance=_TABLE_CLEARANCE + 0.05,
            ),
        ]

    def tip(self, q: F64) -> tuple[F64, F64]:
        """Tool-tip position ``(3,)`` and rotation ``(3, 3)`` at joint configuration ``q``."""
        self.configuration.update(np.asarray(q, dtype=np.float64))
        data = self.configuration.data
        site = data.site(self._site)
        return site.xpos.copy(), site.xmat.reshape(3, 3).copy()

    def solve(self, q_start: F64, target: F64) -> IKResult:
        """Joint configuration that puts the tool tip at ``target (3,)``, rod pointing down."""
        target = np.asarray(target, dtype=np.float64)
        config = self.configuration
        q = np.clip(np.asarray(q_start, dtype=np.float64), self.range[:, 0], self.range[:, 1])
        config.update(q)
        self.frame_task.set_target(
            mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(TOOL_DOWN), target)
        )
        tasks = [self.frame_task, self.posture_task]
        site = config.data.site(self._site)
        iterations = 0
        while iterations < self.max_iterations:
            iterations += 1
            velocity = mink.solve_ik(
                config, tasks, self.dt, solver="daqp", damping=1e-6, limits=self.limits
            )
            config.integrate_inplace(velocity, self.dt)
            if (
                np.linalg.norm(site.xpos - target) < 0.1 * self.tolerance
                or np.max(np.abs(velocity)) * self.dt < 1e-6
            ):
                break
        q = config.q.copy()
        error = float(np.linalg.norm(site.xpos - target))
        tilt = float(np.arccos(np.clip(site.xmat[8], -1.0, 1.0)))
        at_limit = bool(
            np.any(q - self.range[:, 0] < _LIMIT_MARGIN)
            or np.any(self.range[:, 1] - q < _LIMIT_MARGIN)
        )
        return IKResult(
            q=q,
            tip=site.xpos.copy(),
            error_m=error,
            tilt=tilt,
            at_limit=at_limit,
            reachable=error <= self.tolerance and not at_limit,
            iterations=iterations,
        )
