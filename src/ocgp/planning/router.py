"""Where the safe planner heads: the shortest safe path to the goal, else the best expander.

:class:`SafeRouter` searches the safe grid graph from the end effector with lazy edge checks
(as in Lazy PRM): the grid only tells that both ends of an edge are safe, so the edges of the
chosen path near the end effector are sampled at ``segment_spacing``, failing ones removed and
remembered, and the search repeated. It keeps the episode memory this choice needs: blocked
edges, probe counts per expander and the progress record (which clears stale probe counts and
runs out of patience).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ocgp.planning.base import BoolArray, FloatArray, IndexArray
from ocgp.planning.config import SafePlannerConfig
from ocgp.planning.constraint import Constraint, tip_constraint
from ocgp.planning.grid import PlanningGrid
from ocgp.planning.lazy import BlockedEdges, UpperBound
from ocgp.planning.memory import Progress, frontier_distance, track_progress
from ocgp.planning.routes import path_edge_ids, path_to, reachable
from ocgp.planning.safeset import Expander, OptimisticMap, optimistic_map, pick_expander

__all__ = ["LAZY_ROUNDS", "Route", "SafeRouter"]

LAZY_ROUNDS = 5
"""Edge-check rounds per decision before the last path is taken as it is."""


@dataclass(frozen=True)
class Route:
    """One decision's search result.

    Attributes:
        reach: ``(n,)`` cells reachable from the end effector through the safe set.
        cells: ``(k,)`` the path's cells, from the first after the end effector.
        goal_cell: the goal cell the path ends at (when ``choice`` is ``None``).
        choice: ``None`` (a safe path reaches the goal), the :class:`Expander` to walk to, or
            the reason there is none.
        rounds: lazy edge-check rounds used.
        frontier: the reachable safe set's distance to the goal (m).
        patience_out: ``patience_steps`` decisions passed without the frontier getting closer.
    """

    reach: BoolArray
    cells: IndexArray
    goal_cell: int
    choice: Expander | str | None
    rounds: int
    frontier: float
    patience_out: bool


class SafeRouter:
    """The safe planner's search on its grid, with the episode memory the search needs.

    Args:
        grid: the planning grid.
        goal_cells: ``(n,)`` cells that count as in the goal.
        goal_dist: ``(n,)`` each cell's distance to the goal (m).
        config: the planner's settings.
        limit: the constraint the safe set keeps (None: the tip angle of ``config``).
    """

    def __init__(
        self,
        grid: PlanningGrid,
        goal_cells: BoolArray,
        goal_dist: FloatArray,
        config: SafePlannerConfig,
        limit: Constraint | None = None,
    ) -> None:
        self.grid = grid
        self.goal_cells = goal_cells
        self.goal_dist = goal_dist
        self.config = config
        self.limit = tip_constraint(config) if limit is None else limit
        self.horizon = max(3.0 * config.step_size, 4.0 * grid.resolution)
        """How far along a path (m) its edges are checked before it is taken."""
        self.blocked = BlockedEdges(grid, config.segment_spacing, self.limit.bound)
        self.reset()

    def reset(self) -> None:
        """Forget the episode: blocked edges, probe counts and the progress record."""
        self.blocked.clear()
        self.probes: dict[int, int] = {}
        self.progress = Progress()

    def count_probe(self, cell: int, ee: FloatArray) -> int:
        """Count a probe at expander ``cell`` if it is within a step of ``ee``; its count."""
        if np.linalg.norm(self.grid.points[cell] - ee) <= self.config.step_size:
            self.probes[cell] = self.probes.get(cell, 0) + 1
        return self.probes.get(cell, 0)

    def route(
        self,
        ee: FloatArray,
        mean: FloatArray,
        std: FloatArray,
        safe: BoolArray,
        starts: IndexArray,
        start_len: FloatArray,
        upper: UpperBound,
        step: int,
    ) -> Route:
        """Search from ``ee`` (linked to the cells ``starts`` by checked segments of lengths
        ``start_len``) over the safe cells ``safe``; ``mean`` and ``std`` ``(n,)`` are the
        grid's maps (the constraint's unit), ``upper`` checks edges, ``step`` is the
        decision's number."""
        grid = self.grid
        edge_ok = grid.edge_mask(safe)
        self.blocked.recheck(ee, edge_ok, self.horizon + grid.resolution, upper)
        self.blocked.mask(edge_ok)
        optimistic: OptimisticMap | None = None
        cells = np.zeros(0, dtype=np.intp)
        goal_cell = -1
        frontier, patience_out = math.inf, False
        for attempt in range(LAZY_ROUNDS + 1):
            dist, pred = reachable(grid, edge_ok, starts, start_len)
            reach = np.isfinite(dist)
            if attempt == 0:
                frontier, patience_out = self._track_progress(reach, step)
            goal_hit = reach & self.goal_cells
            choice: Expander | str | None = None
            if goal_hit.any():
                goal_cell = int(np.argmin(np.where(goal_hit, dist, np.inf)))
                k = goal_cell
            else:
                if optimistic is None:
                    optimistic = self._optimistic(mean, std, safe)
                choice = self._pick_expander(optimistic, reach, dist)
                if isinstance(choice, str):
                    break
                k = choice.cell
            cells = path_to(pred, k, grid.n)
            if attempt == LAZY_ROUNDS:
                break
            ids = path_edge_ids(grid, ee, cells, self.horizon)
            fails = self.blocked.failing(ids, upper)
            bad = [e for e, f in zip(ids, fails, strict=True) if f]
            if not bad:
                break
            edge_ok[bad] = False
            self.blocked.block(bad)
        return Route(reach, cells, goal_cell, choice, attempt, frontier, patience_out)

    def _track_progress(self, reach: BoolArray, step: int) -> tuple[float, bool]:
        """Update the progress record (clearing stale probe counts); ``(frontier, patience ran
        out)``."""
        frontier = frontier_distance(self.goal_dist, reach)
        self.progress, stale = track_progress(
            self.progress, int(reach.sum()), frontier, step, 0.5 * self.grid.resolution
        )
        if stale:
            self.probes.clear()
        return frontier, step - self.progress.best_step > self.config.patience_steps

    def _optimistic(self, mean: FloatArray, std: FloatArray, safe: BoolArray) -> OptimisticMap:
        cfg, lim = self.config, self.limit
        return optimistic_map(
            self.grid,
            self.goal_cells,
            mean,
            std,
            safe,
            threshold=lim.bound,
            beta=lim.beta,
            min_sigma=lim.min_sigma,
            risk_weight=cfg.explore_risk_weight,
        )

    def _pick_expander(
        self, opt: OptimisticMap, reach: BoolArray, dist: FloatArray
    ) -> Expander | str:
        cfg = self.config
        return pick_expander(
            self.grid,
            opt,
            reach,
            dist,
            self.probes,
            max_probes=cfg.max_probes_per_cell,
            sigma_weight=cfg.explore_sigma_weight,
            min_sigma_text=self.limit.setting_text(self.limit.min_sigma),
        )
