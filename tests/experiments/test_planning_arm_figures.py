"""Arm contacts in the path figure: each panel marks the contact steps up to its moment."""

from __future__ import annotations

import numpy as np

from ocgp.experiments.plan.figures import mark_arm_contacts, write_episode_figures
from ocgp.io.rundir import RunDir
from ocgp.viz.episode import EpisodeTrace, moments, plot_episode_paths


def trace(steps: int = 40, n: int = 2) -> EpisodeTrace:
    t = np.arange(steps + 1)
    ee = np.stack([np.linspace(-0.25, 0.25, steps + 1), 0.01 * np.sin(t)], axis=1)
    poses = np.zeros((steps + 1, n, 7))
    poses[..., 6] = 1.0
    poses[..., 1] = np.linspace(-0.1, 0.1, n)
    tips = np.full((steps + 1, n), 0.02)
    return EpisodeTrace(ee=ee, poses=poses, tips_true=tips,
                        mode=np.array(["start"] + ["explore"] * steps), radii=np.full(n, 0.04),
                        kinds=["tipping"] * n, workspace=(-0.3, 0.3, -0.3, 0.3),
                        goal=(0.2, 0.3, -0.3, 0.3), threshold_deg=10.0)


def test_each_panel_marks_the_contacts_so_far():
    tr = trace()
    steps = np.array([3, 4, 30])
    fig = mark_arm_contacts(plot_episode_paths(tr, 3), tr, 3, steps)
    shown = moments(tr.steps, 3, tr.peak_step)
    panels = [ax for ax in fig.axes if ax.get_visible()][:len(shown)]
    for ax, t in zip(panels, shown, strict=True):
        marked = [c for c in ax.collections if c.get_label() == "arm contact"]
        expected = int(np.sum(steps <= t))
        assert (len(marked[0].get_offsets()) if marked else 0) == expected, t


def test_write_figures_with_arm_contacts(tmp_path):
    tr = trace()
    contacts = np.zeros((tr.steps + 1, 2), dtype=bool)
    contacts[[5, 6], 1] = True
    with RunDir(tmp_path / "run") as run:
        sections, errors = write_episode_figures(run, tr, moments=3, gif=False,
                                                 arm_contacts=contacts)
    assert errors == []
    caption = next(c for title, name, c in sections if name == "paths.png")
    assert "the 2 steps in which a link of the arm" in caption
    assert (tmp_path / "run" / "paths.png").is_file()
