"""The library between kinds: a box never takes a bottle's prior, nor a bottle a box's, so an
episode of one kind with a library of the other is the fresh episode, byte for byte
(docs/priors.md, "Bottles and boxes")."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

from ocgp.experiments.plan.episode import PlanConfig, run_episode
from ocgp.io.config import load_config
from ocgp.io.library import ModelLibrary

TINY = ["safe.max_steps=40", "figures=false"]
ON = ["prior.library=true", "prior.mean=true", "prior.hyperparameters=true"]

BOXES = """
name = "two_boxes"
start = [-0.25, 0.0]

[workspace]
x_min = -0.30
x_max = 0.30
y_min = -0.12
y_max = 0.12

[goal]
x_min = 0.22

[[objects]]
name = "left"
shape = { kind = "box", half_extents = [0.03, 0.04, 0.09] }
mass = 0.5
friction = 0.9
com_height = 0.06
x = -0.14
y = -0.05

[[objects]]
name = "right"
shape = { kind = "box", half_extents = [0.03, 0.04, 0.09] }
mass = 0.3
friction = 0.15
com_height = 0.05
x = -0.14
y = 0.05
"""


def _cfg(*extra: str) -> PlanConfig:
    cfg: PlanConfig = load_config(PlanConfig, None, [*TINY, *extra])
    return cfg


def _sha(path: Path) -> str:
    return hashlib.sha256((path / "data.npz").read_bytes()).hexdigest()


def test_bottles_and_boxes_never_share_a_prior(tmp_path: Path) -> None:
    scene = tmp_path / "two_boxes.toml"
    scene.write_text(BOXES, encoding="utf-8")
    boxes = f'scene_file="{scene}"'
    bottles, box_lib = tmp_path / "bottles", tmp_path / "boxes"
    # a library of bottles (the paper scene), and one of boxes (the box scene, fresh)
    run_episode(_cfg(), tmp_path / "paper", progress=False, library=bottles)
    run_episode(_cfg(boxes), tmp_path / "box", progress=False, library=box_lib)
    assert {e.key for e in ModelLibrary(bottles).entries()} == {"cylinder-r40-h200"}
    assert {e.key for e in ModelLibrary(box_lib).entries()} == {"box-60x80x180"}
    for scene_items, fresh, library in (([boxes], "box", bottles), ([], "paper", box_lib)):
        lib = tmp_path / f"copy-{fresh}"
        shutil.copytree(library, lib)
        used = run_episode(_cfg(*scene_items, *ON), tmp_path / f"{fresh}-used", progress=False,
                           library=lib)
        prior = used.metrics["prior"]
        assert prior["objects"] == 0 and set(prior["kinds"].values()) == {0}
        assert _sha(tmp_path / f"{fresh}-used") == _sha(tmp_path / fresh)
    # the same kind does take it: the box scene again, with its own library
    again = run_episode(_cfg(boxes, *ON), tmp_path / "box-again", progress=False,
                        library=box_lib)
    assert again.metrics["prior"]["kinds"] == {"box-60x80x180": 2}
