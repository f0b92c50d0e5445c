"""The registries of scene families, models and planners drive the CLI's choices, the
config's validation, the help text and the sweep's pairs: a family or model registered in a
test is valid at once, everywhere, and gone when it is removed."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

import ocgp.experiments.plan.episode as planning
from ocgp.cli import main
from ocgp.cli.app import build_parser
from ocgp.errors import ConfigError, InvalidInputError
from ocgp.experiments.plan.episode import PAIRS, PlanConfig
from ocgp.experiments.plan.models import MODELS, PLANNERS, ModelKind, plan_pairs
from ocgp.experiments.registry import Registry
from ocgp.experiments.scene.catalog import SCENE_FAMILIES, SceneFamily, make_scene
from ocgp.experiments.sweep.config import SweepConfig
from ocgp.io.config import load_config


def _subparser(*names):
    parser = build_parser()
    for name in names:
        parser = parser._subparsers._group_actions[0].choices[name]
    return {a.dest: a for a in parser._actions}


def _lone_bottle(seed):
    """A test family: the paper scene's middle bottle alone."""
    paper = make_scene("paper", seed)
    return replace(paper, name=f"lone/{seed}", specs=paper.specs[2:3], kinds=paper.kinds[2:3])


LONE = SceneFamily(_lone_bottle, "the paper scene's middle bottle alone (a test family)")


def test_the_cli_choices_are_the_registries_keys():
    plan = _subparser("experiment", "plan")
    assert list(plan["scene"].choices) == list(SCENE_FAMILIES) == [
        "paper", "random", "crowded", "clutter"]
    assert list(plan["planner"].choices) == list(PLANNERS) == ["safe", "straight"]
    assert list(plan["model"].choices) == list(MODELS) == ["oc", "fs", "fs_gated", "oc_plain"]
    assert list(_subparser("experiment", "plan-sweep")["scene"].choices) == list(SCENE_FAMILIES)


def test_the_pairs_come_from_the_registries_in_the_order_they_had():
    assert PAIRS == plan_pairs() == (
        "safe/oc", "safe/fs", "straight", "safe/fs_gated", "safe/oc_plain")
    assert SweepConfig().pairs == list(PAIRS)


def test_a_registered_scene_family_is_a_choice_a_config_value_and_in_the_help(
        tmp_path, capsys):
    with pytest.raises(ConfigError, match="scene"):
        load_config(PlanConfig, overrides=["scene=lone"])
    with SCENE_FAMILIES.registered("lone", LONE):
        assert load_config(PlanConfig, overrides=["scene=lone"]).scene == "lone"
        assert PlanConfig(scene="lone").scene == "lone"
        assert "lone" in _subparser("experiment", "plan")["scene"].choices
        assert "lone" in _subparser("experiment", "plan-sweep")["scene"].choices
        with pytest.raises(SystemExit):
            main(["experiment", "plan", "--help"])
        assert LONE.help in " ".join(capsys.readouterr().out.split())
        out = tmp_path / "lone"
        assert main(["experiment", "plan", "--scene", "lone", "--planner", "straight",
                     "--set", "figures=false", "--set", "safe.max_steps=2", "--out",
                     str(out), "--quiet"]) == 0
        metrics = json.loads((out / "metrics.json").read_text())
        assert metrics["scene"] == "lone/0" and metrics["kinds"] == ["tipping"]
    # gone again: neither a choice nor a value
    assert "lone" not in _subparser("experiment", "plan")["scene"].choices
    with pytest.raises(ConfigError, match='is not one of "paper"'):
        PlanConfig(scene="lone")


def test_a_registered_model_is_swept_and_valid():
    copy = ModelKind(MODELS["oc"].build, MODELS["oc"].planner, "oc again (a test model)",
                     "safe_oc_copy")
    with MODELS.registered("oc_copy", copy):
        pairs = planning.PAIRS  # read from the registries at each access
        assert "safe/oc_copy" in pairs and pairs.index("safe/oc_copy") < pairs.index("straight")
        assert SweepConfig(pairs=["safe/oc_copy"]).pairs == ["safe/oc_copy"]
        assert PlanConfig(model="oc_copy").model == "oc_copy"
        assert "oc_copy" in _subparser("experiment", "plan")["model"].choices
    with pytest.raises(ConfigError, match="pairs has 'safe/oc_copy'"):
        SweepConfig(pairs=["safe/oc_copy"])
    with pytest.raises(ConfigError, match="registered models"):
        PlanConfig(model="oc_copy")


def test_the_registry_refuses_in_one_line():
    reg: Registry[SceneFamily] = Registry("scene family")
    reg.register("a", LONE)
    with pytest.raises(InvalidInputError, match="registered already"):
        reg.register("a", LONE)
    reg.register("a", SceneFamily(_lone_bottle, "other"), replace=True)
    assert reg["a"].help == "other" and reg.names() == ("a",)
    with pytest.raises(InvalidInputError, match=r"^scene='b' is not a scene family; expected "
                                                r"one of a$"):
        reg.get("b", "scene")
    for bad in ("", "two words", 3):
        with pytest.raises(InvalidInputError, match="name must be a word"):
            reg.register(bad, LONE)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="help"):
        reg.register("c", object())  # type: ignore[arg-type]
    reg.unregister("a")
    assert len(reg) == 0
    with pytest.raises(InvalidInputError, match="file"):
        from ocgp.experiments.scene.catalog import register_scene_family

        register_scene_family("file", _lone_bottle, "taken")


def test_a_plug_in_family_reaches_the_sweeps_workers(tmp_path, capsys):
    import importlib
    import sys

    from ocgp.experiments.scene.catalog import SCENE_FAMILIES as families

    if "scene_plugin_example" in sys.modules:  # imported before: register it again
        importlib.reload(sys.modules["scene_plugin_example"])
    else:
        importlib.import_module("scene_plugin_example")
    try:
        assert "scene_plugin_example" in families.modules()
        out = tmp_path / "sweep"
        assert main(["experiment", "plan-sweep", "--scene", "lone_plugin", "--seeds", "0",
                     "--jobs", "1", "--set", 'pairs=["straight"]', "--set",
                     "episode.safe.max_steps=2", "--quiet", "--out", str(out)]) == 0
        rows = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()]
        assert [(r["scene"], r.get("error")) for r in rows] == [("lone_plugin/0", None)]
    finally:
        families.unregister("lone_plugin")
