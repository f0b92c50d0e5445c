"""Which moments and frames of an episode are shown: the start, the end and always the step
of the largest true tip angle."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError
from ocgp.viz.episode import (
    EpisodeTrace,
    moments,
    pick_frames,
    plot_episode_paths,
    plot_frames,
    plot_tip_timeline,
)


def trace(steps: int, peak: int, n: int = 3) -> EpisodeTrace:
    rows = steps + 1
    ee = np.stack([np.linspace(-0.25, 0.25, rows), np.zeros(rows)], axis=1)
    poses = np.zeros((rows, n, 7))
    poses[..., 6] = 1.0
    poses[..., 1] = (np.arange(n) - n // 2) * 0.092
    tips = np.full((rows, n), 0.01)
    tips[peak, n - 1] = 0.2
    modes = np.array(["start"] + ["explore"] * steps)
    return EpisodeTrace(ee=ee, poses=poses, tips_true=tips, mode=modes,
                        radii=np.full(n, 0.04), kinds=["tipping"] * n,
                        workspace=(-0.3, 0.3, -0.21, 0.21), goal=(0.22, 0.3, -0.21, 0.21),
                        threshold_deg=10.0)


def test_peak_step_is_the_row_of_the_largest_true_tip() -> None:
    assert trace(120, 37).peak_step == 37
    empty = trace(5, 0, n=1)
    object.__setattr__(empty, "tips_true", np.full((6, 1), np.nan))
    assert empty.peak_step is None


@given(n=st.integers(0, 3000), k=st.integers(1, 12), data=st.data())
def test_moments_always_hold_the_peak_start_and_end(n: int, k: int, data) -> None:
    peak = data.draw(st.integers(0, n))
    chosen = moments(n, k, peak)
    assert peak in chosen and chosen[0] == 0 and chosen[-1] == n
    assert chosen == sorted(set(chosen)) and len(chosen) <= k + 2
    assert set(moments(n, k)) - set(chosen) <= set(moments(n, k)) - {0, n}


@given(n=st.integers(1, 400), k=st.integers(1, 12), data=st.data())
def test_pick_frames_always_holds_the_required_frame(n: int, k: int, data) -> None:
    must = data.draw(st.integers(0, n - 1))
    picks = pick_frames(n, k, must)
    assert must in picks and picks[-1] == n - 1 and picks == sorted(set(picks))


def test_out_of_range_peaks_are_refused_by_name() -> None:
    with pytest.raises(InvalidInputError, match="peak step 11"):
        moments(10, 3, 11)
    with pytest.raises(InvalidInputError, match="frame 4"):
        pick_frames(4, 2, 4)


def test_the_path_figure_shows_the_peak_moment() -> None:
    fig = plot_episode_paths(trace(200, 133), 4)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert any(t.startswith("step 133") and "peak: bottle 2" in t for t in titles), titles
    indices = sorted({t.get_text() for ax in fig.axes for t in ax.texts})
    assert indices == ["0", "1", "2"]


def test_the_frame_strip_shows_the_frame_nearest_the_peak() -> None:
    frames = [(s, np.zeros((4, 4, 3), np.uint8)) for s in range(0, 201, 25)]
    fig = plot_frames(frames, k=3, peak_step=130)
    titles = [ax.get_title() for ax in fig.axes]
    assert "step 125 (peak tip)" in titles and titles[-1] == "step 200"


def test_the_timeline_marks_the_peak() -> None:
    fig = plot_tip_timeline(trace(50, 20))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "peak: bottle 2, step 20" in labels


def test_rendered_frames_number_the_bottles_where_they_stand() -> None:
    """``labels[step]`` writes each bottle's index at its pixel; out of view (NaN or off the
    image) it writes nothing."""
    frames = [(0, np.zeros((40, 60, 3), np.uint8)), (5, np.zeros((40, 60, 3), np.uint8))]
    labels = {0: np.array([[10.0, 20.0], [np.nan, 5.0], [30.0, 25.0]]),
              5: np.array([[10.0, 20.0], [70.0, 5.0], [30.0, 25.0]])}
    fig = plot_frames(frames, k=2, labels=labels)
    for ax in fig.axes:
        texts = {t.get_text(): t.get_position() for t in ax.texts}
        assert sorted(texts) == ["0", "2"]
        assert texts["2"] == (30.0, 25.0)


# ---------------------------------------------- what a newcomer needs (issue 21, item 12)
def test_the_mode_strip_is_labelled_and_every_mode_is_visible_on_white() -> None:
    from matplotlib.colors import to_rgb

    from ocgp.viz.episode import MODE_COLORS

    fig = plot_tip_timeline(trace(50, 20))
    strip = fig.axes[1]
    assert "mode" in strip.get_ylabel()
    legend = strip.get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["explore", "start"]
    for name, color in MODE_COLORS.items():
        assert min(to_rgb(color)) < 0.9, name  # "start" was white: invisible
    assert all(patch.get_edgecolor()[3] > 0 for patch in legend.get_patches())


def test_rendered_frames_carry_the_scale_of_the_bottles_colours() -> None:
    frames = [(s, np.zeros((4, 4, 3), np.uint8)) for s in range(0, 101, 25)]
    fig = plot_frames(frames, k=3, red_at_deg=10.0)
    bars = [ax for ax in fig.axes if "tip angle" in ax.get_ylabel()]
    assert len(bars) == 1 and bars[0].get_ylim() == (0.0, 10.0)
    assert len(fig.axes) == 4 + 1  # four frames (k = 3 and the last), one colour bar
    assert len(plot_frames(frames, k=3).axes) == 4  # no angle to scale to: no bar
