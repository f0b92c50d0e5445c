"""The Panda arm runs every planning scene family (issue 21, item 9).

Before, the arm stood 0.25 m behind the start and its reach rectangle was the largest by
area: on ``crowded`` and ``clutter`` tables wider than about 0.31 m (and ``random/2``) it ended
at x = 0.242 (0.20), short of the goal, and the planner refused the episode before its first
step. Now the base stands 0.23 m behind the start and the rectangle is the largest that
reaches the goal line.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ocgp.experiments.plan.episode import PlanConfig, run_episode
from ocgp.experiments.scene.catalog import make_scene
from ocgp.geometry import Workspace
from ocgp.planning import HalfPlaneGoal
from ocgp.sim import SceneConfig
from ocgp.sim.reach import GRID_SPACING, _axis, _even, reach_grid

FAMILIES = ("paper", "random", "crowded", "clutter")
SEEDS = range(50)


def _scene_config(family: str, seed: int) -> SceneConfig:
    scene = make_scene(family, seed)
    return SceneConfig(objects=scene.specs, workspace=scene.workspace, ee_start=scene.start_xy,
                       robot="panda", goal_x=scene.goal_x)


@pytest.mark.parametrize("family", FAMILIES)
def test_the_arm_reaches_the_goal_on_the_widest_and_narrowest_tables(family: str) -> None:
    # Every seed's scene builds with the arm and its goal; the reach rectangle shrinks in y as
    # the table widens, so the widest table of the family over 50 seeds is the hard case (and
    # the narrowest one the other end). IK grids cost about 2 s each: two per family.
    configs = [_scene_config(family, seed) for seed in SEEDS]
    widths = [c.workspace.y_max - c.workspace.y_min for c in configs]
    for k in sorted({int(np.argmax(widths)), int(np.argmin(widths))}):
        cfg = configs[k]
        assert cfg.goal_x is not None
        reach = reach_grid(cfg.workspace, cfg.start_xy, cfg.ee_height, cfg.ee_radius,
                           cfg.goal_x)
        rect = reach.rectangle
        assert rect is not None, f"{family}/{k}: the start is out of reach"
        assert rect.contains(cfg.start_xy), f"{family}/{k}: {rect} misses the start"
        assert rect.x_max >= cfg.goal_x, f"{family}/{k}: {rect} ends before the goal"
        # The planner accepts it: a grid cell of the rectangle lies in the goal.
        goal = HalfPlaneGoal(normal=(1.0, 0.0), offset=cfg.goal_x)
        assert goal.contains(np.array([rect.x_max, 0.5 * (rect.y_min + rect.y_max)]))
        # ... with most of the table's width kept (clutter keeps 0.43 of 0.48 m).
        assert rect.y_max - rect.y_min >= 0.6 * widths[k], f"{family}/{k}: {rect}"


def test_a_goal_beyond_the_largest_rectangle_gets_a_narrower_one_that_reaches_it() -> None:
    # The 0.64 m wide random/2 table: the largest rectangle ends at x = 0.225 with the
    # arm's old mount; with a goal line the rectangle reaching it is chosen instead.
    ws, start = Workspace(-0.30, 0.30, -0.32, 0.32), np.array([-0.25, 0.0])
    free = reach_grid(ws, start, 0.12, 0.012).rectangle
    assert free is not None
    goal_x = free.x_max + 0.04
    reaching = reach_grid(ws, start, 0.12, 0.012, goal_x).rectangle
    assert reaching is not None and reaching.x_max >= goal_x
    assert reaching.y_max - reaching.y_min < free.y_max - free.y_min
    assert reaching.contains(start)


def test_an_unreachable_goal_keeps_the_largest_rectangle_and_says_so() -> None:
    ws, start = Workspace(-0.30, 0.60, -0.05, 0.05), np.array([-0.25, 0.0])
    reach = reach_grid(ws, start, 0.12, 0.012, 0.6)  # 0.83 m from the base: out of reach
    assert reach.rectangle is not None and reach.rectangle.x_max < 0.6
    assert "no reachable rectangle around the start reaches the goal" in reach.note


@pytest.mark.slow
@pytest.mark.parametrize("family", FAMILIES)
def test_a_short_panda_episode_runs_on_every_family(family: str) -> None:
    # crowded/0 and clutter/0 failed before their first step.
    cfg = PlanConfig(scene=family, robot="panda", seed=0, figures=False,
                     safe=dataclasses.replace(PlanConfig().safe, max_steps=3))
    metrics = run_episode(cfg, None, progress=False).metrics
    assert metrics["steps"] == 3 and metrics["robot"] == "panda"
    assert metrics["unreachable_steps"] == 0
    assert math.isfinite(metrics["ik_error_m_median"]) and metrics["ik_error_m_median"] < 0.005


def test_the_reach_grid_has_an_x_node_on_the_start() -> None:
    xs = _axis(-0.32, 0.34, -0.26)  # crowded/clutter: the even division misses the start
    assert np.isclose(xs, -0.26, rtol=0, atol=1e-12).any()
    assert xs[0] == -0.32 and xs[-1] == 0.34 and np.diff(xs).max() <= GRID_SPACING + 1e-12
    assert np.all(np.diff(xs) > 0)
    # paper/random: the even division already has it, and is kept bit for bit
    assert np.array_equal(_axis(-0.30, 0.30, -0.25), _even(-0.30, 0.30))
