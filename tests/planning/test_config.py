"""SafePlannerConfig: defaults, units, the checks of every field and the dict round trip."""

from __future__ import annotations

import math

import pytest

from ocgp.errors import ConfigError, InvalidInputError
from ocgp.planning import SafePlannerConfig
from ocgp.planning.config import SafePlannerConfig as FromModule
from ocgp.planning.safe import SafePlannerConfig as FromSafe


def test_one_class_at_every_import_path():
    assert FromModule is SafePlannerConfig is FromSafe


def test_config_defaults_and_units():
    cfg = SafePlannerConfig()
    assert cfg.beta == 2.0
    assert cfg.threshold == pytest.approx(math.radians(cfg.threshold_deg))
    assert cfg.retreat_level == pytest.approx(
        math.radians(cfg.threshold_deg - cfg.retreat_margin_deg)
    )
    assert cfg.probe_step <= cfg.step_size
    assert SafePlannerConfig.from_dict(cfg.to_dict()) == cfg


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("beta", 0.0, "beta must be > 0"),
        ("beta", float("nan"), "beta must be finite"),
        ("threshold_deg", -5.0, "threshold_deg must be > 0"),
        ("step_size", "big", "step_size must be a number"),
        ("grid_resolution", 0.0, "grid_resolution must be > 0"),
        ("max_grid_points", 2.5, "max_grid_points must be an integer"),
        ("max_grid_points", True, "max_grid_points must be an integer"),
        ("max_steps", 0, "max_steps must be >= 1"),
        ("retreat_margin_deg", 10.0, "retreat_margin_deg must be below threshold_deg"),
        ("retreat_margin_deg", -1.0, "retreat_margin_deg must be >= 0"),
        ("segment_spacing", 0.05, "segment_spacing must not exceed step_size"),
        ("probe_step", 0.05, "probe_step must not exceed step_size"),
        ("known_sigma_fraction", 1.5, "known_sigma_fraction must be in"),
        ("retreat_distance", -0.1, "retreat_distance must be > 0"),
        ("max_probes_per_cell", 0, "max_probes_per_cell must be >= 1"),
    ],
)
def test_config_errors_name_the_field(field, value, match):
    with pytest.raises(InvalidInputError, match=f"SafePlannerConfig.{match}"):
        SafePlannerConfig(**{"threshold_deg": 10.0, field: value})


def test_config_from_dict_errors_name_source_and_key():
    with pytest.raises(ConfigError, match=r"run\.toml.*unknown planner key\(s\) \['bta'\]"):
        SafePlannerConfig.from_dict({"bta": 2.0}, source="run.toml")
    with pytest.raises(ConfigError, match=r"run\.toml: SafePlannerConfig\.beta must be > 0"):
        SafePlannerConfig.from_dict({"beta": -1.0}, source="run.toml")
