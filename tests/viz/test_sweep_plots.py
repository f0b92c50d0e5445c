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
