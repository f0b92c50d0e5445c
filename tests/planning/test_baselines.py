"""Baseline planners: straight line, and the safe planner on the full-state model."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.planning import (
    DiscGoal,
    FullStateSafePlanner,
    HalfPlaneGoal,
    SafePlanner,
    SafePlannerConfig,
    StraightLinePlanner,
    Workspace,
)
from ocgp.planning.stubs import bottle_row_field

WS = Workspace(-0.3, 0.3, 0.0, 0.6)
GOAL = HalfPlaneGoal.y_at_least(0.5)
ROW = pose_from_xy_yaw(np.linspace(-0.2, 0.2, 5), np.full(5, 0.3))


def test_straight_line_goes_straight_and_ignores_objects():
    planner = StraightLinePlanner(WS, GOAL, step_size=0.02, ee_height=0.1)
    other = StraightLinePlanner(WS, GOAL, step_size=0.02, ee_height=0.1)
    start = ee = np.array([0.05, 0.05])
    n = 0
    while True:
        d = planner.decide(ee, ROW, np.full(5, 0.5))  # objects and big angles: ignored
        assert d.target_xy == pytest.approx(other.decide(ee).target_xy)
        if d.finished:
            break
        assert d.mode == "exploit"
        assert d.target_xy[0] == pytest.approx(start[0])  # straight at the nearest goal point
        assert d.target_pose[2] == 0.1
        assert np.linalg.norm(d.target_xy - ee) <= 0.02 + 1e-12
        ee = d.target_xy
        n += 1
    assert d.mode == "done" and GOAL.contains(ee)
    assert n == int(np.ceil((0.5 + 0.005 - 0.05) / 0.02))


def test_straight_line_to_a_disc_goal():
    goal = DiscGoal(center=(0.2, 0.4), radius=0.05)
    planner = StraightLinePlanner(WS, goal, step_size=0.03)
    ee = np.array([-0.2, 0.1])
    direction = np.array([0.4, 0.3]) / 0.5
    for _ in range(100):
        d = planner.decide(ee)
        if d.finished:
            break
        step = d.target_xy - ee
        assert step / np.linalg.norm(step) == pytest.approx(direction)
        ee = d.target_xy
    assert d.mode == "done" and goal.contains(ee)


def test_straight_line_budget_and_validation():
    planner = StraightLinePlanner(WS, GOAL, step_size=0.01, max_steps=2)
    ee = np.array([0.0, 0.05])
    modes = []
    for _ in range(3):
        d = planner.decide(ee)
        modes.append(d.mode)
        ee = d.target_xy
    assert modes == ["exploit", "exploit", "stuck"]
    with pytest.raises(InvalidInputError, match="step_size must be a finite number > 0"):
        StraightLinePlanner(WS, GOAL, step_size=0.0)
    with pytest.raises(InvalidInputError, match="max_steps must be an integer"):
        StraightLinePlanner(WS, GOAL, max_steps=0)
    with pytest.raises(InvalidInputError, match="goal must have contains"):
        StraightLinePlanner(WS, "north")


def test_full_state_baseline_is_the_safe_planner_under_another_name():
    model = bottle_row_field(peak=0.5, known_center=(0.0, 0.08), known_radius=0.08)
    cfg = SafePlannerConfig(threshold_deg=10.0)
    base = FullStateSafePlanner(model, WS, GOAL, cfg)
    ref = SafePlanner(model, WS, GOAL, cfg)
    assert base.name == "safe_full_state" and ref.name == "safe"
    ee = np.array([0.0, 0.08])
    for _ in range(5):
        a = base.decide(ee, ROW, np.zeros(5))
        b = ref.decide(ee, ROW, np.zeros(5))
        assert a.mode == b.mode
        assert a.target_xy == pytest.approx(b.target_xy)
        ee = a.target_xy
