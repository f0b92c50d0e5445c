"""The episode memory's updates: the progress record and the retreat trigger."""

from __future__ import annotations

import math

import numpy as np

from ocgp.planning import SafePlannerConfig
from ocgp.planning.memory import (
    Progress,
    RetreatState,
    frontier_distance,
    retreat_trigger,
    track_progress,
)

CFG = SafePlannerConfig(threshold_deg=10.0, retreat_margin_deg=2.0, max_retreat_steps=2)
SAFE_HERE = 0.0  # upper bound at the end effector, rad


def test_frontier_distance():
    dist = np.array([0.3, 0.2, 0.5])
    assert frontier_distance(dist, np.array([True, False, True])) == 0.3
    assert frontier_distance(dist, np.zeros(3, dtype=bool)) == math.inf


def test_progress_records_the_closest_frontier_and_when():
    p, stale = track_progress(Progress(), n_reach=100, frontier=0.3, step=1, tolerance=0.01)
    assert stale  # the reachable set grew from nothing, and the frontier came closer
    assert (p.best_frontier, p.best_step, p.last_reach, p.best_reach) == (0.3, 1, 100, 100)
    # Same set, frontier within the tolerance: nothing is stale, the record stays.
    q, stale = track_progress(p, n_reach=101, frontier=0.295, step=2, tolerance=0.01)
    assert not stale and q.best_step == 1 and q.best_frontier == 0.3 and q.last_reach == 101
    # Closer by more than the tolerance.
    r, stale = track_progress(q, n_reach=101, frontier=0.28, step=3, tolerance=0.01)
    assert stale and r.best_step == 3 and r.best_frontier == 0.28


def test_probe_counts_go_stale_when_the_reachable_set_changes():
    p = Progress(best_frontier=0.3, best_step=1, last_reach=200, best_reach=200)
    _, shrunk = track_progress(p, n_reach=190, frontier=0.3, step=2, tolerance=0.01)
    assert shrunk  # more than 2 % (4 cells) fewer
    q, small = track_progress(p, n_reach=197, frontier=0.3, step=2, tolerance=0.01)
    assert not small and q.best_reach == 200
    _, record = track_progress(
        Progress(0.3, 1, 205, 200), n_reach=206, frontier=0.3, step=2, tolerance=0.01
    )
    assert record  # past the record by more than 2 %, though only 1 more than last time


def test_retreat_on_a_near_threshold_tilt_then_accept_it():
    tips = np.array([0.0, math.radians(8.5)])
    state = RetreatState()
    reason, state = retreat_trigger(state, tips, SAFE_HERE, CFG)
    assert "object 1 tipped 8.50 deg" in reason
    state = RetreatState(retreats=2, accepted_tilt=state.accepted_tilt)
    reason, state = retreat_trigger(state, tips, SAFE_HERE, CFG)
    assert reason == ""  # max_retreat_steps reached: accepted as the object's rest state
    assert state.accepted_tilt is not None and state.accepted_tilt[1] == tips[1]
    state = RetreatState(retreats=0, accepted_tilt=state.accepted_tilt)
    reason, _ = retreat_trigger(state, tips + math.radians(1.0), SAFE_HERE, CFG)
    assert reason == ""  # grew, but by less than the margin
    reason, _ = retreat_trigger(state, tips + math.radians(2.5), SAFE_HERE, CFG)
    assert "object 1" in reason
    # Once it settles below the level the acceptance is forgotten.
    _, settled = retreat_trigger(state, np.zeros(2), SAFE_HERE, CFG)
    assert settled.accepted_tilt is not None and np.all(np.isinf(settled.accepted_tilt))


def test_no_retreat_below_the_level_or_without_angles():
    low = np.array([math.radians(7.9)])
    assert retreat_trigger(RetreatState(), low, SAFE_HERE, CFG)[0] == ""
    reason, state = retreat_trigger(RetreatState(), None, SAFE_HERE, CFG)
    assert reason == "" and state.accepted_tilt is None


def test_retreat_when_predicted_unsafe_where_it_stands_then_accept_it():
    unsafe = CFG.threshold + 0.01
    reason, state = retreat_trigger(RetreatState(), None, unsafe, CFG)
    assert "predicted unsafe" in reason
    reason, state = retreat_trigger(RetreatState(retreats=2), None, unsafe, CFG)
    assert reason == "" and state.accepted_unsafe
    assert retreat_trigger(state, None, unsafe, CFG)[0] == ""
    _, safe_again = retreat_trigger(state, None, SAFE_HERE, CFG)
    assert not safe_again.accepted_unsafe
