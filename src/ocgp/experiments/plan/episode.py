"""Paper Fig. 4: reach the far side of a crowded table without tipping any bottle too far.

One episode (:func:`run_episode`): the end effector starts on the near side of a
:mod:`scene <ocgp.experiments.scene.catalog>`; at each step the planner decides a target from the
model's predictions given the objects' current poses, the simulator moves there, and the model
learns the observed tip angles (the object poses *before* the move are the frame of the
observation, see :mod:`ocgp.models`). The episode ends in the goal region, when the planner
reports that no safe progress is possible, or at the step budget.

``success`` means: the goal was reached and no object's *true* tip angle exceeded the
threshold at any moment of any step: the angle judged is each step's peak, the largest true
angle at any physics substep while the end effector moved (``tips_peak``, not the angle once
the step has come to rest, which is what the model observes). The environment's reward and
termination follow the same rule step by step (:mod:`ocgp.sim.task`); the episode loop reads
its own records instead. A sweep (:mod:`ocgp.experiments.sweep.run`) runs planner/model pairs
over many seeds in parallel.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections import Counter
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm import tqdm

from ocgp.errors import InvalidInputError
from ocgp.experiments.calibration import (
    CALIBRATION_RADIUS,
    PrequentialRecord,
    predict_before_learning,
)
from ocgp.experiments.plan.config import CompositionName, PlanConfig, RobotName
from ocgp.experiments.plan.files import Maps, save_maps, write_rerun
from ocgp.experiments.plan.frames import SnapshotTaker
from ocgp.experiments.plan.library import EpisodeLibrary
from ocgp.experiments.plan.limits import StepLimits, blind_contacts
from ocgp.experiments.plan.models import PLANNERS, build_model, build_planner, plan_pairs
from ocgp.experiments.plan.outcome import (
    episode_outcome,
    episode_trace,
    judged_tips,
    print_episode,
    robot_metrics,
    summary_line,
)
from ocgp.experiments.runfiles import figures_done, figures_pending, write_config, write_report
from ocgp.experiments.scene.catalog import FILE_SCENE, RUN_SCENE_FILE, episode_scene
from ocgp.extras import require_extras
from ocgp.geometry import pose_from_xy_yaw
from ocgp.io.rundir import RunDir
from ocgp.planning import HalfPlaneGoal

if TYPE_CHECKING:  # the figures' record type; matplotlib is imported only to draw
    from ocgp.viz.episode import EpisodeTrace

__all__ = [  # the config and its name types are plan_config's, re-exported
    "PAIRS",  # noqa: F822 - a module __getattr__, read from the registries
    "CompositionName",
    "EpisodeResult",
    "PlanConfig",
    "RobotName",
    "episode_outcome",
    "episode_trace",
    "print_episode",
    "run_episode",
]


def __getattr__(name: str) -> Any:
    """``PAIRS``: the planner/model pairs of a sweep, read from the registries at each access
    (:func:`~ocgp.experiments.plan.models.plan_pairs`): for the built-ins the object-centric
    safe planner, the same planner on the full-state GP, the straight-line baseline (which
    uses no model), and the two fair baselines that separate the representation from the
    interaction prior: the full-state GP *with* the prior and the object-centric model
    *without* it (see :mod:`ocgp.experiments.plan.models`)."""
    if name == "PAIRS":
        return plan_pairs()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass
class EpisodeResult:
    """What :func:`run_episode` returns."""

    metrics: dict[str, Any]
    run_dir: Path | None


class _Episode:
    """The sim -> model -> planner loop of one episode, with its records."""

    def __init__(self, cfg: PlanConfig, progress: bool, scene_text: str | None = None,
                 library: str | Path | None = None) -> None:
        from ocgp.sim import TabletopPushEnv
        from ocgp.world.sim_world import SimWorld

        self.cfg = cfg
        self.progress = progress
        # scene_text: the scene file's text for a file scene (None: read cfg.scene_file)
        self.scene, self.scene_text = episode_scene(cfg, scene_text)
        self.threshold = math.radians(cfg.safe.threshold_deg)
        robot: dict[str, Any] = {} if cfg.robot == "floating" else {"robot": cfg.robot}
        self.world = SimWorld(TabletopPushEnv(
            objects=list(self.scene.specs), seed=cfg.seed, workspace=self.scene.workspace,
            ee_start=self.scene.start_xy, fall_angle=math.radians(cfg.fall_angle_deg),
            obs_noise_std=math.radians(cfg.obs_noise_deg), max_step=cfg.safe.step_size,
            goal_x=self.scene.goal_x, tip_threshold=self.threshold, **robot,
        ), perception=cfg.perception, seed=cfg.seed)
        self.obs = self.world.reset(seed=cfg.seed)
        self.truth = self.world.evaluation.truth()
        self.perceiving = self.world.sensor is not None
        if self.world.perception_note:
            import sys

            print(f"ocgp: warning: {self.world.perception_note}", file=sys.stderr)
        # The arm's tip cannot reach every point of the table: its planner works in the
        # reachable rectangle the world reports (the report says which).
        described = self.world.description
        ws: Any = self.scene.workspace if cfg.robot == "floating" else described.robot_workspace
        self.robot_note = described.note
        self.ee_height = described.ee_height
        self.ee_radius = described.ee_radius
        self.goal = HalfPlaneGoal(normal=(1.0, 0.0), offset=self.scene.goal_x)
        self.radii = np.array([s.radius for s in self.scene.specs])
        self.model = None
        if PLANNERS.get(cfg.planner).uses_model:
            rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 17]))
            self.model = build_model(cfg, self.radii, self.ee_height, self.scene.start_xy,
                                     self.obs.object_poses, rng,
                                     shapes=[s.shape for s in self.scene.specs])
        self.library: EpisodeLibrary | None = None
        if library is not None:  # the library's priors before the planner sees the model
            self.library = EpisodeLibrary(cfg, library, self.scene.specs, self.model)
        self.planner: Any = build_planner(cfg, self.model, ws, self.goal, self.ee_height)
        self.input_noise = self.model is not None and cfg.gp.input_noise
        # a model of several outputs learns each step's outcome from the poses before and
        # after it; the planner's constraint: what it is told, recorded, judged (plan_limits)
        self.learns_steps = self.model is not None and cfg.gp.outcome != "tip"
        self.limits = StepLimits(cfg.displacement_bound,
                                 getattr(self.planner, "constraint", None), len(self.radii))
        # safe.pose_margin: the planner's bounds take the worst over the poses' error
        # ellipses, which stands in for the models' query-side input-noise term (the
        # calibration record still scores the models with it)
        self.robust = self.model is not None and cfg.safe.pose_margin > 0
        self.rows: dict[str, list[Any]] = {}
        self.calibration = PrequentialRecord()
        self.near_radius = (cfg.gp.interaction_radius if cfg.gp.interaction_radius is not None
                            else CALIBRATION_RADIUS)
        self.decision_s: list[float] = []
        self.end_reason = ""
        self.step_log: Any = None

    def _record(self, **values: Any) -> None:
        for key, value in values.items():
            self.rows.setdefault(key, []).append(np.asarray(value))
        if self.step_log is not None:
            self.step_log.append(**values)

    def _robot_records(self) -> dict[str, Any]:
        """The step's records beyond the floating robot's, from the world's truth:
        ``tips_peak (N,)`` (the largest true angle inside the step); for the arm also
        ``ik_error_m`` (tip distance from its target), ``reachable``, ``arm_contacts (N,)`` (a
        link other than the tool touches the bottle) and ``arm_link_poses``."""
        truth = self.truth
        out: dict[str, Any] = {"tips_peak": truth.tip_peaks}
        if self.perceiving:  # what the robot saw beside the truth: poses_true (N, 7), seen (N,)
            out.update(poses_true=truth.object_poses, seen=self.obs.seen)
        if self.cfg.robot != "floating":
            for name in ("ik_error_m", "reachable", "arm_contacts", "arm_link_poses"):
                if name in truth.extras:
                    out[name] = truth.extras[name]  # arm_link_poses (L + 1, 3): the figures
        return out

    def trace(self) -> EpisodeTrace:
        """The episode's records for the figures (plain arrays, no simulator)."""
        return episode_trace(self.scene, self.arrays(), self.cfg.safe.threshold_deg)

    def final_maps(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The model's worst-case mean and std over the table for the final object poses."""
        from ocgp.viz.maps import grid_xy

        X, Y, points = grid_xy(self.scene.workspace, 61)
        robots = pose_from_xy_yaw(points[:, 0], points[:, 1], self.ee_height)
        if self.model is None:
            raise InvalidInputError("the straight-line planner has no model to map")
        pred = self.model.predict(robots, self.rows["poses"][-1])
        return X, Y, pred[0].reshape(X.shape), np.sqrt(pred[1]).reshape(X.shape)

    def run(self, on_step: Any = None) -> None:
        budget = self.cfg.safe.max_steps
        self._record(ee=self.obs.robot_pose[:2], poses=self.obs.object_poses,
                     tips_true=self.truth.tip_angles, tips_obs=self.obs.tip_angles,
                     mode="start", **self._robot_records(),
                     **self.limits.records(None, self.truth.object_poses))
        with tqdm(total=budget, desc=f"{self.scene.name} {self.planner.name}", unit="step",
                  disable=not self.progress, leave=False) as bar:
            for _ in range(budget):
                ee = self.obs.ee_xy
                if bool(self.goal.contains(ee)):
                    self.end_reason = "reached the goal region"
                    break
                start = time.perf_counter()
                if self.input_noise and self.model is not None:  # the bounds count the
                    self.model.set_pose_covariance(  # estimates' uncertainty
                        None if self.robust else self.obs.pose_cov)
                robust = {"pose_cov": self.obs.pose_cov} if self.robust else {}
                told = self.limits.observed(self.obs.tip_angles)
                if told.ndim == 1 and not self.obs.seen.all():  # not seen: assume the worst
                    told = blind_contacts(told, ee, self.obs.object_poses, self.obs.pose_cov,
                                          self.obs.seen, self.radii, self.ee_radius,
                                          self.threshold)
                decision = self.planner.decide(ee, self.obs.object_poses, told, **robust)
                self.decision_s.append(time.perf_counter() - start)
                if decision.mode == "done":
                    self.end_reason = "planner: in the goal"
                    break
                if decision.mode == "stuck":
                    self.end_reason = f"planner stopped: {decision.reason}"
                    break
                pre, pre_cov, pre_true = (self.obs.object_poses, self.obs.pose_cov,
                                          self.truth.object_poses)
                self.obs = self.world.step(decision.target_xy)
                self.truth = self.world.evaluation.truth()
                self.limits.stepped(pre, self.obs.object_poses, self.obs.tip_angles)
                if self.model is not None:
                    if self.input_noise and self.robust:
                        self.model.set_pose_covariance(pre_cov)
                    # an unseen object's outcome is no measurement: not scored, not learnt
                    seen = None if self.obs.seen.all() else self.obs.seen
                    self.calibration.add(*predict_before_learning(
                        self.model, self.obs.robot_pose, pre, self.obs.tip_angles,
                        self.near_radius, seen=seen))
                    if self.library is not None:  # after the record scored the prior
                        self.library.guard(self.obs.robot_pose, pre, self.obs.tip_angles,
                                           seen=seen)
                    # the poses' covariance: input noise with gp.input_noise (NIGP), and
                    # what tells a model's refresh a move from the tracker's noise
                    if self.learns_steps:
                        self.model.observe_step(self.obs.robot_pose, pre, self.obs.object_poses,
                                                self.obs.tip_angles, pose_cov=pre_cov,
                                                seen=seen)
                    else:
                        self.model.observe(self.obs.robot_pose, pre, self.obs.tip_angles,
                                           pose_cov=pre_cov, seen=seen)
                self._record(ee=self.obs.robot_pose[:2], poses=self.obs.object_poses,
                             tips_true=self.truth.tip_angles,
                             tips_obs=self.obs.tip_angles, mode=decision.mode,
                             **self._robot_records(),
                             **self.limits.records(pre_true, self.truth.object_poses))
                bar.update(1)
                if self.progress:
                    to_goal = float(self.goal.distance(self.obs.robot_pose[:2]))
                    worst = float(np.rad2deg(self.truth.tip_angles.max()))
                    bar.set_postfix_str(f"{decision.mode}, {to_goal:.2f} m to goal, "
                                        f"largest tip now {worst:.1f} deg", refresh=False)
                if on_step is not None:
                    on_step(self)
            else:
                self.end_reason = f"step budget of {budget} decisions used up"
        if self.input_noise and self.robust and self.model is not None:
            self.model.set_pose_covariance(None)  # the maps show what the planner used

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.stack(v) for k, v in self.rows.items()}

    def metrics(self, wall_s: float) -> dict[str, Any]:
        data = self.arrays()
        modes = Counter(str(m) for m in data["mode"][1:])
        outcome = episode_outcome(data["ee"], judged_tips(data), self.goal, self.threshold,
                                  int(np.sum(self.truth.fallen)))
        return {
            **outcome,
            "observations": int(len(data["ee"]) - 1) if self.model is not None else 0,
            "planner_ms_median": round(1e3 * float(np.median(self.decision_s)), 3)
            if self.decision_s else None,
            "planner_ms_p90": round(1e3 * float(np.percentile(self.decision_s, 90)), 3)
            if self.decision_s else None,
            "wall_s": round(wall_s, 2),
            "end": self.end_reason,
            "modes": dict(modes),
            "scene": self.scene.name,
            "kinds": list(self.scene.kinds),
            "planner": self.planner.name,
            "threshold_deg": self.cfg.safe.threshold_deg,
            "robot": self.cfg.robot,
            **robot_metrics(data),
            **({"calibration": self.calibration.summary()} if self.model is not None else {}),
            **self.limits.metrics(data, outcome["reached_goal"]),
            **({"perception": {"estimator": self.world.perception.estimator,
                               "note": self.world.perception_note,
                               **seen_summary(data["seen"])}}
               if self.perceiving else {}),
        }


def seen_summary(seen: np.ndarray) -> dict[str, Any]:
    """How much of the scene the robot saw, from ``seen (T, N)``: ``seen_share``, the share of
    object-steps seen, and ``never_seen``, the objects not seen at any step (their models
    learn nothing: :meth:`~ocgp.models.MultiObjectModel.observe`)."""
    flags = np.asarray(seen, dtype=bool)
    return {"seen_share": round(float(flags.mean()), 4) if flags.size else None,
            "never_seen": int(np.sum(~flags.any(axis=0))) if flags.size else 0}


def run_episode(cfg: PlanConfig, out: str | Path | None, overwrite: bool = False,
                progress: bool = True, scene_text: str | None = None,
                library: str | Path | None = None) -> EpisodeResult:
    """Run one planning episode; with ``out``, write its run directory there.

    A file scene (``scene = "file"``) is read from ``cfg.scene_file``, or from ``scene_text``
    when given (a sweep reads its file once), and checked before anything is written; the
    run directory records it as ``scene.toml`` (the file's text), its ``config.toml`` naming
    ``scene_file = "scene.toml"``, so ``--config RUN/config.toml`` runs it again.

    Order of writing: ``config.toml`` (and ``scene.toml``); ``steps.jsonl`` as the episode
    runs (a killed episode keeps its steps); then ``data.npz`` and ``metrics.json``; only then
    the figures and the report, whose failures become ``figures_error`` in the metrics and a
    warning line, never an exception.

    ``library``: the model library's directory (``--library DIR``, created when missing):
    with ``prior.library`` its priors are given to the objects of the kinds it knows, and a
    finished episode adds its objects to it (:mod:`ocgp.experiments.plan.library`); the
    metrics then hold ``prior``. ``prior.library`` without a library is refused.
    """
    if cfg.prior.library and library is None:
        raise InvalidInputError("prior.library = true needs a library: --library DIR")
    require_extras("sim", *(("arm",) if cfg.robot == "panda" else ()),
                   what=f"a planning episode with robot={cfg.robot!r}")
    if cfg.figures and out is not None:
        require_extras("viz", what="a planning episode's figures (figures = false: none)")
    if cfg.scene == FILE_SCENE:  # a bad file fails here, before a run directory exists
        scene_text = episode_scene(cfg, scene_text)[1]
    rundir = RunDir(out, overwrite=overwrite) if out is not None else None
    with rundir if rundir is not None else contextlib.nullcontext():
        return _run_episode(cfg, rundir, progress, scene_text, library)


def _run_episode(cfg: PlanConfig, rundir: RunDir | None, progress: bool,
                 scene_text: str | None = None,
                 library: str | Path | None = None) -> EpisodeResult:
    started = time.perf_counter()
    if rundir is not None:
        if scene_text is not None:  # the run reproduces from its own folder
            rundir.write_text(RUN_SCENE_FILE, scene_text)
            write_config(rundir, replace(cfg, scene_file=Path(RUN_SCENE_FILE)))
        else:
            write_config(rundir, cfg)
    episode = _Episode(cfg, progress, scene_text, library)
    snapshots = SnapshotTaker(episode) if (rundir is not None and cfg.figures) else None
    steps = rundir.stream("steps.jsonl") if rundir is not None else None
    episode.step_log = steps
    try:
        episode.run(on_step=snapshots)
    finally:
        if steps is not None:
            steps.close()
        if rundir is not None and episode.rows:
            rundir.save_arrays("data.npz", **episode.arrays(), radii=episode.radii)
    metrics = episode.metrics(time.perf_counter() - started)
    if episode.library is not None:  # a finished episode: its objects join the library
        written = episode.library.extend(episode.scene.name, cfg.seed)
        metrics["prior"] = episode.library.metrics(written)
    if rundir is None:
        return EpisodeResult(metrics, None)
    figures_pending(metrics, cfg.figures)
    rundir.write_metrics(metrics)
    maps = save_maps(episode.final_maps if episode.model is not None else None, rundir) \
        if (cfg.figures or cfg.rerun) else None
    if cfg.rerun:  # before the report, so that the report lists the recording
        write_rerun(rundir, metrics)
    if snapshots is not None:
        errors = _write_figures(episode, rundir, snapshots, cfg, metrics, started, maps)
        figures_done(metrics, errors)
    metrics["wall_s"] = round(time.perf_counter() - started, 2)
    rundir.write_metrics(metrics)
    return EpisodeResult(metrics, rundir.path)


def _write_figures(episode: _Episode, rundir: RunDir, snapshots: SnapshotTaker,
                   cfg: PlanConfig, metrics: dict[str, Any], started: float,
                   maps: Maps | None = None) -> list[str]:
    """Figures and report of a finished episode; returns the errors, each also printed as a
    warning line (the episode's data and metrics are already on disk)."""
    import sys

    from ocgp.experiments.calibration_figure import calibration_section
    from ocgp.experiments.plan.figures import write_episode_figures

    errors: list[str] = []
    sections: list[Any] = []
    try:
        snapshots.final()
        trace = episode.trace()
        sections, errors = write_episode_figures(
            rundir, trace, moments=cfg.moments, frames=snapshots.frames,
            maps=(lambda: maps) if maps is not None else None,
            tips_obs_last=episode.rows["tips_obs"][-1], beta=cfg.safe.beta,
            planner=episode.planner.name,
            arm_contacts=np.stack(episode.rows["arm_contacts"])
            if "arm_contacts" in episode.rows else None,
            arm_links=np.stack(episode.rows["arm_link_poses"])
            if "arm_link_poses" in episode.rows else None,
            frame_labels=snapshots.labels)
    except Exception as exc:  # noqa: BLE001 - figures never lose the episode
        errors.append(f"figures: {type(exc).__name__}: {exc}")
    if "calibration" in metrics:
        try:
            sections.append(calibration_section(rundir, {episode.planner.name:
                                                         metrics["calibration"]}))
        except Exception as exc:  # noqa: BLE001
            errors.append(f"calibration.png: {type(exc).__name__}: {exc}")
    notices = [f"figure failed: {e}" for e in errors]
    if snapshots.note:
        notices.append(snapshots.note)
    try:
        write_report(
            rundir,
            f"Planning episode: {episode.scene.name}, {episode.planner.name}",
            # the report is drawn last: its figures are as they will be recorded, not pending
            metrics={**metrics, "figures": "failed" if errors else "written",
                     **({"figures_error": "; ".join(errors)} if errors else {})},
            sections=sections, seed=cfg.seed, run_time_s=time.perf_counter() - started,
            info={"scene": episode.scene.description, "end": episode.end_reason,
                  **({"robot": f"{cfg.robot}: {episode.robot_note}"} if episode.robot_note
                     else {})},
            summary=summary_line(metrics), notices=notices)
    except Exception as exc:  # noqa: BLE001
        errors.append(f"report.html: {type(exc).__name__}: {exc}")
    for error in errors:
        print(f"ocgp: warning: {rundir.path}: {error}", file=sys.stderr)
    return errors
