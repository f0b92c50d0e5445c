"""``gp.input_noise`` and ``gp.angle_noise_deg`` reach every model of the experiments (oc,
oc_plain, fs, fs_gated and the open-loop and long runs' object-centric models), off by
default, and a bad value is one line naming the key."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from ocgp.errors import ConfigError, InvalidInputError
from ocgp.experiments.long.run import LongRunConfig
from ocgp.experiments.open_loop.config import ModelConfig
from ocgp.experiments.plan.episode import PlanConfig, _Episode
from ocgp.experiments.plan.models import MODELS
from ocgp.io.config import load_config
from ocgp.models import MultiObjectModel


def noise_settings(model):
    parts = model.models if isinstance(model, MultiObjectModel) else [model]
    return {(p.input_noise, p.angle_noise) for p in parts}


@pytest.mark.parametrize("name", MODELS.names())
def test_the_settings_reach_each_planning_model(name):
    default = _Episode(PlanConfig(figures=False, model=name), progress=False)
    assert noise_settings(default.model) == {(False, 0.0)}
    cfg = PlanConfig(figures=False, model=name)
    cfg = replace(cfg, gp=replace(cfg.gp, input_noise=True, angle_noise_deg=0.5))
    built = _Episode(cfg, progress=False)
    assert noise_settings(built.model) == {(True, math.radians(0.5))}


def test_the_keys_are_set_from_the_command_line_and_checked():
    cfg = load_config(LongRunConfig, overrides=["gp.input_noise=true",
                                                "gp.angle_noise_deg=0.5"]).gp
    assert isinstance(cfg, ModelConfig)
    assert cfg.input_noise is True and cfg.angle_noise == pytest.approx(math.radians(0.5))
    model = cfg.build_object_centric([0.03, 0.04], 0.05)
    assert noise_settings(model) == {(True, math.radians(0.5))}
    with pytest.raises((ConfigError, InvalidInputError), match="angle_noise_deg"):
        load_config(LongRunConfig, overrides=["gp.angle_noise_deg=-1"])
