"""The figure of a planning sweep: success rate (with its 95% interval), steps above the
threshold and steps, per table row (a planner/model pair, or a pair at one grid value), from
the sweep's summary records."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from matplotlib.figure import Figure

from ocgp.viz.common import new_figure

__all__ = ["plot_sweep_summary"]

_COLORS = ("tab:blue", "tab:orange", "tab:gray", "tab:green", "tab:red", "tab:purple",
           "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def _tick_style(labels: list[str], panel_width_in: float) -> tuple[list[str], float, str, int]:
    """The bar labels as drawn, their rotation, alignment and font size: flat when every
    label's longest line fits under its bar; else one line each, slanted just enough that
    neighbours stand apart (35 or 60 degrees, or upright), so no two overlap."""
    import math

    size = 7 if len(labels) > 4 else 8
    longest = max((len(line) for label in labels for line in label.split("\n")), default=0)
    per_bar_pt = 72.0 * panel_width_in / max(len(labels), 1)
    if longest * size * 0.62 <= 0.95 * per_bar_pt:  # about 0.6 em a character
        return labels, 0.0, "center", size
    flat = [label.replace("\n", " ") for label in labels]
    for angle in (35.0, 60.0):
        if per_bar_pt * math.sin(math.radians(angle)) >= 1.5 * size:  # a line and a gap
            return flat, angle, "right", size
    return flat, 90.0, "right", size


def plot_sweep_summary(summary: Mapping[str, Mapping[str, Any]]) -> Figure:
    """Three bar panels, one bar per key of ``summary`` (its label): success rate with the
    ``success_ci95`` interval as whiskers where given, mean steps above the threshold and mean
    steps, whose whiskers span the seeds' range (``*_min`` .. ``*_max`` where given). Bars of
    the same pair (the label's first line) share a colour. Each panel names its quantity on
    its y axis and a line under the panels says what the whiskers are; labels too long to
    stand side by side are slanted."""
    labels = list(summary)
    pairs = list(dict.fromkeys(label.split("\n")[0] for label in labels))
    colors = [_COLORS[pairs.index(label.split("\n")[0]) % len(_COLORS)] for label in labels]
    width = min(max(9.0, 0.45 * len(labels) * 3), 30.0)
    ticks, rotation, align, size = _tick_style(labels, width / 3 - 0.6)
    fig = new_figure(width, 3.8 if rotation == 0 else 4.6)
    axes = fig.subplots(1, 3)
    x = list(range(len(labels)))
    rate = [summary[p]["success"] / summary[p]["episodes"] for p in labels]
    ci = [summary[p].get("success_ci95") for p in labels]
    err = None
    if all(c is not None for c in ci):
        err = [[r - c[0] for r, c in zip(rate, ci, strict=True)],  # type: ignore[index]
               [c[1] - r for r, c in zip(rate, ci, strict=True)]]  # type: ignore[index]
    axes[0].bar(x, rate, color=colors, yerr=err, capsize=3)
    axes[0].set_ylim(0, 1.05)
    axes[0].set_title("success rate", fontsize=10)
    axes[0].set_ylabel("episodes that succeeded (share)", fontsize=9)
    for ax, key, title, ylabel in (
            (axes[1], "violations", "steps above the threshold",
             "mean steps above the threshold"),
            (axes[2], "steps", "episode length", "mean steps per episode")):
        means = [summary[p][f"{key}_mean"] for p in labels]
        lo = [summary[p][f"{key}_mean"] - summary[p].get(f"{key}_min", summary[p][f"{key}_mean"])
              for p in labels]
        hi = [summary[p].get(f"{key}_max", summary[p][f"{key}_mean"]) - summary[p][f"{key}_mean"]
              for p in labels]
        ax.bar(x, means, color=colors, yerr=[lo, hi], capsize=3)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(ylabel, fontsize=9)
    for ax in axes:
        ax.set_xticks(x, ticks, fontsize=size, rotation=rotation, ha=align,
                      rotation_mode="anchor" if rotation else "default")
        ax.tick_params(axis="y", labelsize=8)
    fig.supxlabel(("whiskers: success, its 95% Wilson interval; " if err else "whiskers: ")
                  + "steps, the smallest to the largest over the seeds", fontsize=8)
    return fig
