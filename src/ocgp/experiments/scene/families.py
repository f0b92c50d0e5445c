"""Harder planning scene families (``crowded``, ``clutter``) and per-seed bottle variation.

Every bottle of these families, and of the open-loop experiments, is a preset (the paper's
tipping or pushing bottle, :class:`ocgp.sim.ObjectSpec`) with its physical parameters drawn per
seed from :data:`PRESET_SPREAD` (:func:`vary_preset`): mass, centre-of-mass height and friction
within +/- 15 %, radius within +/- 10 %. Over those ranges a tipping bottle still tips and a
pushing bottle still slides when pushed at the end-effector height (friction against
``radius / 0.12 m``: tipping >= 0.765 > 0.367, pushing <= 0.173 < 0.30), so each bottle's kind
stays what its name says.

Families (each scene reproducible from its seed; none is tuned to particular seeds):

- ``crowded``: two rows of 5 or 6 bottles across the whole workspace width, the second row
  offset by half a pitch; every gap narrower than the end effector (0.4 to 2.0 cm against its
  2.4 cm), and the workspace's y limits reach into the outer bottles, so no passage exists
  without moving a bottle; each row has one to three pushing bottles (the only ones that can
  be moved ahead without tipping) and the bottle of each row nearest the straight line from
  the start is a tipping one.
- ``clutter``: 8 to 12 bottles scattered between the start and the goal, no two closer than
  0.5 cm (surface to surface), each tipping or pushing with equal odds except the first, a
  tipping bottle on the straight line from the start; passages around bottles may exist.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ocgp.errors import SimulationError
from ocgp.experiments.scene.spec import PlanningScene

__all__ = ["CLUTTER_COUNT", "CROWDED_GAP", "CROWDED_ROW", "EE_RADIUS", "PRESET_SPREAD",
           "clutter_scene", "crowded_scene", "vary_preset"]

PRESET_SPREAD: dict[str, float] = {"mass": 0.15, "com_height": 0.15, "friction": 0.15,
                                   "radius": 0.10}
"""Relative half-width of the uniform factor each preset parameter is scaled by per seed."""

EE_RADIUS = 0.012
"""The end effector's radius (m), :class:`ocgp.sim.SceneConfig`'s default."""

CROWDED_ROW = (5, 6)
"""Bottles per row of a ``crowded`` scene (inclusive range)."""
CROWDED_GAP = (0.004, 0.020)
"""Gap (m) between neighbouring bottles of a ``crowded`` row: below the end effector's 2.4 cm."""
CROWDED_ROWS_X = (-0.07, 0.07)
"""x (m) of the two rows of a ``crowded`` scene."""
CLUTTER_COUNT = (8, 12)
"""Number of bottles of a ``clutter`` scene (inclusive range)."""
CLUTTER_REGION = (-0.12, 0.14, -0.20, 0.20)
"""Where the centres of a ``clutter`` scene's bottles lie: ``(x_min, x_max, y_min, y_max)`` (m)."""
CLUTTER_MIN_GAP = 0.005
"""Smallest surface-to-surface distance (m) between two ``clutter`` bottles."""


def vary_preset(kind: str, rng: np.random.Generator, **placement: Any) -> Any:
    """The ``kind`` preset (``"tipping"`` or ``"pushing"``) with mass, centre-of-mass height,
    friction and radius each scaled by a factor drawn uniformly in ``1 +/- PRESET_SPREAD[key]``
    (in that order), then set by ``placement`` (``x``, ``y``, ``yaw``, ``name``; a parameter
    given there replaces its draw, which is still made so the draws stay in order)."""
    from ocgp.sim import ObjectSpec

    base = getattr(ObjectSpec, kind)()
    scaled = {key: float(getattr(base, key) * rng.uniform(1.0 - s, 1.0 + s))
              for key, s in PRESET_SPREAD.items()}
    return base.replace(**{**scaled, **placement})


def _row(rng: np.random.Generator, x: float, n: int, prefix: str,
         offset: float) -> tuple[list[Any], list[str], float]:
    """One row of ``n`` bottles at ``x``, centred on ``y = offset``, 1-3 of them pushing but
    never the one nearest the straight line ``y = 0``; returns the bottles, their kinds and
    the half width from the row's centre to its outer bottles' axes."""
    s = PRESET_SPREAD["radius"]
    radii = 0.04 * rng.uniform(1.0 - s, 1.0 + s, n)
    gaps = rng.uniform(*CROWDED_GAP, n - 1)
    ys = np.concatenate([[0.0], np.cumsum(radii[:-1] + gaps + radii[1:])])
    half = 0.5 * float(ys[-1])
    ys = ys - half + offset
    on_line = int(np.argmin(np.abs(ys)))
    others = [i for i in range(n) if i != on_line]
    pushing = set(rng.choice(others, size=int(rng.integers(1, 4)), replace=False).tolist())
    kinds = ["pushing" if i in pushing else "tipping" for i in range(n)]
    specs = [vary_preset(kind, rng, radius=float(radii[i]),
                         x=float(x + rng.uniform(-0.004, 0.004)), y=float(ys[i]),
                         yaw=float(rng.uniform(-math.pi, math.pi)), name=f"{prefix}{i}")
             for i, kind in enumerate(kinds)]
    return specs, kinds, half


def crowded_scene(seed: int) -> PlanningScene:
    """Two staggered rows of bottles with no gap the end effector fits through (see the
    module docstring)."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 19]))
    specs: list[Any] = []
    kinds: list[str] = []
    inner = math.inf
    pitch = 2 * 0.04 + float(np.mean(CROWDED_GAP))
    for r, x in enumerate(CROWDED_ROWS_X):
        n = int(rng.integers(CROWDED_ROW[0], CROWDED_ROW[1] + 1))
        offset = 0.0 if r == 0 else 0.5 * pitch * (1 if rng.random() < 0.5 else -1)
        row, row_kinds, half = _row(rng, x, n, f"row{r}-", offset)
        specs.extend(row)
        kinds.extend(row_kinds)
        # The workspace's y limits must reach into every row's outer bottles.
        outer = min(half + offset, half - offset)
        inner = min(inner, float(outer + 0.5 * min(row[0].radius, row[-1].radius)))
    return PlanningScene(f"crowded/{seed}", tuple(specs), (-0.32, 0.34, -inner, inner),
                         (-0.26, 0.0), 0.25, tuple(kinds))


def clutter_scene(seed: int) -> PlanningScene:
    """8-12 bottles scattered between start and goal, one tipping bottle on the straight line
    (see the module docstring)."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 23]))
    n = int(rng.integers(CLUTTER_COUNT[0], CLUTTER_COUNT[1] + 1))
    x_min, x_max, y_min, y_max = CLUTTER_REGION
    specs: list[Any] = []
    kinds: list[str] = []
    for i in range(n):
        kind = "tipping" if i == 0 or rng.random() < 0.5 else "pushing"
        kinds.append(kind)
        spec = vary_preset(kind, rng, yaw=float(rng.uniform(-math.pi, math.pi)),
                           name=f"{kind}{i}")
        for _ in range(10_000):
            if i == 0:  # on the straight line y = 0 from the start: it blocks it
                x, y = rng.uniform(x_min, 0.0), rng.uniform(-0.5, 0.5) * spec.radius
            else:
                x, y = rng.uniform(x_min, x_max), rng.uniform(y_min, y_max)
            if all(math.hypot(x - s.x, y - s.y) >= spec.radius + s.radius + CLUTTER_MIN_GAP
                   for s in specs):
                break
        else:  # pragma: no cover - the region holds many more bottles than 12
            raise SimulationError(f"clutter/{seed}: no free spot for bottle {i}")
        specs.append(spec.replace(x=float(x), y=float(y)))
    return PlanningScene(f"clutter/{seed}", tuple(specs), (-0.32, 0.34, -0.24, 0.24),
                         (-0.26, 0.0), 0.25, tuple(kinds))
