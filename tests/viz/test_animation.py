"""The episode animation: readable at its own size (>= 800 px wide, text >= 10 pt, a
legend, bottle indices), the step of the largest tip angle always among its frames, and a
GIF that reads back as it was written."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from matplotlib.text import Text

from ocgp.errors import InvalidInputError
from ocgp.viz.animation import (
    GIF_FONT,
    _frame_figure,
    frame_steps,
    topview_frames,
    write_animation,
)
from ocgp.viz.map_inputs import PathSnapshot

WORKSPACE = (-0.3, 0.3, -0.21, 0.21)
GOAL = (0.22, 0.3, -0.21, 0.21)


def episode(rows: int, n: int = 3, peak: int | None = None):
    """A path across the table past ``n`` bottles; bottle 1 tips most at row ``peak``."""
    ee = np.stack([np.linspace(-0.25, 0.25, rows), np.zeros(rows)], axis=1)
    xy = np.tile(np.stack([np.zeros(n), (np.arange(n) - n // 2) * 0.092], axis=1),
                 (rows, 1, 1))
    tips = np.full((rows, n), np.radians(1.0))
    if peak is not None:
        tips[peak, 1] = np.radians(12.0)
    return ee, xy, tips


def test_gif_is_at_least_800_px_wide_and_reads_back(tmp_path: Path) -> None:
    ee, xy, tips = episode(30, peak=17)
    frames = topview_frames(ee, xy, 0.04, tips, workspace=WORKSPACE, goal=GOAL,
                            threshold_deg=10.0, max_frames=6)
    out = write_animation(frames, tmp_path / "episode.gif", fps=10)
    assert out is not None
    back = iio.imread(out, index=None)
    assert back.shape[0] == len(frames) == 6
    assert back.shape[2] >= 800, back.shape
    # one shared palette, no dithering: the frames come back close to what was drawn
    assert np.abs(back[..., :3].astype(int) - np.stack(frames).astype(int)).mean() < 4.0


def test_every_text_is_readable_and_there_is_a_legend() -> None:
    ee, xy, tips = episode(10, peak=4)
    snaps = [PathSnapshot(path=ee[:5], objects=(xy[4], 0.04, tips[4]), title="step 4")]
    fig, ax = _frame_figure(snaps, xy[0], 0.04, WORKSPACE, GOAL, 10.0, True, (9.0, 6.0), 100)
    assert fig.get_figwidth() * fig.dpi >= 800
    assert fig.legends, "the animation has no legend"
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "EE path" in labels and "goal" in labels and "tip > 10 deg" in labels
    fig.canvas.draw()
    texts = [t for t in fig.findobj(Text) if t.get_text().strip() and t.get_visible()]
    assert texts
    small = [(t.get_text(), t.get_fontsize()) for t in texts if t.get_fontsize() < 10.0]
    assert small == [], small
    assert GIF_FONT >= 10.0


def test_bottle_indices_are_drawn_in_the_frames() -> None:
    ee, xy, tips = episode(5, n=4)
    snaps = [PathSnapshot(path=ee, objects=(xy[-1], 0.04, tips[-1]), title="")]
    fig, ax = _frame_figure(snaps, xy[0], 0.04, WORKSPACE, None, None, True, (9.0, 6.0), 100)
    from ocgp.viz.topview import draw_topview, tip_norm_for

    draw_topview(ax, snaps[0], workspace=None, goal=None, tip_norm=tip_norm_for(snaps, None),
                 threshold_deg=None, font_size=GIF_FONT)
    shown = sorted(t.get_text() for t in ax.texts)
    assert shown == ["0", "1", "2", "3"]
    assert all(t.get_fontsize() >= 10.0 for t in ax.texts)


@pytest.mark.parametrize("rows,peak", [(200, 1), (200, 101), (200, 198), (7, 3), (2, 0)])
def test_the_peak_step_is_a_frame(rows: int, peak: int) -> None:
    ee, xy, tips = episode(rows, peak=peak)
    steps = frame_steps(rows, 5, int(np.argmax(tips.max(axis=1))))
    assert peak in steps and steps[0] == 0 and steps[-1] == rows - 1
    frames = topview_frames(ee, xy, 0.04, tips, threshold_deg=10.0, max_frames=5,
                            figsize=(3, 2), dpi=40)
    assert len(frames) == len(steps)


@given(rows=st.integers(1, 500), k=st.integers(1, 100), data=st.data())
def test_frame_steps_keep_start_end_budget_and_peak(rows: int, k: int, data) -> None:
    peak = data.draw(st.integers(0, rows - 1))
    steps = frame_steps(rows, k, peak)
    assert steps == sorted(set(steps)) and peak in steps
    assert steps[-1] == rows - 1 and (steps[0] == 0 or k == 1)
    # the budget holds from three frames on; below it the peak is added to the first and last
    assert len(steps) <= min(rows, k if k >= 3 else k + 1)


def test_frame_steps_refuse_a_peak_outside_the_episode() -> None:
    with pytest.raises(InvalidInputError, match="peak step 9"):
        frame_steps(5, 3, 9)
    with pytest.raises(InvalidInputError, match="max_frames"):
        frame_steps(5, 0)


def test_an_arm_chain_is_drawn_and_checked() -> None:
    """``arm_xy (T, L, 2)`` adds the arm's chain (grey) to each frame and to the legend; a
    wrong shape is one error naming it."""
    ee, xy, tips = episode(6, peak=3)
    arm = np.stack([np.linspace([-0.5, 0.0], e, 5) for e in ee])  # base to the tip
    plain = topview_frames(ee, xy, 0.04, tips, threshold_deg=10.0, max_frames=3,
                           figsize=(3, 2), dpi=40)
    with_arm = topview_frames(ee, xy, 0.04, tips, threshold_deg=10.0, max_frames=3,
                              figsize=(3, 2), dpi=40, arm_xy=arm)
    assert len(with_arm) == len(plain)
    assert any(np.any(a != b) for a, b in zip(with_arm, plain, strict=True))
    with pytest.raises(InvalidInputError, match="arm_xy"):
        topview_frames(ee, xy, 0.04, tips, arm_xy=arm[:-1])
