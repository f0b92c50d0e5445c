"""The figure of a planning sweep: success rate, steps above the threshold and steps, per
planner/model pair, from the sweep's summary dict."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from matplotlib.figure import Figure

__all__ = ["plot_sweep_summary"]


def plot_sweep_summary(summary: Mapping[str, Mapping[str, Any]]) -> Figure:
    """Three bar panels per pair: success rate, mean steps above the threshold and mean
    steps; whiskers span the seeds' range (``*_min`` .. ``*_max`` where given)."""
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
