"""The scripted pusher of ``ocgp experiment long``: endless pushes into bottles that are put back
whenever they fall or leave the table.

A stroke picks a standing bottle at random, puts the end effector (lifted, so it records
nothing on the way) 3 cm outside it on a random side, and pushes towards the bottle's axis,
offset sideways by up to 0.7 of its radius, in steps of ``step`` metres, up to ``depth`` past
the first contact: a mix of gentle touches, tips and falls, at every side of every bottle.
After each step, every bottle that fell or left the workspace is put back upright at a new
random pose clear of the others and of the end effector (:meth:`Pusher.put_back`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from ocgp.errors import InvalidInputError, SimulationError

__all__ = ["Pusher"]

_TRIES = 200  # random spots tried before a placement is given up
_MARGIN = 0.06  # bottles are put back at least this far inside the workspace (m)


class Pusher:
    """Strokes into the bottles of ``world`` (a :class:`ocgp.world.sim_world.SimWorld`): it
    aims at the bottles where the robot perceives them (the world's latest observation) and,
    as the experimenter, lifts the end effector to a stroke's start and puts fallen bottles
    back (the world's controls).

    Args:
        world: the world, already reset.
        rng: every random choice of the pusher.
        step: length of one push step (m), at most the environment's ``max_step``.
        depth: the largest push past first contact (m).
    """

    def __init__(self, world: Any, rng: np.random.Generator, step: float, depth: float) -> None:
        self.world = world
        self.described = world.description
        self.rng = rng
        self.step = min(float(step), float(self.described.max_step))
        self.depth = float(depth)
        self.resets = 0

    def strokes(self) -> Iterator[np.ndarray]:
        """Moves ``(dx, dy)`` (m) of one stroke after another, forever (the caller stops)."""
        while True:
            direction, steps = self._start_stroke()
            for _ in range(steps):
                yield direction * self.step

    def _start_stroke(self) -> tuple[np.ndarray, int]:
        """Put the end effector at the start of a new stroke; its direction and step count."""
        described = self.described
        poses = self.world.latest.object_poses
        radii = described.object_radii
        ws = described.workspace
        for _ in range(_TRIES):
            i = int(self.rng.integers(len(radii)))
            angle = self.rng.uniform(-math.pi, math.pi)
            outward = np.array([math.cos(angle), math.sin(angle)])
            side = np.array([-outward[1], outward[0]])
            offset = self.rng.uniform(-0.7, 0.7) * float(radii[i])
            gap = float(radii[i]) + described.ee_radius + 0.03
            start = poses[i, :2] + gap * outward + offset * side
            if not ws.contains(start):
                continue
            try:
                self.world.controls.place_ee(float(start[0]), float(start[1]))
            except InvalidInputError:
                continue  # inside another bottle: another side or bottle
            reach = 0.03 + self.rng.uniform(0.0, self.depth)
            return -outward, max(1, int(math.ceil(reach / self.step)))
        raise SimulationError("the pusher found no free start for a stroke in "
                              f"{_TRIES} tries; use fewer --objects")

    def put_back(self, truth: Any) -> list[int]:
        """Put every bottle that fell or left the workspace back at a new random pose;
        returns their indices. ``truth``: the world's :class:`~ocgp.world.base.Truth` (the
        experimenter sees which bottles truly fell)."""
        ws = self.described.workspace
        poses = truth.object_poses
        inside = ((poses[:, 0] > ws.x_min) & (poses[:, 0] < ws.x_max)
                  & (poses[:, 1] > ws.y_min) & (poses[:, 1] < ws.y_max))
        gone = np.flatnonzero(np.asarray(truth.fallen)
                              | np.asarray(truth.extras["off_table"]) | ~inside)
        for i in gone:
            self._place(int(i))
        self.resets += int(gone.size)
        return [int(i) for i in gone]

    def _place(self, i: int) -> None:
        ws = self.described.workspace
        for _ in range(_TRIES):
            x = self.rng.uniform(ws.x_min + _MARGIN, ws.x_max - _MARGIN)
            y = self.rng.uniform(ws.y_min + _MARGIN, ws.y_max - _MARGIN)
            try:
                self.world.controls.place_object(
                    i, float(x), float(y), float(self.rng.uniform(-math.pi, math.pi)))
                return
            except InvalidInputError:
                continue
        raise SimulationError(f"no free spot to put bottle {i} back in {_TRIES} tries; use "
                              "fewer --objects")
