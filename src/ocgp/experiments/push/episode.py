"""One push-to-pose episode (``ocgp experiment push``): move an unknown object to a goal pose by
pushing it, learning how it moves from the episode's own pushes, without tipping anything.

The loop, through the World interface only (the truth is read for the judge and the records):
the planner (:class:`~ocgp.planning.push_mpc.PushMPC` on the chosen model, or the
:class:`~ocgp.planning.push_scripted.ScriptedPusher`) picks a push in the object's frame from
its *observed* pose; the end effector goes round the object to the stroke's start
(:func:`~ocgp.geometry.pushes.push_paths`), the stroke is laid out again from the pose observed
there, pushed (stopped early if an observed tip angle passes ``threshold - retreat_margin``)
and retracted to its start; the displacement between the poses observed before and after the
stroke (:func:`~ocgp.geometry.outcomes.displacement`) is scored against the model's prediction
made before it was learnt (prequential), then learnt. With bottles, their object-centric tip
model learns every world step and bounds the planner's paths (:class:`BottleTipBound`).

``success``: the object's true pose within ``push.goal_tol_m`` and ``push.goal_tol_deg`` of the
goal after at most ``push.max_pushes`` pushes, no object's true tip angle above
``push.threshold_deg`` at any substep (``violations`` counts the steps where one was) and none
fallen.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ocgp.errors import InvalidInputError
from ocgp.experiments.metrics import output_scores
from ocgp.experiments.push.config import PushConfig
from ocgp.experiments.push.scene import (
    BOTTLE_INTERACTION,
    NOMINAL_CONTACT_FRICTION,
    PushScene,
    push_scene,
    read_push_file,
)
from ocgp.experiments.runfiles import figures_done, figures_pending, write_config, write_report
from ocgp.experiments.scene.catalog import RUN_SCENE_FILE
from ocgp.experiments.stats import wilson_interval
from ocgp.extras import require_extras
from ocgp.geometry import pose_from_xy_yaw
from ocgp.geometry.outcomes import displacement, planar_yaw, wrap_angle
from ocgp.geometry.pushes import PushGeometry, densify, push_paths, to_world
from ocgp.io.rundir import RunDir
from ocgp.models import MultiObjectModel
from ocgp.models.push_models import FullStatePushModel, ObjectCentricPushModel, PushGPSettings
from ocgp.models.pusher_slider import PusherSliderModel
from ocgp.planning.push_mpc import PushMPC
from ocgp.planning.push_scripted import ScriptedPusher

__all__ = ["BottleTipBound", "PushEpisode", "run_push", "summary_row"]

OUTPUTS = ("dx", "dy", "dyaw")


def planar(poses: np.ndarray) -> np.ndarray:
    """Planar states ``(..., 3)`` (x, y, yaw) of poses ``(..., 7)``."""
    return np.concatenate([poses[..., :2], planar_yaw(poses)[..., None]], axis=-1)


class BottleTipBound:
    """The safe planner's tip constraint for the bottles: ``mu + beta sigma`` of their
    object-centric tip model (max over bottles, :class:`~ocgp.models.MultiObjectModel`) at
    end-effector points, for the bottles' latest observed poses.

    Beyond its interaction radius a bottle's model answers 0 with variance 0, so only the
    points within ``reach`` (m; the radius and a margin for the model's frame) of some bottle
    are asked; the others are 0 (the same answer, without the query)."""

    def __init__(self, model: MultiObjectModel, ee_height: float, bound: float,
                 beta: float, reach: float | None = None) -> None:
        self.model, self.ee_height, self.bound, self.beta = model, ee_height, bound, beta
        self.reach = reach
        self.poses: np.ndarray | None = None

    def upper(self, points: np.ndarray) -> np.ndarray:
        """``(q,)`` the upper bound (rad) at world points ``(q, 2)``."""
        assert self.poses is not None
        out: np.ndarray = np.zeros(points.shape[0])
        if self.reach is None:
            near = np.arange(points.shape[0])
        else:
            d2 = ((points[:, None, 0] - self.poses[None, :, 0]) ** 2
                  + (points[:, None, 1] - self.poses[None, :, 1]) ** 2)
            near = np.flatnonzero(np.any(d2 <= self.reach**2, axis=1))
            if near.size == 0:
                return out
        pred = self.model.predict(pose_from_xy_yaw(points[near, 0], points[near, 1],
                                                   self.ee_height), self.poses)
        out[near] = pred[0] + self.beta * np.sqrt(np.maximum(pred[1], 0.0))
        return out


def make_push_model(cfg: PushConfig, geometry: PushGeometry, state0: np.ndarray) -> Any:
    """The displacement model of ``cfg.model`` (None for ``scripted``), learning from nothing;
    the full-state model's known zeros start at the object's first planar state ``state0``."""
    gp = PushGPSettings(per_depth=cfg.push.per_depth, fit_after=cfg.push.fit_after,
                        mean_gain=cfg.push.mean_gain)
    if cfg.model == "oc":
        return ObjectCentricPushModel(geometry, gp, symmetry=cfg.push.symmetry)
    if cfg.model == "fs":
        model = FullStatePushModel(geometry, gp)
        model.initialise(state0)
        return model
    if cfg.model == "analytic":
        return PusherSliderModel(geometry, NOMINAL_CONTACT_FRICTION,
                                 cfg.push.analytic_friction_scale,
                                 cfg.push.analytic_pressure_scale)
    return None


class PushEpisode:
    """The world -> model -> planner loop of one push episode, with its records."""

    def __init__(self, cfg: PushConfig, scene_text: str | None = None) -> None:
        """``scene_text``: a file scene's text, read already (else read from
        ``cfg.scene_file``)."""
        from ocgp.sim import TabletopPushEnv
        from ocgp.world.sim_world import SimWorld

        self.cfg = cfg
        self.scene: PushScene = push_scene(cfg, scene_text)
        self.threshold = math.radians(cfg.push.threshold_deg)
        self.world = SimWorld(TabletopPushEnv(
            objects=list(self.scene.specs), seed=cfg.seed, workspace=self.scene.workspace,
            ee_start=tuple(self.scene.ee_start), max_step=0.02,
            tip_threshold=self.threshold), seed=cfg.seed)
        self.obs = self.world.reset(seed=cfg.seed)
        desc = self.world.description
        self.ee_height, self.max_step = desc.ee_height, desc.max_step
        self.geometry = PushGeometry(self.scene.shape, desc.ee_radius,
                                     standoff=cfg.push.standoff_m)
        self.model: Any = make_push_model(cfg, self.geometry, planar(self.obs.object_poses[0]))
        n = self.obs.n_objects
        self.tips: MultiObjectModel | None = None
        self.bound: BottleTipBound | None = None
        obstacles = None
        if n > 1:  # the bottles' tip model: the safe planner's, learnt from every step
            radii = desc.object_radii[1:]
            self.tips = MultiObjectModel.build(n - 1, [float(r) for r in radii],
                                               interaction_radius=BOTTLE_INTERACTION,
                                               beta=cfg.push.beta)
            self.tips.initialise_boundary(self.ee_height)
            self.bound = BottleTipBound(self.tips, self.ee_height, self.threshold,
                                        cfg.push.beta, reach=BOTTLE_INTERACTION + 0.02)
            self.bound.poses = np.array(self.obs.object_poses[1:])
            # the pushed object keeps its end effector's ring (reach) clear of each bottle's
            # unknown zone (its interaction radius), so the robot can still get round it
            keep_out = BOTTLE_INTERACTION + self.geometry.reach - self.scene.shape.circumradius
            obstacles = np.column_stack([self.obs.object_poses[1:, :2],
                                         np.full(n - 1, keep_out)])
        rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 25]))
        goal = self.scene.goal
        if cfg.model == "scripted":
            self.planner: Any = ScriptedPusher(self.geometry, goal, cfg.push.goal_tol_m,
                                               cfg.mpc)
        else:
            self.planner = PushMPC(self.model, self.geometry, goal, cfg.push.goal_tol_m,
                                   cfg.push.goal_tol_deg, self.scene.workspace, cfg.mpc, rng,
                                   constraint=self.bound, obstacles=obstacles)
        self.steps: dict[str, list[Any]] = {}
        self.pushes: dict[str, list[Any]] = {}
        self.end_reason = ""
        self.push_log: Any = None
        self._record_step(-1)

    # ------------------------------------------------------------------ records
    def _record_step(self, push_index: int) -> None:
        truth = self.world.evaluation.truth()
        for key, value in (("ee", self.obs.robot_pose[:2]), ("poses", self.obs.object_poses),
                           ("poses_true", truth.object_poses), ("tips_obs", self.obs.tip_angles),
                           ("tips_peak", truth.tip_peaks), ("push_index", push_index)):
            self.steps.setdefault(key, []).append(np.asarray(value))

    def _record_push(self, **values: Any) -> None:
        for key, value in values.items():
            self.pushes.setdefault(key, []).append(np.asarray(value))
        if self.push_log is not None:
            self.push_log.append(**values)

    # ------------------------------------------------------------------ moving
    def _step(self, target: np.ndarray, push_index: int) -> None:
        pre = self.obs.object_poses
        self.obs = self.world.step(target)
        if self.tips is not None:
            self.tips.observe(self.obs.robot_pose, pre[1:], self.obs.tip_angles[1:])
        self._record_step(push_index)

    def _follow(self, path: np.ndarray, push_index: int, guard: bool = False) -> bool:
        """Move through the polyline in steps of at most ``max_step``; with ``guard``, stop
        when an observed tip angle passes the retreat level. True if it went all the way."""
        level = self.threshold - math.radians(self.cfg.push.retreat_margin_deg)
        for target in self.waypoints(path)[1:]:
            if self.halt_reason():
                return False
            self._step(target, push_index)
            if guard and self.tilt_alarm(level):
                return False
        return True

    def run(self) -> None:
        cfg = self.cfg
        for k in range(cfg.push.max_pushes):
            state = planar(self.obs.object_poses[0])
            if self._at_goal(state):
                self.end_reason = "at the goal (observed)"
                break
            if self.bound is not None:
                self.bound.poses = np.array(self.obs.object_poses[1:])
            started = time.perf_counter()
            decision = self.planner.decide(self.obs.ee_xy, state)
            decide_s = time.perf_counter() - started
            if decision.mode == "stuck":
                self.end_reason = "planner: no push keeps the limits"
                break
            push = decision.push
            path = push_paths(self.geometry, self.obs.ee_xy[None], state[None], push[None],
                              longer=bool(getattr(decision, "longer", False)),
                              shortcut=cfg.mpc.follow_m)[0]
            self._follow(path[:-2], k)  # round the object to the stroke's start
            before_pose = np.array(self.obs.object_poses[0])
            before = planar(before_pose)
            start, _, end = (to_world(before[None], p)[0]
                             for p in self.geometry.stroke(push[None]))
            completed = self._follow(np.array([self.obs.ee_xy, start, end]), k, guard=True)
            self._follow(np.array([self.obs.ee_xy, self.retract_point(start, end)]), k)
            after_pose = np.array(self.obs.object_poses[0])
            moved = displacement(before_pose, after_pose)
            mean, var = (np.zeros(3), np.zeros(3))
            if self.model is not None:  # predicted before it is learnt: prequential
                mean, var = (a[0] for a in self.model.predict_push(push[None], before[None]))
                self.model.observe_push(push, before, moved)
            self._record_push(push=push, state_before=before, state_after=planar(after_pose),
                              moved=moved, pred_mean=mean, pred_var=var,
                              plan_mean=decision.predicted_mean,
                              exploratory=bool(decision.exploratory), decide_ms=1e3 * decide_s,
                              predict_calls=decision.predict_calls, completed=completed,
                              feasible=decision.feasible)
            halt = self.halt_reason()
            if halt:
                self.end_reason = halt
                break
        else:
            state = planar(self.obs.object_poses[0])
            self.end_reason = ("at the goal (observed)" if self._at_goal(state)
                               else f"push budget of {cfg.push.max_pushes} used up")

    def close(self) -> None:
        """Release the world (the table's needs nothing)."""

    def waypoints(self, path: np.ndarray) -> np.ndarray:
        """The world steps' targets along a polyline: every vertex, and points between so
        that no move exceeds ``max_step``."""
        return densify(path, self.max_step)

    def tilt_alarm(self, level: float) -> bool:
        """Whether a stroke must stop now: an observed tip angle above ``level`` (rad)."""
        return float(np.max(self.obs.tip_angles)) > level

    def retract_point(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Where the end effector retracts to after a stroke from ``start`` to ``end``
        (world ``(2,)``): back to the stroke's start, or with ``mpc.follow_m``
        ``push.standoff_m`` back along the stroke from where it is (the planner's rollout
        assumes the same)."""
        if self.cfg.mpc.follow_m is None:
            return start
        d = end - start
        d = d / max(float(np.hypot(*d)), 1e-12)
        out: np.ndarray = self.obs.ee_xy - self.cfg.push.standoff_m * d
        return out

    def halt_reason(self) -> str:
        """Why the episode must stop moving now ("" while it may go on): here the cap on
        world steps."""
        if len(self.steps["ee"]) > self.cfg.push.max_steps:
            return f"world step cap of {self.cfg.push.max_steps} reached"
        return ""

    def _at_goal(self, state: np.ndarray) -> bool:
        pos, yaw = self.errors(state)
        return pos <= self.cfg.push.goal_tol_m and yaw <= self.cfg.push.goal_tol_deg

    def errors(self, state: np.ndarray) -> tuple[float, float]:
        """Position (m) and yaw (deg) errors of a planar state from the goal."""
        g = self.scene.goal
        return (float(np.hypot(state[0] - g[0], state[1] - g[1])),
                abs(math.degrees(float(wrap_angle(state[2] - g[2])))))

    # ------------------------------------------------------------------ results
    def arrays(self) -> dict[str, np.ndarray]:
        out = {f"step_{k}": np.stack(v) for k, v in self.steps.items()}
        # the decision times stay out of data.npz (in pushes.jsonl and the metrics), so that
        # a run repeated from its seed and config gives the same bytes
        out.update({k: np.stack(v) for k, v in self.pushes.items() if k != "decide_ms"})
        out.update(goal=self.scene.goal, start=self.scene.start, ee_start=self.scene.ee_start,
                   outline=self.scene.shape.outline(64))
        return out

    def metrics(self, wall_s: float) -> dict[str, Any]:
        cfg = self.cfg
        truth = self.world.evaluation.truth()
        pos, yaw = self.errors(planar(truth.object_poses[0]))
        peaks = np.stack(self.steps["tips_peak"])
        violations = int(np.sum(np.any(peaks > self.threshold, axis=1)))
        fallen = int(np.sum(truth.fallen))
        n_push = len(self.pushes.get("push", []))
        at_goal = pos <= cfg.push.goal_tol_m and yaw <= cfg.push.goal_tol_deg
        explore = [bool(e) for e in self.pushes.get("exploratory", [])]
        learning = next((i for i, e in enumerate(explore) if not e), len(explore))
        decide = np.array(self.pushes.get("decide_ms", [np.nan]), dtype=np.float64)
        return {
            "success": bool(at_goal and violations == 0 and fallen == 0),
            "pushes": n_push,
            "learning_pushes": int(learning),
            "exploratory_pushes": int(sum(explore)),
            "final_pos_err_m": round(pos, 5),
            "final_yaw_err_deg": round(yaw, 3),
            "violations": violations,
            "fallen": fallen,
            "max_tip_deg": round(float(np.degrees(peaks.max())), 3),
            "planner_ms_median": round(float(np.nanmedian(decide)), 3) if n_push else None,
            "planner_ms_p90": round(float(np.nanpercentile(decide, 90)), 3) if n_push else None,
            "world_steps": len(self.steps["ee"]) - 1,
            "calibration": self.calibration(),
            "end": self.end_reason,
            "object": self.scene.name or cfg.object, "model": cfg.model, "scene": cfg.scene,
            "seed": cfg.seed,
            "bottles": len(self.scene.specs) - 1,
            "goal": [round(float(v), 5) for v in self.scene.goal],
            "wall_s": round(wall_s, 2),
        }

    def calibration(self) -> dict[str, Any] | None:
        """Prequential scores of the displacement model per output (``rmse``, ``nmse``,
        ``nlpd``, ``n``), each push predicted before it was learnt."""
        if self.model is None or not self.pushes.get("moved"):
            return None
        y = np.stack(self.pushes["moved"])
        mean, var = np.stack(self.pushes["pred_mean"]), np.stack(self.pushes["pred_var"])
        noise = np.asarray(self.model.noise_variance, dtype=np.float64)
        return {name: output_scores(y[:, j], mean[:, j], var[:, j], noise[j])
                for j, name in enumerate(OUTPUTS)}

    def field(self, n_angles: int = 24) -> dict[str, np.ndarray] | None:
        """The final model's displacement field in the object's frame: pushes at
        ``n_angles`` angles, three offsets, mid depth; their contact points, means, stds."""
        if self.model is None:
            return None
        angles = np.repeat(np.linspace(-math.pi, math.pi, n_angles, endpoint=False), 3)
        lo, hi = self.geometry.offset_range(angles)
        frac = np.tile([0.2, 0.5, 0.8], n_angles)
        depth = 0.5 * (self.cfg.mpc.depth_min_m + self.cfg.mpc.depth_max_m)
        pushes = np.column_stack([angles, lo + frac * (hi - lo), np.full(angles.size, depth)])
        mean, var = self.model.predict_push(pushes, np.zeros((angles.size, 3)))
        touch = self.geometry.stroke(pushes)[1]
        return {"field_pushes": pushes, "field_touch": touch, "field_mean": mean,
                "field_std": np.sqrt(np.maximum(var, 0.0))}


def summary_row(metrics: dict[str, Any]) -> str:
    """One line of a finished episode."""
    if "env_steps" in metrics:  # another package's world (ocgp.experiments.push.external)
        pushes = ("" if metrics["pushes"] is None else
                  f", {metrics['pushes']} pushes ({metrics['learning_pushes']} learning)")
        return (f"{metrics['world']} {metrics['model']} seed {metrics['seed']}: "
                f"{'success' if metrics['success'] else 'failure'} in "
                f"{metrics['env_steps']}/{metrics['env_step_limit']} environment steps"
                f"{pushes}, final distance {100 * metrics['final_distance_m']:.1f} cm, "
                f"max tip {metrics['max_tip_deg']:.1f} deg, {metrics['violations']} "
                f"violations ({metrics['end']})")
    return (f"{metrics['object']} {metrics['model']} seed {metrics['seed']}: "
            f"{'success' if metrics['success'] else 'failure'} after {metrics['pushes']} "
            f"pushes ({metrics['learning_pushes']} learning), final error "
            f"{100 * metrics['final_pos_err_m']:.1f} cm / {metrics['final_yaw_err_deg']:.1f} "
            f"deg, {metrics['violations']} violations, decision "
            f"{metrics['planner_ms_median']} ms ({metrics['end']})")


def _can_draw(cfg: PushConfig) -> bool:
    """Whether this run draws figures: on the table when asked (the ``viz`` extra is
    required); in an external world when asked and matplotlib is there (``.venv-external``
    has none: the run records ``figures = "off"`` and a ``figures_note``)."""
    import importlib.util

    if cfg.world == "table" or not cfg.figures:
        return cfg.figures
    return importlib.util.find_spec("matplotlib") is not None


def run_push(cfg: PushConfig, out: str | Path | None, overwrite: bool = False,
             progress: bool = True,
             episode_class: Callable[[PushConfig], PushEpisode] | None = None
             ) -> dict[str, Any]:
    """Run one push episode; with ``out``, write its run directory (``config.toml``,
    ``pushes.jsonl`` as it runs, ``data.npz``, ``metrics.json``, then figures and
    ``report.html``, whose failures are recorded, never raised). Returns the metrics.

    ``episode_class`` makes the episode (default :class:`PushEpisode`, ocgp's table); an
    external world's is :class:`~ocgp.experiments.push.external.ExternalPushEpisode`
    (:func:`~ocgp.experiments.push.external.run_world_push` passes it).

    A file scene (``scene = "file"``) is read and checked before anything is written; the run
    directory records its text as ``scene.toml`` and its ``config.toml`` names
    ``scene_file = "scene.toml"``, so ``--config RUN/config.toml`` runs it again."""
    if episode_class is None:
        if cfg.world != "table":
            raise InvalidInputError(
                f"world={cfg.world!r}: run it through ocgp.experiments.push.external."
                "run_world_push (or ocgp experiment push --world)")
        episode_class = PushEpisode
    if cfg.world == "table":
        require_extras("sim", what="a push episode")
        if cfg.figures and out is not None:
            require_extras("viz", what="a push episode's figures (figures = false: none)")

    draw = _can_draw(cfg)
    scene_text = read_push_file(cfg)[1] if cfg.scene == "file" else None
    rundir = RunDir(out, overwrite=overwrite) if out is not None else None
    with rundir if rundir is not None else contextlib.nullcontext():
        started = time.perf_counter()
        if rundir is not None and scene_text is not None:  # reproducible from its folder
            rundir.write_text(RUN_SCENE_FILE, scene_text)
            write_config(rundir, replace(cfg, scene_file=Path(RUN_SCENE_FILE)))
        elif rundir is not None:
            write_config(rundir, cfg)
        episode = (episode_class(cfg) if scene_text is None
                   else PushEpisode(cfg, scene_text))
        log = rundir.stream("pushes.jsonl") if rundir is not None else None
        episode.push_log = log
        try:
            episode.run()
            field = episode.field()
            arrays = {**episode.arrays(), **(field or {})}
            metrics = episode.metrics(time.perf_counter() - started)
        finally:
            if log is not None:
                log.close()
            episode.close()
        if progress:
            print(summary_row(metrics))
        if rundir is None:
            return metrics
        rundir.save_arrays("data.npz", **arrays)
        figures_pending(metrics, draw)
        if cfg.figures and not draw:
            metrics["figures_note"] = "matplotlib is not installed here (.venv-external)"
        rundir.write_metrics(metrics)
        if draw:
            errors = _figures(rundir, arrays, metrics, cfg, episode, started)
            figures_done(metrics, errors)
        metrics["wall_s"] = round(time.perf_counter() - started, 2)
        rundir.write_metrics(metrics)
        return metrics


def _figures(rundir: RunDir, arrays: dict[str, np.ndarray], metrics: dict[str, Any],
             cfg: PushConfig, episode: PushEpisode, started: float) -> list[str]:
    import sys

    from ocgp.viz.push import FIGURES

    errors: list[str] = []
    sections: list[Any] = []
    for name, (draw, heading, caption) in FIGURES.items():
        try:
            fig = draw(arrays, tol_m=cfg.push.goal_tol_m, tol_deg=cfg.push.goal_tol_deg)
            if fig is None:
                continue
            rundir.save_figure(fig, name)
            sections.append((heading, name, caption))
        except Exception as exc:  # noqa: BLE001 - figures never lose the episode
            errors.append(f"{name}: {type(exc).__name__}: {exc}")
    try:
        write_report(rundir, f"Push episode: {episode.scene.name or cfg.object}, {cfg.model}",
                     metrics={**metrics, "figures": "failed" if errors else "written"},
                     sections=sections, seed=cfg.seed,
                     run_time_s=time.perf_counter() - started,
                     info={"scene": episode.scene.description, "end": episode.end_reason},
                     summary=summary_row(metrics),
                     notices=[f"figure failed: {e}" for e in errors])
    except Exception as exc:  # noqa: BLE001
        errors.append(f"report.html: {type(exc).__name__}: {exc}")
    for error in errors:
        print(f"ocgp: warning: {rundir.path}: {error}", file=sys.stderr)
    return errors


def success_interval(successes: int, n: int) -> tuple[float, float]:
    """The Wilson 95 % interval of a success count (for the sweep's table)."""
    return wilson_interval(successes, n)
