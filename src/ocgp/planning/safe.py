"""Safe explore/exploit planner on a model's upper confidence bound (paper Fig. 4).

At every decision the planner queries the (composite) model once on a grid over the workspace,
given the objects' current poses, and forms the upper bound ``u = mu + beta * sigma`` (paper
Sec. on composing object-centric GPs) of what its :class:`~ocgp.planning.constraint.Constraint`
limits: the tip angle (the paper's, and the default, from ``threshold_deg``) or, for example,
how far an object moves in a step. The safe set is ``S = {x : u(x) < threshold}``, the
threshold being the constraint's bound; every level below is the constraint's.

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

With ``pose_margin > 0`` and the poses' covariance given to :meth:`SafePlanner.decide`, every
bound above is the robust one of :mod:`~ocgp.planning.robust`: the worst over the estimated
poses and the points of their error ellipses, so that a step stays safe wherever within them
the objects really are. The retreat rule alone reads the bound at the estimate where the end
effector stands (it is there and sees the tips); and a position that robust bounds enclose,
because a fresh estimate moved the ellipses, is left back along the path the robot came by
(at most ``max_retreat_steps`` times in a row, then ``stuck``).

Every move is a straight segment from the current position whose upper bound is checked at
``segment_spacing``; only ``retreat`` may move on a segment that fails the check (it then goes
back along the path it came, or without one the least unsafe ``probe_step``, never a full step
into space nothing vouches for; :func:`~ocgp.planning.moves.retreat`). The planner keeps only
the episode memory (path history, probe counts, failed edges, progress record); a model with
``predict_grid`` (:class:`GridModel`) may reuse its grid answers. Each decision runs on one
BLAS thread (:mod:`.blas`).

This module is the mode machine: :meth:`SafePlanner.decide` runs its named steps in order. The
search for the goal path or the expander (with lazy edge checks) is :mod:`~ocgp.planning.router`;
the algorithms below it are functions of arrays: the safe set and expanders in
:mod:`~ocgp.planning.safeset`, routes in :mod:`~ocgp.planning.routes`, checked moves in
:mod:`~ocgp.planning.moves`, the episode memory's updates in :mod:`~ocgp.planning.memory`.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import Workspace, pose_from_xy_yaw
from ocgp.planning.base import (
    BoolArray,
    Decision,
    FloatArray,
    IndexArray,
    TippingModel,
    check_model,
    check_object_poses,
    check_tip_angles,
    make_decision,
)
from ocgp.planning.blas import one_blas_thread
from ocgp.planning.config import SafePlannerConfig
from ocgp.planning.constraint import Constraint, tip_constraint
from ocgp.planning.grid import PlanningGrid, sample_segments, segment_max
from ocgp.planning.memory import RetreatState, retreat_trigger
from ocgp.planning.moves import MOVE_EPS, advance, escape, retreat
from ocgp.planning.query import GridMaps, ModelQuery, check_constraint_model, grid_maps
from ocgp.planning.regions import GoalRegion, check_xy
from ocgp.planning.robust import check_pose_cov, robust_pose_sets
from ocgp.planning.router import Route, SafeRouter
from ocgp.planning.safeset import Expander, safe_set

# SafePlannerConfig lives in ocgp.planning.config; it is exported here too because callers
# outside this package import it from this module (tests/cli/test_errors.py).
__all__ = ["SafePlanner", "SafePlannerConfig"]


@dataclass
class _Context:
    """One decision's inputs, its model query and the fields every outcome reports."""

    raw: FloatArray
    ee: FloatArray
    query: ModelQuery
    tips: FloatArray | None
    t0: float
    common: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class _Scan:
    """The first query's results: the grid's maps, the safe set, the end effector's links."""

    mean: FloatArray
    std: FloatArray
    safe: BoolArray
    upper_at_ee: float
    starts: IndexArray
    start_len: FloatArray


class SafePlanner:
    """Safe explore/exploit planner; see the module docstring for the algorithm.

    Args:
        model: a tipping model (``predict(robot_poses (m, 7), object_poses (N, 7))`` returning
            mean and latent variance of the worst-case tip angle, radians); for a constraint
            on another outcome also an :class:`~ocgp.planning.base.OutcomeModel`. The planner
            sees objects only through it.
        workspace: :class:`~ocgp.geometry.Workspace` or ``(x_min, x_max, y_min, y_max)`` (m).
        goal: a :class:`GoalRegion` (:class:`HalfPlaneGoal`, :class:`DiscGoal`, ...).
        config: :class:`SafePlannerConfig`; defaults if ``None``.
        ee_height: end-effector height (m) of the queried and returned poses.
        name: label for reports (``"safe"``; the full-state baseline uses another).
        constraint: what the planner keeps below its bound
            (:class:`~ocgp.planning.constraint.Constraint`); None: the tip angle below
            ``config.threshold_deg`` (:func:`~ocgp.planning.constraint.tip_constraint`).
    """

    def __init__(
        self,
        model: TippingModel,
        workspace: Workspace | Sequence[float],
        goal: GoalRegion,
        config: SafePlannerConfig | None = None,
        ee_height: float = 0.0,
        name: str = "safe",
        constraint: Constraint | None = None,
    ) -> None:
        check_model(model)
        if not isinstance(goal, GoalRegion):
            raise InvalidInputError(
                f"goal must have contains, distance and inner_point; got {describe(goal)}"
            )
        config = SafePlannerConfig() if config is None else config
        if not isinstance(config, SafePlannerConfig):
            raise InvalidInputError(f"config must be a SafePlannerConfig; got {describe(config)}")
        limit = tip_constraint(config) if constraint is None else constraint
        if not isinstance(limit, Constraint):
            raise InvalidInputError(f"constraint must be a Constraint; got {describe(limit)}")
        check_constraint_model(model, limit)
        height = float(ee_height)
        if not math.isfinite(height):
            raise InvalidInputError(f"ee_height must be finite; got {ee_height!r}")
        self.model = model
        self.workspace = Workspace.coerce(workspace)
        self.goal = goal
        self.config = config
        self.constraint = limit
        self.ee_height = height
        self.name = name
        self.grid = PlanningGrid(self.workspace, config.grid_resolution, config.max_grid_points)
        self._grid_poses = pose_from_xy_yaw(self.grid.points[:, 0], self.grid.points[:, 1],
                                            z=height)
        res = self.grid.resolution
        goal_dist = np.asarray(goal.distance(self.grid.points), dtype=np.float64)
        goal_cells = goal_dist <= 0.5 * res
        if not goal_cells.any():
            raise InvalidInputError(
                f"goal {describe(goal)} does not meet workspace {self.workspace} "
                f"(no grid cell within {0.5 * res:.4f} m of it)"
            )
        self._goal_depth = 0.25 * min(res, config.step_size)
        self._connect_radius = 1.5 * res
        self._caution = limit.caution_level(float(getattr(model, "noise_variance", 0.0) or 0.0))
        self._router = SafeRouter(self.grid, goal_cells, goal_dist, config, limit)
        self.last_maps: GridMaps | None = None
        self.reset()

    # ----------------------------------------------------------------- episode memory
    def reset(self) -> None:
        """Forget the episode: path history, probe counts, progress record, step count."""
        self._step = 0
        self._history: deque[FloatArray] = deque(maxlen=512)
        self._router.reset()
        self._retreat = RetreatState()
        self._stall = 0
        self._pocket_retreats = 0

    @property
    def step_count(self) -> int:
        """Decisions taken since the last :meth:`reset`."""
        return self._step

    def evaluate_grid(self, object_poses: ArrayLike) -> GridMaps:
        """The model's mean, std, upper bound and safe set on the planning grid (for plots)."""
        query = self._query(check_object_poses(object_poses))
        with one_blas_thread():
            mean, std = query.predict_grid(self._grid_poses)
        return grid_maps(self.grid, mean, std, self.constraint.beta, self.constraint.bound)

    def _query(self, objs: FloatArray, pose_sets: FloatArray | None = None) -> ModelQuery:
        return ModelQuery(self.model, objs, self.ee_height, self.constraint.beta, pose_sets,
                          self.constraint)

    # ----------------------------------------------------------------- the decision
    def decide(
        self,
        ee_xy: ArrayLike,
        object_poses: ArrayLike,
        last_tip_angles: ArrayLike | None = None,
        pose_cov: ArrayLike | None = None,
    ) -> Decision:
        """The next end-effector target.

        Args:
            ee_xy: ``(2,)`` current end-effector position (m); clipped into the workspace.
            object_poses: ``(N, 7)`` the objects' current (estimated) poses, world frame.
            last_tip_angles: the last observed outcome of each object, or ``None``: ``(N,)``
                tip angles (radians) for the tip constraint, else ``(N, k)`` rows of the
                constraint's outcome (:meth:`Constraint.observed
                <ocgp.planning.constraint.Constraint.observed>`).
            pose_cov: ``(N, 6, 6)`` the poses' error covariances (m, rad), or ``None``; with
                ``config.pose_margin > 0`` every bound is the worst over their error
                ellipses (:mod:`~ocgp.planning.robust`), else it is not used.

        Returns:
            A :class:`Decision`; ``decision.finished`` tells the loop to stop.
        """
        with one_blas_thread():
            return self._decide(ee_xy, object_poses, last_tip_angles, pose_cov)

    def _decide(
        self,
        ee_xy: ArrayLike,
        object_poses: ArrayLike,
        last_tip_angles: ArrayLike | None,
        pose_cov: ArrayLike | None,
    ) -> Decision:
        ctx = self._begin(ee_xy, object_poses, last_tip_angles, pose_cov)
        cfg = self.config
        if bool(self.goal.contains(ctx.ee)):
            return self._finish(
                ctx, ctx.ee, "done", reason="the end effector is in the goal region"
            )
        if self._step > cfg.max_steps:
            return self._finish(
                ctx, ctx.ee, "stuck", reason=f"decision budget max_steps={cfg.max_steps} exhausted"
            )
        scan = self._scan(ctx)
        reason, self._retreat = retreat_trigger(self._retreat, ctx.tips,
                                                self._upper_here(ctx, scan), cfg,
                                                self.constraint)
        if reason:
            return self._retreat_step(ctx, reason)
        self._retreat = replace(self._retreat, retreats=0)
        if scan.starts.size == 0:
            return self._leave_pocket(ctx, scan)
        self._pocket_retreats = 0
        tips = ctx.tips
        cautious = tips is not None and bool(np.max(tips, initial=-np.inf) > self._caution)
        lim = self.constraint
        info: dict[str, Any] = {f"upper_at_ee_{lim.display_unit}": lim.display(scan.upper_at_ee),
                                "cautious": cautious}
        route = self._router.route(ctx.ee, scan.mean, scan.std, scan.safe, scan.starts,
                                   scan.start_len, ctx.query.upper, self._step)
        info["lazy_rounds"] = route.rounds
        ctx.common["n_reachable"] = int(route.reach.sum())
        if route.patience_out:
            return self._finish(
                ctx,
                ctx.ee,
                "stuck",
                reason=f"no progress toward the goal in {cfg.patience_steps} decisions "
                f"(patience_steps); the safe set stays {route.frontier:.3f} m from it",
                info=info,
            )
        if route.choice is None:
            return self._exploit(ctx, route, cautious, info)
        if isinstance(route.choice, str):
            return self._finish(ctx, ctx.ee, "stuck", reason=route.choice, info=info)
        return self._explore(ctx, scan, route, route.choice, cautious, info)

    def _begin(
        self, ee_xy: ArrayLike, object_poses: ArrayLike, last_tip_angles: ArrayLike | None,
        pose_cov: ArrayLike | None = None,
    ) -> _Context:
        """Validate the inputs, count the step and extend the path history."""
        t0 = time.perf_counter()
        raw = check_xy(ee_xy, "ee_xy")
        objs = check_object_poses(object_poses)
        lim = self.constraint
        tips = (check_tip_angles(last_tip_angles, len(objs)) if lim.outcome.dim == 1
                else lim.observed(last_tip_angles, len(objs)))
        sets = None
        if pose_cov is not None and self.config.pose_margin > 0:
            cov = check_pose_cov(pose_cov, len(objs))
            near = (np.hypot(objs[:, 0] - raw[0], objs[:, 1] - raw[1])
                    <= self.config.pose_margin_radius)
            sets = robust_pose_sets(objs, cov, self.config.pose_margin, near)
        ee = self.workspace.clip(raw)
        self._step += 1
        if not self._history or np.linalg.norm(self._history[-1] - ee) > 1e-9:
            self._history.append(ee.copy())
        return _Context(raw, ee, self._query(objs, sets), tips, t0, {"step": self._step})

    def _finish(self, ctx: _Context, target: FloatArray, mode: str, **kw: Any) -> Decision:
        """The :class:`Decision` with the fields every outcome reports."""
        info = kw.pop("info", {})
        if not np.array_equal(ctx.raw, ctx.ee):
            info["ee_clipped_from"] = ctx.raw.tolist()
        return make_decision(
            self.ee_height,
            target,
            mode,
            n_queried=ctx.query.n_points,
            elapsed_s=time.perf_counter() - ctx.t0,
            info=info,
            **ctx.common,
            **kw,
        )

    def _stall_or(
        self, ctx: _Context, target: FloatArray, mode: str, reason: str, **kw: Any
    ) -> Decision:
        """The move to ``target``, or ``stuck`` once the end effector has not moved for too long."""
        moved = float(np.linalg.norm(target - self._history[-1])) > MOVE_EPS
        self._stall = 0 if moved else self._stall + 1
        if self._stall > self.config.max_stall_steps:
            return self._finish(
                ctx,
                self._history[-1],
                "stuck",
                reason=f"no movement for {self._stall} decisions (last: {reason})",
                **{k: v for k, v in kw.items() if k in ("path_xy", "info")},
            )
        return self._finish(ctx, target, mode, reason=reason, **kw)

    def _scan(self, ctx: _Context) -> _Scan:
        """Query 1: the grid, the current position, and the segments to the nearby cells.

        Also sets :attr:`last_maps` and the decision's ``n_safe``.
        """
        cfg, lim, grid, ee = self.config, self.constraint, self.grid, ctx.ee
        n = grid.n
        near = grid.cells_within(ee, self._connect_radius)
        conn_pts, conn_off = sample_segments(ee, grid.points[near], cfg.segment_spacing)
        mean, std = ctx.query.predict_with_grid(self._grid_poses, grid.points,
                                                np.vstack([ee[None], conn_pts]))
        upper = mean + lim.beta * std
        mu_g, sd_g = mean[:n], std[:n]
        self.last_maps = grid_maps(grid, mu_g, sd_g, lim.beta, lim.bound)
        safe = safe_set(upper[:n], lim.bound)
        ctx.common["n_safe"] = int(safe.sum())
        # The end effector links to the nearby safe cells whose straight segment passed.
        conn_u = segment_max(upper[n + 1 :], conn_off)
        starts = near[safe[near] & (conn_u < lim.bound)]
        start_len = np.linalg.norm(grid.points[starts] - ee, axis=-1)
        return _Scan(mu_g, sd_g, safe, float(upper[n]), starts, start_len)

    def _upper_here(self, ctx: _Context, scan: _Scan) -> float:
        """The upper bound where the end effector stands, for the retreat rule: at the
        estimated poses only. The robot is there and sees the tips; the robust bound's worst
        case over the poses' error ellipses (``pose_margin``) guards every move instead,
        and at the edge of the safe set it would flip with each fresh estimate."""
        if not ctx.query.pose_sets:
            return scan.upper_at_ee
        mean, std = ctx.query.predict_at_estimate(ctx.ee[None])
        return float(mean[0] + self.constraint.beta * std[0])

    def _retreat_step(self, ctx: _Context, reason: str) -> Decision:
        """Back along the recent path (or the least unsafe way out), trimming the history."""
        self._retreat = replace(self._retreat, retreats=self._retreat.retreats + 1)
        target, seg_u, keep = retreat(
            ctx.query.upper, ctx.ee, list(self._history), self.config, self.workspace,
            self.constraint,
        )
        if keep is not None:
            self._history = deque(list(self._history)[:keep], maxlen=self._history.maxlen)
        return self._finish(ctx, target, "retreat", reason=reason, segment_max_upper=seg_u)

    def _leave_pocket(self, ctx: _Context, scan: _Scan) -> Decision:
        """No grid cell is reachable in a checked segment: a pocket smaller than the grid."""
        ee = ctx.ee
        target, seg_u = escape(ctx.query.upper, ee, self.config, self.workspace, self.constraint)
        where = f"({ee[0]:.3f}, {ee[1]:.3f})"
        if (target is None and ctx.query.pose_sets and len(self._history) > 1
                and self._pocket_retreats < self.config.max_retreat_steps):
            # Robust bounds move with each fresh estimate: a place checked safe when the
            # robot stepped there may be enclosed now. Back along the path it came by, at
            # most max_retreat_steps times in a row.
            self._pocket_retreats += 1
            return self._retreat_step(
                ctx, f"no safe move from {where} over the poses' error ellipses; back along "
                "the path")
        if target is None:
            return self._finish(
                ctx,
                ee,
                "stuck",
                reason=f"no safe move from {where}: no grid cell is reachable in a checked "
                f"segment and no probe_step move is safe (upper bound here "
                f"{self.constraint.text(scan.upper_at_ee)})",
            )
        return self._stall_or(
            ctx,
            target,
            "explore",
            f"no grid cell reachable from {where}; stepping to the safest point nearby",
            segment_max_upper=seg_u,
        )

    def _exploit(
        self, ctx: _Context, route: Route, cautious: bool, info: dict[str, Any]
    ) -> Decision:
        """Step along the safe path to the goal cell, ending inside the goal."""
        points, ee = self.grid.points, ctx.ee
        inner = self.goal.inner_point(points[route.goal_cell], self._goal_depth)
        poly = np.vstack([ee, points[route.cells], inner])
        target, seg_u = advance(ctx.query.predict, ee, poly, self.config, self.workspace, cautious,
                                self.constraint)
        if target is None:
            return self._stall_or(
                ctx, ee, "exploit", "no checked step along the safe path; holding",
                path_xy=poly, info=info,
            )
        return self._stall_or(
            ctx, target, "exploit", "a safe path reaches the goal",
            path_xy=poly, segment_max_upper=seg_u, info=info,
        )

    def _explore(
        self,
        ctx: _Context,
        scan: _Scan,
        route: Route,
        expander: Expander,
        cautious: bool,
        info: dict[str, Any],
    ) -> Decision:
        """Walk to the expander on the reachable safe set's frontier and probe beyond it."""
        points, ee = self.grid.points, ctx.ee
        x, z = expander.cell, expander.frontier
        poly = np.vstack([ee, points[route.cells], points[z]])
        probes = self._router.count_probe(x, ee)
        lim = self.constraint
        info.update({
            "score": expander.score,
            f"frontier_sigma_{lim.display_unit}": lim.display(float(scan.std[z])),
            "probes_at_expander": probes,
        })
        kw: dict[str, Any] = {
            "path_xy": poly,
            "expander_xy": points[x].copy(),
            "frontier_xy": points[z].copy(),
            "info": info,
        }
        target, seg_u = advance(ctx.query.predict, ee, poly, self.config, self.workspace, cautious,
                                self.constraint)
        if target is None:
            return self._stall_or(
                ctx, ee, "explore", "probe blocked at the frontier; observing in place", **kw
            )
        return self._stall_or(
            ctx, target, "explore", "no safe path to the goal yet; learning at the frontier",
            segment_max_upper=seg_u, **kw,
        )
