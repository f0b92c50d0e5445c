"""SafePlannerConfig: defaults, units, the checks of every field and the TOML round trip."""

from __future__ import annotations

import math

import pytest

from ocgp.errors import ConfigError, InvalidInputError
from ocgp.io.config import config_to_toml, load_config
from ocgp.planning import SafePlannerConfig
from ocgp.planning.config import SafePlannerConfig as FromModule
from ocgp.planning.safe import SafePlannerConfig as FromSafe


def test_one_class_at_every_import_path():
    assert FromModule is SafePlannerConfig is FromSafe


def test_config_defaults_and_units(tmp_path):
    cfg = SafePlannerConfig()
    assert cfg.beta == 2.0
    assert cfg.threshold == pytest.approx(math.radians(cfg.threshold_deg))
    assert cfg.retreat_level == pytest.approx(
        math.radians(cfg.threshold_deg - cfg.retreat_margin_deg)
    )
    assert cfg.probe_step <= cfg.step_size
    path = tmp_path / "safe.toml"
    path.write_text(config_to_toml(SafePlannerConfig(retreat_distance=0.01)))
    assert load_config(SafePlannerConfig, path) == SafePlannerConfig(retreat_distance=0.01)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("beta", 0.0, "key 'beta' = 0.0 is out of range (expected > 0 and <= 10)"),
        ("beta", float("nan"), "key 'beta' = nan is not a finite number"),
        ("threshold_deg", -5.0, "key 'threshold_deg' = -5.0 is out of range"),
        ("step_size", "big", "key 'step_size' = \"big\" has the wrong type (expected a number)"),
        ("grid_resolution", 0.0, "key 'grid_resolution' = 0.0 is out of range"),
        ("max_grid_points", 2.5, "key 'max_grid_points' = 2.5 has the wrong type"),
        ("max_steps", 0, "key 'max_steps' = 0 is out of range (expected >= 1 and <= 100000)"),
        ("retreat_margin_deg", 10.0, "retreat_margin_deg = 10 must be below threshold_deg = 10"),
        ("retreat_margin_deg", -1.0, "key 'retreat_margin_deg' = -1.0 is out of range"),
        ("segment_spacing", 0.05, "segment_spacing = 0.05 must not exceed step_size = 0.02"),
        ("probe_step", 0.05, "probe_step = 0.05 must not exceed step_size = 0.02"),
        ("known_sigma_fraction", 1.5, "key 'known_sigma_fraction' = 1.5 is out of range"),
        ("retreat_distance", -0.1, "key 'retreat_distance' = -0.1 is out of range"),
        ("max_probes_per_cell", 0, "key 'max_probes_per_cell' = 0 is out of range"),
    ],
)
def test_config_errors_name_the_field(field, value, message):
    with pytest.raises(InvalidInputError) as info:  # a ConfigError is an InvalidInputError
        SafePlannerConfig(**{"threshold_deg": 10.0, field: value})
    assert isinstance(info.value, ConfigError)
    assert str(info.value).startswith(f"SafePlannerConfig: {message}"), str(info.value)


def test_config_file_errors_name_source_and_key(tmp_path):
    path = tmp_path / "run.toml"
    path.write_text("bta = 2.0\n")
    unknown = r"run\.toml: unknown key 'bta' \(did you mean 'beta'\?\)"
    with pytest.raises(ConfigError, match=unknown):
        load_config(SafePlannerConfig, path)
    path.write_text("beta = -1.0\n")
    with pytest.raises(ConfigError, match=r"run\.toml: key 'beta' = -1.0 is out of range"):
        load_config(SafePlannerConfig, path)
