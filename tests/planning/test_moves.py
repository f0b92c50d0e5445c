"""Checked moves: candidates along a polyline, the step choice, escape and retreat."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.planning import SafePlannerConfig, Workspace
from ocgp.planning.moves import (
    MOVE_EPS,
    advance,
    choose_retreat,
    choose_step,
    escape,
    polyline_candidates,
    retreat,
    retreat_candidates,
    ring,
    walk_back,
)

CFG = SafePlannerConfig(threshold_deg=10.0)  # step 2 cm, probe 5 mm, spacing 3 mm
H = CFG.threshold
WS = Workspace(-0.3, 0.3, 0.0, 0.6)
KNOWN = 0.001  # rad: std of a known field


def field(mean_fn, std=KNOWN):
    def predict(xy):
        return np.asarray(mean_fn(xy), dtype=float), np.full(len(xy), std)

    return predict


def upper_of(mean_fn):
    return lambda xy: np.asarray(mean_fn(xy), dtype=float) + CFG.beta * KNOWN


def flat(xy):
    return np.zeros(len(xy))


def test_ring():
    pts = ring(np.array([1.0, 2.0]), 0.5)
    assert pts.shape == (16, 2)
    assert pts[0] == pytest.approx([1.5, 2.0])
    assert np.linalg.norm(pts - [1.0, 2.0], axis=1) == pytest.approx(np.full(16, 0.5))


def test_polyline_candidates_spread_along_the_path_up_to_the_reach():
    poly = np.array([[0.0, 0.0], [0.0, 0.01], [0.1, 0.01]])
    cand = polyline_candidates(poly, 0.02, CFG)
    assert cand is not None
    along = np.minimum(cand[:, 1], 0.01) + cand[:, 0]  # distance along the polyline
    assert along.max() == pytest.approx(0.02)
    assert np.all(np.diff(along) > 0)  # sorted, no duplicates
    assert np.any(np.isclose(along, CFG.probe_step)) and np.any(np.isclose(along, 0.01))
    assert polyline_candidates(np.zeros((3, 2)), 0.02, CFG) is None
    short = polyline_candidates(np.array([[0.0, 0.0], [0.003, 0.0]]), 0.02, CFG)
    assert short is not None and short[-1] == pytest.approx([0.003, 0.0])


def test_choose_step_takes_the_farthest_safe_and_known_candidate():
    ee = np.zeros(2)
    cand = np.array([[0.0, 0.004], [0.0, 0.01], [0.0, 0.02]])
    safe, known = np.zeros(3), np.full(3, KNOWN)
    assert choose_step(ee, cand, safe, known, CFG) == 2
    blocked = np.array([0.0, 0.0, 1.0])
    assert choose_step(ee, cand, blocked, known, CFG) == 1
    # Beyond probe_step only through known space.
    unknown = np.full(3, 0.5 * CFG.threshold)
    assert choose_step(ee, cand, safe, unknown, CFG) == 0
    assert choose_step(ee, cand, np.ones(3), known, CFG) is None


def test_advance_steps_along_the_polyline_checking_the_segment():
    ee = np.array([0.0, 0.1])
    poly = np.array([ee, [0.0, 0.3]])
    target, seg_u = advance(field(flat), ee, poly, CFG, WS, cautious=False)
    assert target == pytest.approx([0.0, 0.1 + CFG.step_size])
    assert seg_u == pytest.approx(CFG.beta * KNOWN)
    careful, _ = advance(field(flat), ee, poly, CFG, WS, cautious=True)
    assert careful == pytest.approx([0.0, 0.1 + CFG.probe_step])

    def wall(xy):  # unsafe beyond y = 0.11
        return np.where(xy[:, 1] > 0.11, 1.0, 0.0)

    short, _ = advance(field(wall), ee, poly, CFG, WS, cautious=False)
    assert short is not None and 0.1 < short[1] <= 0.11
    none, least = advance(field(lambda xy: np.ones(len(xy))), ee, poly, CFG, WS, False)
    assert none is None and least == pytest.approx(1.0 + CFG.beta * KNOWN)
    assert advance(field(flat), ee, np.array([ee, ee]), CFG, WS, False)[0] is None


def test_escape_takes_the_safest_probe_step_move():
    ee = np.array([0.0, 0.1])

    def slope(xy):  # lower toward -x
        return 0.1 + xy[:, 0]

    target, seg_u = escape(upper_of(slope), ee, CFG, WS)
    assert target == pytest.approx(ee + [-CFG.probe_step, 0.0])
    assert seg_u < H
    none, least = escape(upper_of(lambda xy: np.ones(len(xy))), ee, CFG, WS)
    assert none is None and least >= H
    # In a corner the clipped directions that do not move are left out.
    corner = np.array([-0.3, 0.0])
    moved, _ = escape(upper_of(flat), corner, CFG, WS)
    assert moved is not None and np.linalg.norm(moved - corner) > MOVE_EPS


def test_walk_back_along_the_history():
    hist = [np.array([0.0, 0.0]), np.array([0.0, 0.02]), np.array([0.01, 0.02])]
    point, keep = walk_back(hist, 0.005)
    assert point == pytest.approx([0.005, 0.02]) and keep == 2
    point, keep = walk_back(hist, 0.02)
    assert point == pytest.approx([0.0, 0.01]) and keep == 1
    point, keep = walk_back(hist, 1.0)
    assert point == pytest.approx([0.0, 0.0]) and keep == 1
    assert walk_back(hist[:1], 0.01) == (None, 1)


def test_retreat_goes_back_when_safe_else_the_least_unsafe_way():
    ee = np.array([0.0, 0.1])
    hist = [np.array([0.0, 0.05]), ee]
    cands, back_first = retreat_candidates(ee, np.array([0.0, 0.08]), 0.02, WS)
    assert back_first and len(cands) == 17
    cands, back_first = retreat_candidates(ee, ee.copy(), 0.02, WS)
    assert not back_first and len(cands) == 16
    assert choose_retreat(np.array([0.1, 0.0, 0.05]), True, H) == 0
    assert choose_retreat(np.array([0.5, 0.0, 0.05]), True, H) == 1
    assert choose_retreat(np.array([0.1, 0.0, 0.05]), False, H) == 1
    assert choose_retreat(np.array([0.5, 0.3, 0.4]), True, H) is None  # none passes

    target, seg_u, keep = retreat(upper_of(flat), ee, hist, CFG, WS)
    assert target == pytest.approx([0.0, 0.1 - CFG.step_size]) and keep == 1
    assert seg_u < H

    def behind_unsafe(xy):  # the way back is predicted unsafe; +x is safe
        return np.where(xy[:, 1] < 0.095, 1.0, 0.1 - 2.0 * xy[:, 0])

    target, seg_u, keep = retreat(upper_of(behind_unsafe), ee, hist, CFG, WS)
    assert keep is None and target == pytest.approx(ee + [CFG.step_size, 0.0])
    assert seg_u < H


def test_retreat_with_no_checked_move_goes_back_not_into_the_unknown():
    # crowded seed 6, random seed 12: a pushed bottle moved, and the model certifies no
    # move at all; the least unsafe direction (here +x) is space nothing vouches for, where
    # a full step tipped the bottle past the threshold. The retreat takes the way it came.
    ee = np.array([0.0, 0.1])
    hist = [np.array([0.0, 0.05]), ee]

    def nothing_safe(xy):  # everywhere above the threshold, lowest toward +x
        return 0.5 - xy[:, 0]

    target, seg_u, keep = retreat(upper_of(nothing_safe), ee, hist, CFG, WS)
    assert target == pytest.approx([0.0, 0.1 - CFG.step_size]) and keep == 1
    assert seg_u >= H
    # Without a path back, the least unsafe direction, but no farther than probe_step.
    target, seg_u, keep = retreat(upper_of(nothing_safe), ee, [ee], CFG, WS)
    assert keep is None and target == pytest.approx(ee + [CFG.probe_step, 0.0])
