"""Model-predictive control of pushes: the cross-entropy method over short sequences of pushes,
rolled out through a displacement model (docs/push.md).

Each decision (:meth:`PushMPC.decide`) samples ``samples`` sequences of ``horizon`` pushes
(``angle, offset, depth`` in the pushed object's frame, :mod:`ocgp.geometry.pushes`), rolls
each out through the model from the object's current planar state, scores it, refits the
sampling distribution to the best ``elite_fraction`` and repeats ``iterations`` times; the
first push of the best sequence found is the decision. A rollout step is *one* model call for
all samples: ``model.predict_push(pushes (samples, 3), states (samples, 3))`` returns the mean
and latent variance of each push's displacement ``(dx, dy, dyaw)`` in the object's frame before
it; the state moves by the mean (:func:`~ocgp.geometry.outcomes.apply_displacement`), so each
next push is made in the frame the previous one is predicted to leave, and the variances add
up along the sequence. So a decision makes exactly ``iterations * horizon`` displacement
predictions (counted in :attr:`PushDecision.predict_calls`).

The score of a sequence (lower is better), with the goal's tolerances ``tol_m`` and
``tol_rad`` as the units of error:

* ``progress``: the normalised error ``e = sqrt(|p - g|^2 / tol_m^2 + dyaw^2 / tol_rad^2)`` of
  the predicted mean at the end, plus ``running_weight`` times its mean over the steps;
* ``risk``: ``risk_weight`` times the std of that error from the accumulated variances;
* ``explore``: minus ``explore_weight`` times the information the pushes would gain,
  ``sum_t sum_k 0.5 log(1 + var_tk / noise_k)`` (nats; ``noise_k`` the model's noise
  variance of output ``k``): where the model is uncertain a push teaches most;
* ``travel`` (off by default): ``travel_weight`` times the end effector's way to each
  stroke's start along the sequence (:func:`~ocgp.geometry.pushes.push_paths`; the stroke
  itself is the push's work) in goal tolerances: where time is counted in the robot's steps (an
  environment's step limit), a push from the side the end effector is already on is
  cheaper than one that must go round the object first.

With ``follow_m`` (off by default) the end effector follows the object: after a stroke it
retracts ``standoff`` only, and goes straight to the next stroke's start wherever that keeps
its disc ``follow_m`` clear of the object (``push_paths(..., shortcut=follow_m)``); the
rollout's end effector moves the same way.

A push is *goal-directed* when the model predicts that it, the first of its sequence, takes
the object at least :data:`GOAL_DIRECTED_GAIN` tolerance units closer to the goal (or a fifth
of the error left, near the goal); otherwise it is *exploratory* (it was chosen for what it
may teach, or the model cannot yet say what any push does: a GP that has seen nothing predicts
no motion). ``learning_pushes`` counts the pushes before the first goal-directed one.

Hard limits: every point of the end effector's
path (:func:`~ocgp.geometry.pushes.push_paths`: round the object, in, along the stroke) inside
the workspace and, with a ``constraint`` (:class:`TipConstraint`, the safe planner's upper bound
``mu + beta sigma`` of every other object's tip angle), below its bound; the pushed object's
predicted position at least :attr:`~ocgp.geometry.pushes.PushGeometry.reach` inside the
workspace (so that the end effector can always go round it: an object pushed nearer an edge
than that could be pushed back from that side no more; one already nearer may only get
farther from the edge) and its circle clear of the ``obstacles`` (other objects' discs; one
already too near may only get farther), both but for :data:`NEAR_SLACK_M`. The push made now
must keep them (a sequence whose first push breaks one is never chosen); each later push that
breaks one adds :data:`LATER_PENALTY` to the score (they are predictions, remade at the next
decision). If no sampled first push keeps them, the decision
is ``stuck``.

Why the cross-entropy method and not MPPI: the sequences are short (2-3 pushes of 3
parameters) and the cost is multimodal in the side the robot pushes from (a box may be moved
to the right from its left face or turned from either end); MPPI's update is a weighted
*average* of all samples, which between two good sides is a push from neither, while CEM refits
to its elites and, seeded with uniform samples, keeps the best mode in 2-3 iterations of about
a hundred samples, which a batched GP prediction answers in well under a millisecond.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import Workspace
from ocgp.geometry.outcomes import apply_displacement, wrap_angle
from ocgp.geometry.pushes import PushGeometry, path_length, push_paths, to_world
from ocgp.io.config import config_class, setting
from ocgp.planning.blas import one_blas_thread

__all__ = ["GOAL_DIRECTED_GAIN", "LATER_PENALTY", "NEAR_SLACK_M", "PushDecision", "PushMPC",
           "PushMPCConfig", "PushModel", "TipConstraint", "goal_error"]

Float = NDArray[np.float64]

LATER_PENALTY = 10.0
"""The score (tolerance units) added for each later push of a sequence that breaks a hard
limit: only the push made now must keep them; the later ones are predictions."""
GOAL_DIRECTED_GAIN = 0.25
NEAR_SLACK_M = 0.002
"""How much nearer (m) an object already too near an edge or another object may be predicted
to get in one push: a model that has learnt a few pushes predicts a little of that motion
for every push (the mean of a GP between its data), and a strict ``no nearer`` would then
leave no push at all; a push that barely moves the object keeps the limits."""
"""The predicted error reduction (tolerance units) that makes a push goal-directed."""


@runtime_checkable
class PushModel(Protocol):
    """What the push planner asks a displacement model."""

    @property
    def noise_variance(self) -> Float:
        """Each output's observation noise variance ``(3,)`` (m^2, m^2, rad^2)."""
        ...

    def predict_push(self, pushes: ArrayLike, states: ArrayLike) -> tuple[Float, Float]:
        """Mean and latent variance ``(m, 3)`` of the displacements of ``pushes (m, 3)`` on
        objects at planar states ``(m, 3)``."""
        ...


@runtime_checkable
class TipConstraint(Protocol):
    """The tip angles' upper bound along end-effector paths (the other objects')."""

    bound: float

    def upper(self, points: Float) -> Float:
        """``(q,)`` the largest upper bound ``mu + beta sigma`` (rad) over the objects at
        world points ``(q, 2)`` of the end effector."""
        ...


@config_class(frozen=True)
class PushMPCConfig:
    """The push planner's settings (``mpc.*``)."""

    horizon: int = setting(default=3, ge=1, le=10, help="pushes per sequence")
    samples: int = setting(default=128, ge=8, le=4096, help="sequences per iteration")
    iterations: int = setting(default=3, ge=1, le=20, help="CEM iterations per decision")
    elite_fraction: float = setting(default=0.1, gt=0, le=0.5,
                                    help="share of the samples the distribution is refit to")
    depth_min_m: float = setting(default=0.005, gt=0, le=0.1, unit="m",
                                 help="shortest stroke past contact")
    depth_max_m: float = setting(default=0.04, gt=0, le=0.2, unit="m",
                                 help="longest stroke past contact")
    running_weight: float = setting(default=0.3, ge=0,
                                    help="weight of the mean error over the steps")
    risk_weight: float = setting(default=0.5, ge=0,
                                 help="weight of the end error's predicted std")
    explore_weight: float = setting(default=0.1, ge=0,
                                    help="weight of the information gain (per nat)")
    clearance_m: float = setting(default=0.01, ge=0, le=0.2, unit="m",
                                 help="margin between the pushed object's circle and others")
    travel_weight: float = setting(
        default=0.0, ge=0, le=10,
        help="weight of the end effector's way to each stroke's start along the sequence, "
             "per goal tolerance travelled (0: none)")
    follow_m: float | None = setting(
        default=None, ge=0, le=0.1, unit="m",
        help="follow the object: after a stroke the end effector retracts push.standoff_m "
             "only, and goes straight to the next stroke's start where that keeps its disc "
             "this far clear of the object (none: round it, from the stroke's start)")


def goal_error(states: Float, goal: Float, tol_m: float, tol_rad: float) -> Float:
    """``(m,)`` the normalised error ``sqrt(|p - g|^2 / tol_m^2 + dyaw^2 / tol_rad^2)`` of
    planar states ``(m, 3)`` from the goal ``(3,)``."""
    dp = np.hypot(states[:, 0] - goal[0], states[:, 1] - goal[1]) / tol_m
    dy = wrap_angle(states[:, 2] - goal[2]) / tol_rad
    out: Float = np.sqrt(dp * dp + dy * dy)
    return out


@dataclass
class PushDecision:
    """One decision of :class:`PushMPC`.

    Attributes:
        mode: ``"push"``, or ``"stuck"`` when no sampled sequence kept the hard limits.
        push: ``(3,)`` the push to make now (object frame).
        plan: ``(horizon, 3)`` the best sequence.
        predicted_mean: ``(3,)`` its first push's predicted displacement.
        predicted_var: ``(3,)`` and its latent variance.
        exploratory: whether the information term outweighs the predicted progress.
        cost: the best sequence's score and its parts (``progress``, ``risk``, ``explore``,
            ``error_now``, ``error_end``).
        predict_calls: displacement predictions made (``iterations * horizon``).
        feasible: sequences that kept the hard limits in the last iteration.
        elapsed_s: wall time of the decision.
        longer: whether the end effector goes round the object the longer way to the push
            (:func:`~ocgp.geometry.pushes.push_paths`).
    """

    mode: str
    push: Float
    plan: Float
    predicted_mean: Float
    predicted_var: Float
    exploratory: bool
    cost: dict[str, float] = field(default_factory=dict)
    predict_calls: int = 0
    feasible: int = 0
    elapsed_s: float = 0.0
    longer: bool = False


class PushMPC:
    """The cross-entropy push planner (module docstring).

    Args:
        model: the displacement model (:class:`PushModel`).
        geometry: where pushes meet the pushed object.
        goal: ``(3,)`` the goal state ``x, y, yaw`` (m, m, rad).
        tol_m: the goal's position tolerance (m), the unit of the position error.
        tol_deg: its yaw tolerance (deg), the unit of the yaw error.
        workspace: where the end effector may go.
        config: the settings.
        rng: the sampler's generator.
        constraint: the other objects' tip bound along the path (None: none).
        obstacles: ``(k, 3)`` other objects' discs ``x, y, radius`` the pushed object must
            keep clear of.
    """

    def __init__(self, model: PushModel, geometry: PushGeometry, goal: ArrayLike,
                 tol_m: float, tol_deg: float, workspace: Workspace | tuple[float, ...],
                 config: PushMPCConfig | None = None, rng: np.random.Generator | None = None,
                 constraint: TipConstraint | None = None,
                 obstacles: ArrayLike | None = None) -> None:
        self.model = model
        self.geometry = geometry
        self.goal = np.asarray(goal, dtype=np.float64).reshape(3)
        if not (tol_m > 0 and tol_deg > 0):
            raise InvalidInputError(f"tolerances must be positive; got tol_m={tol_m!r}, "
                                    f"tol_deg={tol_deg!r}")
        self.tol_m, self.tol_rad = float(tol_m), math.radians(float(tol_deg))
        self.workspace = Workspace.coerce(workspace)
        self.config = PushMPCConfig() if config is None else config
        if self.config.depth_min_m > self.config.depth_max_m:
            raise InvalidInputError(
                f"mpc.depth_min_m={self.config.depth_min_m:g} exceeds mpc.depth_max_m="
                f"{self.config.depth_max_m:g}")
        self.rng = np.random.default_rng(0) if rng is None else rng
        self.constraint = constraint
        self.obstacles = (np.zeros((0, 3)) if obstacles is None
                          else np.asarray(obstacles, dtype=np.float64).reshape(-1, 3))
        self._previous: Float | None = None  # the last best plan, normalised

    def reset(self) -> None:
        """Forget the warm start."""
        self._previous = None

    # ------------------------------------------------------------------ sampling
    def _to_pushes(self, z: Float) -> Float:
        """Normalised samples ``(..., 3)`` (angle, u in [-1, 1], depth fraction in [0, 1])
        as pushes."""
        angle = wrap_angle(z[..., 0])
        lo, hi = self.geometry.offset_range(angle.reshape(-1))
        u = np.clip(z[..., 1], -1.0, 1.0).reshape(-1)
        offset = (0.5 * (lo + hi) + 0.5 * (hi - lo) * u).reshape(angle.shape)
        c = self.config
        depth = c.depth_min_m + np.clip(z[..., 2], 0.0, 1.0) * (c.depth_max_m - c.depth_min_m)
        out: Float = np.stack([angle, offset, depth], axis=-1)
        return out

    def _uniform(self, n: int) -> Float:
        h = self.config.horizon
        out: Float = np.stack([self.rng.uniform(-math.pi, math.pi, (n, h)),
                               self.rng.uniform(-1.0, 1.0, (n, h)),
                               self.rng.uniform(0.0, 1.0, (n, h))], axis=-1)
        return out

    def _gaussian(self, n: int, mean: Float, std: Float) -> Float:
        out: Float = mean[None] + std[None] * self.rng.standard_normal((n, *mean.shape))
        return out

    # ------------------------------------------------------------------ rollout
    def rollout(self, state: ArrayLike, ee_xy: ArrayLike,
                pushes: Float) -> dict[str, Float]:
        """Roll ``pushes (n, horizon, 3)`` out from the object's ``state (3,)`` with the end
        effector at ``ee_xy (2,)``: one model call per horizon step for all ``n``. Returns the
        states ``(n, horizon + 1, 3)``, means and variances ``(n, horizon, 3)`` and
        ``feasible (n,)`` (the first push keeps the hard limits), ``later (n,)`` (how many of
        the later pushes break one), ``longer (n,)``, whether the first push's path goes
        round the object the longer way (with a constraint, when only that way keeps it), and
        ``travel (n,)``, the end effector's way along the sequence (m; zeros unless
        ``travel_weight`` is set)."""
        n, h = pushes.shape[:2]
        s = np.repeat(np.asarray(state, dtype=np.float64).reshape(1, 3), n, axis=0)
        ee = np.repeat(np.asarray(ee_xy, dtype=np.float64).reshape(1, 2), n, axis=0)
        states, means, varis = [s], [], []
        ok = np.ones(n, dtype=bool)
        ws = self.workspace
        keep = self.geometry.reach  # room for the end effector to go round the object
        longer = np.zeros(n, dtype=bool)
        reach = self.geometry.reach
        later = np.zeros(n, dtype=np.int64)  # later steps that break a limit
        gap_now = self._gaps(s)  # (n, 0) without obstacles
        edge_now = _edge_gap(s[:, :2], ws, keep)
        follow = self.config.follow_m
        travel = np.zeros(n)  # the end effector's way along the sequence (m)
        for t in range(h):
            if t == 1:
                first, ok = ok, np.ones(n, dtype=bool)
            elif t > 1:
                later += ~ok
                ok = np.ones(n, dtype=bool)
            a = pushes[:, t]
            mean, var = self.model.predict_push(a, s)
            stroke = self.geometry.stroke(a)
            start = to_world(s, stroke[0])
            if self.config.travel_weight > 0.0:
                # the way to the stroke's start (the stroke itself is the push's work)
                travel += path_length(push_paths(self.geometry, ee, s, a,
                                                 shortcut=follow)[:, :-2])
            if self.constraint is not None and t == 0:  # bottles do not move in a rollout
                # the shorter way round the object; the other way only where that breaks it
                shorter = self._path_keeps(ee, s, a, False)
                other = np.flatnonzero(~shorter)
                if other.size:
                    longer[other] = self._path_keeps(ee[other], s[other], a[other], True)
                ok &= shorter | longer
            else:  # the path stays in the circle about the object through the farthest of
                # the end effector, the stroke's start and the reach circle (the stroke's end
                # is within it): only paths near an edge are drawn
                radius = np.maximum.reduce([
                    np.hypot(ee[:, 0] - s[:, 0], ee[:, 1] - s[:, 1]),
                    np.hypot(start[:, 0] - s[:, 0], start[:, 1] - s[:, 1]),
                    np.full(n, reach)])
                near = ~_inside(s[:, :2], ws, 0.0) | ~_inside_by(s[:, :2], ws, radius)
                if np.any(near):
                    idx = np.flatnonzero(near)
                    paths = push_paths(self.geometry, ee[idx], s[idx], a[idx],
                                       shortcut=follow)
                    ok[idx] &= _inside(paths.reshape(-1, 2), ws, 0.0).reshape(
                        idx.size, -1).all(axis=1)
            if follow is None:
                ee = start  # back at the stroke's start after the retreat
            else:  # the stroke's end, push.standoff_m back along it
                end = to_world(s, stroke[2])
                d = end - start
                d /= np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
                ee = end - self.geometry.standoff * d
            s = apply_displacement(s[:, 0], s[:, 1], s[:, 2], mean)
            # the object's reach circle in the workspace; one already beyond it may only
            # get back nearer (a push that overshot does not trap it at the edge)
            edge = _edge_gap(s[:, :2], ws, keep)
            ok &= (edge >= 0.0) | (edge >= edge_now - NEAR_SLACK_M)
            if self.obstacles.shape[0]:
                gap = self._gaps(s)
                # clear of every other object; one already too near may only get farther
                ok &= np.all((gap > 0.0) | (gap >= gap_now - NEAR_SLACK_M), axis=1)
            states.append(s)
            means.append(mean)
            varis.append(np.maximum(var, 0.0))
        if h == 1:
            first = ok
        else:
            later += ~ok
        return {"states": np.stack(states, axis=1), "mean": np.stack(means, axis=1),
                "var": np.stack(varis, axis=1), "feasible": first, "later": later,
                "longer": longer, "travel": travel}

    def _path_keeps(self, ee: Float, s: Float, a: Float, longer: bool) -> NDArray[np.bool_]:
        """``(m,)`` whether the end effector's path to each push (round the object the
        shorter way, or with ``longer`` the other) stays in the workspace and below the
        constraint's bound (its first point is where the end effector already is)."""
        assert self.constraint is not None
        m = a.shape[0]
        paths = push_paths(self.geometry, ee, s, a, longer=longer,
                           shortcut=self.config.follow_m)
        inside = _inside(paths.reshape(-1, 2), self.workspace, 0.0).reshape(m, -1).all(axis=1)
        up = self.constraint.upper(paths[:, 1:].reshape(-1, 2)).reshape(m, -1)
        out: NDArray[np.bool_] = inside & (up.max(axis=1) < self.constraint.bound)
        return out

    def _gaps(self, s: Float) -> Float:
        """``(n, k)`` how far the pushed object's circle (at states ``s (n, 3)``) is from each
        obstacle's disc beyond ``clearance_m`` (m)."""
        out: Float = (np.hypot(s[:, None, 0] - self.obstacles[None, :, 0],
                               s[:, None, 1] - self.obstacles[None, :, 1])
                      - self.obstacles[None, :, 2] - self.geometry.shape.circumradius
                      - self.config.clearance_m)
        return out

    def score(self, state: ArrayLike, roll: dict[str, Float]) -> dict[str, Float]:
        """The score of each rolled-out sequence and its parts (module docstring)."""
        c = self.config
        states, var = roll["states"], roll["var"]
        n, h1 = states.shape[:2]
        err = goal_error(states.reshape(-1, 3), self.goal, self.tol_m,
                         self.tol_rad).reshape(n, h1)
        progress = err[:, -1] + c.running_weight * err[:, 1:].mean(axis=1)
        acc = var.sum(axis=1)  # (n, 3): the variances summed along the sequence
        risk = np.sqrt((acc[:, 0] + acc[:, 1]) / self.tol_m**2 + acc[:, 2] / self.tol_rad**2)
        noise = np.maximum(np.asarray(self.model.noise_variance, dtype=np.float64), 1e-18)
        info = 0.5 * np.log1p(var / noise).sum(axis=(1, 2))
        travel = c.travel_weight * roll["travel"] / self.tol_m
        total = (progress + c.risk_weight * risk - c.explore_weight * info
                 + LATER_PENALTY * roll["later"] + travel)
        total = np.where(roll["feasible"], total, np.inf)
        return {"total": total, "progress": progress, "risk": risk, "info": info,
                "travel": travel, "error_now": err[:, 0], "error_first": err[:, 1],
                "error_end": err[:, -1]}

    # ------------------------------------------------------------------ decide
    def decide(self, ee_xy: ArrayLike, state: ArrayLike) -> PushDecision:
        """The next push for the object at planar ``state (3,)`` (x, y, yaw) with the end
        effector at ``ee_xy (2,)`` (module docstring)."""
        started = time.perf_counter()
        c = self.config
        n, h = c.samples, c.horizon
        n_elite = max(2, int(round(c.elite_fraction * n)))
        best_z: Float | None = None
        best: dict[str, float] = {}
        best_roll: tuple[Float, Float] | None = None
        best_longer = False
        calls = 0
        mean = std = None
        feasible = 0
        with one_blas_thread():
            for it in range(c.iterations):
                if it == 0:
                    z = self._uniform(n)
                    if self._previous is not None:  # warm start: the last plan, shifted
                        shifted = np.concatenate([self._previous[1:], self._uniform(1)[0, :1]])
                        k = n // 4
                        z[:k] = self._gaussian(k, shifted, np.array([0.3, 0.3, 0.2]))
                        z[0] = shifted
                else:
                    assert mean is not None and std is not None
                    z = self._gaussian(n, mean, std)
                    if best_z is not None:
                        z[0] = best_z
                pushes = self._to_pushes(z)
                roll = self.rollout(state, ee_xy, pushes)
                calls += h
                sc = self.score(state, roll)
                feasible = int(np.sum(roll["feasible"]))
                order = np.argsort(sc["total"])
                i = int(order[0])
                if np.isfinite(sc["total"][i]) and (not best or sc["total"][i] < best["total"]):
                    best_z = z[i].copy()
                    best = {k: float(v[i]) for k, v in sc.items()}
                    best_roll = (roll["mean"][i, 0].copy(), roll["var"][i, 0].copy())
                    best_longer = bool(roll["longer"][i])
                elite = z[order[:n_elite]]
                elite = elite[np.isfinite(sc["total"][order[:n_elite]])]
                if elite.shape[0] < 2:
                    elite = z[order[:n_elite]]
                mean, std = _refit(elite)
        elapsed = time.perf_counter() - started
        if best_z is None or best_roll is None:
            self._previous = None
            zeros = np.zeros(3)
            return PushDecision("stuck", zeros, np.zeros((h, 3)), zeros, zeros, False,
                                {}, calls, 0, elapsed)
        self._previous = best_z
        plan = self._to_pushes(best_z)
        gain = best["error_now"] - best["error_first"]
        exploratory = gain < min(GOAL_DIRECTED_GAIN, 0.2 * best["error_now"])
        return PushDecision("push", plan[0], plan, best_roll[0], best_roll[1], bool(exploratory),
                            best, calls, feasible, elapsed, best_longer)


def _refit(elite: Float) -> tuple[Float, Float]:
    """Mean and std ``(horizon, 3)`` of normalised elites: the angle's circular mean and the
    spread of its wrapped residuals; floors keep the search alive."""
    ang = elite[..., 0]
    centre = np.arctan2(np.sin(ang).mean(axis=0), np.cos(ang).mean(axis=0))
    resid = wrap_angle(ang - centre[None])
    mean = np.stack([centre, elite[..., 1].mean(axis=0), elite[..., 2].mean(axis=0)], -1)
    std = np.stack([resid.std(axis=0), elite[..., 1].std(axis=0),
                    elite[..., 2].std(axis=0)], -1)
    floor = np.array([0.05, 0.05, 0.03])
    out_std: Float = np.maximum(std, floor[None])
    return mean, out_std


def _edge_gap(points: Float, ws: Workspace, margin: float) -> Float:
    """``(m,)`` how far ``points (m, 2)`` lie inside the workspace shrunk by ``margin`` (m;
    negative: outside it)."""
    out: Float = np.minimum.reduce([points[:, 0] - ws.x_min, ws.x_max - points[:, 0],
                                    points[:, 1] - ws.y_min, ws.y_max - points[:, 1]]) - margin
    return out


def _inside_by(points: Float, ws: Workspace, margin: Float) -> NDArray[np.bool_]:
    """Whether discs of radii ``margin (m,)`` about ``points (m, 2)`` lie in the workspace."""
    out: NDArray[np.bool_] = ((points[:, 0] - margin >= ws.x_min)
                              & (points[:, 0] + margin <= ws.x_max)
                              & (points[:, 1] - margin >= ws.y_min)
                              & (points[:, 1] + margin <= ws.y_max))
    return out


def _inside(points: Float, ws: Workspace, margin: float) -> NDArray[np.bool_]:
    out: NDArray[np.bool_] = ((points[:, 0] >= ws.x_min + margin)
                              & (points[:, 0] <= ws.x_max - margin)
                              & (points[:, 1] >= ws.y_min + margin)
                              & (points[:, 1] <= ws.y_max - margin))
    return out
