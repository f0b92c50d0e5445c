"""Planning scenes (paper Fig. 4), selectable by name from the registry
:data:`SCENE_FAMILIES`: ``paper``, ``random``, the harder families ``crowded`` and ``clutter``
(:mod:`ocgp.experiments.scene.families`), and any family registered later; or read from a scene
file (:mod:`ocgp.experiments.scene.file`, :func:`episode_scene`).

Both put a row of bottles across a bounded workspace between the start (low x) and the goal
region (``x >= goal_x``); the end effector's hard limits in y reach into the outer bottles, so
it cannot go around the row. The robot knows the bottles' poses and radii (it sees them), not
their mass, centre of mass or friction.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ocgp.errors import InvalidInputError
from ocgp.experiments.registry import Registry
from ocgp.experiments.scene.families import clutter_scene, crowded_scene
from ocgp.experiments.scene.io import read_scene_file, scene_from_text
from ocgp.experiments.scene.spec import PlanningScene, SceneFamily

__all__ = ["BUNDLED_SCENES", "FILE_SCENE", "RUN_SCENE_FILE", "SCENES", "SCENE_FAMILIES",
           "PlanningScene", "SceneFamily", "bundled_scene_names", "episode_scene", "make_scene",
           "paper_scene", "random_scene", "register_scene_family", "scene_file_path",
           "scene_names"]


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


SCENE_FAMILIES: Registry[SceneFamily] = Registry("scene family")
"""Every scene family by name, in registration order (the CLI's ``--scene`` choices, the
config's ``scene`` values and the help list them from here). A new family is one function
``draw(seed) -> PlanningScene`` and one call of :func:`register_scene_family`."""

SCENES = SCENE_FAMILIES
"""The registry's older name (a mapping of name -> family)."""

FILE_SCENE = "file"
"""The ``scene`` value of an episode whose scene is read from ``scene_file``."""

RUN_SCENE_FILE = "scene.toml"
"""The name of a file scene's text in a run directory (its ``config.toml`` names it)."""


def register_scene_family(name: str, draw: Any, help: str, *,
                          replace: bool = False) -> SceneFamily:
    """Register ``draw(seed) -> PlanningScene`` as the scene family ``name`` (``help``: its
    one line in ``--help``); it becomes a valid ``--scene`` and ``scene =`` at once (in this
    process: a sweep's worker processes see it when the module that registers it is imported
    by ``ocgp.experiments.scene.catalog``' importers, e.g. a plug-in imported at start-up)."""
    if name == FILE_SCENE:
        raise InvalidInputError(f"scene family name {name!r} is taken: scene = {name!r} means "
                                "the scene of scene_file")
    return SCENE_FAMILIES.register(name, SceneFamily(draw, help), replace=replace)


register_scene_family("paper", paper_scene,
                      "five bottles in a row, one or more pushing ones (the paper's Fig. 4)")
register_scene_family("random", random_scene, "3-7 random bottles in a jittered row")
register_scene_family("crowded", crowded_scene,
                      "two staggered rows; no passage without pushing a bottle ahead")
register_scene_family("clutter", clutter_scene, "8-12 bottles scattered between start and goal")


def scene_names() -> tuple[str, ...]:
    """The valid ``scene`` values of an episode config: every family's, then ``"file"``."""
    return (*SCENE_FAMILIES.names(), FILE_SCENE)


def make_scene(name: str, seed: int) -> PlanningScene:
    """The scene of family ``name`` (see :data:`SCENE_FAMILIES`) drawn for ``seed``."""
    return SCENE_FAMILIES.get(name, "scene").draw(seed)


BUNDLED_SCENES = Path(__file__).resolve().parents[2] / "scenes"
"""The scene files shipped with ocgp (``ocgp/scenes/NAME.toml``), named by ``NAME`` alone."""


def bundled_scene_names() -> tuple[str, ...]:
    """The names of the scene files shipped with ocgp (:data:`BUNDLED_SCENES`)."""
    return tuple(sorted(p.stem for p in BUNDLED_SCENES.glob("*.toml")))


def scene_file_path(name: str | Path, base: str | Path | None = None) -> Path:
    """Where the scene file ``name`` is: a path (a relative one taken from ``base`` when
    given, else from the current directory); or, when no such file exists and ``name`` is a
    bare word, the scene file of that name shipped with ocgp (``mixed_row``, ...)."""
    path = Path(name)
    if base is not None and not path.is_absolute():
        path = Path(base) / path
    if not path.exists() and str(name) in bundled_scene_names():
        return BUNDLED_SCENES / f"{name}.toml"
    return path


def episode_scene(cfg: Any, text: str | None = None,
                  base: str | Path | None = None) -> tuple[PlanningScene, str | None]:
    """The scene of an episode config ``cfg`` (its ``scene``, ``scene_file`` and ``seed``) and,
    for a file scene, the file's text (what the run directory records as ``scene.toml``).

    ``text``: the scene file's text, read already (a sweep reads it once, in its driver);
    else the file ``cfg.scene_file`` is read, a relative path taken from ``base`` (the folder
    of the config file that named it, e.g. a run directory) when given."""
    if cfg.scene != FILE_SCENE:
        return make_scene(cfg.scene, cfg.seed), None
    if text is None:
        if cfg.scene_file is None:
            raise InvalidInputError('scene = "file" needs scene_file (--scene-file PATH)')
        scene, text = read_scene_file(scene_file_path(cfg.scene_file, base))
    else:
        scene = scene_from_text(text, str(cfg.scene_file or "(given as text)"))
    return scene.draw(cfg.seed), text
