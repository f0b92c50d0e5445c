"""The safe planner's episode memory as pure updates: the progress record and the retreat
trigger. Each function takes the old state and this decision's values and returns the new
state; the planner keeps the result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ocgp.planning.base import BoolArray, FloatArray
from ocgp.planning.config import SafePlannerConfig
from ocgp.planning.constraint import Constraint, tip_constraint

__all__ = ["Progress", "RetreatState", "frontier_distance", "retreat_trigger", "track_progress"]


@dataclass(frozen=True)
class Progress:
    """How close the reachable safe set has come to the goal, and when.

    Attributes:
        best_frontier: least distance (m) from the reachable safe set to the goal so far.
        best_step: the decision that set it.
        last_reach: size of the reachable safe set at the last decision (cells).
        best_reach: its record size.
    """

    best_frontier: float = math.inf
    best_step: int = 0
    last_reach: int = 0
    best_reach: int = 0


def frontier_distance(goal_dist: FloatArray, reach: BoolArray) -> float:
    """Distance (m) from the reachable cells ``reach (n,)`` to the goal (``inf`` if none);
    ``goal_dist (n,)`` is each cell's distance to the goal."""
    return float(goal_dist[reach].min()) if reach.any() else math.inf


def track_progress(
    progress: Progress, n_reach: int, frontier: float, step: int, tolerance: float
) -> tuple[Progress, bool]:
    """The record after decision ``step``, and whether the probe counts went stale.

    Probe counts go stale when the reachable set (``n_reach`` cells) changes by more than 2 %
    (at least 3 cells) since the last decision or grows past its record by as much, or when
    the ``frontier`` gets closer to the goal than the record by more than ``tolerance`` (m).
    """
    changed = abs(n_reach - progress.last_reach) > max(3, 0.02 * progress.last_reach)
    record = n_reach > progress.best_reach + max(3, 0.02 * progress.best_reach)
    closer = frontier < progress.best_frontier - tolerance
    new = replace(
        progress,
        last_reach=n_reach,
        best_reach=n_reach if record else progress.best_reach,
        best_frontier=frontier if closer else progress.best_frontier,
        best_step=step if closer else progress.best_step,
    )
    return new, changed or record or closer


@dataclass(frozen=True)
class RetreatState:
    """What the retreat trigger remembers.

    Attributes:
        retreats: consecutive retreats so far.
        accepted_tilt: ``(N,)`` observed values (the constraint's: tilts in radians for the
            tip angle) accepted as objects' rest states (``-inf``: none), or ``None`` before
            the first observation.
        accepted_unsafe: being predicted unsafe where it stands is accepted for now.
    """

    retreats: int = 0
    accepted_tilt: FloatArray | None = None
    accepted_unsafe: bool = False


def retreat_trigger(
    state: RetreatState, tips: FloatArray | None, upper_at_ee: float, cfg: SafePlannerConfig,
    limit: Constraint | None = None,
) -> tuple[str, RetreatState]:
    """Why the planner must retreat (``""``: it need not), and the updated state.

    It retreats when an observed value ``tips (N,)`` (the constraint's number of each object:
    the tip angle in radians without ``limit``) exceeds the constraint's retreat level, or the
    upper bound where it stands, ``upper_at_ee``, reaches its bound. After
    ``max_retreat_steps`` consecutive retreats a persisting value is accepted as the object's
    rest state and re-triggers only if it grows by the margin; a position predicted unsafe is
    accepted until it is predicted safe again (no endless cycling).
    """
    lim = tip_constraint(cfg) if limit is None else limit
    reason = ""
    ack = state.accepted_tilt
    unsafe_ack = state.accepted_unsafe
    if tips is not None:
        if ack is None or ack.shape != tips.shape:
            ack = np.full(tips.shape, -np.inf)
        margin = lim.retreat_margin
        level = lim.level
        # A tilt accepted as a rest state re-triggers only if it grows by the margin.
        over = tips > np.maximum(level, ack + margin)
        if over.any():
            if state.retreats < cfg.max_retreat_steps:
                i = int(np.argmax(np.where(over, tips, -np.inf)))
                verb = "tipped" if lim.reads_tip else f"moved ({lim.name})"
                reason = (
                    f"object {i} {verb} {lim.text(tips[i])}, within "
                    f"{lim.setting_text(margin)} of the {lim.setting_text(lim.bound)} threshold"
                )
            else:
                ack = np.where(over, tips, ack)
        ack = np.where(tips < level, -np.inf, ack)
    if upper_at_ee < lim.bound:
        unsafe_ack = False
    elif not reason and not unsafe_ack:
        if state.retreats < cfg.max_retreat_steps:
            reason = (
                f"the current position is predicted unsafe (upper bound "
                f"{lim.text(upper_at_ee)} >= {lim.setting_text(lim.bound)})"
            )
        else:
            unsafe_ack = True
    return reason, replace(state, accepted_tilt=ack, accepted_unsafe=unsafe_ack)
