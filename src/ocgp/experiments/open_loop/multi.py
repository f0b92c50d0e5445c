"""Paper Fig. 3: an open-loop path through several bottles, some of which it pushes away.

``N`` bottles stand in a row along y at x = 0, 13 cm apart, alternately the tipping and the
pushing preset (from the first), each with mass, centre-of-mass height, friction and radius
drawn per seed around its preset (:func:`ocgp.experiments.scene.families.vary_preset`: +/- 15 %,
radius +/- 10 %), and placed within 5 mm of its spot; the push depths below are for the 4 cm
presets and move with each bottle's drawn radius. The probe path (world
x-y, 1 cm waypoints) visits every bottle twice, moving between them along x = -0.15:

* pass 1, in row order, through each axis: a tipping bottle is pushed to x = -0.02 (about 15
  degrees) and released; a pushing bottle to x = +0.04 (it slides about 9 cm);
* pass 2, in reverse order, 1.5 cm to the side of each axis: tipping bottles to x = -0.025,
  pushing bottles to x = +0.10.

``shapes`` (``--set 'shapes=["box", "lshape", "cylinder"]'``, one entry per object) sets the
row's objects instead: ``"cylinder"`` is the bottle the row has there by default (tipping at
even positions, pushing at odd ones), ``"tipping"`` and ``"pushing"`` a preset bottle, ``"box"``
and ``"lshape"`` the sliding shapes of ``experiment single``
(:data:`~ocgp.experiments.open_loop.single.SHAPE_PRESETS`, mass and friction drawn per seed).
A shape is probed as a pushing bottle is (through its axis to 4 cm past it, then 1.5 cm to the
side to 10 cm past it; depths counted from the face the push meets), and the row is spaced to
at least ``shape_gap`` (3 cm) between the objects' circumcircles.

The tidy-up between probe and re-probe is one random rigid motion of the whole arrangement
(rotation within +/- 25 degrees about the row's centre, shift within +/- 10 cm in x and +/- 6 cm
in y) that moves every bottle by at least 6 cm, so every bottle keeps its neighbours where they
were relative to it. A row of shapes, which the probe may push together closer than their
circumcircles (the simulator places objects with their circumcircles apart), is first spread
apart along the lines between their centres (:func:`spread_apart`).
"""

from __future__ import annotations

import math
from functools import partial
from pathlib import Path
from typing import Literal, Self

import numpy as np
from pydantic import model_validator

from ocgp.errors import SimulationError
from ocgp.experiments.open_loop.config import OpenLoopConfig
from ocgp.experiments.open_loop.probe_paths import rotate_xy, stroke
from ocgp.experiments.open_loop.run import OpenLoopResult, OpenLoopRunner, Scene
from ocgp.experiments.open_loop.single import SHAPE_PRESETS, shape_spec
from ocgp.experiments.scene.families import vary_preset
from ocgp.geometry import Workspace
from ocgp.io.config import config_class, setting

__all__ = ["MultiObjectConfig", "multi_scene", "run_multi", "spread_apart"]

SPACING = 0.13
X_START = -0.15
MIN_MOVE = 0.06
SHAPE_GAP = 0.03
PLACE_GAP = 0.002
"""Gap (m) between circumcircles that :func:`spread_apart` restores before a tidy-up."""
"""Least gap (m) between neighbouring circumcircles of a row with ``shapes``."""

ObjectKind = Literal["cylinder", "tipping", "pushing", "box", "lshape"]
"""The entries of ``shapes``: the row's default bottle there, a preset bottle, or a shape."""


@config_class
class MultiObjectConfig(OpenLoopConfig):
    """``ocgp experiment multi``: a row of bottles probed, moved and re-probed."""

    objects: int = setting(default=3, ge=2, le=6, help="number of bottles in the row")
    robot: Literal["floating", "panda"] = setting(
        default="floating", help="the robot that probes: floating or panda (a Franka arm)")
    shapes: tuple[ObjectKind, ...] | None = setting(
        default=None,
        help='the objects of the row, one per object, e.g. ["box", "lshape", "cylinder"]: '
             "cylinder (the default bottle there: tipping, pushing, ... alternately) | "
             "tipping | pushing | box | lshape (none: every object a cylinder)")
    shape_gap: float = setting(
        default=SHAPE_GAP, ge=0.0, le=0.1, unit="m",
        help="least gap between neighbouring circumcircles of a row with shapes (wider: "
             "fewer pushes of one object into the next)")

    @model_validator(mode="after")
    def _one_shape_per_object(self) -> Self:
        if self.shapes is not None and len(self.shapes) != self.objects:
            raise ValueError(
                f"shapes has {len(self.shapes)} entr{'y' if len(self.shapes) == 1 else 'ies'} "
                f"({', '.join(self.shapes) or 'none'}); expected one per object "
                f"(objects = {self.objects})")
        return self


def _row_y(n: int, spacing: float = SPACING) -> np.ndarray:
    return (np.arange(n) - 0.5 * (n - 1)) * spacing


def multi_probe(kinds: list[str], step: float,
                radii: list[float] | None = None, spacing: float = SPACING) -> np.ndarray:
    """The documented probe path for bottles of ``kinds`` (and ``radii``, m, each the
    distance from the axis to the face a push along +x meets; 4 cm each when None) in a row
    ``spacing`` (m) apart, ``(k, 2)``; a shape is pushed as a pushing bottle."""
    ys = _row_y(len(kinds), spacing)
    shifts = [0.0] * len(kinds) if radii is None else [0.04 - r for r in radii]
    parts = [np.array([[X_START, ys[0]]])]
    order = list(range(len(kinds)))
    for pass_, offset in ((order, 0.0), (order[::-1], 0.015)):
        for i in pass_:
            y = ys[i] + offset
            first = offset == 0.0
            kind = "pushing" if kinds[i] in SHAPE_PRESETS else kinds[i]
            depth = {"tipping": -0.02 if first else -0.025,
                     "pushing": 0.04 if first else 0.10}[kind] + shifts[i]
            parts.append(stroke(parts[-1][-1], (X_START, y), step, back=False))
            parts.append(stroke((X_START, y), (depth, y), step))
    return np.vstack(parts)


def spread_apart(xy: np.ndarray, radii: np.ndarray, gap: float = PLACE_GAP) -> np.ndarray:
    """Centres ``(N, 2)`` moved apart along the lines between them until every two
    circumcircles (``radii (N,)``, m) are ``gap`` apart: the spots the simulator's placement
    accepts (it keeps circumcircles apart). Centres already that far apart are returned as
    they are (a copy)."""
    out = np.array(xy, dtype=np.float64)
    for _ in range(200):
        moved = False
        for i in range(len(out)):
            for j in range(i + 1, len(out)):
                d = out[j] - out[i]
                dist = float(np.hypot(*d))
                need = float(radii[i] + radii[j]) + gap
                if dist < need:
                    unit = d / dist if dist > 1e-12 else np.array([0.0, 1.0])
                    push = 0.5 * (need - dist) + 1e-6
                    out[i] -= push * unit
                    out[j] += push * unit
                    moved = True
        if not moved:
            break
    return out


def _rigid_tidy_up(rng: np.random.Generator, poses: np.ndarray, ws: Workspace,
                   radii: np.ndarray | None = None) -> list[tuple[float, float, float]]:
    """One random rigid motion of every object's current (x, y, yaw), kept on the workspace;
    with ``radii`` (a row of shapes, which a probe may push together closer than their
    circumcircles) the centres are first :func:`spread_apart`."""
    from ocgp.geometry import yaw_of

    xy = poses[:, :2] if radii is None else spread_apart(poses[:, :2], radii)
    yaw = yaw_of(poses)
    centre = np.array([0.0, 0.0])
    for _ in range(1000):
        angle = rng.uniform(-math.radians(25), math.radians(25))
        shift = rng.uniform([-0.1, -0.06], [0.1, 0.06])
        new = rotate_xy(xy - centre, angle) + centre + shift
        inside = ((new[:, 0] > ws.x_min + 0.13) & (new[:, 0] < ws.x_max - 0.1)
                  & (new[:, 1] > ws.y_min + 0.05) & (new[:, 1] < ws.y_max - 0.05))
        moved = np.hypot(*(new - xy).T) >= MIN_MOVE
        if inside.all() and moved.all():
            return [(float(p[0]), float(p[1]), float(a + angle)) for p, a in zip(new, yaw,
                                                                                 strict=True)]
    raise SimulationError("no rigid tidy-up keeps the objects on the workspace (try another "
                          "--seed or --no-relocate)")


def multi_scene(cfg: MultiObjectConfig) -> Scene:
    """Scene, probe path and tidy-up of the multi-object experiment."""

    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 3]))
    kinds = ["tipping" if i % 2 == 0 else "pushing" for i in range(cfg.objects)]
    if cfg.shapes is not None:
        return _shapes_scene(cfg, rng, kinds)
    specs = []
    for i, (kind, y) in enumerate(zip(kinds, _row_y(cfg.objects), strict=True)):
        spec = vary_preset(kind, rng, name=f"{kind}{i}")
        jitter = rng.uniform(-0.005, 0.005, 2)
        specs.append(spec.replace(x=float(jitter[0]), y=float(y + jitter[1]),
                                  yaw=float(rng.uniform(-math.pi, math.pi))))
    half_y = max(0.25, 0.5 * SPACING * (cfg.objects - 1) + 0.12)
    return Scene(
        name="multi", specs=specs,
        probe=multi_probe(kinds, cfg.step, [float(s.radius) for s in specs]),
        workspace=(-0.35, 0.35, -half_y, half_y), relocate=_rigid_tidy_up,
        description=(f"{cfg.objects} bottles ({', '.join(kinds)}): probe, "
                     f"{'rigid tidy-up, ' if cfg.relocate else ''}re-probe (seed {cfg.seed})"),
    )


def _shapes_scene(cfg: MultiObjectConfig, rng: np.random.Generator,
                  defaults: list[str]) -> Scene:
    """:func:`multi_scene` of a row with ``shapes``: each object drawn in row order (its
    parameters, then its jitter and yaw), the row spaced to fit the largest."""
    assert cfg.shapes is not None
    kinds = [d if k == "cylinder" else k for k, d in zip(cfg.shapes, defaults, strict=True)]
    drawn = []
    for i, kind in enumerate(kinds):
        name = f"{kind}{i}"
        spec = (shape_spec(kind, rng, name=name) if kind in SHAPE_PRESETS
                else vary_preset(kind, rng, name=name))
        jitter = rng.uniform(-0.005, 0.005, 2)
        drawn.append((spec, jitter, float(rng.uniform(-math.pi, math.pi))))
    spacing = max(SPACING, 2.0 * max(s.radius for s, _, _ in drawn) + cfg.shape_gap)
    specs = [spec.replace(x=float(jitter[0]), y=float(y + jitter[1]), yaw=yaw)
             for (spec, jitter, yaw), y in zip(drawn, _row_y(cfg.objects, spacing),
                                               strict=True)]
    faces = [float(s.support_distance((-1.0, 0.0))) for s in specs]
    half_y = max(0.25, 0.5 * spacing * (cfg.objects - 1) + 0.12)
    return Scene(
        name="multi", specs=specs, probe=multi_probe(kinds, cfg.step, faces, spacing),
        workspace=(-0.35, 0.35, -half_y, half_y),
        relocate=partial(_rigid_tidy_up, radii=np.array([s.circumradius for s in specs])),
        description=(f"{cfg.objects} objects ({', '.join(kinds)}): probe, "
                     f"{'rigid tidy-up, ' if cfg.relocate else ''}re-probe (seed {cfg.seed})"),
    )


def run_multi(cfg: MultiObjectConfig, out: str | Path, overwrite: bool = False,
              progress: bool = True) -> OpenLoopResult:
    """Run the multi-object experiment and write its run directory under ``out``."""
    what = "bottles" if cfg.shapes is None else "objects"
    runner = OpenLoopRunner(cfg, multi_scene(cfg), out,
                            title=f"Multi-object experiment: {cfg.objects} {what}",
                            overwrite=overwrite, progress=progress)
    return runner.run()
