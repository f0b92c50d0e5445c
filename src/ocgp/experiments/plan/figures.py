"""The figures and report of a planning episode, written after its data and metrics.

A figure can never lose or falsify a finished episode: :func:`write_episode_figures` draws
each figure in turn and turns a failure into an entry of the returned error list (and a
section saying so in the report) instead of an exception; the caller records the list as
``figures_error`` in ``metrics.json`` and prints a warning line.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ocgp.geometry import yaw_of
from ocgp.io.rundir import RunDir
from ocgp.viz.episode import (
    EpisodeTrace,
    plot_episode_paths,
    plot_frames,
    plot_tip_timeline,
)
from ocgp.viz.episode import moments as moment_steps

__all__ = ["FigureResult", "MapData", "write_episode_figures"]

MapData = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""``(X, Y, mean, std)`` of the final worst-case maps, all ``(H, W)``, radians."""

Section = tuple[str, Any, str]
FigureResult = tuple[list[Section], list[str]]


def _yaws(trace: EpisodeTrace) -> np.ndarray | None:
    """``(T + 1, N)`` the objects' headings at every row, for outlines (None without)."""
    if trace.outlines is None or trace.poses.shape[1] == 0:
        return None
    return np.asarray(yaw_of(trace.poses), dtype=np.float64)


def mark_arm_contacts(fig: Any, trace: EpisodeTrace, n_moments: int,
                      steps: np.ndarray) -> Any:
    """Mark on each panel of the path figure the end effector's position at every arm-contact
    step up to that panel's moment (the panels are the :func:`~ocgp.viz.episode.moments`)."""
    if len(steps) == 0:
        return fig
    shown = moment_steps(trace.steps, n_moments, trace.peak_step)
    panels = [ax for ax in fig.axes if ax.get_visible()][:len(shown)]
    for ax, t in zip(panels, shown, strict=False):
        upto = steps[steps <= t]
        if len(upto):
            ax.scatter(trace.ee[upto, 0], trace.ee[upto, 1], marker="s", s=14,
                       facecolors="none", edgecolors="magenta", linewidths=0.9, zorder=6,
                       label="arm contact")
            ax.legend(loc="lower left", fontsize=6, frameon=False)
    return fig


def write_episode_figures(rundir: RunDir, trace: EpisodeTrace, *, moments: int,
                          frames: Sequence[tuple[int, np.ndarray]] = (),
                          maps: Callable[[], MapData] | None = None,
                          tips_obs_last: np.ndarray | None = None, beta: float = 2.0,
                          planner: str = "", gif: bool = True,
                          arm_contacts: np.ndarray | None = None,
                          arm_links: np.ndarray | None = None,
                          frame_labels: Mapping[int, np.ndarray] | None = None) -> FigureResult:
    """Draw every figure of the episode into ``rundir``; returns the report's sections and
    one ``"<file>: <error>"`` line per figure that failed. ``arm_contacts (T + 1, N)`` (the
    arm's records) marks, in the path figure, the steps in which a link other than the tool
    touched a bottle; ``arm_links (T + 1, L, 3)`` draws the arm's chain in the animation;
    ``frame_labels[step]`` places the bottles' indices on the rendered frames."""
    from ocgp.viz.animation import topview_frames, write_animation
    from ocgp.viz.maps import plot_worst_case_maps

    n_moments = moments

    sections: list[Section] = []
    errors: list[str] = []

    def attempt(title: str, name: str, caption: str, draw: Callable[[], Any]) -> None:
        try:
            result = draw()
            if result is None:
                return
            if name.endswith(".gif"):
                if write_animation(result, rundir.claim(name), fps=10) is None:
                    raise RuntimeError("the GIF encoder failed (see the warning above)")
            else:
                rundir.save_figure(result, name)
        except Exception as exc:  # noqa: BLE001 - a figure never ends the run
            last = traceback.extract_tb(exc.__traceback__)[-1]
            where = f" at {last.filename.rsplit('/', 1)[-1]}:{last.lineno}" if last else ""
            line = str(exc).splitlines()[0] if str(exc) else ""
            errors.append(f"{name}: {type(exc).__name__}: {line}{where}")
            sections.append((title, None, f"This figure could not be drawn: {errors[-1]}"))
            return
        sections.append((title, name, caption))

    contact_steps = (np.flatnonzero(np.any(arm_contacts, axis=1)) if arm_contacts is not None
                     else np.zeros(0, dtype=int))
    attempt("The episode at several moments", "paths.png",
            "Top view at steps 0..T of the episode: the end-effector path so far, the bottles "
            "then (colour: true tip angle; red ring: above the threshold), the goal region "
            "shaded." + (f" Magenta squares: the {len(contact_steps)} steps in which a link "
                         "of the arm other than the tool touched a bottle."
                         if arm_contacts is not None else ""),
            lambda: mark_arm_contacts(plot_episode_paths(trace, n_moments), trace, n_moments,
                                      contact_steps))
    if frames:
        attempt("Rendered scene", "frames.png",
                "MuJoCo renders during the episode, the step of the largest tip angle among "
                "them; each bottle is coloured by its true tip angle, red at the threshold "
                "(the colour bar).",
                lambda: plot_frames(frames, peak_step=trace.peak_step, labels=frame_labels,
                                    red_at_deg=trace.threshold_deg))
    if maps is not None:
        def draw_maps() -> Any:
            X, Y, mean, std = maps()
            last = trace.tips_true[-1] if tips_obs_last is None else tips_obs_last
            return plot_worst_case_maps(
                (X, Y), mean, std, {**trace.objects_at(len(trace.ee) - 1), "tip": last},
                trace.ee, trace.threshold_deg, trace.goal, trace.workspace, beta=beta,
                title=f"{planner}: worst-case tip angle at the last step")

        attempt("Final worst-case maps", "maps.png",
                "The model's mean and standard deviation of the worst tip angle over "
                "end-effector positions, for the bottles' final poses; inside the solid red "
                "line the upper bound is below the threshold (the safe set).", draw_maps)
    attempt("Tip angles over the episode", "tips.png",
            "True tip angle of every bottle at each step against the threshold (dashed); the "
            "strip below shows the planner's mode at each step.",
            lambda: plot_tip_timeline(trace))
    if gif:
        attempt("Animation", "episode.gif",
                "The whole episode from above, one frame every few steps.",
                lambda: topview_frames(trace.ee, trace.poses[:, :, :2], trace.radii,
                                       trace.tips_true, workspace=trace.workspace,
                                       goal=trace.goal, threshold_deg=trace.threshold_deg,
                                       max_frames=80,
                                       arm_xy=None if arm_links is None
                                       else arm_links[:, :, :2],
                                       object_outlines=trace.outlines,
                                       object_yaw=_yaws(trace)))
    return sections, errors
