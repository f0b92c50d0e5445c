"""Safe-set algorithms on a 4 x 3 grid: safe and possibly-safe cells, risk, expanders."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

from ocgp.planning import PlanningGrid, Workspace
from ocgp.planning.safeset import (
    Expander,
    frontier_pairs,
    optimistic_map,
    pick_expander,
    possibly_safe,
    risk_weighted_lengths,
    safe_set,
    tipping_risk,
)

H = 0.2  # threshold, rad
BETA = 2.0
S_MIN = 0.01


def small_grid() -> PlanningGrid:
    """4 x 3 nodes at x in {0, .1, .2, .3}, y in {0, .1, .2}; node k = iy * 4 + ix."""
    return PlanningGrid(Workspace(0.0, 0.3, 0.0, 0.2), 0.1, 100)


def rows(bottom: float, middle: float, top: float) -> np.ndarray:
    return np.repeat(np.array([bottom, middle, top]), 4)


def opt_map(grid, mean, std, goal_cells=None, risk_weight=0.0):
    safe = safe_set(mean + BETA * std, H)
    goal = rows(0, 0, 1).astype(bool) if goal_cells is None else goal_cells
    return safe, optimistic_map(
        grid, goal, mean, std, safe, threshold=H, beta=BETA, min_sigma=S_MIN,
        risk_weight=risk_weight,
    )


def test_safe_set_is_the_strict_sublevel_set_of_the_upper_bound():
    assert safe_set(np.array([0.1, 0.2, 0.3]), 0.2).tolist() == [True, False, False]


def test_possibly_safe_needs_uncertainty_and_a_mean_that_allows_safety():
    mean = np.array([0.0, 0.0, 0.195, 0.19, 0.5])
    std = np.array([0.001, 0.2, 0.005, 0.2, 0.2])
    safe = safe_set(mean + BETA * std, H)
    assert safe.tolist() == [True, False, False, False, False]
    got = possibly_safe(mean, std, safe, threshold=H, beta=BETA, min_sigma=S_MIN)
    # safe already; uncertain and could be safe; too certain to change; mean too close to H
    # for beta * min_sigma; mean above H.
    assert got.tolist() == [False, True, False, False, False]


def test_tipping_risk_is_minus_log_of_the_safe_probability():
    mean = np.array([0.0, 0.1, 0.3])
    std = np.array([0.1, 0.05, 0.2])
    assert tipping_risk(mean, std, H) == pytest.approx(-norm.logcdf((H - mean) / std))
    # A certain cell: no risk below the threshold, a huge one above it.
    certain = tipping_risk(np.array([0.0, 0.3]), np.zeros(2), H)
    assert certain[0] == pytest.approx(0.0) and certain[1] > 1e6


def test_risk_weighted_lengths():
    grid = small_grid()
    assert risk_weighted_lengths(grid, np.zeros(grid.n), 5.0) == pytest.approx(grid.edge_len)
    risk = np.full(grid.n, 0.5)
    assert risk_weighted_lengths(grid, risk, 2.0) == pytest.approx(2.0 * grid.edge_len)


def test_optimistic_cost_to_go_runs_through_uncertain_cells():
    grid = small_grid()
    mean = np.zeros(grid.n)
    std = rows(0.001, 0.2, 0.2)  # bottom row known safe, the rest uncertain
    safe, opt = opt_map(grid, mean, std)
    assert safe.tolist() == rows(1, 0, 0).astype(bool).tolist()
    assert opt.possible.tolist() == rows(0, 1, 1).astype(bool).tolist()
    assert opt.goal_open
    assert opt.to_goal == pytest.approx(rows(0.2, 0.1, 0.0))  # risk_weight 0: lengths


def test_optimistic_map_when_the_goal_is_known_unsafe():
    grid = small_grid()
    mean = rows(0.0, 0.0, 0.5)
    std = rows(0.001, 0.2, 0.001)
    _, opt = opt_map(grid, mean, std)
    assert not opt.goal_open
    assert np.all(np.isinf(opt.to_goal))


def test_frontier_pairs_join_reachable_safe_cells_to_uncertain_neighbours():
    grid = small_grid()
    _, opt = opt_map(grid, np.zeros(grid.n), rows(0.001, 0.2, 0.2))
    reach = rows(1, 0, 0).astype(bool)
    xs, zs, ws = frontier_pairs(grid, opt, reach)
    pairs = set(zip(xs.tolist(), zs.tolist(), strict=True))
    # Each bottom cell to the middle cell above it and, diagonally, its neighbours' (corners ok).
    assert {(k, k + 4) for k in range(4)} <= pairs
    assert (0, 5) in pairs and (1, 4) in pairs
    assert all(x < 4 <= z < 8 for x, z in pairs)
    assert len(pairs) == 4 + 2 * 3
    lengths = np.linalg.norm(grid.points[xs] - grid.points[zs], axis=1)
    assert ws == pytest.approx(lengths)


def pick(grid, opt, reach, dist, probes=None, max_probes=5, sigma_weight=0.0):
    return pick_expander(
        grid, opt, reach, dist, probes or {}, max_probes=max_probes,
        sigma_weight=sigma_weight, min_sigma_text=f"{math.degrees(S_MIN)} deg",
    )


def test_pick_expander_minimises_route_cost_minus_the_uncertainty_bonus():
    grid = small_grid()
    std = rows(0.001, 0.2, 0.2)
    std[4 + 3] = 0.4  # the middle row's right cell is the most uncertain
    _, opt = opt_map(grid, np.zeros(grid.n), std)
    reach = rows(1, 0, 0).astype(bool)
    dist = np.where(reach, grid.points[:, 0], np.inf)  # route cost grows to the right
    near = pick(grid, opt, reach, dist)
    assert isinstance(near, Expander)
    assert (near.cell, near.frontier) == (0, 4)
    assert near.score == pytest.approx(0.0 + 0.1 + 0.1)
    keen = pick(grid, opt, reach, dist, sigma_weight=10.0)
    assert isinstance(keen, Expander) and keen.frontier == 7
    # Probed out: the next best.
    other = pick(grid, opt, reach, dist, probes={0: 5})
    assert isinstance(other, Expander) and other.cell != 0


def test_pick_expander_says_why_there_is_none():
    grid = small_grid()
    reach = rows(1, 0, 0).astype(bool)
    dist = np.where(reach, 0.0, np.inf)
    _, closed = opt_map(grid, rows(0.0, 0.0, 0.5), rows(0.001, 0.2, 0.001))
    assert "every goal cell is known unsafe" in pick(grid, closed, reach, dist)
    _, known = opt_map(grid, rows(0.0, 0.5, 0.0), rows(0.001, 0.001, 0.2))
    assert "no frontier left" in pick(grid, known, reach, dist)
    # Uncertain middle row, but the goal row beyond it known unsafe except a cell that the
    # frontier cannot reach: goal open, yet cut off.
    goal = np.zeros(grid.n, dtype=bool)
    goal[11] = True
    mean, std = rows(0.0, 0.0, 0.5), rows(0.001, 0.2, 0.001)
    std[4 + 3] = 0.001
    mean[4 + 3] = 0.5
    mean[11], std[11] = 0.0, 0.2
    _, cut = opt_map(grid, mean, std, goal_cells=goal)
    assert cut.goal_open
    assert "cut off" in pick(grid, cut, np.isin(np.arange(grid.n), [0]), dist)
    _, fine = opt_map(grid, np.zeros(grid.n), rows(0.001, 0.2, 0.2))
    spent = {k: 5 for k in range(4)}
    assert "probed 5 times" in pick(grid, fine, reach, dist, probes=spent)
