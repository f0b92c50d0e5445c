"""Paper Fig. 4: reach the far side of a crowded table without tipping any bottle too far.

One episode (:func:`run_episode`): the end effector starts on the near side of a
:mod:`scene <ocgp.experiments.scenes>`; at each step the planner decides a target from the
model's predictions given the objects' current poses, the simulator moves there, and the model
learns the observed tip angles (the object poses *before* the move are the frame of the
observation, see :mod:`ocgp.models`). The episode ends in the goal region, when the planner
reports that no safe progress is possible, or at the step budget.

``success`` means: the goal was reached and no object's *true* tip angle exceeded the
threshold at any step (read when the step has come to rest, as every observation is). A
sweep (:func:`run_sweep`) runs planner/model pairs over many seeds in parallel.
"""

from __future__ import annotations

import contextlib
import csv
import math
import multiprocessing
import os
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from tqdm import tqdm

from ocgp.errors import InvalidInputError, RenderUnavailableError
from ocgp.experiments.open_loop import ModelConfig
from ocgp.experiments.scenes import PlanningScene, make_scene
from ocgp.geometry import pose_from_xy_yaw
from ocgp.models import FullStateModel, MultiObjectModel, initial_robot_poses
from ocgp.planning import (
    FullStateSafePlanner,
    HalfPlaneGoal,
    SafePlanner,
    SafePlannerConfig,
    StraightLinePlanner,
)
from ocgp.rundir import RunDir

__all__ = [
    "PAIRS",
    "PlanConfig",
    "SweepConfig",
    "parse_seeds",
    "register_cli",
    "run_episode",
    "run_sweep",
]

PAIRS = ("safe/oc", "safe/fs", "straight")
"""Planner/model pairs of a sweep: the object-centric safe planner, the same planner on the
full-state GP, and the straight-line baseline (which uses no model)."""


@dataclass
class PlanConfig:
    """``ocgp experiment plan``: one planning episode."""

    scene: Literal["paper", "random"] = field(default="paper", metadata={
        "help": "planning scene: paper (five bottles in a row) or random"})
    seed: int = field(default=0, metadata={"min": 0, "help": "seed of the scene, noise, init"})
    planner: Literal["safe", "straight"] = field(default="safe", metadata={
        "help": "safe (explore/exploit on the model) or straight (ignores the objects)"})
    model: Literal["oc", "fs"] = field(default="oc", metadata={
        "help": "oc: one object-centric GP per bottle; fs: the full-state GP baseline"})
    fall_angle_deg: float = field(default=30.0, metadata={
        "gt": 0, "lt": 90, "unit": "deg", "help": "tip angle past which a bottle has fallen"})
    obs_noise_deg: float = field(default=0.57, metadata={
        "min": 0, "unit": "deg", "help": "std of the simulated tip-angle sensor noise"})
    figures: bool = field(default=True, metadata={
        "help": "write figures, rendered frames, the animation and report.html"})
    moments: int = field(default=4, metadata={
        "min": 1, "max": 12, "help": "moments of the episode shown in the path figure"})
    gp: ModelConfig = field(default_factory=lambda: ModelConfig(
        interaction_radius=0.10, init_half_extent=(0.04, 0.1)))
    safe: SafePlannerConfig = field(default_factory=lambda: SafePlannerConfig(
        threshold_deg=10.0, max_steps=1500))

    def validate(self) -> None:
        if self.gp.fit_hyperparameters:
            raise ValueError("gp.fit_hyperparameters = true is not supported in planning "
                             "episodes (the defaults are used); fit a logged episode offline "
                             "with: ocgp fit LOG --fit-hyperparameters")


@dataclass
class EpisodeResult:
    """What :func:`run_episode` returns."""

    metrics: dict[str, Any]
    run_dir: Path | None


def _build_model(cfg: PlanConfig, scene: PlanningScene, env: Any, obs: dict[str, Any],
                 rng: np.random.Generator) -> MultiObjectModel | FullStateModel:
    # The composition must pick, per query, the object with the largest bound the planner
    # checks, so it uses the planner's beta (gp.beta is the open-loop experiments').
    mc = replace(cfg.gp, beta=cfg.safe.beta)
    n = env.n_objects
    radii = np.array([s.radius for s in scene.specs])
    if cfg.model == "oc":
        model: MultiObjectModel | FullStateModel = mc.build_object_centric(radii,
                                                                           env.ee_height)
    else:
        model = mc.build_full_state(n)
    poses = initial_robot_poses(rng, scene.start_xy, mc.init_half_extent, mc.init_samples,
                                env.ee_height)
    model.initialise(poses, obs["object_poses"])
    return model


class _Episode:
    """The sim -> model -> planner loop of one episode, with its records."""

    def __init__(self, cfg: PlanConfig, progress: bool) -> None:
        from ocgp.sim import TabletopPushEnv

        self.cfg = cfg
        self.progress = progress
        self.scene = make_scene(cfg.scene, cfg.seed)
        self.threshold = math.radians(cfg.safe.threshold_deg)
        self.env = TabletopPushEnv(
            objects=list(self.scene.specs), seed=cfg.seed, workspace=self.scene.workspace,
            ee_start=self.scene.start_xy, fall_angle=math.radians(cfg.fall_angle_deg),
            obs_noise_std=math.radians(cfg.obs_noise_deg), max_step=cfg.safe.step_size,
        )
        self.obs, self.info = self.env.reset(seed=cfg.seed)
        ws = self.scene.workspace
        self.goal = HalfPlaneGoal(normal=(1.0, 0.0), offset=self.scene.goal_x)
        self.model = None
        if cfg.planner == "safe":
            rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 17]))
            self.model = _build_model(cfg, self.scene, self.env, self.obs, rng)
            if cfg.model == "oc":
                self.planner: Any = SafePlanner(self.model, ws, self.goal, cfg.safe,
                                                ee_height=self.env.ee_height, name="safe_oc")
            else:
                self.planner = FullStateSafePlanner(self.model, ws, self.goal, cfg.safe,
                                                    ee_height=self.env.ee_height)
        else:
            self.planner = StraightLinePlanner(ws, self.goal, cfg.safe.step_size,
                                               ee_height=self.env.ee_height)
        self.rows: dict[str, list[Any]] = {}
        self.decision_s: list[float] = []
        self.end_reason = ""

    def _record(self, **values: Any) -> None:
        for key, value in values.items():
            self.rows.setdefault(key, []).append(np.asarray(value))

    def run(self, on_step: Any = None) -> None:
        budget = self.cfg.safe.max_steps
        self._record(ee=self.obs["ee_pose"][:2], poses=self.obs["object_poses"],
                     tips_true=self.info["tip_angles_true"], tips_obs=self.obs["tip_angles"],
                     mode="start")
        with tqdm(total=budget, desc=f"{self.scene.name} {self.planner.name}", unit="step",
                  disable=not self.progress, leave=False) as bar:
            for _ in range(budget):
                ee = self.obs["ee_pose"][:2].copy()
                if bool(self.goal.contains(ee)):
                    self.end_reason = "reached the goal region"
                    break
                start = time.perf_counter()
                decision = self.planner.decide(ee, self.obs["object_poses"],
                                               self.obs["tip_angles"])
                self.decision_s.append(time.perf_counter() - start)
                if decision.mode == "done":
                    self.end_reason = "planner: in the goal"
                    break
                if decision.mode == "stuck":
                    self.end_reason = f"planner stopped: {decision.reason}"
                    break
                pre = self.obs["object_poses"].copy()
                self.obs, _, _, _, self.info = self.env.step(decision.target_xy - ee)
                if self.model is not None:
                    self.model.observe(self.obs["ee_pose"], pre, self.obs["tip_angles"])
                self._record(ee=self.obs["ee_pose"][:2], poses=self.obs["object_poses"],
                             tips_true=self.info["tip_angles_true"],
                             tips_obs=self.obs["tip_angles"], mode=decision.mode)
                bar.update(1)
                if self.progress:
                    to_goal = float(self.goal.distance(self.obs["ee_pose"][:2]))
                    worst = float(np.rad2deg(self.info["tip_angles_true"].max()))
                    bar.set_postfix_str(f"{decision.mode}, {to_goal:.2f} m to goal, "
                                        f"largest tip now {worst:.1f} deg", refresh=False)
                if on_step is not None:
                    on_step(self)
            else:
                self.end_reason = f"step budget of {budget} decisions used up"

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.stack(v) for k, v in self.rows.items()}

    def metrics(self, wall_s: float) -> dict[str, Any]:
        data = self.arrays()
        tips = data["tips_true"]
        reached = bool(self.goal.contains(data["ee"][-1]))
        violations = int(np.sum(tips.max(axis=1) > self.threshold))
        fallen = int(np.sum(self.info["fallen"]))
        modes = Counter(str(m) for m in data["mode"][1:])
        return {
            "success": reached and violations == 0,
            "reached_goal": reached,
            "fallen": fallen,
            "max_tip_deg": round(float(np.rad2deg(tips.max())), 3),
            "violations": violations,
            "steps": int(len(data["ee"]) - 1),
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
        }


def run_episode(cfg: PlanConfig, out: str | Path | None, overwrite: bool = False,
                progress: bool = True) -> EpisodeResult:
    """Run one planning episode; with ``out``, write its run directory there."""
    rundir = RunDir(out, overwrite=overwrite) if out is not None else None
    with rundir if rundir is not None else contextlib.nullcontext():
        return _run_episode(cfg, rundir, progress)


def _run_episode(cfg: PlanConfig, rundir: RunDir | None, progress: bool) -> EpisodeResult:
    started = time.perf_counter()
    if rundir is not None:
        rundir.write_config(cfg)
    episode = _Episode(cfg, progress)
    snapshots = _SnapshotTaker(episode, cfg) if (rundir is not None and cfg.figures) else None
    try:
        episode.run(on_step=snapshots)
    finally:
        if rundir is not None and episode.rows:
            rundir.save_arrays("data.npz", **episode.arrays(),
                               radii=np.array([s.radius for s in episode.scene.specs]))
    metrics = episode.metrics(time.perf_counter() - started)
    if rundir is not None:
        rundir.write_metrics(metrics)
        if snapshots is not None:
            snapshots.final()
            sections = _figures(episode, rundir, snapshots, cfg)
            rundir.write_report(
                f"Planning episode: {episode.scene.name}, {episode.planner.name}",
                metrics=metrics, sections=sections, seed=cfg.seed,
                run_time_s=time.perf_counter() - started,
                info={"scene": episode.scene.description, "end": episode.end_reason,
                      **({"note": snapshots.note} if snapshots.note else {})},
                summary=_summary_line(metrics))
        metrics["wall_s"] = round(time.perf_counter() - started, 2)
        rundir.write_metrics(metrics)
    return EpisodeResult(metrics, None if rundir is None else rundir.path)


def _summary_line(m: dict[str, Any]) -> str:
    verdict = "success" if m["success"] else "failure"
    return (f"{verdict}: goal {'reached' if m['reached_goal'] else 'not reached'} in "
            f"{m['steps']} steps, largest tip {m['max_tip_deg']:.1f} deg "
            f"(threshold {m['threshold_deg']:.0f} deg), {m['violations']} steps above it, "
            f"{m['fallen']} fallen. {m['end']}.")


class _SnapshotTaker:
    """Rendered frames at a few moments, decided after the fact from the step count."""

    def __init__(self, episode: _Episode, cfg: PlanConfig) -> None:
        self.episode = episode
        self.cfg = cfg
        self.frames: list[tuple[int, np.ndarray]] = []
        self.note = ""
        self.every = 25

    def __call__(self, episode: _Episode) -> None:
        step = len(episode.rows["ee"]) - 1
        if step % self.every == 0:
            self._render(step)

    def _render(self, step: int) -> None:
        if self.note:
            return
        try:
            self.frames.append((step, self.episode.env.render_camera("behind")))
        except RenderUnavailableError as exc:
            self.note = f"rendered frames skipped: {exc}"

    def final(self) -> None:
        self._render(len(self.episode.rows["ee"]) - 1)


def _moments(n_steps: int, k: int) -> list[int]:
    return sorted({int(round(n_steps * j / k)) for j in range(1, k + 1)} | {0})


def _figures(episode: _Episode, rundir: RunDir, snapshots: _SnapshotTaker,
             cfg: PlanConfig) -> list[tuple[str, Any, str]]:
    from ocgp.viz.animation import topview_frames, write_animation
    from ocgp.viz.maps import PathSnapshot, plot_paths_over_time, plot_worst_case_maps

    data = episode.arrays()
    radii = np.array([s.radius for s in episode.scene.specs])
    ws = episode.scene.workspace
    goal = (episode.scene.goal_x, ws[1], ws[2], ws[3])
    n = len(data["ee"]) - 1
    sections: list[tuple[str, Any, str]] = []
    moments = _moments(n, cfg.moments)
    snaps = [PathSnapshot(path=data["ee"][: t + 1],
                          objects={"xy": data["poses"][t][:, :2], "radius": radii,
                                   "tip": data["tips_true"][t]},
                          title=f"step {t} ({t / max(n, 1):.0%})")
             for t in moments]
    rundir.save_figure(plot_paths_over_time(snaps, workspace=ws, goal=goal,
                                            threshold_deg=cfg.safe.threshold_deg), "paths.png")
    sections.append(("The episode at several moments", "paths.png",
                     "Top view at steps 0..T of the episode: the end-effector path so far, the "
                     "bottles then (colour: true tip angle; red ring: above the threshold), "
                     "the goal region shaded."))
    if snapshots.frames:
        from matplotlib.figure import Figure

        picks = snapshots.frames[:: max(1, len(snapshots.frames) // 5)][:5]
        if snapshots.frames[-1] not in picks:
            picks.append(snapshots.frames[-1])
        fig = Figure(figsize=(3.0 * len(picks), 2.5))
        for k, (step, image) in enumerate(picks):
            ax = fig.add_subplot(1, len(picks), k + 1)
            ax.imshow(image)
            ax.set_title(f"step {step}", fontsize=9)
            ax.axis("off")
        fig.tight_layout()
        rundir.save_figure(fig, "frames.png")
        sections.append(("Rendered scene", "frames.png",
                         "MuJoCo's camera behind the start during the episode."))
    if episode.model is not None:
        from ocgp.viz.maps import grid_xy

        X, Y, points = grid_xy(ws, 61)
        robots = pose_from_xy_yaw(points[:, 0], points[:, 1], episode.env.ee_height)
        pred = episode.model.predict(robots, data["poses"][-1])
        mean = pred[0].reshape(X.shape)
        std = np.sqrt(pred[1]).reshape(X.shape)
        rundir.save_figure(plot_worst_case_maps(
            (X, Y), mean, std,
            {"xy": data["poses"][-1][:, :2], "radius": radii, "tip": data["tips_obs"][-1]},
            data["ee"], cfg.safe.threshold_deg, goal, ws, beta=cfg.safe.beta,
            title=f"{episode.planner.name}: worst-case tip angle at the last step"), "maps.png")
        sections.append(("Final worst-case maps", "maps.png",
                         "The model's mean and standard deviation of the worst tip angle over "
                         "end-effector positions, for the bottles' final poses; inside the "
                         "solid red line the upper bound is below the threshold (the safe set)."))
    sections.append(("Tip angles over the episode", _tip_figure(episode, data, rundir, cfg),
                     "True tip angle of every bottle at each step against the threshold "
                     "(dashed); the strip below shows the planner's mode at each step."))
    frames = topview_frames(data["ee"], data["poses"][:, :, :2], radii, data["tips_true"],
                            workspace=ws, goal=goal, threshold_deg=cfg.safe.threshold_deg,
                            max_frames=80)
    if write_animation(frames, rundir.file("episode.gif"), fps=10) is not None:
        sections.append(("Animation", "episode.gif",
                         "The whole episode from above, one frame every few steps."))
    return sections


_MODE_COLORS = {"exploit": "tab:green", "explore": "tab:blue", "retreat": "tab:red",
                "stuck": "black", "done": "tab:gray", "start": "white"}


def _tip_figure(episode: _Episode, data: dict[str, np.ndarray], rundir: RunDir,
                cfg: PlanConfig) -> str:
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    tips = np.rad2deg(data["tips_true"])
    fig = Figure(figsize=(9, 3.6))
    ax, strip = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [5, 1]})
    steps = np.arange(tips.shape[0])
    for i, name in enumerate(episode.scene.kinds):
        ax.plot(steps, tips[:, i], lw=1.0, label=f"{i}: {name}")
    ax.axhline(cfg.safe.threshold_deg, color="tab:red", ls="--", lw=1, label="threshold")
    ax.set_ylabel("true tip angle (deg)")
    ax.legend(fontsize=7, ncol=3, loc="upper left")
    modes = [str(m) for m in data["mode"]]
    colors = [_MODE_COLORS.get(m, "0.5") for m in modes]
    strip.bar(steps, np.ones_like(steps), width=1.0, color=colors)
    strip.set_yticks([])
    strip.set_xlabel("step")
    strip.legend(handles=[Patch(color=c, label=m) for m, c in _MODE_COLORS.items()
                          if m in modes], fontsize=7, ncol=5, loc="upper center",
                 bbox_to_anchor=(0.5, -0.9))
    fig.tight_layout()
    rundir.save_figure(fig, "tips.png")
    return "tips.png"


# ---------------------------------------------------------------------------- sweep
@dataclass
class SweepConfig:
    """``ocgp experiment plan-sweep``: every planner/model pair on every seed."""

    seeds: str = field(default="0-19", metadata={"help": "seeds, e.g. 0-19 or 0,3,5-7"})
    pairs: list[str] = field(default_factory=lambda: list(PAIRS), metadata={
        "help": "planner/model pairs: safe/oc, safe/fs, straight"})
    jobs: int = field(default=0, metadata={"min": 0, "max": 64,
                                           "help": "worker processes (0: all cores)"})
    episode: PlanConfig = field(default_factory=lambda: PlanConfig(figures=False))

    def validate(self) -> None:
        bad = [p for p in self.pairs if p not in PAIRS]
        if bad:
            raise ValueError(f"pairs has {bad[0]!r}; expected some of {list(PAIRS)}")
        parse_seeds(self.seeds)


def parse_seeds(text: str) -> list[int]:
    """``"0-19"`` or ``"0,3,5-7"`` -> list of ints; an error names the bad part."""
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(v) for v in part.split("-", 1))
                if hi < lo:
                    raise ValueError
                seeds.extend(range(lo, hi + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise InvalidInputError(f"seeds={text!r}: cannot read {part!r}; use e.g. 0-19 "
                                    "or 0,3,5-7") from None
    if not seeds or min(seeds) < 0:
        raise InvalidInputError(f"seeds={text!r} must name non-negative seeds")
    return seeds


def _pair_config(base: PlanConfig, pair: str, seed: int) -> PlanConfig:
    planner, _, model = pair.partition("/")
    return replace(base, seed=seed, planner=planner, model=model or base.model)


def _sweep_job(args: tuple[PlanConfig, str, str | None]) -> dict[str, Any]:
    """One sweep episode; a failure becomes a row saying so instead of ending the sweep."""
    cfg, pair, out = args
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        result = run_episode(cfg, out, progress=False)
    except Exception as exc:  # noqa: BLE001 - reported in the table, the sweep goes on
        return {"pair": pair, "seed": cfg.seed, "success": False, "reached_goal": False,
                "fallen": 0, "max_tip_deg": float("nan"), "violations": 0, "steps": 0,
                "observations": 0, "planner_ms_median": None, "wall_s": 0.0,
                "end": f"error: {type(exc).__name__}: {exc}", "error": True}
    return {"pair": pair, "seed": cfg.seed, **result.metrics}


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

COLUMNS = ("pair", "seed", "success", "reached_goal", "fallen", "max_tip_deg", "violations",
           "steps", "observations", "planner_ms_median", "wall_s", "end")


def run_sweep(cfg: SweepConfig, out: str | Path, overwrite: bool = False,
              progress: bool = True) -> tuple[list[dict[str, Any]], Path]:
    """Every pair on every seed, in parallel; writes results.csv, summary.md and sweep.png."""
    seeds = parse_seeds(cfg.seeds)
    rundir = RunDir(out, overwrite=overwrite)
    rundir.write_config(cfg)
    jobs = [(_pair_config(cfg.episode, pair, seed), pair,
             str(rundir.file(f"episodes/{pair.replace('/', '-')}-s{seed}"))
             if cfg.episode.figures else None)
            for seed in seeds for pair in cfg.pairs]
    workers = cfg.jobs or os.cpu_count() or 1
    rows: list[dict[str, Any]] = []
    # One BLAS thread per worker: the workers already use every core, and oversubscribed BLAS
    # threads would inflate the planning times the sweep reports. Spawned workers read these
    # variables when they import numpy.
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    os.environ.update({k: "1" for k in _THREAD_VARS})
    try:
        with ProcessPoolExecutor(max_workers=workers,
                                 mp_context=multiprocessing.get_context("spawn")) as pool, \
                tqdm(total=len(jobs), desc="plan-sweep", unit="episode",
                     disable=not progress) as bar:
            futures = [pool.submit(_sweep_job, job) for job in jobs]
            for future in as_completed(futures):
                rows.append(future.result())
                bar.update(1)
                _write_rows(rundir, rows)  # keep what is done if a later episode fails
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
    rows.sort(key=lambda r: (cfg.pairs.index(r["pair"]), r["seed"]))
    _write_rows(rundir, rows)
    summary = summarise(rows, cfg.pairs)
    rundir.write_text("summary.md", summary_markdown(summary, cfg))
    rundir.write_metrics({"pairs": summary, "seeds": seeds})
    rundir.save_figure(_sweep_figure(summary), "sweep.png")
    rundir.write_report(
        f"Planning sweep: {cfg.episode.scene}, seeds {cfg.seeds}", metrics={"pairs": summary},
        sections=[("Success, violations and steps per pair", "sweep.png",
                   "Bars: share of seeds with success (goal reached, no angle above the "
                   "threshold), mean steps with an angle above the threshold, mean steps; "
                   "whiskers span the seeds' range.")],
        summary=summary_markdown(summary, cfg))
    return rows, rundir.path


def _write_rows(rundir: RunDir, rows: list[dict[str, Any]]) -> None:
    from io import StringIO

    buffer = StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(COLUMNS), extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow(row)
    rundir.write_text("results.csv", buffer.getvalue())


def summarise(rows: list[dict[str, Any]], pairs: list[str]) -> dict[str, dict[str, Any]]:
    """Per pair: episodes, successes, violated episodes, fallen episodes, step statistics."""
    out: dict[str, dict[str, Any]] = {}
    for pair in pairs:
        mine = [r for r in rows if r["pair"] == pair]
        if not mine:
            continue
        steps = np.array([r["steps"] for r in mine], dtype=float)
        viol = np.array([r["violations"] for r in mine], dtype=float)
        ms = [r["planner_ms_median"] for r in mine if r["planner_ms_median"] is not None]
        out[pair] = {
            "episodes": len(mine),
            "errors": int(sum(bool(r.get("error")) for r in mine)),
            "success": int(sum(bool(r["success"]) for r in mine)),
            "reached_goal": int(sum(bool(r["reached_goal"]) for r in mine)),
            "violated": int(sum(r["violations"] > 0 for r in mine)),
            "any_fallen": int(sum(r["fallen"] > 0 for r in mine)),
            "violations_mean": round(float(viol.mean()), 2),
            "violations_max": int(viol.max()),
            "steps_mean": round(float(steps.mean()), 1),
            "steps_min": int(steps.min()),
            "steps_max": int(steps.max()),
            "max_tip_deg_max": round(float(np.nanmax([r["max_tip_deg"] for r in mine])), 2)
            if any(np.isfinite(r["max_tip_deg"]) for r in mine) else None,
            "planner_ms_median": round(float(np.median(ms)), 2) if ms else None,
            "wall_s_mean": round(float(np.mean([r["wall_s"] for r in mine])), 1),
        }
    return out


def summary_markdown(summary: dict[str, dict[str, Any]], cfg: SweepConfig) -> str:
    lines = [f"Scene `{cfg.episode.scene}`, seeds {cfg.seeds}, threshold "
             f"{cfg.episode.safe.threshold_deg:g} deg.", "",
             "| pair | success | reached goal | threshold violated | any fallen | "
             "mean steps | planner ms (median) | mean wall s |",
             "|---|---|---|---|---|---|---|---|"]
    for pair, s in summary.items():
        n = s["episodes"]
        ms = "-" if s["planner_ms_median"] is None else f"{s['planner_ms_median']:.1f}"
        lines.append(f"| {pair} | {s['success']}/{n} | {s['reached_goal']}/{n} | "
                     f"{s['violated']}/{n} | {s['any_fallen']}/{n} | {s['steps_mean']:.0f} | "
                     f"{ms} | {s['wall_s_mean']:.1f} |")
    failed = {pair: s["errors"] for pair, s in summary.items() if s.get("errors")}
    if failed:
        lines += ["", "Episodes that failed with an error (see results.csv, column end): "
                  + ", ".join(f"{pair}: {k}" for pair, k in failed.items()) + "."]
    return "\n".join(lines) + "\n"


def _sweep_figure(summary: dict[str, dict[str, Any]]):
    from matplotlib.figure import Figure

    pairs = list(summary)
    fig = Figure(figsize=(9, 3.2))
    axes = fig.subplots(1, 3)
    colors = ["tab:blue", "tab:orange", "tab:gray", "tab:green"][: len(pairs)]
    rate = [summary[p]["success"] / summary[p]["episodes"] for p in pairs]
    axes[0].bar(pairs, rate, color=colors)
    axes[0].set_ylim(0, 1)
    axes[0].set_title("success rate")
    for ax, key, title in ((axes[1], "violations", "steps above threshold"),
                           (axes[2], "steps", "steps")):
        means = [summary[p][f"{key}_mean"] for p in pairs]
        lo = [summary[p][f"{key}_mean"] - summary[p].get(f"{key}_min", summary[p][f"{key}_mean"])
              for p in pairs]
        hi = [summary[p][f"{key}_max"] - summary[p][f"{key}_mean"] for p in pairs]
        ax.bar(pairs, means, color=colors, yerr=[lo, hi], capsize=3)
        ax.set_title(title)
    for ax in axes:
        ax.tick_params(axis="x", labelsize=8)
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------- CLI
def register_cli(kinds: Any, add_run_options: Any, config: Any, default_out: Any,
                 formatter: Any, options_epilog: Any) -> None:
    """Add ``experiment plan`` and ``experiment plan-sweep`` to the ``ocgp`` parser."""
    import textwrap

    plan = kinds.add_parser(
        "plan", help="paper Fig. 4: one planning episode through a row of bottles",
        description=textwrap.dedent("""\
            Paper Fig. 4. The end effector must reach the far side of the table through a
            row of bottles of unknown dynamics without tipping any past the threshold
            (safe.threshold_deg). metrics.json: success, reached_goal, fallen, max_tip_deg,
            violations, steps, observations, planner_ms_median, wall_s.

            example:
              ocgp experiment plan --scene paper --seed 3 --planner safe --model oc"""),
        epilog=options_epilog(PlanConfig), formatter_class=formatter)
    plan.add_argument("--scene", choices=["paper", "random"], default=None,
                      help="planning scene (default from config: paper)")
    plan.add_argument("--planner", choices=["safe", "straight"], default=None,
                      help="planner (default from config: safe)")
    plan.add_argument("--model", choices=["oc", "fs"], default=None,
                      help="model of the safe planner (default from config: oc)")
    add_run_options(plan)

    def run_plan(args: Any) -> int:
        cfg = config(PlanConfig, args, {"scene": args.scene, "planner": args.planner,
                                        "model": args.model})
        name = f"plan-{cfg.scene}-{cfg.planner}" + (f"-{cfg.model}" if cfg.planner == "safe"
                                                     else "") + f"-s{cfg.seed}"
        result = run_episode(cfg, args.out or default_out(name), overwrite=args.overwrite,
                             progress=not args.quiet)
        print_episode(result)
        return 0

    plan.set_defaults(func=run_plan)

    sweep = kinds.add_parser(
        "plan-sweep", help="every planner/model pair on many seeds, in parallel",
        description=textwrap.dedent("""\
            Run safe/oc, safe/fs and straight on every seed of a scene over the machine's
            cores; writes results.csv, summary.md (the table), sweep.png and report.html.

            example:
              ocgp experiment plan-sweep --scene paper --seeds 0-19"""),
        epilog=options_epilog(SweepConfig), formatter_class=formatter)
    sweep.add_argument("--scene", choices=["paper", "random"], default=None,
                       help="planning scene (default from config: paper)")
    sweep.add_argument("--seeds", default=None, help="seeds, e.g. 0-19 (default: 0-19)")
    sweep.add_argument("--jobs", type=int, default=None,
                       help="worker processes (default: all cores)")
    sweep.add_argument("--figures", action="store_true",
                       help="also write every episode's figures (slower)")
    add_run_options(sweep)

    def run_plan_sweep(args: Any) -> int:
        if args.seed is not None:
            raise InvalidInputError("plan-sweep takes --seeds (e.g. --seeds 0-19), not --seed")
        cfg = config(SweepConfig, args, {"episode.scene": args.scene, "seeds": args.seeds,
                                         "jobs": args.jobs,
                                         "episode.figures": True if args.figures else None})
        out = args.out or default_out(f"sweep-{cfg.episode.scene}")
        rows, path = run_sweep(cfg, out, overwrite=args.overwrite, progress=not args.quiet)
        print(summary_markdown(summarise(rows, cfg.pairs), cfg))
        print(f"run directory: {path}")
        return 0

    sweep.set_defaults(func=run_plan_sweep)


def print_episode(result: EpisodeResult) -> None:
    """The three-line summary of an episode, then where it was written."""
    m = result.metrics
    print(f"success: {m['success']} (goal reached: {m['reached_goal']}, "
          f"steps above threshold: {m['violations']}, fallen: {m['fallen']})")
    print(f"max tip angle: {m['max_tip_deg']:.2f} deg (threshold {m['threshold_deg']:g} deg)")
    print(f"steps: {m['steps']} ({m['end']}; planner {m['planner_ms_median']} ms median)")
    if result.run_dir is not None:
        print(f"run directory: {result.run_dir}")
        print(f"report: {Path(result.run_dir) / 'report.html'}")
