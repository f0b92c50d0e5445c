"""The rendered frames of a planning episode: every few steps, the peak tip's step, the last,
from the camera that suits the robot."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from ocgp.errors import RenderUnavailableError
from ocgp.experiments.plan.frames import SnapshotTaker


class _Env:
    def __init__(self, fail: bool = False) -> None:
        self.cameras: list[str] = []
        self.fail = fail

    def render_camera(self, camera: str, red_at: float | None = None) -> np.ndarray:
        assert red_at is None or red_at > 0
        if self.fail:
            raise RenderUnavailableError("no OpenGL here")
        self.cameras.append(camera)
        return np.full((2, 2, 3), len(self.cameras), dtype=np.uint8)


def _run(tips: list[float], robot: str = "floating", every: int = 4,
         fail: bool = False) -> tuple[SnapshotTaker, _Env]:
    env = _Env(fail)
    episode = SimpleNamespace(world=SimpleNamespace(controls=env),
                              cfg=SimpleNamespace(robot=robot),
                              rows={"ee": [np.zeros(2)], "tips_true": [np.zeros(2)]})
    taker = SnapshotTaker(episode, every=every)
    for tip in tips:
        episode.rows["ee"].append(np.zeros(2))
        episode.rows["tips_true"].append(np.array([tip, 0.0]))
        taker(episode)
    taker.final()
    return taker, env


def test_the_peak_step_is_among_the_frames_once_with_the_regular_ones():
    tips = [0.01, 0.02, 0.05, 0.03, 0.02, 0.01, 0.0, 0.0, 0.0, 0.0]  # peak at step 3
    taker, env = _run(tips)
    steps = [s for s, _ in taker.frames]
    assert steps == [3, 4, 8, 10]  # every 4 steps, the peak, the last, in order
    assert set(env.cameras) == {"behind"}


def test_a_later_larger_peak_replaces_the_earlier_one():
    tips = [0.05, 0.0, 0.0, 0.0, 0.0, 0.09, 0.0]  # peaks at 1 then 6
    taker, _ = _run(tips)
    assert [s for s, _ in taker.frames] == [4, 6, 7]


def test_an_arm_is_rendered_from_the_side_camera():
    _, env = _run([0.01, 0.0, 0.0, 0.0], robot="panda")
    assert set(env.cameras) == {"side"}


def test_no_gl_leaves_a_note_and_no_frames():
    taker, _ = _run([0.01, 0.02, 0.0, 0.0, 0.0], fail=True)
    assert taker.frames == [] and "no OpenGL" in taker.note
