"""Paper Fig. 2: probing one object, tipping or pushing, and re-probing it after it moved.

The object stands at the origin. Its probe path (world x-y, metres, 1 cm waypoints) is:

* ``tipping``: four pushes along +x from x = -0.15 to a depth of x = -0.02 (through the axis)
  and -0.025 (at y = -0.02 and +0.02), each retracting to x = -0.15; then a move around the
  object at 0.15 m and one push along +y to y = -0.025. Each push tips the bottle by about
  15 degrees, below its critical angle, so it comes back upright.
* ``pushing``: four pushes along +x, alternately through the axis and 1.5 cm either side, each
  reaching 3.5 cm further than the last so the sliding bottle ends about 12 cm from its start.

After the probe the object is put upright at a random spot of the table with a random yaw
(``relocate``), and the parts of the probe within ``near_radius`` of it are replayed in its new
frame.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ocgp.errors import SimulationError
from ocgp.experiments.open_loop import OpenLoopResult, OpenLoopRunner, Scene
from ocgp.experiments.open_loop_config import OpenLoopConfig
from ocgp.experiments.probe_paths import stroke
from ocgp.io.config import config_class, setting

__all__ = ["SingleObjectConfig", "run_single", "single_scene"]

WORKSPACE = (-0.35, 0.35, -0.25, 0.25)


@config_class
class SingleObjectConfig(OpenLoopConfig):
    """``ocgp experiment single``: one bottle, probed, relocated and re-probed."""

    object: Literal["tipping", "pushing"] = setting(
        default="tipping",
        help="which preset bottle: tipping (tips on contact) or pushing (slides)")


def tipping_probe(step: float) -> np.ndarray:
    """The documented probe of the tipping bottle at the origin, ``(k, 2)``."""
    x0 = -0.15
    parts = [np.array([[x0, 0.0]])]
    for y, depth in ((0.0, -0.02), (-0.02, -0.025), (0.02, -0.025), (0.0, -0.02)):
        parts.append(stroke(parts[-1][-1], (x0, y), step, back=False))
        parts.append(stroke((x0, y), (depth, y), step))
    for corner in ((x0, -0.15), (0.0, -0.15)):
        parts.append(stroke(parts[-1][-1], corner, step, back=False))
    parts.append(stroke((0.0, -0.15), (0.0, -0.025), step))
    return np.vstack(parts)


def pushing_probe(step: float) -> np.ndarray:
    """The documented probe of the pushing bottle at the origin, ``(k, 2)``."""
    x0 = -0.15
    parts = [np.array([[x0, 0.0]])]
    for k, y in enumerate((0.0, 0.015, -0.015, 0.0)):
        end = -0.02 + 0.035 * k
        start = (end - 0.13, y)
        parts.append(stroke(parts[-1][-1], start, step, back=False))
        parts.append(stroke(start, (end, y), step, back=False))
        parts.append(stroke((end, y), start, step, back=False))
    return np.vstack(parts)


def _relocate_anywhere(rng: np.random.Generator, env: Any) -> list[tuple[float, float, float]]:
    """A random upright pose on the table, at least 8 cm from where the object is now."""
    current = env.physics.object_poses()[0, :2]
    for _ in range(1000):
        x, y = rng.uniform(-0.12, 0.12), rng.uniform(-0.07, 0.07)
        if math.hypot(x - current[0], y - current[1]) >= 0.08:
            return [(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))]
    raise SimulationError("no relocation spot found")  # pragma: no cover - there are many


def single_scene(cfg: SingleObjectConfig) -> Scene:
    """Scene, probe path and relocation of the single-object experiment."""
    from ocgp.sim import ObjectSpec

    spec = getattr(ObjectSpec, cfg.object)(x=0.0, y=0.0, yaw=0.0)
    probe = tipping_probe(cfg.step) if cfg.object == "tipping" else pushing_probe(cfg.step)
    return Scene(
        name=cfg.object, specs=[spec], probe=probe, workspace=WORKSPACE,
        relocate=_relocate_anywhere,
        description=(f"Single {cfg.object} bottle: probe, "
                     f"{'relocation, ' if cfg.relocate else ''}re-probe (seed {cfg.seed})"),
    )


def run_single(cfg: SingleObjectConfig, out: str | Path, overwrite: bool = False,
               progress: bool = True) -> OpenLoopResult:
    """Run the single-object experiment and write its run directory under ``out``."""
    runner = OpenLoopRunner(cfg, single_scene(cfg), out,
                            title=f"Single-object experiment: {cfg.object} bottle",
                            overwrite=overwrite, progress=progress)
    return runner.run()
