"""``ocgp experiment long``: learning online for a long time, and what it costs.

In MuJoCo (:class:`ocgp.sim.TabletopPushEnv`, ``objects`` random bottles), a scripted pusher
(:mod:`~ocgp.experiments.long.pusher`) keeps pushing the bottles, which are put back at new
poses whenever they fall or leave the workspace. One object-centric model per bottle
(``gp.*`` as in the planning episodes: ``gp.kind`` exact or sparse, ``gp.budget``,
``gp.kernel``) learns every observation within its interaction radius, after predicting it
(prequential: predict, then observe). ``prequential`` scores every prediction; a fall (tens of
degrees where a sigma of one degree was predicted) weighs heavily in the NLPD, so
``prequential_standing`` also scores those of bottles that stayed standing and on the table.

Recorded over time: ms per GP update (each learnt point), ms per prediction (the prequential
one-point predictions, and every ``predict_every`` steps a planner-sized batch of
``predict_batch`` candidate positions through the composite model), the process RSS, and the
prequential RMSE, NLPD and 2-sigma coverage. ``metrics.json`` holds (contract)
``update_ms_first_1000`` and ``update_ms_last_1000`` (medians), ``rss_mb_max``,
``observations`` and ``prequential`` (``rmse_deg``, ``nlpd``, ``coverage_2sigma``); with fewer
than 2,000 observations the two windows overlap, which ``windows_overlap`` and
``windows_note`` say (and the printed line and the report with them).

Size: with the exact GP a run may take at most :data:`EXACT_MAX_STEPS` steps (its cost grows
with the cube of the length; ``gp.kind = "sparse"`` bounds it); a long one says what it will
cost before it starts (:func:`cost_line`).

Order of writing, as in the other experiments: ``config.toml``; ``steps.jsonl`` as the run
goes; then ``data.npz`` and ``metrics.json``; only then figures and ``report.html``, whose
failures are recorded, never raised.
"""

from __future__ import annotations

import contextlib
import os
import resource
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import numpy as np
from pydantic import model_validator
from tqdm import tqdm

from ocgp.experiments.calibration import calibration_summary
from ocgp.experiments.long.pusher import Pusher
from ocgp.experiments.metrics import predictive_scores
from ocgp.experiments.open_loop.config import ModelConfig
from ocgp.experiments.runfiles import figures_done, figures_pending, write_config, write_report
from ocgp.extras import require_extras
from ocgp.gp.online import MAX_POINTS
from ocgp.io.config import config_class, setting
from ocgp.io.rundir import RunDir
from ocgp.world.perception import PerceptionConfig

__all__ = ["EXACT_MAX_STEPS", "LongResult", "LongRunConfig", "cost_line", "rss_mb", "run_long",
           "window_note"]

_WINDOW = 1000  # updates in the first / last medians of the contract

EXACT_MAX_STEPS = (4 * MAX_POINTS * 9) // 10
"""Most steps a run with the exact GP may take (72,000): a tenth below where its largest GP
would reach the exact GP's :data:`~ocgp.gp.online.MAX_POINTS` and stop the run part-way. Its
GPs keep every point: the largest held about a quarter as many points as steps (1,173 after
4,000 steps, 10,593 after 42,000), and
each update costs O(n^2) time and its factor O(n^2) memory, so a run's cost grows with the
cube of its length (10,000,000 steps: some 2.5 million points, terabytes). Beyond it,
``gp.kind = "sparse"`` bounds both."""

EXACT_WARN_STEPS = 20_000
"""From this many steps on, a run with the exact GP says what it will cost before it starts."""

STEP_S = 0.0076
"""Wall seconds per step of a long run with bounded cost (42,000 steps in 5 min 20 s with
``gp.kind = "sparse"``, README): the simulation and the pusher, a floor for either kind."""

LONG_RUN_NOTE_STEPS = 100_000
"""From this many steps on, any run says how long it will take at :data:`STEP_S`."""


@config_class
class LongRunConfig:
    """``ocgp experiment long``: push bottles for ``steps`` steps, learning online."""

    objects: int = setting(default=5, ge=1, le=8, help="number of random bottles")
    steps: int = setting(default=5000, ge=1, le=10_000_000, help="pusher steps to run")
    seed: int = setting(default=0, ge=0, le=2**32 - 1, help="seed of the scene, noise, pusher")
    step: float = setting(default=0.01, gt=0, le=0.02, unit="m", help="length of a push step")
    depth: float = setting(default=0.07, ge=0, le=0.2, unit="m",
                           help="largest push past first contact (strokes draw up to it)")
    predict_every: int = setting(default=10, ge=1, le=100_000,
                                 help="steps between two timed batch predictions")
    predict_batch: int = setting(default=100, ge=1, le=100_000,
                                 help="candidate end-effector positions in a batch prediction")
    rss_every: int = setting(default=20, ge=1, le=100_000,
                             help="steps between two samples of the process RSS")
    figures: bool = setting(default=True, help="draw the figures and report.html")
    gp: ModelConfig = setting(default_factory=ModelConfig)
    perception: PerceptionConfig = setting(default_factory=PerceptionConfig)

    @model_validator(mode="after")
    def _no_action_inputs(self) -> Self:
        """The long run's batch predictions have no commanded moves to give."""
        if self.gp.action_inputs:
            raise ValueError("gp.action_inputs = true is for the open-loop experiments "
                             "(single, multi); the long run's predictions have no commanded "
                             "moves")
        return self

    @model_validator(mode="after")
    def _bounded_cost(self) -> Self:
        """The exact GP's cost explodes with the run's length: at most
        :data:`EXACT_MAX_STEPS` steps with it."""
        if self.gp.kind == "exact" and self.steps > EXACT_MAX_STEPS:
            raise ValueError(
                f"steps={self.steps} with gp.kind=\"exact\": the exact GP keeps every point "
                f"(about {self.steps // 4:,} in the largest), with O(n^2) memory and O(n^3) time "
                f"in all; at most {EXACT_MAX_STEPS:,} steps with it, or set gp.kind=sparse "
                "(bounded cost per update and memory, gp.budget points)")
        return self


def cost_line(cfg: LongRunConfig) -> str | None:
    """One line on what a long run will cost, said before it starts; None for a short one."""
    if cfg.gp.kind == "exact" and cfg.steps >= EXACT_WARN_STEPS:
        points = cfg.steps // 4
        return (f"long run: {cfg.steps:,} steps with the exact GP: about {points:,} points in "
                f"the largest GP at the end, its factor about {12 * points**2 / 1e9:.1f} GB "
                f"and each update O(n^2) (slower as it grows; at least "
                f"{cfg.steps * STEP_S / 3600:.1f} h); gp.kind=sparse bounds both")
    if cfg.steps >= LONG_RUN_NOTE_STEPS:
        return (f"long run: {cfg.steps:,} steps, about {cfg.steps * STEP_S / 3600:.1f} h at "
                f"~{STEP_S * 1e3:.1f} ms per step")
    return None


def window_note(observations: int) -> str:
    """What the ``first_1000`` and ``last_1000`` medians cover when fewer than 2,000
    observations make them overlap; empty when they are apart."""
    if observations >= 2 * _WINDOW:
        return ""
    if observations <= _WINDOW:
        return f"first and last 1000 are the same window: all {observations} observations"
    both = 2 * _WINDOW - observations
    return (f"first and last 1000 overlap: {observations} observations, the middle {both} "
            "in both")


@dataclass(frozen=True)
class LongResult:
    """What a run returns: its metrics and run directory."""

    metrics: dict[str, Any]
    run_dir: Path


def rss_mb() -> float:
    """The process's resident set size now (MB; the peak where /proc is missing)."""
    with contextlib.suppress(OSError, ValueError, IndexError):
        with open("/proc/self/statm", encoding="ascii") as fh:
            pages = int(fh.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 1e6
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1e6 if sys.platform == "darwin" else peak / 1e3


class _Recorder:
    """The series of a run, appended as it goes."""

    def __init__(self) -> None:
        self.obs: dict[str, list[float]] = {k: [] for k in (
            "step", "object", "y", "mean", "var", "noise", "update_ms", "predict_ms", "gp_n",
            "fell")}
        self.batch_step: list[int] = []
        self.batch_ms: list[float] = []
        self.rss_step: list[int] = []
        self.rss: list[float] = []

    def arrays(self) -> dict[str, np.ndarray]:
        kinds: dict[str, Any] = {"step": np.int64, "object": np.int64, "gp_n": np.int64,
                                 "fell": np.bool_}
        out: dict[str, np.ndarray] = {f"obs_{k}": np.asarray(v, dtype=kinds.get(k, np.float64))
               for k, v in self.obs.items()}
        out.update(batch_step=np.asarray(self.batch_step, dtype=np.int64),
                   batch_predict_ms=np.asarray(self.batch_ms),
                   rss_step=np.asarray(self.rss_step, dtype=np.int64),
                   rss_mb=np.asarray(self.rss))
        return out


def _median(values: list[float] | np.ndarray) -> float | None:
    return float(np.median(values)) if len(values) else None


def _part(noise: Any, index: Any) -> Any:
    """The noise variances of some observations: the scalar, or the array's part."""
    return noise[index] if isinstance(noise, np.ndarray) else noise


def _metrics(cfg: LongRunConfig, rec: _Recorder, noise: float, resets: int,
             wall: float) -> dict[str, Any]:
    o = {k: np.asarray(v) for k, v in rec.obs.items()}
    upd = o["update_ms"]
    pre = o["predict_ms"]
    each: Any = o["noise"] if o["noise"].size else noise  # each observation's own noise
    stood = ~o["fell"].astype(bool) if o["fell"].size else np.zeros(0, dtype=bool)
    scores = predictive_scores(o["y"], o["mean"], o["var"], each)
    n = upd.size
    half = max(1, n // 2)
    return {
        "observations": int(n),
        "steps": cfg.steps,
        "gp_kind": cfg.gp.kind,
        "gp_budget": cfg.gp.budget,
        "gp_kernel": cfg.gp.kernel,
        "update_ms_first_1000": _median(upd[:_WINDOW]),
        "update_ms_last_1000": _median(upd[-_WINDOW:]),
        "predict_ms_first_1000": _median(pre[:_WINDOW]),
        "predict_ms_last_1000": _median(pre[-_WINDOW:]),
        "windows_overlap": bool(n < 2 * _WINDOW),
        "windows_note": window_note(int(n)),
        "batch_predict_ms_first_10": _median(rec.batch_ms[:10]),
        "batch_predict_ms_last_10": _median(rec.batch_ms[-10:]),
        "rss_mb_first": rec.rss[0] if rec.rss else None,
        "rss_mb_last": rec.rss[-1] if rec.rss else None,
        "rss_mb_max": max(rec.rss) if rec.rss else None,
        "largest_gp_points": int(o["gp_n"].max()) if n else 0,
        "prequential": scores,
        "prequential_standing": predictive_scores(o["y"][stood], o["mean"][stood],
                                                  o["var"][stood], _part(each, stood)),
        "falls_observed": int(np.sum(~stood)),
        "prequential_first_half": predictive_scores(o["y"][:half], o["mean"][:half],
                                                    o["var"][:half], _part(each, slice(half))),
        "prequential_second_half": predictive_scores(o["y"][half:], o["mean"][half:],
                                                     o["var"][half:],
                                                     _part(each, slice(half, None))),
        "resets": resets,
        "calibration": calibration_summary(o["y"], o["mean"], o["var"] + each),
        "wall_s": round(wall, 2),
    }


def _batch(rng: np.random.Generator, ee: np.ndarray, size: int) -> np.ndarray:
    """``size`` candidate end-effector poses within 5 cm of ``ee`` (a planner's question)."""
    poses = np.tile(ee, (size, 1))
    poses[:, :2] += rng.uniform(-0.05, 0.05, (size, 2))
    return poses


def _loop(cfg: LongRunConfig, rec: _Recorder, log: Any, progress: bool) -> tuple[float, int]:
    """Run the pusher and learn; returns the model's noise variance and the resets."""
    from ocgp.sim import TabletopPushEnv
    from ocgp.world.sim_world import SimWorld

    world = SimWorld(TabletopPushEnv(objects=cfg.objects, seed=cfg.seed),
                     perception=cfg.perception, seed=cfg.seed)
    world.reset(seed=cfg.seed)
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 12]))
    described = world.description
    model = cfg.gp.build_object_centric(described.object_radii, described.ee_height)
    pusher = Pusher(world, rng, cfg.step, cfg.depth)
    noisy = cfg.gp.input_noise
    actions = pusher.strokes()
    bar = tqdm(total=cfg.steps, disable=not progress, desc="long run", unit="step",
               file=sys.stderr)
    try:
        for step in range(cfg.steps):
            move = next(actions)  # may move the end effector to a new stroke's start
            now = world.latest
            assert now is not None
            before, cov_before = now.object_poses, now.pose_cov
            obs = world.step(now.ee_xy + move)
            truth = world.evaluation.truth()
            ee = obs.robot_pose
            fell = truth.fallen | truth.extras["off_table"]
            for i, m in enumerate(model.models):
                if not obs.seen[i]:  # unseen: its outcome is no measurement
                    continue
                local = m.local_poses(ee[None], before[i])
                if m.interaction_radius is not None and np.hypot(
                        local[0, 0], local[0, 1]) > m.interaction_radius:
                    continue
                t0 = time.perf_counter()
                if noisy:  # the prediction counts the pose's uncertainty (NIGP)
                    m.set_pose_covariance(cov_before[i])
                mean, var = m.predict(ee[None], before[i])
                t1 = time.perf_counter()
                if noisy:
                    m.observe(ee, before[i], float(obs.tip_angles[i]), pose_cov=cov_before[i])
                else:
                    m.observe(ee, before[i], float(obs.tip_angles[i]))
                t2 = time.perf_counter()
                noise = float(m.observation_variance(mean, before[i])[0])
                for key, value in (("step", step), ("object", i),
                                   ("y", float(obs.tip_angles[i])), ("mean", float(mean[0])),
                                   ("var", float(var[0])), ("noise", noise),
                                   ("update_ms", 1e3 * (t2 - t1)),
                                   ("predict_ms", 1e3 * (t1 - t0)), ("gp_n", m.gp.n),
                                   ("fell", bool(fell[i]))):
                    rec.obs[key].append(value)
            if step % cfg.predict_every == 0:
                if noisy:  # every object with the covariance it is seen with now
                    for i, m in enumerate(model.models):
                        m.set_pose_covariance(obs.pose_cov[i])
                batch = _batch(rng, ee, cfg.predict_batch)
                t0 = time.perf_counter()
                model.predict(batch, obs.object_poses)
                rec.batch_step.append(step)
                rec.batch_ms.append(1e3 * (time.perf_counter() - t0))
            if step % cfg.rss_every == 0 or step == cfg.steps - 1:
                rec.rss_step.append(step)
                rec.rss.append(rss_mb())
            put_back = pusher.put_back(truth)
            if log is not None:
                log.append(step=step, observations=len(rec.obs["y"]),
                           gp_points=[int(m.gp.n) for m in model.models], put_back=put_back,
                           rss_mb=rec.rss[-1] if rec.rss else None)
            bar.update(1)
    finally:
        bar.close()
        world.close()
    return model.noise_variance, pusher.resets


def run_long(cfg: LongRunConfig, out: str | Path, overwrite: bool = False,
             progress: bool = True) -> LongResult:
    """Run the long experiment and write its run directory under ``out``."""
    require_extras("sim", "viz", what="ocgp experiment long")
    started = time.perf_counter()
    line = cost_line(cfg)
    if line is not None:  # said even with --quiet: it is about the cost
        print(line, file=sys.stderr, flush=True)
    with RunDir(out, overwrite=overwrite) as rundir:
        write_config(rundir, cfg)
        rec = _Recorder()
        log = rundir.stream("steps.jsonl")
        noise, resets = 0.0, 0
        try:
            noise, resets = _loop(cfg, rec, log, progress)
        finally:
            log.close()
            if rec.obs["y"] or rec.rss:
                rundir.save_arrays("data.npz", **rec.arrays())
        metrics = _metrics(cfg, rec, noise, resets, time.perf_counter() - started)
        figures_pending(metrics, cfg.figures)
        rundir.write_metrics(metrics)
        if cfg.figures:
            errors = _figures(rundir, cfg, rec, noise, metrics, started)
            figures_done(metrics, errors)
        metrics["wall_s"] = round(time.perf_counter() - started, 2)
        rundir.write_metrics(metrics)
        return LongResult(metrics, rundir.path)


def _figures(rundir: RunDir, cfg: LongRunConfig, rec: _Recorder, noise: float,
             metrics: dict[str, Any], started: float) -> list[str]:
    """Figures and report; returns the errors, each also printed as a warning line."""
    from ocgp.experiments.long.figures import write_long_figures

    errors: list[str] = []
    sections: list[Any] = []
    try:
        sections = write_long_figures(rundir, rec.arrays(), noise, cfg.predict_batch)
    except Exception as exc:  # noqa: BLE001 - figures never lose the run
        errors.append(f"figures: {type(exc).__name__}: {exc}")
    try:
        from ocgp.experiments.calibration_figure import calibration_section

        sections.append(calibration_section(rundir, {"object-centric": metrics["calibration"]}))
    except Exception as exc:  # noqa: BLE001
        errors.append(f"calibration.png: {type(exc).__name__}: {exc}")
    try:
        pre = metrics["prequential"]
        write_report(
            rundir, f"Long run: {cfg.objects} bottles, {cfg.steps} steps, gp.kind={cfg.gp.kind}",
            # the report is drawn last: its figures are as they will be recorded, not pending
            metrics={**metrics, "figures": "failed" if errors else "written",
                     **({"figures_error": "; ".join(errors)} if errors else {})},
            sections=sections, seed=cfg.seed,
            run_time_s=time.perf_counter() - started,
            summary=(f"{metrics['observations']} observations; update "
                     f"{_fmt(metrics['update_ms_first_1000'])} -> "
                     f"{_fmt(metrics['update_ms_last_1000'])} ms"
                     f"{' (' + metrics['windows_note'] + ')' if metrics['windows_note'] else ''}"
                     f"; RSS max "
                     f"{_fmt(metrics['rss_mb_max'])} MB; prequential RMSE "
                     f"{_fmt(pre['rmse_deg'])} deg, coverage {_fmt(pre['coverage_2sigma'])}"),
            notices=[f"figure failed: {e}" for e in errors])
    except Exception as exc:  # noqa: BLE001
        errors.append(f"report.html: {type(exc).__name__}: {exc}")
    for error in errors:
        print(f"ocgp: warning: {rundir.path}: {error}", file=sys.stderr)
    return errors


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{value:.3g}"
