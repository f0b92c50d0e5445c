"""Paper Fig. 2: probing one object, tipping or pushing, and re-probing it after it moved.

The object stands at the origin. Its probe path (world x-y, metres, 1 cm waypoints) is:

* ``tipping``: four pushes along +x from x = -0.15 to a depth of x = -0.02 (through the axis)
  and -0.025 (at y = -0.02 and +0.02), each retracting to x = -0.15; then a move around the
  object at 0.15 m and one push along +y to y = -0.025. Each push tips the bottle by about
  15 degrees, below its critical angle, so it comes back upright.
* ``pushing``: four pushes along +x, alternately through the axis and 1.5 cm either side, each
  reaching 3.5 cm further than the last so the sliding bottle ends about 12 cm from its start.

With ``vary_bottle`` (the default) the preset's mass, centre-of-mass height, friction and radius
are drawn per seed (:func:`ocgp.experiments.scene.families.vary_preset`: +/- 15 %, radius
+/- 10 %), so seeds probe different bottles of the same kind; the push depths above are for the
4 cm preset and move with the drawn radius, so each push reaches as far past the bottle's
surface. ``vary_bottle = false`` probes the preset itself on every seed.

* ``box`` and ``lshape`` (shapes that slide and turn, :data:`SHAPE_PRESETS`): pushes along
  +x and -x alternately, from either side of the object (the robot goes round it at 15 cm
  between them), 1.5 cm off its axis on alternate sides so that it turns both ways, each
  reaching 3 cm past the face it meets (:func:`sliding_probe`); each push slides the object
  about 2-3 cm and turns it by a few degrees a step, and the next push brings it back.

  With ``probe = "fan"`` (:func:`fan_probe`) each push comes in along another direction,
  straight or 40 degrees either side of the face's normal, to the same contact points: the same
  end-effector position is reached by different pushes, which an input of position alone cannot
  tell apart (the case for ``gp.action_inputs``).

With ``vary_bottle`` a shape's mass and friction are drawn per seed (+/- 15 %) the same way.
``box_half_extents`` sets the box (a square footprint has C4 symmetry, a rectangle C2).

After the probe the object is put upright at a random spot of the table with a random yaw
(``relocate``), and the parts of the probe within ``near_radius`` of it are replayed in its new
frame.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal, Self

import numpy as np
from pydantic import model_validator

from ocgp.errors import SimulationError
from ocgp.experiments.open_loop.config import OpenLoopConfig
from ocgp.experiments.open_loop.probe_paths import stroke
from ocgp.experiments.open_loop.run import OpenLoopResult, OpenLoopRunner, Scene
from ocgp.experiments.scene.families import vary_preset
from ocgp.geometry import Workspace
from ocgp.io.config import config_class, setting

__all__ = ["SHAPE_PRESETS", "SingleObjectConfig", "fan_probe", "run_single", "shape_spec",
           "single_scene", "sliding_probe"]

WORKSPACE = (-0.35, 0.35, -0.25, 0.25)
PRESET_RADIUS = 0.04
"""Radius (m) of both presets: the probe's documented depths are for it."""

SHAPE_PRESETS: dict[str, dict[str, float]] = {
    "box": {"mass": 0.4, "friction": 0.2},
    "lshape": {"mass": 0.4, "friction": 0.2},
}
"""Mass (kg) and friction of the shapes that slide: at the end effector's 12 cm a push tips
neither (``friction`` 0.2 +/- 15 % below ``r / 0.12`` for their least face distance ``r`` >= 4 cm:
``ObjectSpec.tips_at``), checked in MuJoCo (``tests/experiments/test_single_shapes.py``)."""
LSHAPE_SIZE = (0.10, 0.08, 0.04, 0.16)
"""The L: arms of outer lengths 10 cm and 8 cm, 4 cm wide, 16 cm tall (the end effector at
12 cm meets it), origin at its footprint's centroid."""
BOX_HALF_EXTENTS = (0.04, 0.03, 0.08)
"""The box's half extents (m): 8 x 6 cm, 16 cm tall (a rectangle: C2 symmetry)."""
SHAPE_SPREAD = 0.15
"""+/- fraction of the per-seed draws of a shape's mass and friction (``vary_bottle``)."""


@config_class
class SingleObjectConfig(OpenLoopConfig):
    """``ocgp experiment single``: one bottle, probed, relocated and re-probed."""

    object: Literal["tipping", "pushing", "box", "lshape"] = setting(
        default="tipping",
        help="which object: the preset bottles tipping (tips on contact) or pushing "
             "(slides), or a box or an L shape (both slide and turn when pushed)")
    box_half_extents: tuple[float, float, float] = setting(
        default=BOX_HALF_EXTENTS, gt=0.0, le=0.2, unit="m",
        help="half extents (x, y, z) of --object box (equal x and y: a square)")
    vary_bottle: bool = setting(
        default=True,
        help="draw the bottle's mass, centre of mass, friction and radius per seed around "
             "the preset (false: the preset itself)")
    robot: Literal["floating", "panda"] = setting(
        default="floating", help="the robot that probes: floating or panda (a Franka arm)")
    probe: Literal["sliding", "fan"] = setting(
        default="sliding",
        help="probe of a box or L shape: sliding (pushes along x) | fan (pushes along x and "
             "40 deg either side of it, to the same contact points)")

    @model_validator(mode="after")
    def _fan_needs_a_shape(self) -> Self:
        if self.probe != "sliding" and self.object not in SHAPE_PRESETS:
            raise ValueError(f"probe = {self.probe!r} is a probe of a box or L shape; got "
                             f"object = {self.object!r} (its probe is the documented one)")
        return self


def tipping_probe(step: float, radius: float = PRESET_RADIUS) -> np.ndarray:
    """The documented probe of the tipping bottle of ``radius`` (m) at the origin, ``(k, 2)``."""
    x0 = -0.15
    shift = PRESET_RADIUS - radius  # as far past the surface as for the preset
    parts = [np.array([[x0, 0.0]])]
    for y, depth in ((0.0, -0.02), (-0.02, -0.025), (0.02, -0.025), (0.0, -0.02)):
        parts.append(stroke(parts[-1][-1], (x0, y), step, back=False))
        parts.append(stroke((x0, y), (depth + shift, y), step))
    for corner in ((x0, -0.15), (0.0, -0.15)):
        parts.append(stroke(parts[-1][-1], corner, step, back=False))
    parts.append(stroke((0.0, -0.15), (0.0, -0.025 + shift), step))
    return np.vstack(parts)


def pushing_probe(step: float, radius: float = PRESET_RADIUS) -> np.ndarray:
    """The documented probe of the pushing bottle of ``radius`` (m) at the origin, ``(k, 2)``."""
    x0 = -0.15
    shift = PRESET_RADIUS - radius
    parts = [np.array([[x0, 0.0]])]
    for k, y in enumerate((0.0, 0.015, -0.015, 0.0)):
        end = -0.02 + 0.035 * k + shift
        start = (end - 0.13, y)
        parts.append(stroke(parts[-1][-1], start, step, back=False))
        parts.append(stroke(start, (end, y), step, back=False))
        parts.append(stroke((end, y), start, step, back=False))
    return np.vstack(parts)


def sliding_probe(step: float, face_minus_x: float, face_plus_x: float) -> np.ndarray:
    """The probe of a sliding shape at the origin whose faces lie ``face_minus_x`` and
    ``face_plus_x`` (m) from its origin along -x and +x, ``(k, 2)`` (module docstring)."""
    x0, far = 0.15, 0.15
    reach = 0.03
    parts = [np.array([[-x0, 0.0]])]
    pushes = ((-1, 0.0), (1, 0.015), (-1, -0.015), (1, -0.015), (-1, 0.015), (1, 0.0))
    for k, (side, y) in enumerate(pushes):
        start = (side * x0, y)
        if k:  # round the object at 15 cm, on alternate sides
            around = far if k % 2 else -far
            prev = parts[-1][-1]
            parts.append(stroke(prev, (prev[0], around), step, back=False))
            parts.append(stroke((prev[0], around), (start[0], around), step, back=False))
            parts.append(stroke((start[0], around), start, step, back=False))
        face = face_minus_x if side < 0 else face_plus_x
        parts.append(stroke(start, (side * (face - reach), y), step))
    return np.vstack(parts)


FAN_ANGLES_DEG = (0.0, 40.0, -40.0, 0.0, -40.0, 40.0, 40.0, -40.0)
"""Approach angle (deg, from the face's normal) of each push of :func:`fan_probe`."""
FAN_OFFSETS = (0.0, 0.015, -0.015, -0.015, 0.015, 0.0, -0.015, 0.015)
"""Lateral offset (m) of each push's contact point from the object's axis."""


def fan_probe(step: float, face_minus_x: float, face_plus_x: float) -> np.ndarray:
    """The fan probe of a sliding shape at the origin (faces as :func:`sliding_probe`),
    ``(k, 2)``: eight pushes, alternately from -x and +x, each ending 3 cm past the face at a
    lateral offset of :data:`FAN_OFFSETS` and coming in along the normal turned by
    :data:`FAN_ANGLES_DEG`, from 12 cm away, then drawn back along the same line; the robot
    goes round the object at 15 cm between them."""
    far, reach, run = 0.15, 0.03, 0.12
    parts: list[np.ndarray] = []
    for k, (angle, y) in enumerate(zip(FAN_ANGLES_DEG, FAN_OFFSETS, strict=True)):
        side = -1 if k % 2 == 0 else 1
        face = face_minus_x if side < 0 else face_plus_x
        end = np.array([side * (face - reach), y])
        target = (float(end[0]), float(end[1]))
        a = math.radians(angle)
        direction = np.array([-side * math.cos(a), math.sin(a)])  # the push, towards -side
        start = tuple(end - run * direction)
        if not parts:
            parts.append(np.array([start]))
        else:  # round the object at 15 cm, on alternate sides
            around = far if k % 2 else -far
            prev = parts[-1][-1]
            parts.append(stroke(prev, (prev[0], around), step, back=False))
            parts.append(stroke((prev[0], around), (start[0], around), step, back=False))
            parts.append(stroke((start[0], around), start, step, back=False))
        parts.append(stroke(start, target, step))
    return np.vstack(parts)


def _relocate_anywhere(rng: np.random.Generator, poses: np.ndarray,
                       ws: Workspace) -> list[tuple[float, float, float]]:
    """A random upright pose on the table, at least 8 cm from where the object is now."""
    current = poses[0, :2]
    for _ in range(1000):
        x, y = rng.uniform(-0.12, 0.12), rng.uniform(-0.07, 0.07)
        if math.hypot(x - current[0], y - current[1]) >= 0.08:
            return [(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))]
    raise SimulationError("no relocation spot found")  # pragma: no cover - there are many


def single_scene(cfg: SingleObjectConfig) -> Scene:
    """Scene, probe path and relocation of the single-object experiment."""
    from ocgp.sim import ObjectSpec

    if cfg.object in SHAPE_PRESETS:
        return _shape_scene(cfg)
    if cfg.vary_bottle:
        rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 5]))
        spec = vary_preset(cfg.object, rng, x=0.0, y=0.0, yaw=0.0, name=cfg.object)
    else:
        spec = getattr(ObjectSpec, cfg.object)(x=0.0, y=0.0, yaw=0.0)
    probe = (tipping_probe if cfg.object == "tipping" else pushing_probe)(cfg.step, spec.radius)
    return Scene(
        name=cfg.object, specs=[spec], probe=probe, workspace=WORKSPACE,
        relocate=_relocate_anywhere,
        description=(f"Single {cfg.object} bottle ({_parameters(spec)}): probe, "
                     f"{'relocation, ' if cfg.relocate else ''}re-probe (seed {cfg.seed})"),
    )


def shape_spec(kind: str, rng: np.random.Generator | None,
               box_half_extents: tuple[float, float, float] = BOX_HALF_EXTENTS,
               **placement: Any) -> Any:
    """The ``kind`` (``"box"`` or ``"lshape"``) of :data:`SHAPE_PRESETS`, its mass and
    friction each scaled by a factor drawn from ``rng`` in ``1 +/- SHAPE_SPREAD`` (in that
    order; None: the preset itself), placed by ``placement`` (``x``, ``y``, ``yaw``,
    ``name``)."""
    from ocgp.sim import ObjectSpec

    params = dict(SHAPE_PRESETS[kind])
    if rng is not None:
        params = {k: float(v * rng.uniform(1.0 - SHAPE_SPREAD, 1.0 + SHAPE_SPREAD))
                  for k, v in params.items()}
    mass, friction = params["mass"], params["friction"]
    if kind == "box":
        return ObjectSpec.box(box_half_extents, mass=mass, friction=friction, **placement)
    length_x, length_y, width, height = LSHAPE_SIZE
    return ObjectSpec.lshape(length_x, length_y, width, height, mass=mass, friction=friction,
                             **placement)


def _shape_scene(cfg: SingleObjectConfig) -> Scene:
    """The scene of ``--object box | lshape``: the shape at the origin, yaw 0."""
    rng = (np.random.default_rng(np.random.SeedSequence([cfg.seed, 5])) if cfg.vary_bottle
           else None)
    spec = shape_spec(cfg.object, rng, cfg.box_half_extents, x=0.0, y=0.0, yaw=0.0,
                      name=cfg.object)
    probe = (fan_probe if cfg.probe == "fan" else sliding_probe)(
        cfg.step, spec.support_distance((-1.0, 0.0)), spec.support_distance((1.0, 0.0)))
    return Scene(
        name=cfg.object, specs=[spec], probe=probe, workspace=WORKSPACE,
        relocate=_relocate_anywhere,
        description=(f"Single {cfg.object} (mass {spec.mass:.3f} kg, friction "
                     f"{spec.friction:.2f}, circumradius {100 * spec.radius:.2f} cm): probe, "
                     f"{'relocation, ' if cfg.relocate else ''}re-probe (seed {cfg.seed})"))


def _parameters(spec: Any) -> str:
    return (f"mass {spec.mass:.3f} kg, centre of mass {100 * spec.com_height:.1f} cm, "
            f"friction {spec.friction:.2f}, radius {100 * spec.radius:.2f} cm")


def run_single(cfg: SingleObjectConfig, out: str | Path, overwrite: bool = False,
               progress: bool = True) -> OpenLoopResult:
    """Run the single-object experiment and write its run directory under ``out``."""
    kind = "bottle" if cfg.object in ("tipping", "pushing") else "object"
    runner = OpenLoopRunner(cfg, single_scene(cfg), out,
                            title=f"Single-object experiment: {cfg.object} {kind}",
                            overwrite=overwrite, progress=progress)
    return runner.run()
