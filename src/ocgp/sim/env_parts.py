"""What :class:`~ocgp.sim.env.TabletopPushEnv` builds once per robot: physics, spaces, reach.

* :func:`make_physics`: the floating sphere's :class:`~ocgp.sim.physics.TabletopPhysics` or the
  Panda arm's :class:`~ocgp.sim.arm_physics.ArmPhysics` (imported only when asked for);
* :func:`observation_space`: the gymnasium observation space (no degenerate Box: a fixed height
  gets the bounds [0, 2] m, so ``check_env`` passes without warnings);
* :func:`robot_reach`: the robot's workspace and a sentence on it (for the arm, IK checks on a
  grid, :mod:`ocgp.sim.reach`);
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from ocgp.extras import needs_extra
from ocgp.geometry import Workspace
from ocgp.sim.controller import MotionConfig
from ocgp.sim.physics import TabletopPhysics
from ocgp.sim.scene import SceneConfig

__all__ = [
    "OBS_POSITION_BOUND",
    "make_physics",
    "observation_space",
    "robot_reach",
]

OBS_POSITION_BOUND = 10.0
"""Bound (m) of object positions in the observation space (the table is a few decimetres)."""


def make_physics(scene: SceneConfig, motion: MotionConfig) -> TabletopPhysics:
    """The physics of ``scene.robot``: the floating sphere's or the Panda arm's."""
    if scene.robot == "panda":
        with needs_extra("robot='panda'"):
            from ocgp.sim.arm_physics import ArmPhysics

        return ArmPhysics(scene, motion)
    return TabletopPhysics(scene, motion)


def observation_space(scene: SceneConfig) -> spaces.Dict:
    """``ee_pose (7,)``, ``object_poses (N, 7)``, ``tip_angles (N,)`` (float64 boxes)."""
    n, ws = len(scene.objects), scene.workspace
    if scene.robot == "floating":
        # The joint limits are soft (MuJoCo constraints): allow a centimetre of give. The
        # height is fixed, but a Box whose low equals its high is degenerate: allow [0, 2].
        ee_low = np.array([ws.x_min - 0.01, ws.y_min - 0.01, 0.0, -1.0, -1.0, -1.0, -1.0])
        ee_high = np.array([ws.x_max + 0.01, ws.y_max + 0.01, 2.0, 1.0, 1.0, 1.0, 1.0])
    else:  # the arm's tip may miss targets: the same bound as the objects' positions
        ee_low = np.array([-OBS_POSITION_BOUND] * 3 + [-1.0] * 4)
        ee_high = -ee_low
    pose_low = np.tile([-OBS_POSITION_BOUND] * 3 + [-1.0] * 4, (n, 1))
    return spaces.Dict(
        {
            "ee_pose": spaces.Box(ee_low, ee_high, dtype=np.float64),
            "object_poses": spaces.Box(pose_low, -pose_low, dtype=np.float64),
            "tip_angles": spaces.Box(-math.pi, 2.0 * math.pi, shape=(n,), dtype=np.float64),
        }
    )


def robot_reach(scene: SceneConfig) -> tuple[Workspace, str]:
    """Where the robot's tip can go, and one sentence on it for reports.

    The floating robot: the workspace. The arm: the largest rectangle of the workspace around
    the start that it reaches at push height and that reaches the scene's ``goal_x`` if one is
    set and any reachable rectangle does (:func:`ocgp.sim.reach.reach_grid`, cached per
    geometry); if not even the start is reachable, a millimetre square around it (the sentence
    says so).
    """
    ws = scene.workspace
    if scene.robot == "floating":
        return ws, (
            f"Floating end effector: the whole workspace x in [{ws.x_min:.3f}, "
            f"{ws.x_max:.3f}] m, y in [{ws.y_min:.3f}, {ws.y_max:.3f}] m."
        )
    from ocgp.sim.reach import reach_grid

    start = scene.start_xy
    reach = reach_grid(ws, start, scene.ee_height, scene.ee_radius, scene.goal_x)
    x, y = (float(v) for v in start)
    return reach.rectangle or Workspace(x - 1e-3, x + 1e-3, y - 1e-3, y + 1e-3), reach.note
