"""The figure of a planning sweep: success rate (with its 95% interval), steps above the
threshold and steps, per table row (a planner/model pair, or a pair at one grid value), from
the sweep's summary records."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from matplotlib.figure import Figure

__all__ = ["plot_sweep_summary"]

_COLORS = ("tab:blue", "tab:orange", "tab:gray", "tab:green", "tab:red", "tab:purple",
           "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def plot_sweep_summary(summary: Mapping[str, Mapping[str, Any]]) -> Figure:
    """Three bar panels, one bar per key of ``summary`` (its label): success rate with the
    ``success_ci95`` interval as whiskers where given, mean steps above the threshold and mean
    steps, whose whiskers span the seeds' range (``*_min`` .. ``*_max`` where given). Bars of
    the same pair (the label's first line) share a colour."""
    labels = list(summary)
    pairs = list(dict.fromkeys(label.split("\n")[0] for label in labels))
    colors = [_COLORS[pairs.index(label.split("\n")[0]) % len(_COLORS)] for label in labels]
    width = max(9.0, 0.45 * len(labels) * 3)
    fig = Figure(figsize=(min(width, 30.0), 3.6))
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
    axes[0].set_title("success rate (95% Wilson interval)" if err else "success rate")
    for ax, key, title in ((axes[1], "violations", "steps above threshold"),
                           (axes[2], "steps", "steps")):
        means = [summary[p][f"{key}_mean"] for p in labels]
        lo = [summary[p][f"{key}_mean"] - summary[p].get(f"{key}_min", summary[p][f"{key}_mean"])
              for p in labels]
        hi = [summary[p][f"{key}_max"] - summary[p][f"{key}_mean"] for p in labels]
        ax.bar(x, means, color=colors, yerr=[lo, hi], capsize=3)
        ax.set_title(title)
    for ax in axes:
        ax.set_xticks(x, labels, fontsize=7 if len(labels) > 4 else 8,
                      rotation=90 if len(labels) > 6 else 0)
    fig.tight_layout()
    return fig
