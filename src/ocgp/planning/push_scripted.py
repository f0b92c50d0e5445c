"""The scripted baseline of the push task: push through the object's centre towards the goal,
re-aimed before every push (as the scripted policies of Meta-World and Fetch push do), with the
offset steering its turn.

:class:`ScriptedPusher` needs no model. Each push goes along the world direction from the
object to the goal position (in the object's frame: that direction minus its yaw), through the
centre when the yaw is right and off it in proportion to the yaw error otherwise (a push off
the centre turns the object; an offset on the line's left, ``+n``, turns it clockwise), as far
as the remaining distance or the longest stroke, whichever is less.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.geometry.outcomes import wrap_angle
from ocgp.geometry.pushes import PushGeometry
from ocgp.planning.push_mpc import PushDecision, PushMPCConfig

__all__ = ["ScriptedPusher"]

Float = NDArray[np.float64]


class ScriptedPusher:
    """Push through the centre towards the goal (module docstring).

    Args:
        geometry: where pushes meet the object.
        goal: ``(3,)`` the goal state.
        tol_m: the position tolerance (m): closer than this, only the yaw is steered.
        config: the strokes' depth range (``mpc.depth_min_m``, ``mpc.depth_max_m``).
        full_turn_deg: the yaw error (deg) at which the offset reaches its range's edge.
    """

    def __init__(self, geometry: PushGeometry, goal: ArrayLike, tol_m: float,
                 config: PushMPCConfig | None = None, full_turn_deg: float = 45.0) -> None:
        self.geometry = geometry
        self.goal = np.asarray(goal, dtype=np.float64).reshape(3)
        self.tol_m = float(tol_m)
        self.config = PushMPCConfig() if config is None else config
        self.full_turn = math.radians(full_turn_deg)

    def reset(self) -> None:
        """Nothing to forget."""

    def decide(self, ee_xy: ArrayLike, state: ArrayLike) -> PushDecision:
        """The next push for the object at ``state (3,)`` (``ee_xy`` is not read)."""
        started = time.perf_counter()
        s = np.asarray(state, dtype=np.float64).reshape(3)
        to_goal = self.goal[:2] - s[:2]
        dist = float(np.hypot(*to_goal))
        yaw_err = float(wrap_angle(self.goal[2] - s[2]))
        angle = float(wrap_angle(math.atan2(to_goal[1], to_goal[0]) - s[2]))
        lo, hi = self.geometry.offset_range(np.array([angle]))
        steer = max(-1.0, min(1.0, yaw_err / self.full_turn))
        offset = float(0.5 * (lo + hi)[0] - steer * 0.5 * (hi - lo)[0])  # left turns it right
        c = self.config
        depth = min(max(dist, c.depth_min_m), c.depth_max_m)
        push = np.array([angle, offset, depth])
        zeros = np.zeros(3)
        return PushDecision("push", push, push[None].copy(), zeros, zeros, False, {}, 0, 1,
                            time.perf_counter() - started)
