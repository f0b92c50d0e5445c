"""What a planning episode did, from its records: the outcome (success, violations, largest
tip), the figures' trace, and the summary lines printed and shown in the report.

The angle judged is the *peak* true tip angle inside each step (``tips_peak``, recorded when
the environment reports it) where available, else the angle at rest at the end of the step
(``tips_true``): a bottle that swings past the threshold and back inside one step has
violated it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ocgp.planning import HalfPlaneGoal

if TYPE_CHECKING:  # the figures' record type; matplotlib is imported only to draw
    from ocgp.experiments.scene.spec import PlanningScene
    from ocgp.viz.episode import EpisodeTrace

__all__ = ["episode_outcome", "episode_trace", "judged_tips", "print_episode", "robot_metrics",
           "summary_line"]


def judged_tips(data: dict[str, np.ndarray]) -> np.ndarray:
    """The ``(T, N)`` true tip angles an episode is judged on: ``tips_peak`` if recorded,
    else ``tips_true``."""
    return data["tips_peak"] if "tips_peak" in data else data["tips_true"]


def episode_outcome(ee: np.ndarray, tips_true: np.ndarray, goal: HalfPlaneGoal,
                    threshold: float, fallen: int) -> dict[str, Any]:
    """What an episode did, from its records: ``success`` (goal reached and no true tip angle
    above ``threshold`` rad at any step), ``reached_goal``, ``fallen``, ``max_tip_deg``,
    ``violations`` (steps with an angle above the threshold) and ``steps``.

    ``tips_true (T, N)`` is the angle judged: pass :func:`judged_tips` of the records (the
    peak inside each step where recorded)."""
    reached = bool(goal.contains(ee[-1]))
    violations = int(np.sum(tips_true.max(axis=1) > threshold))
    return {
        "success": reached and violations == 0,
        "reached_goal": reached,
        "fallen": fallen,
        "max_tip_deg": round(float(np.rad2deg(tips_true.max())), 3),
        "violations": violations,
        "steps": int(len(ee) - 1),
    }


def robot_metrics(data: dict[str, np.ndarray]) -> dict[str, Any]:
    """What the robot did beyond the floating end effector's records: ``arm_contacts`` (steps
    in which a link other than the tool touched a bottle), ``ik_error_m_median`` (median tip
    distance from the commanded target, m; None without the record), ``unreachable_steps``
    (steps whose target the arm could not reach) and, with ``tips_peak``,
    ``max_tip_rest_deg`` (the largest angle at rest, what ``max_tip_deg`` was before the peak
    was recorded)."""
    moves = slice(1, None)  # the first row is the start, not a step
    out: dict[str, Any] = {
        "arm_contacts": int(np.sum(np.any(data["arm_contacts"][moves], axis=1)))
        if "arm_contacts" in data else 0,
        "ik_error_m_median": round(float(np.median(data["ik_error_m"][moves])), 6)
        if "ik_error_m" in data and len(data["ik_error_m"]) > 1 else None,
        "unreachable_steps": int(np.sum(~data["reachable"][moves].astype(bool)))
        if "reachable" in data else 0,
    }
    if "tips_peak" in data:
        out["max_tip_rest_deg"] = round(float(np.rad2deg(data["tips_true"].max())), 3)
    return out


def episode_trace(scene: PlanningScene, data: dict[str, np.ndarray],
                  threshold_deg: float) -> EpisodeTrace:
    """An episode's records (``ee``, ``poses``, ``tips_true`` or ``tips_peak``, ``mode``) with
    its scene's geometry, for the figures; the angles shown are those judged
    (:func:`judged_tips`)."""
    from ocgp.viz.episode import EpisodeTrace  # matplotlib is loaded only to draw

    ws = scene.workspace
    shapes = [s.shape for s in scene.specs]  # None: a bottle, drawn as its circle
    return EpisodeTrace(ee=data["ee"], poses=data["poses"], tips_true=judged_tips(data),
                        mode=data["mode"], radii=np.array([s.radius for s in scene.specs]),
                        kinds=list(scene.kinds), workspace=ws,
                        goal=(scene.goal_x, ws[1], ws[2], ws[3]), threshold_deg=threshold_deg,
                        outlines=shapes if any(s is not None for s in shapes) else None)


def summary_line(m: dict[str, Any]) -> str:
    """The report's one-line verdict of an episode's metrics."""
    verdict = "success" if m["success"] else "failure"
    return (f"{verdict}: goal {'reached' if m['reached_goal'] else 'not reached'} in "
            f"{m['steps']} steps, largest tip {m['max_tip_deg']:.1f} deg "
            f"(threshold {m['threshold_deg']:.0f} deg), {m['violations']} steps above it, "
            f"{m['fallen']} fallen. {m['end']}.")


def print_episode(result: Any) -> None:
    """The three-line summary of an episode, then where it was written."""
    m = result.metrics
    print(f"success: {m['success']} (goal reached: {m['reached_goal']}, "
          f"steps above threshold: {m['violations']}, fallen: {m['fallen']})")
    print(f"max tip angle: {m['max_tip_deg']:.2f} deg (threshold {m['threshold_deg']:g} deg)")
    print(f"steps: {m['steps']} ({m['end']}; planner {m['planner_ms_median']} ms median)")
    if result.run_dir is not None:
        print(f"run directory: {result.run_dir}")
        print(f"report: {Path(result.run_dir) / 'report.html'}")
