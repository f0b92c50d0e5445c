"""A scene-family plug-in as a user would write one (tests/experiments/test_registry.py): one
function and one registration, done when the module is imported."""

from __future__ import annotations

from dataclasses import replace

from ocgp.experiments.scene.catalog import make_scene, register_scene_family


def lone_bottle(seed: int):
    """The paper scene's middle bottle alone."""
    paper = make_scene("paper", seed)
    return replace(paper, name=f"lone_plugin/{seed}", specs=paper.specs[2:3],
                   kinds=paper.kinds[2:3])


register_scene_family("lone_plugin", lone_bottle, "the paper scene's middle bottle alone")
