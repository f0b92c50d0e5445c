"""SafeRouter: the goal path or the expander, lazy edge checks, probe counts, patience."""

from __future__ import annotations

import numpy as np

from ocgp.planning import HalfPlaneGoal, PlanningGrid, SafePlannerConfig, Workspace
from ocgp.planning.router import LAZY_ROUNDS, SafeRouter
from ocgp.planning.safeset import Expander

CFG = SafePlannerConfig(threshold_deg=10.0, grid_resolution=0.02, patience_steps=3)
H = CFG.threshold


def setup(mean_fn, std_fn):
    grid = PlanningGrid(Workspace(-0.1, 0.1, 0.0, 0.3), CFG.grid_resolution, 3000)
    goal = HalfPlaneGoal.y_at_least(0.25)
    dist = goal.distance(grid.points)
    router = SafeRouter(grid, dist <= 0.5 * grid.resolution, dist, CFG)
    mean, std = mean_fn(grid.points), std_fn(grid.points)
    safe = mean + CFG.beta * std < H
    ee = np.array([0.0, 0.02])
    starts = grid.cells_within(ee, 1.5 * grid.resolution)
    starts = starts[safe[starts]]
    start_len = np.linalg.norm(grid.points[starts] - ee, axis=-1)

    def route(upper=lambda xy: mean_fn(xy) + CFG.beta * std_fn(xy), step=1):
        return router.route(ee, mean, std, safe, starts, start_len, upper, step)

    return router, grid, ee, route


def known(xy):
    return np.full(len(xy), 0.001)


def zero(xy):
    return np.zeros(len(xy))


def test_open_field_routes_to_the_goal():
    router, grid, _, route = setup(zero, known)
    r = route()
    assert r.choice is None and r.rounds == 0
    assert r.cells[-1] == r.goal_cell and grid.points[r.goal_cell][1] >= 0.25 - 1e-9
    assert r.reach.all() and not r.patience_out


def test_blocked_goal_explores_and_counts_probes():
    def std(xy):
        return np.where(xy[:, 1] > 0.1, 0.2, 0.001)

    router, grid, ee, route = setup(zero, std)
    r = route()
    assert isinstance(r.choice, Expander)
    assert r.cells[-1] == r.choice.cell
    assert grid.points[r.choice.frontier][1] > 0.1 >= grid.points[r.choice.cell][1]
    far = r.choice.cell
    assert router.count_probe(far, ee) == 0  # more than a step away: not counted
    assert router.count_probe(far, grid.points[far]) == 1
    assert router.count_probe(far, grid.points[far]) == 2
    router.reset()
    assert router.probes == {}


def test_a_thin_ridge_between_nodes_is_found_by_the_lazy_check():
    def ridge(xy):  # 2 mm wide at y = 0.05, right half only: the grid nodes miss it
        return np.where((np.abs(xy[:, 1] - 0.05) < 0.002) & (xy[:, 0] > -0.03), 1.0, 0.0)

    router, _, _, route = setup(zero, known)
    r = route(upper=lambda xy: ridge(xy) + CFG.beta * 0.001)
    assert r.choice is None and 0 < r.rounds <= LAZY_ROUNDS
    assert router.blocked


def test_patience_runs_out_without_progress():
    def std(xy):
        return np.where(xy[:, 1] > 0.1, 0.2, 0.001)

    router, _, _, route = setup(zero, std)
    assert not route(step=1).patience_out
    assert not route(step=4).patience_out
    out = route(step=5)
    assert out.patience_out and out.frontier > 0
