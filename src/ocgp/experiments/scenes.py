"""Planning scenes (paper Fig. 4), selectable by name: ``paper``, ``random``, and the harder
families ``crowded`` and ``clutter`` (:mod:`ocgp.experiments.scene_families`).

Both put a row of bottles across a bounded workspace between the start (low x) and the goal
region (``x >= goal_x``); the end effector's hard limits in y reach into the outer bottles, so
it cannot go around the row. The robot knows the bottles' poses and radii (it sees them), not
their mass, centre of mass or friction.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ocgp.errors import InvalidInputError
from ocgp.experiments.planning_scene import PlanningScene
from ocgp.experiments.scene_families import clutter_scene, crowded_scene

__all__ = ["SCENES", "PlanningScene", "make_scene", "paper_scene", "random_scene"]


PAPER_SPACING = 0.092
"""Centre spacing (m) of the paper scene's bottles: a 1.2 cm gap between two 4 cm-radius
bottles, narrower than the 2.4 cm end effector, so no gap can be passed without contact."""


def _jitter(rng: np.random.Generator, value: float, fraction: float) -> float:
    return float(value * rng.uniform(1.0 - fraction, 1.0 + fraction))


def paper_scene(seed: int) -> PlanningScene:
    """Five bottles in a row at x = 0, 9.2 cm apart, between a start at x = -0.25 and the goal.

    The middle bottle, on the straight line from start to goal, is always a tipping bottle;
    of the other four, one to three (drawn per seed) are pushing bottles. Every bottle's mass,
    centre-of-mass height and friction are its preset's scaled by factors in [0.85, 1.15], and
    it stands within 5 mm of its spot with a random yaw. Driving straight at the goal pushes the
    middle bottle head-on and tips it past any threshold below its fall angle; pushing a
    pushing bottle ahead, or squeezing through a gap that a pushed bottle widens, is safe.
    """
    from ocgp.sim import ObjectSpec

    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 11]))
    n_push = int(rng.integers(1, 4))
    pushing = set(rng.choice([0, 1, 3, 4], size=n_push, replace=False).tolist())
    kinds = tuple("pushing" if i in pushing else "tipping" for i in range(5))
    specs = []
    for i, kind in enumerate(kinds):
        base = ObjectSpec.tipping() if kind == "tipping" else ObjectSpec.pushing()
        x, y = rng.uniform(-0.005, 0.005, 2) + (0.0, (i - 2) * PAPER_SPACING)
        specs.append(base.replace(
            mass=_jitter(rng, base.mass, 0.15), com_height=_jitter(rng, base.com_height, 0.15),
            friction=_jitter(rng, base.friction, 0.15), x=float(x), y=float(y),
            yaw=float(rng.uniform(-math.pi, math.pi)), name=f"{kind}{i}",
        ))
    half = 2 * PAPER_SPACING + 0.025
    return PlanningScene(f"paper/{seed}", tuple(specs), (-0.30, 0.30, -half, half),
                         (-0.25, 0.0), 0.22, kinds)


RANDOM_COUNT = (3, 7)
"""Range of the number of bottles in a ``random`` scene (inclusive)."""


def random_scene(seed: int) -> PlanningScene:
    """3 to 7 bottles drawn from :data:`ocgp.sim.objects.RANDOM_RANGES` in a jittered row.

    The row spans the workspace's width with gaps drawn in [0.5, 3] cm between neighbours and
    each bottle within 3 cm of x = 0; the workspace's y limits reach into the outer bottles.
    Scenes in which no safe passage exists are possible and are reported as such.
    """
    from ocgp.sim import ObjectSpec

    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 13]))
    n = int(rng.integers(RANDOM_COUNT[0], RANDOM_COUNT[1] + 1))
    drafts = [ObjectSpec.random(rng) for _ in range(n)]
    gaps = rng.uniform(0.005, 0.03, n - 1)
    row = [0.0]
    for k in range(1, n):
        row.append(row[-1] + drafts[k - 1].radius + gaps[k - 1] + drafts[k].radius)
    ys = np.array(row) - 0.5 * (row[0] + row[-1])
    specs = tuple(
        spec.replace(x=float(rng.uniform(-0.03, 0.03)), y=float(y), name=f"random{i}")
        for i, (spec, y) in enumerate(zip(drafts, ys, strict=True))
    )
    half = float(ys[-1] + 0.5 * drafts[-1].radius)
    return PlanningScene(f"random/{seed}", specs, (-0.30, 0.30, -half, half), (-0.25, 0.0),
                         0.22, tuple("random" for _ in range(n)))


SCENES: dict[str, Callable[[int], PlanningScene]] = {
    "paper": paper_scene, "random": random_scene,
    "crowded": crowded_scene, "clutter": clutter_scene}
"""Every scene by name; the harder families ``crowded`` and ``clutter`` are defined in
:mod:`ocgp.experiments.scene_families`."""


def make_scene(name: str, seed: int) -> PlanningScene:
    """The scene ``name`` (see :data:`SCENES`) drawn for ``seed``."""
    if name not in SCENES:
        raise InvalidInputError(f"scene={name!r} is not a scene; expected one of {sorted(SCENES)}")
    return SCENES[name](seed)
