"""Safe-set algorithms on the planning grid: arrays in, arrays out, no model and no state.

From the model's mean and std on the grid's cells (the constraint's unit) these functions
form the safe set ``S = {x : mu + beta * sigma < threshold}``, the cells that learning could
make safe, the optimistic cost-to-go to the goal through them, and the SafeOpt-style expander
the planner explores at when no safe path reaches the goal (Sui et al., SafeOpt; Berkenkamp
et al.).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.special import log_ndtr

from ocgp.planning.base import BoolArray, FloatArray, IndexArray
from ocgp.planning.grid import PlanningGrid
from ocgp.planning.routes import cost_to_go

__all__ = [
    "Expander",
    "OptimisticMap",
    "frontier_pairs",
    "optimistic_map",
    "pick_expander",
    "possibly_safe",
    "risk_weighted_lengths",
    "safe_set",
    "tipping_risk",
]


def safe_set(upper: FloatArray, threshold: float) -> BoolArray:
    """``(n,)`` bool: the upper bound ``(n,)`` is below ``threshold`` (radians)."""
    return upper < threshold


def possibly_safe(
    mean: FloatArray,
    std: FloatArray,
    safe: BoolArray,
    *,
    threshold: float,
    beta: float,
    min_sigma: float,
) -> BoolArray:
    """``(n,)`` bool: not safe yet, but uncertain enough to change (``std > min_sigma``) and safe
    once learning has shrunk sigma to ``min_sigma`` (``mean + beta * min_sigma < threshold``).

    SafeOpt's expander test, with the mean in place of its optimistic lower bound; a cell that
    fails it is *known unsafe*.
    """
    return ~safe & (std > min_sigma) & (mean + beta * min_sigma < threshold)


def tipping_risk(mean: FloatArray, std: FloatArray, threshold: float) -> FloatArray:
    """``(n,)`` risk ``-log P(f < threshold)`` of each cell, under its marginal
    ``N(mean, std^2)``."""
    risk: FloatArray = -log_ndtr((threshold - mean) / np.maximum(std, 1e-12))
    return risk


def risk_weighted_lengths(grid: PlanningGrid, risk: FloatArray, risk_weight: float) -> FloatArray:
    """``(e,)`` edge lengths (m), each metre weighted by ``1 + risk_weight * mean risk of its
    two ends``: the cost of an optimistic route through uncertain cells."""
    a, b = grid.edge_a, grid.edge_b
    weights: FloatArray = grid.edge_len * (1.0 + risk_weight * 0.5 * (risk[a] + risk[b]))
    return weights


@dataclass(frozen=True)
class OptimisticMap:
    """What learning could open, for one decision.

    Attributes:
        possible: ``(n,)`` cells that learning could make safe (:func:`possibly_safe`).
        edge_ok: ``(e,)`` edges usable through safe and possibly-safe cells.
        weights: ``(e,)`` risk-weighted edge lengths (:func:`risk_weighted_lengths`).
        to_goal: ``(n,)`` optimistic cost-to-go to the nearest goal cell (``inf``: none).
        std: ``(n,)`` the model's std on the grid (radians).
        goal_open: some goal cell is safe or possibly safe.
    """

    possible: BoolArray
    edge_ok: BoolArray
    weights: FloatArray
    to_goal: FloatArray
    std: FloatArray
    goal_open: bool


def optimistic_map(
    grid: PlanningGrid,
    goal_cells: BoolArray,
    mean: FloatArray,
    std: FloatArray,
    safe: BoolArray,
    *,
    threshold: float,
    beta: float,
    min_sigma: float,
    risk_weight: float,
) -> OptimisticMap:
    """The possibly-safe cells and the optimistic cost-to-go from every cell to the goal."""
    possible = possibly_safe(mean, std, safe, threshold=threshold, beta=beta, min_sigma=min_sigma)
    edge_ok = grid.edge_mask(safe | possible)
    weights = risk_weighted_lengths(grid, tipping_risk(mean, std, threshold), risk_weight)
    sources = np.flatnonzero(goal_cells & (safe | possible))
    to_goal = cost_to_go(grid, edge_ok, weights, sources)
    return OptimisticMap(possible, edge_ok, weights, to_goal, std, sources.size > 0)


@dataclass(frozen=True)
class Expander:
    """A reachable safe cell to learn at, the uncertain neighbour it borders, and its score."""

    cell: int
    frontier: int
    score: float


def frontier_pairs(
    grid: PlanningGrid, opt: OptimisticMap, reach: BoolArray
) -> tuple[IndexArray, IndexArray, FloatArray]:
    """Every usable edge from a reachable safe cell to a possibly-safe one, in both directions.

    Returns:
        ``(xs, zs, ws)``, each ``(p,)``: the safe cell, its uncertain neighbour and the edge's
        weight.
    """
    ea, eb = grid.edge_a[opt.edge_ok], grid.edge_b[opt.edge_ok]
    ew = opt.weights[opt.edge_ok]
    fwd = reach[ea] & opt.possible[eb]
    bwd = reach[eb] & opt.possible[ea]
    xs: IndexArray = np.concatenate([ea[fwd], eb[bwd]])
    zs: IndexArray = np.concatenate([eb[fwd], ea[bwd]])
    ws: FloatArray = np.concatenate([ew[fwd], ew[bwd]])
    return xs, zs, ws


def pick_expander(
    grid: PlanningGrid,
    opt: OptimisticMap,
    reach: BoolArray,
    dist: FloatArray,
    probes: Mapping[int, int],
    *,
    max_probes: int,
    sigma_weight: float,
    min_sigma_text: str,
) -> Expander | str:
    """The expander pair of least ``dist(x) + len(x, z) + to_goal(z) - sigma_weight * std(z)``,
    or a sentence saying why there is none.

    ``dist`` ``(n,)`` is the safe route cost from the end effector (``inf`` if unreachable);
    ``probes`` counts the probes at each cell, and a cell probed ``max_probes`` times is
    exhausted. ``min_sigma_text`` (the smallest sigma that counts, with its unit: ``"0.5 deg"``)
    only words the reason.
    """
    if not opt.goal_open:
        return "every goal cell is known unsafe: nothing left to learn that could open the goal"
    xs, zs, ws = frontier_pairs(grid, opt, reach)
    if xs.size == 0:
        return (
            "the reachable safe set has no frontier left to learn at (every neighbour is "
            f"known unsafe or has sigma below {min_sigma_text})"
        )
    routed = np.isfinite(opt.to_goal[zs])
    if not routed.any():
        return "the goal is cut off: no route from the safe frontier avoids known-unsafe cells"
    counts = np.array([probes.get(int(x), 0) for x in xs])
    valid = routed & (counts < max_probes)
    if not valid.any():
        return (
            f"every frontier cell on a route to the goal was probed {max_probes}"
            " times without the safe set getting closer to the goal"
        )
    # Route cost through the expander minus the SafeOpt-style bonus for uncertainty.
    score = dist[xs] + ws + opt.to_goal[zs] - sigma_weight * opt.std[zs]
    i = int(np.argmin(np.where(valid, score, np.inf)))
    return Expander(int(xs[i]), int(zs[i]), float(score[i]))
