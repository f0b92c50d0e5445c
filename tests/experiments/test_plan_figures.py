"""The planning episode's figures on synthetic episodes of every length from 0 to 200 steps.

A figure bug once turned a successful episode into a crash whenever the step count was a
multiple of the frame interval (frames were selected by comparing tuples holding images).
These tests run the whole figure code on synthetic traces (no simulator, no model) for every
step count 0..200, with rendered frames taken as the episode takes them (every 25 steps and
at the end), and pin that a failing figure becomes an error entry instead of an exception.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ocgp.experiments.plan.figures import write_episode_figures
from ocgp.io.rundir import RunDir
from ocgp.viz.episode import EpisodeTrace, moments, pick_frames

FRAME_EVERY = 25


def synthetic_trace(steps: int, n: int = 3) -> EpisodeTrace:
    """A made-up episode of ``steps`` steps: a path across the table, bottles that drift and
    tip a little, the planner's modes in turn."""
    rng = np.random.default_rng(steps)
    t = np.arange(steps + 1)
    ee = np.stack([np.linspace(-0.25, 0.25, steps + 1), 0.02 * np.sin(t)], axis=1)
    poses = np.zeros((steps + 1, n, 7))
    poses[..., 6] = 1.0
    poses[..., 0] = np.linspace(-0.1, 0.1, n) + 1e-4 * t[:, None]
    tips = np.abs(rng.normal(0.0, 0.08, (steps + 1, n)))
    modes = np.array(["start"] + [("explore", "exploit", "retreat")[i % 3] for i in range(steps)])
    return EpisodeTrace(ee=ee, poses=poses, tips_true=tips, mode=modes, radii=np.full(n, 0.04),
                        kinds=["tipping", "pushing", "tipping"][:n],
                        workspace=(-0.3, 0.3, -0.3, 0.3), goal=(0.2, 0.3, -0.3, 0.3),
                        threshold_deg=10.0)


def episode_frames(steps: int) -> list[tuple[int, np.ndarray]]:
    """Frames as the episode takes them: every FRAME_EVERY steps, then the last step once."""
    taken = [s for s in range(1, steps + 1) if s % FRAME_EVERY == 0]
    if not taken or taken[-1] != steps:
        taken.append(steps)
    return [(s, np.full((12, 16, 3), s % 255, dtype=np.uint8)) for s in taken]


def _maps() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    X, Y = np.meshgrid(np.linspace(-0.3, 0.3, 13), np.linspace(-0.3, 0.3, 13))
    return X, Y, 0.05 * np.exp(-(X**2 + Y**2) / 0.01), np.full_like(X, 0.02)


@pytest.fixture
def low_dpi(monkeypatch: pytest.MonkeyPatch) -> None:
    """Draw every figure for real, at a resolution that keeps the tests quick."""
    save = RunDir.save_figure
    monkeypatch.setattr(RunDir, "save_figure",
                        lambda self, fig, name, dpi=120, close=True: save(self, fig, name, 10,
                                                                          close))


DRAWN_STEPS = (0, 1, 2, 24, 25, 26, 50, 75, 81, 200)
"""Step counts at which every figure is also rasterised and the animation written (drawing
costs about a second per episode); at every other count the figures are built in full but
not rasterised. The step-dependent parts (which moments, which frames, how many GIF frames)
are chosen while the figures are built."""


@pytest.mark.parametrize("steps", range(201))
def test_every_figure_for_every_step_count(tmp_path, low_dpi, monkeypatch, steps):
    drawn = steps in DRAWN_STEPS
    if not drawn:
        def build_only(self, fig, name, dpi=120, close=True):
            self.claim(name).write_bytes(b"built")
            return self.path / name

        monkeypatch.setattr(RunDir, "save_figure", build_only)
    run = RunDir(tmp_path / "run")
    trace = synthetic_trace(steps)
    sections, errors = write_episode_figures(
        run, trace, moments=4, frames=episode_frames(steps), maps=_maps,
        beta=2.0, planner="synthetic", gif=drawn)
    assert errors == []
    expected = ["paths.png", "frames.png", "maps.png", "tips.png"]
    if drawn:
        expected.append("episode.gif")
        from ocgp.viz.animation import topview_frames

        frames = topview_frames(trace.ee, trace.poses[:, :, :2], trace.radii, trace.tips_true,
                                workspace=trace.workspace, goal=trace.goal, max_frames=80)
        assert 1 <= len(frames) <= min(80, steps + 1)
    assert [s[1] for s in sections] == expected
    for name in expected:
        assert (run.path / name).stat().st_size > 0, name


@given(n=st.integers(0, 400), k=st.integers(1, 12))
def test_pick_frames_spreads_and_ends_with_the_last(n, k):
    picks = pick_frames(n, k)
    assert picks == sorted(set(picks))
    if n == 0:
        assert picks == []
    else:
        assert picks[0] == 0 and picks[-1] == n - 1 and len(picks) <= k + 1
        assert all(0 <= p < n for p in picks)


@given(n=st.integers(0, 5000), k=st.integers(1, 12))
def test_moments_cover_start_and_end(n, k):
    chosen = moments(n, k)
    assert chosen[0] == 0 and chosen[-1] == n and chosen == sorted(set(chosen))
    assert len(chosen) <= k + 1


def test_a_failing_figure_is_an_entry_not_an_exception(tmp_path, low_dpi, monkeypatch):
    import ocgp.experiments.plan.figures as pf

    def broken(trace):
        raise ValueError("The truth value of an array is ambiguous")

    monkeypatch.setattr(pf, "plot_tip_timeline", broken)
    run = RunDir(tmp_path / "run")
    sections, errors = write_episode_figures(run, synthetic_trace(30), moments=3, gif=False)
    assert len(errors) == 1 and errors[0].startswith("tips.png: ValueError: The truth value")
    failed = [s for s in sections if s[1] is None]
    assert len(failed) == 1 and "could not be drawn" in failed[0][2]
    assert (run.path / "paths.png").is_file()  # the others are still drawn


def test_trace_shapes_are_checked():
    good = synthetic_trace(5)
    with pytest.raises(ValueError, match="tips_true has shape"):
        EpisodeTrace(ee=good.ee, poses=good.poses, tips_true=good.tips_true[:, :2],
                     mode=good.mode, radii=good.radii, kinds=good.kinds,
                     workspace=good.workspace, goal=good.goal, threshold_deg=10.0)
