"""Figures of one planning episode, from plain arrays: paths over time, rendered frames, the
tip-angle timeline.

:class:`EpisodeTrace` is what an episode recorded (end-effector track, object tracks, true
and observed tip angles, planner modes) with the scene's geometry; every figure here takes
only that, so the figure code can be tested on synthetic episodes of any length without a
simulator or a model. :func:`moments` and :func:`pick_frames` choose which steps to show,
by index only (frames hold images: comparing them is not how to select them).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ocgp.errors import InvalidInputError
from ocgp.viz.map_inputs import PathSnapshot
from ocgp.viz.topview import plot_paths_over_time

__all__ = [
    "MODE_COLORS",
    "EpisodeTrace",
    "moments",
    "pick_frames",
    "plot_frames",
    "plot_episode_paths",
    "plot_tip_timeline",
]

MODE_COLORS = {"exploit": "tab:green", "explore": "tab:blue", "retreat": "tab:red",
               "stuck": "black", "done": "tab:gray", "start": "white"}
"""Colour of each planner mode in the timeline strip."""


@dataclass(frozen=True)
class EpisodeTrace:
    """An episode's records; ``T`` steps give ``T + 1`` rows (row 0 is the start).

    Attributes:
        ee: ``(T+1, 2)`` end-effector positions (m).
        poses: ``(T+1, N, 7)`` object poses.
        tips_true: ``(T+1, N)`` true tip angles (rad).
        mode: ``(T+1,)`` planner mode of each step (``"start"`` first).
        radii: ``(N,)`` object base radii (m).
        kinds: the objects' names, ``N`` of them.
        workspace: ``(x_min, x_max, y_min, y_max)`` of the table (m).
        goal: the goal region as a rectangle ``(x_min, x_max, y_min, y_max)`` (m).
        threshold_deg: the tip-angle threshold.
    """

    ee: np.ndarray
    poses: np.ndarray
    tips_true: np.ndarray
    mode: np.ndarray
    radii: np.ndarray
    kinds: Sequence[str]
    workspace: tuple[float, float, float, float]
    goal: tuple[float, float, float, float]
    threshold_deg: float

    def __post_init__(self) -> None:
        rows = len(self.ee)
        n = len(self.radii)
        if rows < 1:
            raise InvalidInputError("an episode trace needs at least its start row")
        shapes = {"ee": (rows, 2), "poses": (rows, n, 7), "tips_true": (rows, n),
                  "mode": (rows,)}
        for name, shape in shapes.items():
            got = np.shape(getattr(self, name))
            if got != shape:
                raise InvalidInputError(f"trace {name} has shape {got}; expected {shape}")
        if len(self.kinds) != n:
            raise InvalidInputError(f"trace has {len(self.kinds)} kinds for {n} objects")

    @property
    def steps(self) -> int:
        """Number of steps ``T``."""
        return len(self.ee) - 1


def moments(n_steps: int, k: int) -> list[int]:
    """``k`` evenly spread steps of an ``n_steps`` episode, with step 0, sorted and unique."""
    if n_steps < 0 or k < 1:
        raise InvalidInputError(f"moments({n_steps}, {k}): need n_steps >= 0 and k >= 1")
    return sorted({int(round(n_steps * j / k)) for j in range(1, k + 1)} | {0})


def pick_frames(n_frames: int, k: int = 5) -> list[int]:
    """Indices of at most ``k`` frames spread over ``n_frames``, plus the last one, sorted and
    unique (so the final frame is always shown and never twice)."""
    if n_frames <= 0:
        return []
    stride = max(1, n_frames // k)
    picks = set(range(0, n_frames, stride)[:k]) | {n_frames - 1}
    return sorted(picks)


def plot_episode_paths(trace: EpisodeTrace, k: int) -> Figure:
    """Top views at ``k`` moments: path so far, bottles coloured by true tip angle."""
    n = trace.steps
    snaps = [PathSnapshot(path=trace.ee[: t + 1],
                          objects={"xy": trace.poses[t][:, :2], "radius": trace.radii,
                                   "tip": trace.tips_true[t]},
                          title=f"step {t} ({t / max(n, 1):.0%})")
             for t in moments(n, k)]
    return plot_paths_over_time(snaps, workspace=trace.workspace, goal=trace.goal,
                                threshold_deg=trace.threshold_deg)


def plot_frames(frames: Sequence[tuple[int, np.ndarray]], k: int = 5) -> Figure:
    """A strip of rendered frames ``(step, image)``: at most ``k`` spread over the episode,
    and the last one."""
    if not frames:
        raise InvalidInputError("no frames to show")
    picks = [frames[i] for i in pick_frames(len(frames), k)]
    fig = Figure(figsize=(3.0 * len(picks), 2.5))
    for j, (step, image) in enumerate(picks):
        ax = fig.add_subplot(1, len(picks), j + 1)
        ax.imshow(image)
        ax.set_title(f"step {step}", fontsize=9)
        ax.axis("off")
    fig.tight_layout()
    return fig


def plot_tip_timeline(trace: EpisodeTrace) -> Figure:
    """True tip angle of every object at each step against the threshold, with a strip of
    the planner's mode below."""
    tips = np.rad2deg(trace.tips_true)
    fig = Figure(figsize=(9, 3.6))
    ax, strip = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [5, 1]})
    steps = np.arange(tips.shape[0])
    for i, name in enumerate(trace.kinds):
        ax.plot(steps, tips[:, i], lw=1.0, label=f"{i}: {name}")
    ax.axhline(trace.threshold_deg, color="tab:red", ls="--", lw=1, label="threshold")
    ax.set_ylabel("true tip angle (deg)")
    ax.legend(fontsize=7, ncol=3, loc="upper left")
    modes = [str(m) for m in trace.mode]
    colors = [MODE_COLORS.get(m, "0.5") for m in modes]
    strip.bar(steps, np.ones_like(steps), width=1.0, color=colors)
    strip.set_yticks([])
    strip.set_xlabel("step")
    strip.legend(handles=[Patch(color=c, label=m) for m, c in MODE_COLORS.items()
                          if m in modes], fontsize=7, ncol=5, loc="upper center",
                 bbox_to_anchor=(0.5, -0.9))
    fig.tight_layout()
    return fig
