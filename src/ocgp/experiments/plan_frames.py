"""Rendered frames of a planning episode for its figures: every few steps and the last."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocgp.errors import RenderUnavailableError

__all__ = ["SnapshotTaker"]


class SnapshotTaker:
    """Rendered frames every ``every`` steps and at the last step, each step at most once."""

    def __init__(self, episode: Any, every: int = 25) -> None:
        self.episode = episode
        self.frames: list[tuple[int, np.ndarray]] = []
        self.note = ""
        self.every = every

    def __call__(self, episode: Any) -> None:
        step = len(episode.rows["ee"]) - 1
        if step % self.every == 0:
            self._render(step)

    def _render(self, step: int) -> None:
        if self.note or (self.frames and self.frames[-1][0] == step):
            return
        try:
            self.frames.append((step, self.episode.env.render_camera("behind")))
        except RenderUnavailableError as exc:
            self.note = f"rendered frames skipped: {exc}"

    def final(self) -> None:
        self._render(len(self.episode.rows["ee"]) - 1)
