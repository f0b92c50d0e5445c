"""The end-effector controller: how a quasi-static move is driven and when it has come to rest.

A move from ``p0`` to ``p1`` sends the x/y position actuators along a smooth ``3s^2 - 2s^3``
profile, one target per physics substep (:func:`target_path`), so the end effector starts and ends
at rest. The targets lead the profile by ``kv / kp`` times its velocity, which cancels the lag the
actuators' damping would otherwise cause. :class:`MotionConfig` holds the speeds and the rest test
that :class:`ocgp.sim.physics.TabletopPhysics` uses.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Annotated, Any

import numpy as np
from numpy.typing import NDArray
from pydantic import Field
from pydantic.dataclasses import dataclass

from ocgp.geometry import Workspace
from ocgp.sim.validation import CONFIG, Count, Real, validated

__all__ = ["MotionConfig", "smoothstep", "target_path"]


def _positive(description: str) -> Any:
    return Field(gt=0.0, allow_inf_nan=False, description=description)


@validated
@dataclass(frozen=True, config=CONFIG)
class MotionConfig:
    """How the end effector moves and when the scene counts as at rest.

    Attributes:
        ee_speed: average speed (m/s) of the part of a move that comes within 1 cm of an object
            (the push); 0.05 m/s keeps the tip angles within 0.3 deg of a 2.5 times slower push,
            while at 0.1 m/s a tipping bottle is flung over.
        ee_free_speed: average speed (m/s) of the part of a move clear of every object.
        max_substeps: cap on physics substeps per move (or settle), >= 1.
        settle_lin_tol: linear speed (m/s) below which a body counts as at rest.
        settle_ang_tol: angular speed (rad/s) below which a body counts as at rest.
        check_every: substeps between two rest tests, >= 1.
    """

    ee_speed: Annotated[Real, _positive("push speed (m/s)")] = 0.05
    ee_free_speed: Annotated[Real, _positive("speed clear of objects (m/s)")] = 0.5
    max_substeps: Annotated[Count, Field(ge=1, description="substep cap")] = 400
    settle_lin_tol: Annotated[Real, _positive("rest: linear speed (m/s)")] = 2e-3
    settle_ang_tol: Annotated[Real, _positive("rest: angular speed (rad/s)")] = 2e-2
    check_every: Annotated[Count, Field(ge=1, description="substeps per test")] = 3

    def replace(self, **overrides: Any) -> MotionConfig:
        """A copy with some fields replaced (validated); unknown field names are an error."""
        return dataclasses.replace(self, **overrides)


def smoothstep(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """``3 s^2 - 2 s^3``: from 0 to 1 on ``s`` in [0, 1] with zero slope at both ends."""
    return s * s * (3.0 - 2.0 * s)


def target_path(
    p0: NDArray[np.float64],
    p1: NDArray[np.float64],
    speed: float,
    timestep: float,
    lead: float,
    budget: int,
    workspace: Workspace,
) -> NDArray[np.float64]:
    """``(n, 2)`` actuator targets, one per substep, for a move ``p0 -> p1`` (m) at ``speed``.

    ``n`` is the number of substeps the move takes at that average speed (at least 1, at most
    ``budget``; 0 for a move shorter than a nanometre or no budget). Each target leads the
    smoothstep profile by ``lead`` (s) times its velocity and is clipped to ``workspace``.
    """
    delta = p1 - p0
    dist = float(np.hypot(delta[0], delta[1]))
    if dist < 1e-9 or budget <= 0:
        return np.empty((0, 2))
    n = min(budget, max(1, math.ceil(dist / (speed * timestep))))
    s = np.arange(1, n + 1) / n
    pos = p0 + smoothstep(s)[:, None] * delta
    # The lead is zero at both ends of the move, where the profile's velocity is.
    vel = (6.0 * s * (1.0 - s) / (n * timestep))[:, None] * delta
    return workspace.clip(pos + lead * vel)
