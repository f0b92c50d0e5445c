"""The models of a planning episode: the fair baselines get the same data, hyperparameters
and beta as the models they are compared with, and differ only where documented."""

from __future__ import annotations

import json
from dataclasses import replace
from typing import get_args

import numpy as np
import pytest

from ocgp.cli import main
from ocgp.experiments.plan.episode import PAIRS, PlanConfig, _Episode
from ocgp.experiments.plan.models import MODELS
from ocgp.experiments.scene.catalog import SCENE_FAMILIES
from ocgp.models import FullStateModel, MultiObjectModel
from ocgp.models.full_state import GatedFullStateModel


def episode(model, **kw):
    cfg = PlanConfig(figures=False, model=model, **kw)
    cfg = replace(cfg, safe=replace(cfg.safe, beta=2.5))
    return _Episode(cfg, progress=False)


def test_each_model_gets_the_same_hyperparameters_and_beta():
    built = {m: episode(m) for m in MODELS}
    assert isinstance(built["oc"].model, MultiObjectModel)
    assert isinstance(built["oc_plain"].model, MultiObjectModel)
    assert isinstance(built["fs_gated"].model, GatedFullStateModel)
    assert type(built["fs"].model) is FullStateModel
    assert {e.planner.name for e in built.values()} == {
        "safe_oc", "safe_oc_plain", "safe_full_state", "safe_fs_gated"}
    kernels = set()
    for e in built.values():
        gps = [m.gp for m in e.model.models] if isinstance(e.model, MultiObjectModel) \
            else [e.model.gp]
        for gp in gps:
            kernels.add((tuple(np.unique(np.round(gp.kernel.lengthscale, 12))),
                         round(float(gp.kernel.variance), 12),
                         round(gp.noise_variance, 12)))
        assert e.planner.config.beta == 2.5
    assert len(kernels) == 1
    assert built["oc"].model.beta == built["oc_plain"].model.beta == 2.5


def test_the_prior_is_what_differs():
    oc, plain = episode("oc").model, episode("oc_plain").model
    assert all(m.interaction_radius == 0.10 for m in oc.models)
    assert all(m.interaction_radius is None for m in plain.models)
    # oc: boundary samples only (the start's samples lie beyond every radius); plain: the
    # start's samples only
    assert all(m.n_observed == 0 and m.gp.n > 0 for m in oc.models)
    assert all(m.gp.n == 30 and np.all(m.gp.y == 0) for m in plain.models)
    fs, gated = episode("fs").model, episode("fs_gated").model
    assert fs.gp.n == 30  # the start's samples
    assert gated.interaction_radius == 0.10 and gated.gp.n == gated.n_boundary > 0
    # the gate: zero mean and variance far from every bottle, like oc
    e = episode("fs_gated")
    far = np.array([[-0.25, 0.0, e.ee_height, 0, 0, 0, 1.0]])
    objs = e.obs.object_poses
    assert gated.predict(far, objs)[1][0] == 0.0 == oc.predict(far, objs).var[0]
    assert fs.predict(far, objs)[1][0] > 0.0


def test_fair_pairs_are_swept_and_cli_choices_follow_the_config():
    assert {"safe/fs_gated", "safe/oc_plain"} <= set(PAIRS)
    from ocgp.cli.app import build_parser

    parser = build_parser()
    plan = parser._subparsers._group_actions[0].choices["experiment"]
    plan = plan._subparsers._group_actions[0].choices["plan"]
    actions = {a.dest: a for a in plan._actions}
    assert list(actions["scene"].choices) == list(SCENE_FAMILIES)
    assert list(actions["model"].choices) == list(MODELS)
    assert list(actions["robot"].choices) == ["floating", "panda"]


def test_fs_gated_needs_a_radius(tmp_path, capsys):
    code = main(["experiment", "plan", "--model", "fs_gated", "--set",
                 "gp.interaction_radius=\"none\"", "--out", str(tmp_path / "x"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "gp.interaction_radius" in err


@pytest.mark.parametrize("model", ["fs_gated", "oc_plain"])
def test_fair_baseline_episodes_run_end_to_end(tmp_path, capsys, model):
    out = tmp_path / model
    assert main(["experiment", "plan", "--model", model, "--seed", "2", "--set",
                 "figures=false", "--set", "safe.max_steps=6", "--out", str(out),
                 "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["planner"] == f"safe_{model}" and metrics["steps"] <= 6
    assert metrics["observations"] == metrics["steps"]


def test_composition_choice_reaches_the_model_and_matches_the_models_list():
    from ocgp.experiments.plan.episode import CompositionName
    from ocgp.models.composition import COMPOSITIONS

    assert tuple(get_args(CompositionName)) == tuple(COMPOSITIONS)
    assert episode("oc").model.composition == "max_ucb"
    assert episode("oc_plain", composition="nearest").model.composition == "nearest"
