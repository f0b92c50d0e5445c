"""Rendered frames of a planning episode for its figures: every few steps, the step of the
largest true tip angle so far, and the last."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocgp.errors import RenderUnavailableError

__all__ = ["SnapshotTaker"]


class SnapshotTaker:
    """Rendered frames every ``every`` steps, at the episode's peak tip and at the last step,
    each step at most once.

    The camera is ``behind`` for the floating end effector and ``side`` for an arm (wide
    enough to show it whole); bottles turn red at the episode's threshold, as in the top
    views. Only the frame of the latest peak is kept (a new, larger peak
    replaces it), so the peak costs at most one extra frame in the figure.
    """

    def __init__(self, episode: Any, every: int = 25) -> None:
        self.episode = episode
        self.frames: list[tuple[int, np.ndarray]] = []
        self.note = ""
        self.every = every
        robot = getattr(getattr(episode, "cfg", None), "robot", "floating")
        self.camera = "behind" if robot == "floating" else "side"
        self.red_at = getattr(episode, "threshold", None)  # bottles red at the threshold
        self._peak = -np.inf
        self._peak_frame: tuple[int, np.ndarray] | None = None
        self.labels: dict[int, np.ndarray] = {}  # step -> (N, 2) pixels of the bottles

    def __call__(self, episode: Any) -> None:
        step = len(episode.rows["ee"]) - 1
        if step % self.every == 0:
            self._render(step)
        tips = episode.rows.get("tips_peak", episode.rows["tips_true"])[-1]
        peak = float(np.max(tips)) if np.size(tips) else -np.inf
        if peak > self._peak:
            self._peak = peak
            if not (self.frames and self.frames[-1][0] == step):
                image = self._image(step)
                if image is not None:
                    self._peak_frame = (step, image)
            else:
                self._peak_frame = None  # this step's regular frame shows it

    def _image(self, step: int) -> np.ndarray | None:
        if self.note:
            return None
        env = self.episode.world.controls  # the experimenter's camera, not the robot's
        try:
            image: np.ndarray = env.render_camera(self.camera, self.red_at)
        except RenderUnavailableError as exc:
            self.note = f"rendered frames skipped: {exc}"
            return None
        if hasattr(env, "object_pixels"):  # where to write the bottles' indices
            self.labels[step] = env.object_pixels(self.camera)
        return image

    def _render(self, step: int) -> None:
        if self.frames and self.frames[-1][0] == step:
            return
        image = self._image(step)
        if image is not None:
            self.frames.append((step, image))

    def final(self) -> None:
        """Render the last step and put the peak's frame among the frames, in step order."""
        self._render(len(self.episode.rows["ee"]) - 1)
        if self._peak_frame is not None and all(s != self._peak_frame[0] for s, _ in self.frames):
            self.frames.append(self._peak_frame)
            self.frames.sort(key=lambda frame: frame[0])
        self._peak_frame = None
