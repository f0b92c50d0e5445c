"""Figures of one planning episode, from plain arrays: paths over time, rendered frames, the
tip-angle timeline.

:class:`EpisodeTrace` is what an episode recorded (end-effector track, object tracks, true
and observed tip angles, planner modes) with the scene's geometry; every figure here takes
only that, so the figure code can be tested on synthetic episodes of any length without a
simulator or a model. :func:`moments` and :func:`pick_frames` choose which steps to show,
by index only (frames hold images: comparing them is not how to select them); the step of
the largest true tip angle (:attr:`EpisodeTrace.peak_step`) is always among them, since it
is the moment a reader looks for first.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib import patheffects
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ocgp.errors import InvalidInputError
from ocgp.geometry import yaw_of
from ocgp.viz.common import add_tip_colorbar, new_figure
from ocgp.viz.map_inputs import PathSnapshot
from ocgp.viz.topview import plot_paths_over_time

__all__ = [
    "MODE_COLORS",
    "EpisodeTrace",
    "include_step",
    "moments",
    "pick_frames",
    "plot_frames",
    "plot_episode_paths",
    "plot_tip_timeline",
]

MODE_COLORS = {"exploit": "tab:green", "explore": "tab:blue", "retreat": "tab:red",
               "stuck": "black", "done": "tab:gray", "start": "#d9d9d9"}
"""Colour of each planner mode in the timeline strip (every one visible on white: the start
row is light grey, outlined in the legend)."""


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
        outlines: the objects' bases seen from above in their own frames, ``N`` entries of
            :data:`ocgp.viz.common.Outline` (a ``(k, 2)`` polygon, or None for a cylinder:
            :func:`ocgp.viz.common.shape_outlines`), drawn turned by each pose's yaw; None
            (default): every object is a cylinder of its radius.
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
    outlines: Sequence[np.ndarray | None] | None = None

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
        if self.outlines is not None and len(self.outlines) != n:
            raise InvalidInputError(f"trace has {len(self.outlines)} outlines for {n} objects")

    def objects_at(self, t: int) -> dict[str, object]:
        """The objects at row ``t`` as :class:`ocgp.viz.common.ObjectCircles` takes them:
        centres, radii, true tips, and with :attr:`outlines` those and the poses' yaws."""
        out: dict[str, object] = {"xy": self.poses[t][:, :2], "radius": self.radii,
                                  "tip": self.tips_true[t]}
        if self.outlines is not None:
            out["outlines"] = self.outlines
            out["yaw"] = yaw_of(self.poses[t]) if len(self.radii) else np.zeros(0)
        return out

    @property
    def steps(self) -> int:
        """Number of steps ``T``."""
        return len(self.ee) - 1

    @property
    def peak_step(self) -> int | None:
        """The row of the largest true tip angle of any object (the first such row), or
        ``None`` for a scene without objects or with no finite angle."""
        tips = np.asarray(self.tips_true, dtype=np.float64)
        if tips.size == 0 or not np.isfinite(tips).any():
            return None
        return int(np.nanargmax(np.nanmax(tips, axis=1, initial=-np.inf)))


def include_step(chosen: list[int], step: int | None, keep: int = 2) -> list[int]:
    """``chosen`` (sorted, unique) with ``step`` in it: it replaces the nearest entry other
    than the first and the last ``keep - 1`` (so the start and the end stay), or is added
    when there is no such entry."""
    if step is None or step in chosen:
        return chosen
    inner = chosen[1:len(chosen) - (keep - 1)] if len(chosen) > keep else []
    out = list(chosen)
    if inner:
        out.remove(min(inner, key=lambda t: abs(t - step)))
    return sorted([*out, step])


def moments(n_steps: int, k: int, peak: int | None = None) -> list[int]:
    """``k`` evenly spread steps of an ``n_steps`` episode, with step 0, sorted and unique;
    with ``peak`` (a step in ``0..n_steps``), that step too, in place of the nearest inner
    moment."""
    if n_steps < 0 or k < 1:
        raise InvalidInputError(f"moments({n_steps}, {k}): need n_steps >= 0 and k >= 1")
    if peak is not None and not 0 <= peak <= n_steps:
        raise InvalidInputError(f"moments: peak step {peak} is outside 0..{n_steps}")
    chosen = sorted({int(round(n_steps * j / k)) for j in range(1, k + 1)} | {0})
    return include_step(chosen, peak)


def pick_frames(n_frames: int, k: int = 5, must: int | None = None) -> list[int]:
    """Indices of at most ``k`` frames spread over ``n_frames``, plus the last one, sorted and
    unique (so the final frame is always shown and never twice); with ``must`` (an index in
    ``0..n_frames - 1``), that frame too, in place of the nearest inner pick."""
    if n_frames <= 0:
        return []
    if must is not None and not 0 <= must < n_frames:
        raise InvalidInputError(f"pick_frames: frame {must} is outside 0..{n_frames - 1}")
    stride = max(1, n_frames // k)
    picks = sorted(set(range(0, n_frames, stride)[:k]) | {n_frames - 1})
    return include_step(picks, must)


def plot_episode_paths(trace: EpisodeTrace, k: int) -> Figure:
    """Top views at ``k`` moments and at the peak tip: path so far, bottles coloured by true
    tip angle and labelled with their index."""
    n = trace.steps
    peak = trace.peak_step

    def title(t: int) -> str:
        text = f"step {t} ({t / max(n, 1):.0%})"
        if t == peak:
            i = int(np.argmax(trace.tips_true[t]))
            text += f"\npeak: bottle {i} at {np.degrees(trace.tips_true[t][i]):.1f} deg"
        return text

    snaps = [PathSnapshot(path=trace.ee[: t + 1],
                          objects=trace.objects_at(t),
                          title=title(t))
             for t in moments(n, k, peak)]
    return plot_paths_over_time(snaps, workspace=trace.workspace, goal=trace.goal,
                                threshold_deg=trace.threshold_deg)


def plot_frames(frames: Sequence[tuple[int, np.ndarray]], k: int = 5,
                peak_step: int | None = None,
                labels: Mapping[int, np.ndarray] | None = None,
                red_at_deg: float | None = None) -> Figure:
    """A strip of rendered frames ``(step, image)``: at most ``k`` spread over the episode,
    the last one, and with ``peak_step`` the frame nearest to it (titled as such).
    ``labels[step]`` (``(N, 2)`` pixel columns and rows, NaN when not in view) writes each
    bottle's index on it, as the top views number them. With ``red_at_deg`` (the angle at
    which the renderer draws a bottle red: the threshold) a colour bar says what the
    bottles' colours mean."""
    if not frames:
        raise InvalidInputError("no frames to show")
    nearest = None
    if peak_step is not None:
        nearest = int(np.argmin([abs(int(step) - peak_step) for step, _ in frames]))
    picks = [frames[i] for i in pick_frames(len(frames), k, nearest)]
    fig = new_figure(3.2 * len(picks) + (0.9 if red_at_deg is not None else 0.0), 2.8)
    axes = fig.subplots(1, len(picks), squeeze=False)[0]
    for j, (step, image) in enumerate(picks):
        ax = axes[j]
        ax.imshow(image)
        where = None if labels is None else labels.get(int(step))
        if where is not None:
            h, w = image.shape[:2]
            for i, (u, v) in enumerate(np.asarray(where, dtype=np.float64)):
                if np.isfinite(u) and np.isfinite(v) and 0 <= u < w and 0 <= v < h:
                    ax.text(u, v, str(i), ha="center", va="center", fontsize=9,
                            fontweight="bold", color="white",
                            path_effects=[patheffects.withStroke(linewidth=2,
                                                                 foreground="black")])
        near_peak = nearest is not None and step == frames[nearest][0]
        ax.set_title(f"step {step}" + (" (peak tip)" if near_peak else ""), fontsize=10)
        ax.axis("off")
    if red_at_deg is not None:
        add_tip_colorbar(fig, list(axes), red_at_deg)
    return fig


def plot_tip_timeline(trace: EpisodeTrace) -> Figure:
    """True tip angle of every object at each step against the threshold, the peak marked,
    with a strip of the planner's mode below (labelled, its legend beside it)."""
    tips = np.rad2deg(trace.tips_true)
    fig = Figure(figsize=(10, 4.2))
    ax, strip = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [5, 1]})
    steps = np.arange(tips.shape[0])
    for i, name in enumerate(trace.kinds):
        ax.plot(steps, tips[:, i], lw=1.2, label=f"{i}: {name}")
    ax.axhline(trace.threshold_deg, color="tab:red", ls="--", lw=1, label="threshold")
    peak = trace.peak_step
    if peak is not None:
        i = int(np.nanargmax(tips[peak]))
        ax.plot([peak], [tips[peak, i]], marker="v", color="black", linestyle="none",
                markersize=8, label=f"peak: bottle {i}, step {peak}")
    ax.set_ylabel("true tip angle (deg)", fontsize=10)
    ax.tick_params(labelsize=9)
    ax.legend(fontsize=9, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    modes = [str(m) for m in trace.mode]
    colors = [MODE_COLORS.get(m, "0.5") for m in modes]
    strip.bar(steps, np.ones_like(steps), width=1.0, color=colors)
    strip.set_yticks([])
    strip.set_ylabel("planner\nmode", fontsize=9, rotation=0, ha="right", va="center")
    strip.tick_params(labelsize=9)
    strip.set_xlabel("step", fontsize=10)
    strip.legend(handles=[Patch(facecolor=c, edgecolor="0.3", linewidth=0.6, label=m)
                          for m, c in MODE_COLORS.items() if m in modes],
                 title="planner mode of each step", title_fontsize=8, fontsize=9,
                 loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    fig.tight_layout()
    return fig
