"""Safe explore/exploit planner on a tipping model's upper confidence bound (paper Fig. 4).

At every decision the planner queries the (composite) model once on a grid over the workspace,
given the objects' current poses, and forms the upper bound ``u = mu + beta * sigma`` (paper
Sec. on composing object-centric GPs). The safe set is ``S = {x : u(x) < threshold}``.

* exploit: if a goal cell is reachable through S (8-connected grid graph, no corner cutting,
  Dijkstra), step along that shortest path.
* explore: otherwise pick a SafeOpt-style expander: a reachable safe cell ``x`` next to an
  uncertain cell ``z`` that learning could turn safe (``sigma(z) > sigma_min`` and
  ``mu(z) + beta * sigma_min < threshold``), minimising
  ``cost_safe(ee -> x) + len(x, z) + H(z) - kappa * sigma(z)`` where ``H`` is the optimistic
  cost-to-go from ``z`` to the goal through safe and uncertain cells, uncertain cells weighted by
  their risk ``-log P(f < threshold)``. Walk to ``x`` through S and probe toward ``z`` as far as
  the upper bound allows (at most ``probe_step`` into space that is not yet known); the
  observation there shrinks sigma and grows S.
* retreat: an observed tip angle within ``retreat_margin`` of the threshold (or the current
  position predicted unsafe) sends the end effector back along its recent path.
* stuck / done: no safe progress possible (with the reason) / already in the goal.

Every move is a straight segment from the current position whose upper bound is checked at
``segment_spacing``; only ``retreat`` may move on a segment that fails the check (it then takes
the least unsafe way back). Objects move when pushed, so nothing is cached between decisions
except the episode memory (path history, probe counts, failed edges, progress record).
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np
from scipy.sparse.csgraph import dijkstra
from scipy.special import log_ndtr

from ocgp.errors import ConfigError, InvalidInputError, describe
from ocgp.geometry import pose_from_xy_yaw
from ocgp.planning.base import (
    Decision,
    TippingModel,
    check_model,
    check_object_poses,
    check_tip_angles,
    make_decision,
)
from ocgp.planning.grid import PlanningGrid, sample_segments, segment_max
from ocgp.planning.regions import GoalRegion, Workspace, check_xy

__all__ = ["GridMaps", "SafePlanner", "SafePlannerConfig"]

_MOVE_EPS = 1e-4  # metres; a target closer than this to the current position is "no move"
_LAZY_ROUNDS = 5  # edge-check rounds per decision before the last path is taken as it is


@dataclass(frozen=True)
class _Optimistic:
    """Per-decision optimistic map: possibly-safe cells and cost-to-go to the goal."""

    possible: np.ndarray
    edge_ok: np.ndarray
    weights: np.ndarray
    to_goal: np.ndarray
    sd: np.ndarray
    goal_open: bool


@dataclass(frozen=True)
class SafePlannerConfig:
    """Configuration of :class:`SafePlanner`; every field is checked on construction.

    Attributes:
        beta: confidence multiplier of the upper bound ``u = mu + beta * sigma``.
        threshold_deg: tip angle (degrees) the upper bound must stay below.
        step_size: largest move per decision (m), through known space.
        probe_step: largest move (m) on a segment that is not known, i.e. that reaches where
            ``beta * sigma >= known_sigma_fraction * threshold``: how far the planner steps into
            uncertain space before observing again.
        known_sigma_fraction: share of the threshold the uncertainty term may use for a
            segment to count as known.
        grid_resolution: requested grid spacing (m); coarsened if the grid would exceed
            ``max_grid_points``.
        max_grid_points: cap on grid nodes queried per decision (bounds the predict cost).
        segment_spacing: spacing (m) of the upper-bound checks along every moved segment.
        retreat_margin_deg: retreat when an observed tip angle exceeds
            ``threshold_deg - retreat_margin_deg``.
        caution_tip_deg: while any observed tip angle exceeds this (the end effector is pushing
            something), every move is limited to ``probe_step``. Raised to three observation
            noise std (``model.noise_variance``) so that noise alone does not trigger it.
        retreat_distance: how far back along the recent path a retreat goes (m);
            ``None`` means ``step_size``.
        max_retreat_steps: consecutive retreats before a persisting tilt is accepted as the
            object's new rest state (it triggers again only if it grows by the margin).
        max_steps: decision budget per episode; beyond it the planner reports ``stuck``.
        max_stall_steps: consecutive decisions without movement before reporting ``stuck``.
        patience_steps: decisions without the reachable safe set getting closer to the goal
            before reporting ``stuck``.
        explore_min_sigma_deg: uncertainty (degrees) below which learning is not expected to
            change a cell; frontier cells need more, and ``mu + beta * this`` below threshold.
        explore_risk_weight: weight of the risk ``-log P(f < threshold)`` per metre of an
            optimistic route through uncertain cells.
        explore_sigma_weight: metres of route cost traded per radian of frontier sigma
            (SafeOpt-style preference for the most uncertain expander).
        max_probes_per_cell: probes at one frontier cell before it counts as exhausted (counts
            are cleared whenever the safe set gets closer to the goal or the reachable safe set
            changes by more than 2 % from one decision to the next or grows past its record).

    Every number is bounded (field metadata, checked here and by the config engine, listed in
    ``ocgp experiment plan --help``): angles below 90 deg, beta at most 10, lengths at most
    0.5 m (more than half the table), step and point counts at most 100,000, weights at most
    1000, and segment_spacing at least 0.1 mm (finer checks would only cost time).
    """

    # beta > 0 is left to __post_init__ (its message, "SafePlannerConfig.beta must be > 0",
    # is what tests/test_experiments_planning.py expects), the upper bound is metadata.
    beta: float = field(default=2.0, metadata={"max": 10})
    threshold_deg: float = field(default=10.0, metadata={"gt": 0, "lt": 90, "unit": "deg"})
    step_size: float = field(default=0.02, metadata={"gt": 0, "max": 0.5, "unit": "m"})
    probe_step: float = field(default=0.005, metadata={"gt": 0, "max": 0.5, "unit": "m"})
    known_sigma_fraction: float = field(default=0.3, metadata={"gt": 0, "max": 1})
    grid_resolution: float = field(default=0.015, metadata={"gt": 0, "max": 0.5, "unit": "m"})
    max_grid_points: int = field(default=3000, metadata={"min": 4, "max": 100_000})
    segment_spacing: float = field(default=0.003, metadata={
        "min": 0.0001, "max": 0.5, "unit": "m"})
    retreat_margin_deg: float = field(default=2.0, metadata={"min": 0, "lt": 90, "unit": "deg"})
    caution_tip_deg: float = field(default=1.0, metadata={"min": 0, "lt": 90, "unit": "deg"})
    retreat_distance: float | None = field(default=None, metadata={
        "gt": 0, "max": 0.5, "unit": "m"})
    max_retreat_steps: int = field(default=5, metadata={"min": 0, "max": 100_000})
    max_steps: int = field(default=2000, metadata={"min": 1, "max": 100_000})
    max_stall_steps: int = field(default=10, metadata={"min": 1, "max": 100_000})
    patience_steps: int = field(default=400, metadata={"min": 1, "max": 100_000})
    explore_min_sigma_deg: float = field(default=0.5, metadata={
        "min": 0, "lt": 90, "unit": "deg"})
    explore_risk_weight: float = field(default=2.0, metadata={"min": 0, "max": 1000})
    explore_sigma_weight: float = field(default=0.1, metadata={"min": 0, "max": 1000})
    max_probes_per_cell: int = field(default=5, metadata={"min": 1, "max": 100_000})

    def __post_init__(self) -> None:
        _positive(self, "beta")
        _positive(self, "threshold_deg")
        _positive(self, "step_size")
        _positive(self, "probe_step")
        _positive(self, "known_sigma_fraction")
        _positive(self, "grid_resolution")
        _positive(self, "segment_spacing")
        _nonnegative(self, "retreat_margin_deg")
        _nonnegative(self, "caution_tip_deg")
        _nonnegative(self, "explore_min_sigma_deg")
        _nonnegative(self, "explore_risk_weight")
        _nonnegative(self, "explore_sigma_weight")
        if self.retreat_distance is not None:
            _positive(self, "retreat_distance")
        for name, low in (
            ("max_grid_points", 4),
            ("max_retreat_steps", 0),
            ("max_steps", 1),
            ("max_stall_steps", 1),
            ("patience_steps", 1),
            ("max_probes_per_cell", 1),
        ):
            _integer(self, name, low)
        if self.retreat_margin_deg >= self.threshold_deg:
            raise InvalidInputError(
                f"SafePlannerConfig.retreat_margin_deg must be below threshold_deg "
                f"({self.threshold_deg}); got {self.retreat_margin_deg}"
            )
        if self.known_sigma_fraction > 1.0:
            raise InvalidInputError(
                f"SafePlannerConfig.known_sigma_fraction must be in (0, 1]; "
                f"got {self.known_sigma_fraction}"
            )
        if self.probe_step > self.step_size:
            raise InvalidInputError(
                f"SafePlannerConfig.probe_step must not exceed step_size ({self.step_size}); "
                f"got {self.probe_step}"
            )
        if self.segment_spacing > self.step_size:
            raise InvalidInputError(
                f"SafePlannerConfig.segment_spacing must not exceed step_size "
                f"({self.step_size}); got {self.segment_spacing}"
            )
        tests = (("min", ">=", lambda v, b: v >= b), ("gt", ">", lambda v, b: v > b),
                 ("max", "<=", lambda v, b: v <= b), ("lt", "<", lambda v, b: v < b))
        for f in fields(self):  # the metadata bounds, the upper ones above all
            value = getattr(self, f.name)
            for name, symbol, ok in tests:
                if value is not None and name in f.metadata and not ok(value, f.metadata[name]):
                    raise InvalidInputError(
                        f"SafePlannerConfig.{f.name} must be {symbol} {f.metadata[name]:g}; "
                        f"got {value}"
                    )

    @classmethod
    def from_dict(cls, values: dict[str, Any], source: str = "config") -> SafePlannerConfig:
        """Build from a mapping (e.g. a TOML table); unknown keys raise :class:`ConfigError`."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(
                f"{source}: unknown planner key(s) {unknown}; expected some of {sorted(known)}"
            )
        try:
            return cls(**values)
        except InvalidInputError as exc:
            raise ConfigError(f"{source}: {exc}") from exc

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (``retreat_distance=None`` is left out, for TOML)."""
        return {k: v for k, v in asdict(self).items() if v is not None}

    @property
    def threshold(self) -> float:
        """Threshold on the upper bound, radians."""
        return math.radians(self.threshold_deg)

    @property
    def retreat_level(self) -> float:
        """Observed tip angle (radians) above which the planner retreats."""
        return math.radians(self.threshold_deg - self.retreat_margin_deg)

    @property
    def explore_min_sigma(self) -> float:
        """``explore_min_sigma_deg`` in radians."""
        return math.radians(self.explore_min_sigma_deg)


def _number(cfg: SafePlannerConfig, name: str) -> float:
    value = getattr(cfg, name)
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise InvalidInputError(f"SafePlannerConfig.{name} must be a number; got {describe(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise InvalidInputError(f"SafePlannerConfig.{name} must be finite; got {value}")
    return value


def _positive(cfg: SafePlannerConfig, name: str) -> None:
    if _number(cfg, name) <= 0.0:
        raise InvalidInputError(f"SafePlannerConfig.{name} must be > 0; got {getattr(cfg, name)}")


def _nonnegative(cfg: SafePlannerConfig, name: str) -> None:
    if _number(cfg, name) < 0.0:
        raise InvalidInputError(f"SafePlannerConfig.{name} must be >= 0; got {getattr(cfg, name)}")


def _integer(cfg: SafePlannerConfig, name: str, low: int) -> None:
    value = getattr(cfg, name)
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InvalidInputError(
            f"SafePlannerConfig.{name} must be an integer >= {low}; got {describe(value)}"
        )
    if value < low:
        raise InvalidInputError(f"SafePlannerConfig.{name} must be >= {low}; got {value}")


@dataclass(frozen=True)
class GridMaps:
    """The model's maps on the planning grid, ``(ny, nx)`` each (row = y), radians."""

    xs: np.ndarray
    ys: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    upper: np.ndarray
    safe: np.ndarray


class SafePlanner:
    """Safe explore/exploit planner; see the module docstring for the algorithm.

    Args:
        model: a tipping model (``predict(robot_poses (m, 7), object_poses (N, 7))`` returning
            mean and latent variance of the worst-case tip angle, radians). The planner sees
            objects only through it.
        workspace: :class:`Workspace` or ``(xmin, xmax, ymin, ymax)`` in metres.
        goal: a :class:`GoalRegion` (:class:`HalfPlaneGoal`, :class:`DiscGoal`, ...).
        config: :class:`SafePlannerConfig`; defaults if ``None``.
        ee_height: end-effector height (m) of the queried and returned poses.
        name: label for reports (``"safe"``; the full-state baseline uses another).
    """

    def __init__(
        self,
        model: TippingModel,
        workspace: Workspace | tuple[float, float, float, float],
        goal: GoalRegion,
        config: SafePlannerConfig | None = None,
        ee_height: float = 0.0,
        name: str = "safe",
    ) -> None:
        check_model(model)
        if not isinstance(goal, GoalRegion):
            raise InvalidInputError(
                f"goal must have contains, distance and inner_point; got {describe(goal)}"
            )
        config = SafePlannerConfig() if config is None else config
        if not isinstance(config, SafePlannerConfig):
            raise InvalidInputError(f"config must be a SafePlannerConfig; got {describe(config)}")
        height = float(ee_height)
        if not math.isfinite(height):
            raise InvalidInputError(f"ee_height must be finite; got {ee_height!r}")
        self.model = model
        self.workspace = Workspace.coerce(workspace)
        self.goal = goal
        self.config = config
        self.ee_height = height
        self.name = name
        self.grid = PlanningGrid(self.workspace, config.grid_resolution, config.max_grid_points)
        res = self.grid.resolution
        self._goal_dist = np.asarray(goal.distance(self.grid.points), dtype=np.float64)
        self._goal_cells = self._goal_dist <= 0.5 * res
        if not self._goal_cells.any():
            raise InvalidInputError(
                f"goal {describe(goal)} does not meet workspace {self.workspace} "
                f"(no grid cell within {0.5 * res:.4f} m of it)"
            )
        self._goal_depth = 0.25 * min(res, config.step_size)
        self._connect_radius = 1.5 * res
        noise = float(getattr(model, "noise_variance", 0.0) or 0.0)
        self._noise_std = math.sqrt(noise) if math.isfinite(noise) and noise > 0 else 0.0
        self._edge_id = {
            (int(min(a, b)), int(max(a, b))): i
            for i, (a, b) in enumerate(zip(self.grid.edge_a, self.grid.edge_b, strict=True))
        }
        self.last_maps: GridMaps | None = None
        self.reset()

    # ----------------------------------------------------------------- episode memory
    def reset(self) -> None:
        """Forget the episode: path history, probe counts, progress record, step count."""
        self._step = 0
        self._history: deque[np.ndarray] = deque(maxlen=512)
        self._probes: dict[int, int] = {}
        self._blocked: set[int] = set()
        self._best_frontier = math.inf
        self._best_step = 0
        self._last_reach = 0
        self._best_reach = 0
        self._retreats = 0
        self._stall = 0
        self._ack: np.ndarray | None = None
        self._unsafe_ack = False
        self._n_queried = 0

    @property
    def step_count(self) -> int:
        """Decisions taken since the last :meth:`reset`."""
        return self._step

    # ----------------------------------------------------------------- model access
    def _predict(self, xy: np.ndarray, object_poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and std (radians) of the model at ``(m, 2)`` end-effector positions."""
        m = len(xy)
        poses = pose_from_xy_yaw(xy[:, 0], xy[:, 1], z=self.ee_height)
        out = self.model.predict(poses, object_poses)
        mean = np.asarray(out[0], dtype=np.float64)
        var = np.asarray(out[1], dtype=np.float64)
        if mean.shape != (m,) or var.shape != (m,):
            raise InvalidInputError(
                f"model.predict returned mean {mean.shape} and var {var.shape} for {m} poses; "
                f"expected ({m},) each"
            )
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(var))):
            raise InvalidInputError(
                f"model.predict returned non-finite values: mean {describe(mean)}, "
                f"var {describe(var)}"
            )
        self._n_queried += m
        return mean, np.sqrt(np.maximum(var, 0.0))

    def _upper(self, xy: np.ndarray, object_poses: np.ndarray) -> np.ndarray:
        mean, std = self._predict(xy, object_poses)
        return mean + self.config.beta * std

    def evaluate_grid(self, object_poses: np.ndarray) -> GridMaps:
        """The model's mean, std, upper bound and safe set on the planning grid (for plots)."""
        objs = check_object_poses(object_poses)
        mean, std = self._predict(self.grid.points, objs)
        return self._maps(mean, std)

    def _maps(self, mean: np.ndarray, std: np.ndarray) -> GridMaps:
        upper = mean + self.config.beta * std
        r = self.grid.reshape
        return GridMaps(
            xs=self.grid.xs,
            ys=self.grid.ys,
            mean=r(mean),
            std=r(std),
            upper=r(upper),
            safe=r(upper < self.config.threshold),
        )

    # ----------------------------------------------------------------- the decision
    def decide(
        self,
        ee_xy: np.ndarray,
        object_poses: np.ndarray,
        last_tip_angles: np.ndarray | None = None,
    ) -> Decision:
        """The next end-effector target.

        Args:
            ee_xy: ``(2,)`` current end-effector position (m); clipped into the workspace.
            object_poses: ``(N, 7)`` the objects' current poses, world frame.
            last_tip_angles: ``(N,)`` last observed tip angles (radians), or ``None``.

        Returns:
            A :class:`Decision`; ``decision.finished`` tells the loop to stop.
        """
        t0 = time.perf_counter()
        cfg = self.config
        raw = check_xy(ee_xy, "ee_xy")
        objs = check_object_poses(object_poses)
        tips = check_tip_angles(last_tip_angles, len(objs))
        ee = self.workspace.clip(raw)
        self._step += 1
        self._n_queried = 0
        if not self._history or np.linalg.norm(self._history[-1] - ee) > 1e-9:
            self._history.append(ee.copy())
        common: dict[str, Any] = {"step": self._step}

        def finish(target: np.ndarray, mode: str, **kw: Any) -> Decision:
            info = kw.pop("info", {})
            if not np.array_equal(raw, ee):
                info["ee_clipped_from"] = raw.tolist()
            return make_decision(
                self.ee_height,
                target,
                mode,
                n_queried=self._n_queried,
                elapsed_s=time.perf_counter() - t0,
                info=info,
                **common,
                **kw,
            )

        if bool(self.goal.contains(ee)):
            return finish(ee, "done", reason="the end effector is in the goal region")
        if self._step > cfg.max_steps:
            return finish(
                ee, "stuck", reason=f"decision budget max_steps={cfg.max_steps} exhausted"
            )

        # Query 1: the grid, the current position, and the segments to the nearby cells.
        grid = self.grid
        n = grid.n
        near = grid.cells_within(ee, self._connect_radius)
        conn_pts, conn_off = sample_segments(ee, grid.points[near], cfg.segment_spacing)
        mean, std = self._predict(np.vstack([grid.points, ee[None], conn_pts]), objs)
        upper = mean + cfg.beta * std
        h = cfg.threshold
        caution = max(math.radians(cfg.caution_tip_deg), 3.0 * self._noise_std)
        mu_g, sd_g, u_g = mean[:n], std[:n], upper[:n]
        u_ee = float(upper[n])
        self.last_maps = self._maps(mu_g, sd_g)
        safe = u_g < h
        common["n_safe"] = int(safe.sum())

        reason = self._retreat_reason(tips, u_ee)
        if reason:
            target, seg_u = self._retreat(ee, objs)
            return finish(target, "retreat", reason=reason, segment_max_upper=seg_u)
        self._retreats = 0

        # Safe graph with a virtual node n at the end effector, linked to nearby safe cells
        # whose straight segment from the end effector passed the check.
        conn_u = segment_max(upper[n + 1 :], conn_off)
        ok = safe[near] & (conn_u < h)
        starts = near[ok]
        if starts.size == 0:
            # A pocket smaller than the grid: step to the safest nearby point, if any is safe.
            target, seg_u = self._escape(ee, objs)
            where = f"({ee[0]:.3f}, {ee[1]:.3f})"
            if target is None:
                return finish(
                    ee,
                    "stuck",
                    reason=f"no safe move from {where}: no grid cell is reachable in a checked "
                    f"segment and no probe_step move is safe (upper bound here "
                    f"{math.degrees(u_ee):.2f} deg)",
                )
            return self._stall_or(
                finish,
                target,
                "explore",
                f"no grid cell reachable from {where}; stepping to the safest point nearby",
                segment_max_upper=seg_u,
            )
        extra = (
            np.full(starts.size, n),
            starts,
            np.linalg.norm(grid.points[starts] - ee, axis=-1),
        )
        cautious = tips is not None and bool(np.max(tips, initial=-np.inf) > caution)
        info: dict[str, Any] = {"upper_at_ee_deg": math.degrees(u_ee), "cautious": cautious}
        edge_ok = grid.edge_mask(safe)
        self._recheck_blocked(ee, edge_ok, objs)
        if self._blocked:
            edge_ok[np.fromiter(self._blocked, dtype=np.intp)] = False
        optimistic: _Optimistic | None = None
        # Lazy edge checks (as in Lazy PRM): the grid only tells that both ends of an edge are
        # safe; the edges of the chosen path near the end effector are sampled at
        # segment_spacing, failing ones removed, and the search repeated. Failed edges are
        # remembered for the episode and re-checked once they are near again.
        for attempt in range(_LAZY_ROUNDS + 1):
            graph = grid.graph(edge_ok, grid.edge_len, extra)
            dist, pred = dijkstra(graph, directed=False, indices=n, return_predecessors=True)
            dist = dist[:n]
            reach = np.isfinite(dist)
            if attempt == 0:
                frontier, patience_out = self._bookkeeping(reach)
            goal_hit = reach & self._goal_cells
            if goal_hit.any():
                k = int(np.argmin(np.where(goal_hit, dist, np.inf)))
                choice: tuple[int, int, float] | str | None = None
            else:
                if optimistic is None:
                    optimistic = self._optimistic(mu_g, sd_g, safe)
                choice = self._pick_expander(optimistic, reach, dist)
                if isinstance(choice, str):
                    break
                k = choice[0]
            cells = _path(pred, k, n)
            if attempt == _LAZY_ROUNDS:
                break
            ids = self._path_edges(ee, cells)
            bad = [e for e, f in zip(ids, self._edges_fail(ids, objs), strict=True) if f]
            if not bad:
                break
            edge_ok[bad] = False
            self._blocked.update(bad)
        info["lazy_rounds"] = attempt
        common["n_reachable"] = int(reach.sum())
        if patience_out:
            return finish(
                ee,
                "stuck",
                reason=f"no progress toward the goal in {cfg.patience_steps} decisions "
                f"(patience_steps); the safe set stays {frontier:.3f} m from it",
                info=info,
            )

        if choice is None:
            poly = np.vstack(
                [ee, grid.points[cells], self.goal.inner_point(grid.points[k], self._goal_depth)]
            )
            target, seg_u = self._advance(ee, poly, objs, cautious)
            if target is None:
                return self._stall_or(
                    finish,
                    ee,
                    "exploit",
                    "no checked step along the safe path; holding",
                    path_xy=poly,
                    info=info,
                )
            return self._stall_or(
                finish,
                target,
                "exploit",
                "a safe path reaches the goal",
                path_xy=poly,
                segment_max_upper=seg_u,
                info=info,
            )

        # Explore: walk to the expander on the reachable safe set's frontier, probe beyond it.
        if isinstance(choice, str):
            return finish(ee, "stuck", reason=choice, info=info)
        x, z, score = choice
        poly = np.vstack([ee, grid.points[cells], grid.points[z]])
        if np.linalg.norm(grid.points[x] - ee) <= cfg.step_size:
            self._probes[x] = self._probes.get(x, 0) + 1
        info.update(
            score=float(score),
            frontier_sigma_deg=math.degrees(float(sd_g[z])),
            probes_at_expander=self._probes.get(x, 0),
        )
        kw: dict[str, Any] = {
            "path_xy": poly,
            "expander_xy": grid.points[x].copy(),
            "frontier_xy": grid.points[z].copy(),
            "info": info,
        }
        target, seg_u = self._advance(ee, poly, objs, cautious)
        if target is None:
            return self._stall_or(
                finish, ee, "explore", "probe blocked at the frontier; observing in place", **kw
            )
        return self._stall_or(
            finish,
            target,
            "explore",
            "no safe path to the goal yet; learning at the frontier",
            segment_max_upper=seg_u,
            **kw,
        )

    def _bookkeeping(self, reach: np.ndarray) -> tuple[float, bool]:
        """Update the progress record and probe counts; ``(frontier, patience ran out)``.

        ``frontier`` is the reachable safe set's distance to the goal. Probe counts go stale,
        and are cleared, when the frontier gets closer to the goal, or the reachable set
        changes by more than 2 % since the last decision or grows past its record.
        """
        cfg = self.config
        frontier = float(self._goal_dist[reach].min()) if reach.any() else math.inf
        n_reach = int(reach.sum())
        changed = abs(n_reach - self._last_reach) > max(3, 0.02 * self._last_reach)
        record = n_reach > self._best_reach + max(3, 0.02 * self._best_reach)
        if changed or record:
            self._probes.clear()
        self._last_reach = n_reach
        if record:
            self._best_reach = n_reach
        if frontier < self._best_frontier - 0.5 * self.grid.resolution:
            self._best_frontier = frontier
            self._best_step = self._step
            self._probes.clear()
            return frontier, False
        return frontier, self._step - self._best_step > cfg.patience_steps

    def _horizon(self) -> float:
        return max(3.0 * self.config.step_size, 4.0 * self.grid.resolution)

    def _path_edges(self, ee: np.ndarray, cells: np.ndarray) -> list[int]:
        """Ids of the edges of the path ``cells`` that start within the lazy horizon."""
        pts = self.grid.points[cells]
        along = np.linalg.norm(pts[0] - ee) + np.concatenate(
            [[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=-1))]
        )
        m = min(int(np.searchsorted(along, self._horizon(), side="right")), len(cells) - 1)
        return [
            self._edge_id[(int(min(a, b)), int(max(a, b)))]
            for a, b in zip(cells[:m], cells[1 : m + 1], strict=True)
        ]

    def _edges_fail(self, ids: list[int], objs: np.ndarray) -> np.ndarray:
        """``(len(ids),)`` bool: the edge's interior, sampled at segment_spacing, is not safe."""
        grid = self.grid
        ids_arr = np.asarray(ids, dtype=np.intp)
        if ids_arr.size == 0:
            return np.zeros(0, dtype=bool)
        a, b = grid.points[grid.edge_a[ids_arr]], grid.points[grid.edge_b[ids_arr]]
        counts = np.ceil(grid.edge_len[ids_arr] / self.config.segment_spacing).astype(np.intp)
        inner = np.maximum(counts - 1, 0)  # the ends are grid nodes, already known safe
        owner = np.repeat(np.arange(ids_arr.size), inner)
        bad = np.zeros(ids_arr.size, dtype=bool)
        if owner.size == 0:
            return bad
        offsets = np.concatenate([[0], np.cumsum(inner)])
        j = np.arange(owner.size) - offsets[owner] + 1
        t = (j / counts[owner])[:, None]
        upper = self._upper(a[owner] + t * (b[owner] - a[owner]), objs)
        np.logical_or.at(bad, owner, upper >= self.config.threshold)
        return bad

    def _recheck_blocked(self, ee: np.ndarray, edge_ok: np.ndarray, objs: np.ndarray) -> None:
        """Forget blocked edges that are now moot; re-check those near the end effector."""
        if not self._blocked:
            return
        ids = np.fromiter(self._blocked, dtype=np.intp)
        ids = ids[edge_ok[ids]]  # an edge with an unsafe end is excluded by the grid anyway
        mid = 0.5 * (
            self.grid.points[self.grid.edge_a[ids]] + self.grid.points[self.grid.edge_b[ids]]
        )
        near = np.linalg.norm(mid - ee, axis=-1) <= self._horizon() + self.grid.resolution
        fails = self._edges_fail(ids[near].tolist(), objs)
        self._blocked = set(ids[~near].tolist()) | set(ids[near][fails].tolist())

    def _stall_or(
        self, finish: Any, target: np.ndarray, mode: str, reason: str, **kw: Any
    ) -> Decision:
        """``finish(...)``, or ``stuck`` once the end effector has not moved for too long."""
        moved = float(np.linalg.norm(target - self._history[-1])) > _MOVE_EPS
        self._stall = 0 if moved else self._stall + 1
        if self._stall > self.config.max_stall_steps:
            return finish(
                self._history[-1],
                "stuck",
                reason=f"no movement for {self._stall} decisions (last: {reason})",
                **{k: v for k, v in kw.items() if k in ("path_xy", "info")},
            )
        return finish(target, mode, reason=reason, **kw)

    def _optimistic(self, mu: np.ndarray, sd: np.ndarray, safe: np.ndarray) -> _Optimistic:
        """Cells learning could make safe, and the optimistic cost-to-go to the goal."""
        cfg = self.config
        grid = self.grid
        h, beta, s_min = cfg.threshold, cfg.beta, cfg.explore_min_sigma
        # Uncertain enough to change, and safe once sigma has shrunk (SafeOpt's expander test
        # with the mean in place of the optimistic lower bound).
        possible = ~safe & (sd > s_min) & (mu + beta * s_min < h)
        edge_ok = grid.edge_mask(safe | possible)
        # Risk of a cell: -log P(f < h) under the GP marginal N(mu, sigma^2).
        risk = -log_ndtr((h - mu) / np.maximum(sd, 1e-12))
        a, b = grid.edge_a, grid.edge_b
        weights = grid.edge_len * (1.0 + cfg.explore_risk_weight * 0.5 * (risk[a] + risk[b]))
        sources = np.flatnonzero(self._goal_cells & (safe | possible))
        if sources.size == 0:
            to_goal = np.full(grid.n, np.inf)
        else:
            to_goal = dijkstra(
                grid.graph(edge_ok, weights), directed=False, indices=sources, min_only=True
            )[: grid.n]
        return _Optimistic(possible, edge_ok, weights, to_goal, sd, sources.size > 0)

    def _pick_expander(
        self, opt: _Optimistic, reach: np.ndarray, dist: np.ndarray
    ) -> tuple[int, int, float] | str:
        """``(x, z, score)`` of the best expander pair, or the reason there is none."""
        cfg = self.config
        grid = self.grid
        if not opt.goal_open:
            return "every goal cell is known unsafe: nothing left to learn that could open the goal"
        ea, eb = grid.edge_a[opt.edge_ok], grid.edge_b[opt.edge_ok]
        ew = opt.weights[opt.edge_ok]
        fwd = reach[ea] & opt.possible[eb]
        bwd = reach[eb] & opt.possible[ea]
        xs = np.concatenate([ea[fwd], eb[bwd]])
        zs = np.concatenate([eb[fwd], ea[bwd]])
        ws = np.concatenate([ew[fwd], ew[bwd]])
        if xs.size == 0:
            return (
                "the reachable safe set has no frontier left to learn at (every neighbour is "
                f"known unsafe or has sigma below {cfg.explore_min_sigma_deg} deg)"
            )
        routed = np.isfinite(opt.to_goal[zs])
        if not routed.any():
            return "the goal is cut off: no route from the safe frontier avoids known-unsafe cells"
        counts = np.array([self._probes.get(int(x), 0) for x in xs])
        valid = routed & (counts < cfg.max_probes_per_cell)
        if not valid.any():
            return (
                f"every frontier cell on a route to the goal was probed {cfg.max_probes_per_cell}"
                " times without the safe set getting closer to the goal"
            )
        # Route cost through the expander minus the SafeOpt-style bonus for uncertainty.
        score = dist[xs] + ws + opt.to_goal[zs] - cfg.explore_sigma_weight * opt.sd[zs]
        i = int(np.argmin(np.where(valid, score, np.inf)))
        return int(xs[i]), int(zs[i]), float(score[i])

    def _advance(
        self, ee: np.ndarray, poly: np.ndarray, objs: np.ndarray, cautious: bool
    ) -> tuple[np.ndarray | None, float]:
        """Farthest point along ``poly`` within ``step_size`` whose segment from ``ee`` is safe.

        Candidates are spread along the polyline (and at its vertices); all their segments are
        checked in one model query. A candidate farther than ``probe_step`` also needs its
        segment known (``beta * sigma < known_sigma_fraction * threshold`` throughout);
        ``cautious`` (something is being pushed) limits every move to ``probe_step``.
        Returns ``(None, min max-u)`` if no candidate qualifies.
        """
        cfg = self.config
        seg = np.diff(poly, axis=0)
        lengths = np.linalg.norm(seg, axis=-1)
        keep = lengths > 1e-12
        if not keep.any():
            return None, float("nan")
        starts, seg, lengths = poly[:-1][keep], seg[keep], lengths[keep]
        cum = np.concatenate([[0.0], np.cumsum(lengths)])
        s_max = min(cfg.probe_step if cautious else cfg.step_size, float(cum[-1]))
        count = max(1, math.ceil(s_max / max(cfg.segment_spacing, cfg.step_size / 10)))
        s = np.concatenate([s_max * np.arange(1, count + 1) / count, cum[1:][cum[1:] < s_max]])
        s = np.unique(np.append(s, min(cfg.probe_step, s_max)))
        i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(lengths) - 1)
        frac = np.clip((s - cum[i]) / lengths[i], 0.0, 1.0)
        cand = self.workspace.clip(starts[i] + frac[:, None] * seg[i])
        pts, off = sample_segments(ee, cand, cfg.segment_spacing)
        mean, std = self._predict(pts, objs)
        seg_u = segment_max(mean + cfg.beta * std, off)
        # Beyond probe_step only through known space: uncertainty below its share of threshold.
        seg_sigma = segment_max(std, off)
        known = cfg.beta * seg_sigma < cfg.known_sigma_fraction * cfg.threshold
        length = np.linalg.norm(cand - ee, axis=-1)
        ok = np.flatnonzero((seg_u < cfg.threshold) & (known | (length <= cfg.probe_step + 1e-12)))
        if ok.size == 0:
            return None, float(seg_u.min())
        j = int(ok[-1])
        return cand[j], float(seg_u[j])

    # ----------------------------------------------------------------- retreat
    def _retreat_reason(self, tips: np.ndarray | None, u_ee: float) -> str:
        cfg = self.config
        reason = ""
        if tips is not None:
            if self._ack is None or self._ack.shape != tips.shape:
                self._ack = np.full(tips.shape, -np.inf)
            margin = math.radians(cfg.retreat_margin_deg)
            level = cfg.retreat_level
            # A tilt accepted as a rest state re-triggers only if it grows by the margin.
            over = tips > np.maximum(level, self._ack + margin)
            if over.any():
                if self._retreats < cfg.max_retreat_steps:
                    i = int(np.argmax(np.where(over, tips, -np.inf)))
                    reason = (
                        f"object {i} tipped {math.degrees(tips[i]):.2f} deg, within "
                        f"{cfg.retreat_margin_deg} deg of the {cfg.threshold_deg} deg threshold"
                    )
                else:
                    self._ack = np.where(over, tips, self._ack)
            self._ack = np.where(tips < level, -np.inf, self._ack)
        # Predicted unsafe where it stands: retreat up to max_retreat_steps times in a row,
        # then accept it until the position is predicted safe again (no endless cycling).
        if u_ee < cfg.threshold:
            self._unsafe_ack = False
        elif not reason and not self._unsafe_ack:
            if self._retreats < cfg.max_retreat_steps:
                reason = (
                    f"the current position is predicted unsafe (upper bound "
                    f"{math.degrees(u_ee):.2f} deg >= {cfg.threshold_deg} deg)"
                )
            else:
                self._unsafe_ack = True
        return reason

    def _escape(self, ee: np.ndarray, objs: np.ndarray) -> tuple[np.ndarray | None, float]:
        """The ``probe_step`` move (16 directions) with the lowest upper bound, if it is safe."""
        cfg = self.config
        angles = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
        ring = ee + cfg.probe_step * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        ring = self.workspace.clip(ring)
        ring = ring[np.linalg.norm(ring - ee, axis=-1) > _MOVE_EPS]
        pts, off = sample_segments(ee, ring, cfg.segment_spacing)
        seg_u = segment_max(self._upper(pts, objs), off)
        j = int(np.argmin(seg_u))
        if seg_u[j] >= cfg.threshold:
            return None, float(seg_u[j])
        return ring[j], float(seg_u[j])

    def _retreat(self, ee: np.ndarray, objs: np.ndarray) -> tuple[np.ndarray, float]:
        """Back along the recent path by ``retreat_distance``; else the least unsafe way out."""
        cfg = self.config
        self._retreats += 1
        distance = cfg.retreat_distance if cfg.retreat_distance is not None else cfg.step_size
        hist = list(self._history)
        back, keep = _walk_back(hist, distance)
        angles = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
        ring = self.workspace.clip(ee + distance * np.stack([np.cos(angles), np.sin(angles)], 1))
        cands = ring if back is None else np.vstack([back[None], ring])
        moved = np.linalg.norm(cands - ee, axis=-1) > _MOVE_EPS
        cands = cands[moved]
        if back is not None and not moved[0]:
            back = None
        if len(cands) == 0:
            return ee, float("nan")
        pts, off = sample_segments(ee, cands, cfg.segment_spacing)
        seg_u = segment_max(self._upper(pts, objs), off)
        if back is not None and seg_u[0] < cfg.threshold:
            j = 0
        else:
            j = int(np.argmin(seg_u))
        if back is not None and j == 0:
            self._history = deque(hist[:keep], maxlen=self._history.maxlen)
        return cands[j], float(seg_u[j])


def _path(pred: np.ndarray, k: int, virtual: int) -> np.ndarray:
    """Cells from the first after the virtual start node to ``k``, via Dijkstra predecessors."""
    out = [k]
    while True:
        p = int(pred[out[-1]])
        if p < 0 or p == virtual:
            break
        out.append(p)
    return np.asarray(out[::-1], dtype=np.intp)


def _walk_back(hist: list[np.ndarray], distance: float) -> tuple[np.ndarray | None, int]:
    """The point ``distance`` back along the history polyline and how many points to keep.

    ``hist[-1]`` is the current position. Returns ``(None, len)`` without history.
    """
    if len(hist) < 2:
        return None, len(hist)
    remaining = distance
    i = len(hist) - 1
    while i > 0:
        a, b = hist[i], hist[i - 1]
        d = float(np.linalg.norm(b - a))
        if d >= remaining:
            return a + (b - a) * (remaining / d), i
        remaining -= d
        i -= 1
    return hist[0].copy(), 1
