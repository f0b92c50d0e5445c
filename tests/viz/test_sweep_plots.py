"""The sweep figures show what the summary says: bars with Wilson whiskers, and success
against the threshold per model with the intervals as error bars."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocgp.viz.sweep import plot_sweep_summary
from ocgp.viz.sweep_threshold import plot_success_vs_threshold


def _group(scene: str, pair: str, t: float, k: int, n: int = 10) -> dict[str, Any]:
    return {"scene": scene, "pair": pair, "grid": {"safe.threshold_deg": t}, "episodes": n,
            "success": k, "success_ci95": [max(0.0, k / n - 0.2), min(1.0, k / n + 0.1)],
            "violations_mean": 1.0, "violations_min": 0, "violations_max": 2,
            "steps_mean": 50.0, "steps_min": 40, "steps_max": 60}


GROUPS = [_group(s, p, t, k) for s in ("paper", "crowded")
          for p, base in (("safe/oc", 6), ("safe/fs", 2)) for t, k in ((10.0, base + 3),
                                                                         (5.0, base))]


def test_threshold_plot_has_a_panel_per_scene_and_a_line_per_model() -> None:
    fig = plot_success_vs_threshold(GROUPS, "safe.threshold_deg")
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["scene paper", "scene crowded"]
    for ax in axes:
        series = {c.get_label(): c for c in ax.containers}  # one errorbar per model
        assert list(series) == ["safe/oc", "safe/fs"]
        for name, rates, lows in (("safe/oc", [0.6, 0.9], [0.4, 0.7]),
                                  ("safe/fs", [0.2, 0.5], [0.0, 0.3])):
            line, _, (bars,) = series[name].lines
            assert np.allclose(line.get_ydata(), rates)  # x sorted: 5 then 10 deg
            assert np.allclose(np.asarray(line.get_xdata(), dtype=float), [5.0, 10.0], atol=0.1)
            # the error bars span the Wilson intervals of the summary
            segments = bars.get_segments()
            assert np.allclose([seg[0][1] for seg in segments], lows)
            assert np.allclose([seg[1][1] for seg in segments], [r + 0.1 for r in rates])


def test_summary_bars_carry_the_intervals() -> None:
    summary = {f"{g['pair']}\n{g['scene']} t={g['grid']['safe.threshold_deg']:g}": g
               for g in GROUPS}
    fig = plot_sweep_summary(summary)
    rate = fig.axes[0]
    heights = [p.get_height() for p in rate.patches]
    assert np.allclose(heights, [g["success"] / g["episodes"] for g in GROUPS])
    segments = [seg for c in rate.collections for seg in c.get_segments()]
    assert len(segments) == len(GROUPS)
    assert np.allclose([s[1][1] for s in segments], [g["success_ci95"][1] for g in GROUPS])


def _overlapping_tick_labels(fig) -> int:
    """How many neighbouring x tick labels of any panel overlap once drawn: flat labels by
    their boxes, slanted ones (one line each) by the distance between their baselines."""
    import math

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    count = 0
    for ax in fig.axes:
        texts = [t for t in ax.get_xticklabels() if t.get_text()]
        boxes = [t.get_window_extent(renderer) for t in texts]
        for (a, b), text in zip(zip(boxes, boxes[1:], strict=False), texts, strict=False):
            angle = text.get_rotation()
            if angle == 0:
                count += int(a.x1 > b.x0 + 1)
            else:
                assert "\n" not in text.get_text()  # slanted labels are one line
                height = text.get_fontsize() * fig.dpi / 72.0
                count += int((b.x1 - a.x1) * math.sin(math.radians(angle)) < height)
    return count


def test_summary_bars_are_labelled_and_explained_without_overlapping_text() -> None:
    """Issue 21, item 12: pair labels ran into each other, no y axis said what it counts
    and nothing said what the whiskers were."""
    pairs = ["safe/oc", "safe/fs", "straight", "safe/fs_gated", "safe/oc_plain"]
    summary = {p: _group("paper", p, 10.0, 5) for p in pairs}
    fig = plot_sweep_summary(summary)
    assert _overlapping_tick_labels(fig) == 0
    assert all(ax.get_ylabel() for ax in fig.axes)
    caption = fig.get_supxlabel()
    assert "95% Wilson interval" in caption and "over the seeds" in caption
    many = {f"{g['pair']}\n{g['scene']} threshold_deg={g['grid']['safe.threshold_deg']:g}": g
            for g in GROUPS}
    assert _overlapping_tick_labels(plot_sweep_summary(many)) == 0


def test_threshold_plot_explains_its_error_bars_and_ticks_only_the_swept_values() -> None:
    fig = plot_success_vs_threshold(GROUPS, "safe.threshold_deg")
    assert "95% Wilson" in fig.get_supxlabel() and "10 seeds" in fig.get_supxlabel()
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["5", "10"]
