"""The type of a planning scene (bottles, workspace, start and goal of one episode) and of a
scene family (a generator of scenes from a seed, registered by name).

Its own module so that the scene generators (:mod:`ocgp.experiments.scene.catalog`: ``paper``,
``random``; :mod:`ocgp.experiments.scene.families`: ``crowded``, ``clutter``; a scene file,
:mod:`ocgp.experiments.scene.file`) and the records that describe a scene all import it from
beneath them, and none imports another to reach it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["PlanningScene", "SceneFamily"]


@dataclass(frozen=True)
class PlanningScene:
    """Bottles, workspace, start and goal of one planning episode.

    Attributes:
        name: the scene's name and seed, e.g. ``"paper/3"``.
        specs: the bottles (:class:`ocgp.sim.ObjectSpec`), in environment order.
        workspace: end-effector bounds ``(x_min, x_max, y_min, y_max)`` (m).
        start_xy: where the end effector starts (m).
        goal_x: the goal region is the part of the workspace with ``x >= goal_x`` (m).
        kinds: ``"tipping"``, ``"pushing"`` or ``"random"`` per bottle (for reports only; the
            planner is not told).
    """

    name: str
    specs: tuple
    workspace: tuple[float, float, float, float]
    start_xy: tuple[float, float]
    goal_x: float
    kinds: tuple[str, ...]

    @property
    def description(self) -> str:
        return f"{self.name}: {len(self.specs)} bottles ({', '.join(self.kinds)})"


@dataclass(frozen=True)
class SceneFamily:
    """A registered scene family (:data:`ocgp.experiments.scene.catalog.SCENE_FAMILIES`):
    ``draw(seed)`` gives the family's scene of that seed, the same every time;
    ``help`` is its one line in ``--help``."""

    draw: Callable[[int], PlanningScene]
    help: str
