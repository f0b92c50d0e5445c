"""Success against the safety threshold: one line per model (and other grid value), one panel
per scene family, with the 95% Wilson intervals as error bars."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from matplotlib.figure import Figure

from ocgp.viz.common import new_figure

__all__ = ["plot_success_vs_threshold"]


def _series_name(group: dict[str, Any], key: str) -> str:
    others = [f"{k.rsplit('.', 1)[-1]}={v:g}" if isinstance(v, float)
              else f"{k.rsplit('.', 1)[-1]}={v}"
              for k, v in group["grid"].items() if k != key]
    return " ".join([group["pair"], *others])


def plot_success_vs_threshold(groups: Sequence[dict[str, Any]], key: str) -> Figure:
    """Success rate against ``group["grid"][key]`` (the threshold, deg), a line per pair and
    other grid values, a panel per ``group["scene"]``; error bars from ``success_ci95``.
    ``groups`` are a sweep's summary records (:func:`ocgp.experiments.sweep.report.
    summarise_groups`); those without ``key`` in their grid are left out."""
    mine = [g for g in groups if key in g["grid"]]
    scenes = list(dict.fromkeys(g["scene"] for g in mine)) or ["(none)"]
    fig = new_figure(4.2 * len(scenes) + 1.5, 3.9)
    axes = fig.subplots(1, len(scenes), squeeze=False)[0]
    names = list(dict.fromkeys(_series_name(g, key) for g in mine))
    ticks = sorted({float(g["grid"][key]) for g in mine})
    for ax, scene in zip(axes, scenes, strict=True):
        for i, name in enumerate(names):
            points = sorted((float(g["grid"][key]), g) for g in mine
                            if g["scene"] == scene and _series_name(g, key) == name)
            if not points:
                continue
            xs = [x for x, _ in points]
            rate = [g["success"] / g["episodes"] for _, g in points]
            low = [r - g["success_ci95"][0] for r, (_, g) in zip(rate, points, strict=True)]
            high = [g["success_ci95"][1] - r for r, (_, g) in zip(rate, points, strict=True)]
            shift = (i - (len(names) - 1) / 2) * 0.08  # keep the bars of equal x apart
            ax.errorbar([x + shift for x in xs], rate, yerr=[low, high], marker="o",
                        capsize=3, label=name, color=f"C{i % 10}")
        ax.set_title(f"scene {scene}")
        ax.set_xlabel("threshold (deg)" if "threshold" in key else key)
        if ticks:
            ax.set_xticks(ticks, [f"{t:g}" for t in ticks])  # only the values swept
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("success rate (share of seeds)")
    if names:
        axes[-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5),
                        title="planner/model", title_fontsize=7)
    episodes = sorted({int(g["episodes"]) for g in mine})
    seeds = f"{episodes[0]} seeds" if len(episodes) == 1 else "the seeds"
    fig.suptitle(f"success against {'the threshold' if 'threshold' in key else key}"
                 f" ({key})", fontsize=9)
    fig.supxlabel(f"error bars: 95% Wilson intervals of the success rate over {seeds}; the "
                  "points of one threshold are set slightly apart so that their bars do not "
                  "overlap", fontsize=8)
    return fig
