"""``ocgp report RUN``: (re)write the report of a run directory, finished or not.

The report is rebuilt from what the run left on disk, with its ``status.json`` state at the
top: a run that was interrupted (Ctrl-C, a termination signal, or a kill that left it saying
``running``) or that failed is reported as such. For a planning episode whose figures were
never drawn, the episode figures are drawn from ``steps.jsonl`` (or ``data.npz``) and the
metrics that the steps allow are computed; figures already there are shown as they are.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ocgp.errors import InvalidInputError
from ocgp.experiments.runfiles import config_text, write_report
from ocgp.io.embed import EmbedRefused, read_run_text
from ocgp.io.limits import parse_json
from ocgp.io.rundir import RunDir
from ocgp.io.status import read_status
from ocgp.io.steplog import read_steps
from ocgp.io.versions import describe_versions

__all__ = ["RunReport", "report_run"]

_FIGURES = (
    ("The episode at several moments", "paths.png", "Top view of the run at several moments."),
    ("The probe path", "path.png", "Top view of the probe and re-probe paths."),
    ("Predicted tip angle over end-effector positions", "maps.png",
     "Each model's predicted mean and standard deviation at moments of the run."),
    ("Rendered scene", "frames.png", "MuJoCo's camera during the run."),
    ("Prediction errors", "errors.png", "Each model's error before it learns each point."),
    ("Tip angles over the episode", "tips.png", "True tip angle of every bottle at each step."),
    ("Animation", "episode.gif", "The episode from above."),
    ("Success, violations and steps per pair", "sweep.png", "The sweep's summary."),
)


class RunReport(dict[str, Any]):
    """What :func:`report_run` did: ``report`` (path), ``state``, ``steps`` (or None),
    ``drawn`` (figures drawn now), ``notices``."""


def report_run(path: str | Path) -> RunReport:
    """Write ``report.html`` in the run directory ``path`` and say what state the run is in."""
    run = Path(path)
    status = read_status(run)
    if status is None:
        raise InvalidInputError(f"{run} is not an ocgp run directory (no status.json); "
                                "ocgp report takes a run directory or a model file")
    state = status["state"]
    notices: list[str] = []
    if state != "complete":
        how = ("killed without a chance to record it (the process is gone)"
               if status.get("stale") else status.get("error") or "")
        notices.append(f"This run is {state.upper()}: it did not finish"
                       + (f" ({how})" if how else "") + "; what is shown is what it recorded.")
    config = config_text(run)
    metrics = _read_json(run, "metrics.json", notices)
    steps = _steps(run)
    drawn: list[str] = []
    amend = RunDir.amend(run)
    if steps and "planner" in config and "tips_true" in steps:
        cfg = _plan_config(run)
        if cfg is not None:
            partial = _partial_metrics(cfg, steps)
            if not metrics:
                metrics = {**partial, "note": "computed from the recorded steps"}
            drawn = _draw_missing(amend, cfg, steps, notices)
    if steps and state != "complete":
        notices.append(f"{len(next(iter(steps.values()))) - 1} step(s) recorded.")
    sections = [(title, name, caption) for title, name, caption in _FIGURES
                if (run / name).is_file() or (run / name).is_symlink()]  # a link: a note
    from ocgp.io.embed import EmbedRefused, check_own_file

    for _, name, _ in sections:
        try:
            check_own_file(run, name)
        except EmbedRefused as exc:
            notices.append(f"figure not embedded: {exc}")
    extra = ({"recording": f"episode.rrd (open it with: ocgp view {run})"}
             if (run / "episode.rrd").is_file() else {})
    report = write_report(amend, f"Run {run.name} ({state})", metrics=metrics or {},
                                sections=sections, config_text=config,
                                info={"state": state, "command": status.get("command", ""),
                                      "started": status.get("started", ""),
                                      "ended": status.get("ended") or "-",
                                      "versions": describe_versions(status.get("versions")),
                                      **extra},
                                notices=notices)
    return RunReport(report=report, state=state, drawn=drawn, notices=notices,
                     steps=None if not steps else len(next(iter(steps.values()))) - 1)


def _read_json(run: Path, name: str, notices: list[str]) -> dict[str, Any]:
    """The run's own JSON file ``name`` as a dict; ``{}`` when it is missing or unreadable
    (nested too deep included: :func:`ocgp.io.limits.parse_json`), with a notice when it is
    not the run's own file (:func:`ocgp.io.embed.read_run_text`)."""

    if not (run / name).exists() and not (run / name).is_symlink():
        return {}
    try:
        data = parse_json(read_run_text(run, name), str(run / name))
    except EmbedRefused as exc:
        notices.append(f"{name} not shown: {exc}")
        return {}
    except InvalidInputError:
        return {}
    return data if isinstance(data, dict) else {}


def _steps(run: Path) -> dict[str, np.ndarray]:
    """The run's steps: ``steps.jsonl`` (written as it ran), else ``data.npz``."""
    if (run / "steps.jsonl").is_file():
        return read_steps(run / "steps.jsonl")
    if (run / "data.npz").is_file():
        from ocgp.io.npz import read_npz

        return read_npz(run / "data.npz", "the data of an ocgp run", "run the experiment again")
    return {}


def _plan_config(run: Path) -> Any:
    from ocgp.errors import ConfigError
    from ocgp.experiments.plan.config import PlanConfig
    from ocgp.io.config import load_config

    try:
        cfg = load_config(PlanConfig, run / "config.toml")
    except ConfigError:
        return None  # not a planning run
    if cfg.scene_file is not None and not cfg.scene_file.is_absolute():
        cfg = replace(cfg, scene_file=run / cfg.scene_file)  # the run's own scene.toml
    return cfg


def _partial_metrics(cfg: Any, steps: dict[str, np.ndarray]) -> dict[str, Any]:
    """The metrics of the steps recorded so far (no timing: those were not recorded); a
    bottle counts as fallen if its last recorded angle is past the fall angle."""
    from ocgp.experiments.plan.outcome import episode_outcome, judged_tips, robot_metrics
    from ocgp.experiments.scene.catalog import episode_scene
    from ocgp.planning import HalfPlaneGoal

    scene = episode_scene(cfg)[0]
    tips = steps["tips_true"]
    fallen = int(np.sum(tips[-1] > math.radians(cfg.fall_angle_deg)))
    goal = HalfPlaneGoal(normal=(1.0, 0.0), offset=scene.goal_x)
    return {**episode_outcome(steps["ee"], judged_tips(steps), goal,
                              math.radians(cfg.safe.threshold_deg), fallen),
            **robot_metrics(steps),
            "scene": scene.name, "threshold_deg": cfg.safe.threshold_deg}


def _draw_missing(run: RunDir, cfg: Any, steps: dict[str, np.ndarray],
                  notices: list[str]) -> list[str]:
    """Draw the episode figures that the run did not write (no model, so no maps)."""
    from ocgp.experiments.plan.figures import write_episode_figures
    from ocgp.experiments.plan.outcome import episode_trace
    from ocgp.experiments.scene.catalog import episode_scene

    missing = [n for n in ("paths.png", "tips.png", "episode.gif") if not (run.path / n).is_file()]
    if not missing:
        return []
    trace = episode_trace(episode_scene(cfg)[0], steps, cfg.safe.threshold_deg)
    _, errors = write_episode_figures(run, trace, moments=cfg.moments,
                                      gif="episode.gif" in missing,
                                      arm_contacts=steps.get("arm_contacts"))
    notices.extend(f"figure failed: {e}" for e in errors)
    notices.append("Figures drawn by ocgp report from the recorded steps: "
                   + ", ".join(missing) + " (the model's maps need the live run).")
    return missing
