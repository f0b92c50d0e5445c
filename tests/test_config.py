"""Config machinery: TOML round trip, overrides, nested keys, and one-line errors."""

from __future__ import annotations

import argparse
import dataclasses
import enum
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import pytest

from ocgp.errors import ConfigError
from ocgp.experiments.config import (
    add_config_arguments,
    config_from_args,
    config_help,
    config_to_dict,
    config_to_toml,
    dump_config,
    format_config_help,
    load_config,
    parse_override,
)


class Shape(enum.Enum):
    CYLINDER = "cylinder"
    BOX = "box"


@dataclass
class ObjectCfg:
    mass: float = field(default=0.5, metadata={"gt": 0, "unit": "kg", "help": "object mass"})
    name: str = "cup"
    shape: Shape = Shape.CYLINDER


@dataclass
class PlannerCfg:
    beta: float = field(default=2.0, metadata={"min": 0, "help": "confidence scale"})
    threshold_deg: float = field(default=20.0, metadata={"gt": 0, "lt": 90, "unit": "deg"})
    kind: Literal["safe", "straight"] = "safe"
    goal: tuple[float, float] = (0.5, 0.2)
    weights: list[float] = field(default_factory=lambda: [1.0, 2.0], metadata={"min": 0})
    horizon: int | None = None

    def validate(self) -> None:
        if self.kind == "straight" and self.horizon is not None:
            raise ValueError("horizon must be none for the straight planner")


@dataclass
class ExpCfg:
    seed: int = field(default=0, metadata={"min": 0, "help": "random seed"})
    name: str = "demo"
    verbose: bool = False
    out: Path | None = None
    n_steps: int | None = 100
    gains: dict[str, float] = field(default_factory=lambda: {"kp": 1.0})
    planner: PlannerCfg = field(default_factory=PlannerCfg)
    objects: list[ObjectCfg] = field(
        default_factory=lambda: [ObjectCfg(), ObjectCfg(0.2, "bottle", Shape.BOX)]
    )


@dataclass
class Required:
    steps: int
    rate: float = 1.0


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Run in a temporary directory so messages show the short relative file name."""
    monkeypatch.chdir(tmp_path)


def write(tmp_path: Path, text: str, name: str = "config.toml") -> Path:
    (tmp_path / name).write_text(text, encoding="utf-8")
    return Path(name)  # relative, as a user would type it


def error_of(cls: type, path: Path | None = None, overrides: list[str] = ()) -> str:
    with pytest.raises(ConfigError) as info:
        load_config(cls, path, overrides)
    message = str(info.value)
    assert "\n" not in message, "errors are one line"
    return message


# -- loading and round trip -------------------------------------------------------------------


def test_defaults_without_file_or_overrides() -> None:
    assert load_config(ExpCfg) == ExpCfg()


def test_round_trip_dump_then_load_is_equal(tmp_path: Path) -> None:
    cfg = load_config(
        ExpCfg,
        overrides=[
            "seed=7",
            "out=runs/a",
            "n_steps=none",
            "planner.beta=0.25",
            "planner.horizon=12",
            "planner.goal=[0.1, -0.3]",
            "objects.1.mass=0.75",
            "objects.0.shape=box",
            "gains.kd=0.5",
        ],
    )
    path = dump_config(cfg, tmp_path / "config.toml", header="resolved\nsecond line")
    assert path.read_text().startswith("# resolved\n# second line\n")
    again = load_config(ExpCfg, path)
    assert again == cfg
    assert again.out == Path("runs/a") and again.n_steps is None
    assert again.planner.goal == (0.1, -0.3) and isinstance(again.planner.goal, tuple)
    assert again.objects[1].mass == 0.75 and again.objects[0].shape is Shape.BOX
    assert again.gains == {"kp": 1.0, "kd": 0.5}
    # dumping the reloaded config gives the same text: the file reproduces itself
    assert config_to_toml(again) == config_to_toml(cfg)


def test_round_trip_of_defaults(tmp_path: Path) -> None:
    path = dump_config(ExpCfg(), tmp_path / "c.toml")
    assert load_config(ExpCfg, path) == ExpCfg()
    # None with a None default is left out; short arrays stay on one line
    text = path.read_text()
    assert "horizon" not in text and "goal = [0.5, 0.2]" in text


def test_file_values_and_types(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        'seed = 3\nverbose = true\n[planner]\nbeta = 1\nkind = "straight"\n'
        '[[objects]]\nmass = 0.1\nname = "mug"\n',
    )
    cfg = load_config(ExpCfg, path)
    assert cfg.seed == 3 and cfg.verbose is True
    assert cfg.planner.beta == 1.0 and isinstance(cfg.planner.beta, float)  # int accepted
    assert cfg.planner.kind == "straight"
    assert cfg.planner.threshold_deg == 20.0  # untouched keys keep their defaults
    assert cfg.objects == [ObjectCfg(0.1, "mug")]  # a list of tables is replaced whole


def test_overrides_win_over_file_and_parse_as_toml(tmp_path: Path) -> None:
    path = write(tmp_path, "seed = 3\n[planner]\nbeta = 1.5\n")
    cfg = load_config(
        ExpCfg,
        path,
        ["planner.beta=2.5", "seed=4", "verbose=true", 'name="with space"', "n_steps=1e3"],
    )
    assert cfg.planner.beta == 2.5 and cfg.seed == 4 and cfg.verbose is True
    assert cfg.name == "with space"
    assert cfg.n_steps == 1000 and isinstance(cfg.n_steps, int)


def test_bare_words_are_strings_and_str_fields_keep_text() -> None:
    cfg = load_config(ExpCfg, overrides=["name=hello", "planner.kind=straight", "out=a/b.txt"])
    assert cfg.name == "hello" and cfg.planner.kind == "straight"
    assert cfg.out == Path("a/b.txt")
    # a str field set to something that reads as a number keeps the text as written
    assert load_config(ExpCfg, overrides=["name=007"]).name == "007"


def test_parse_override() -> None:
    assert parse_override("a.b=[1, 2]") == ("a.b", [1, 2], "[1, 2]")
    assert parse_override(" seed = 3 ") == ("seed", 3, "3")
    assert parse_override("x=a=b") == ("x", "a=b", "a=b")
    assert parse_override('s="q"') == ("s", "q", '"q"')


def test_required_keys(tmp_path: Path) -> None:
    assert load_config(Required, overrides=["steps=3"]) == Required(3)
    message = error_of(Required, write(tmp_path, "rate = 2.0\n"))
    assert "config.toml" in message and "missing required key 'steps'" in message


# -- errors -----------------------------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    message = error_of(ExpCfg, tmp_path / "nope.toml")
    assert "nope.toml" in message and "not found" in message


def test_malformed_toml(tmp_path: Path) -> None:
    message = error_of(ExpCfg, write(tmp_path, "seed = = 3\n"))
    assert "config.toml" in message and "not valid TOML" in message and "line 1" in message


def test_unknown_key_suggests(tmp_path: Path) -> None:
    message = error_of(ExpCfg, overrides=["planner.bta=1"])
    assert message == "--set: unknown key 'planner.bta' (did you mean 'planner.beta'?)"
    message = error_of(ExpCfg, write(tmp_path, "[planner]\nbta = 1\n"))
    assert message.startswith("config.toml: unknown key 'planner.bta'")
    assert "did you mean 'planner.beta'" in message
    message = error_of(ExpCfg, overrides=["plannr.beta=2"])
    assert "unknown key 'plannr.beta'" in message and "'planner.beta'" in message


def test_unknown_key_without_close_match_lists_valid_keys() -> None:
    message = error_of(ExpCfg, overrides=["zzzz=1"])
    assert "unknown key 'zzzz'" in message and "seed, name, verbose" in message


def test_out_of_range(tmp_path: Path) -> None:
    path = write(tmp_path, "[planner]\nbeta = -1\n")
    message = error_of(ExpCfg, path)
    assert message == "config.toml: key 'planner.beta' = -1 is out of range (expected >= 0)"
    message = error_of(ExpCfg, overrides=["planner.threshold_deg=95"])
    assert "'planner.threshold_deg' = 95" in message and "> 0 and < 90" in message
    message = error_of(ExpCfg, overrides=["planner.weights=[1, -2]"])
    assert "'planner.weights' = [1, -2]" in message and "every item >= 0" in message
    message = error_of(ExpCfg, overrides=["planner.beta=nan"])
    assert "'planner.beta' = nan is not a finite number" in message
    message = error_of(ExpCfg, overrides=["objects.1.mass=0"])
    assert "'objects.1.mass' = 0 is out of range (expected > 0)" in message


def test_wrong_type(tmp_path: Path) -> None:
    message = error_of(ExpCfg, overrides=["seed=abc"])
    assert message == "--set: key 'seed' = \"abc\" has the wrong type (expected an integer)"
    assert "expected an integer" in error_of(ExpCfg, overrides=["seed=1.5"])
    assert "expected an integer" in error_of(ExpCfg, overrides=["seed=true"])
    assert "expected a number" in error_of(ExpCfg, overrides=["planner.beta=high"])
    assert "expected true or false" in error_of(ExpCfg, overrides=["verbose=1"])
    message = error_of(ExpCfg, write(tmp_path, "name = 3\n"))
    assert message.startswith("config.toml: key 'name' = 3 has the wrong type")
    message = error_of(ExpCfg, overrides=["planner.goal=[1, 2, 3]"])
    assert "'planner.goal' = [1, 2, 3] has 3 items" in message
    message = error_of(ExpCfg, overrides=["planner.goal=[1, x]"])
    assert "'planner.goal'" in message and "wrong type" in message
    message = error_of(ExpCfg, overrides=["planner=3"])
    assert "'planner' = 3 should be a table" in message
    message = error_of(ExpCfg, overrides=["seed.x=1"])
    assert "'seed' is a value" in message


def test_literal_and_enum_choices() -> None:
    message = error_of(ExpCfg, overrides=["planner.kind=greedy"])
    assert message == '--set: key \'planner.kind\' = "greedy" is not one of "safe", "straight"'
    message = error_of(ExpCfg, overrides=["objects.0.shape=sphere"])
    assert "'objects.0.shape' = \"sphere\"" in message and '"cylinder", "box"' in message


def test_list_index_errors() -> None:
    message = error_of(ExpCfg, overrides=["objects.5.mass=1"])
    assert "index 5 is out of range ('objects' has 2 items)" in message
    assert "index it with a number" in error_of(ExpCfg, overrides=["objects.first.mass=1"])


def test_bad_override_syntax() -> None:
    assert "not of the form key=value" in error_of(ExpCfg, overrides=["seed"])
    assert "empty key part" in error_of(ExpCfg, overrides=["planner..beta=1"])


def test_validate_method_errors_name_the_source(tmp_path: Path) -> None:
    path = write(tmp_path, '[planner]\nkind = "straight"\n')
    message = error_of(ExpCfg, path, ["planner.horizon=3"])
    assert message == (
        "config.toml (with --set overrides): [planner] horizon must be none for the "
        "straight planner"
    )


def test_errors_are_value_errors() -> None:
    with pytest.raises(ValueError):
        load_config(ExpCfg, overrides=["seed=-1"])


def test_not_a_dataclass() -> None:
    with pytest.raises(TypeError):
        load_config(dict)  # type: ignore[arg-type]


# -- help and CLI helpers ---------------------------------------------------------------------


def test_config_help_rows() -> None:
    rows = {key: (default, unit, text) for key, default, unit, text in config_help(ExpCfg)}
    assert rows["seed"] == (0, "", "random seed (>= 0)")
    assert rows["planner.beta"] == (2.0, "", "confidence scale (>= 0)")
    assert rows["planner.threshold_deg"][1] == "deg"
    assert "one of" in rows["planner.kind"][2]
    assert rows["objects.1.mass"] == (0.2, "kg", "object mass (> 0)")
    assert config_help(Required)[0][1] is dataclasses.MISSING
    text = format_config_help(ExpCfg)
    assert "planner.threshold_deg = 20.0 [deg]" in text
    assert "(required)" in format_config_help(Required)


def test_argparse_helpers(tmp_path: Path) -> None:
    path = write(tmp_path, "seed = 5\n")
    parser = argparse.ArgumentParser()
    add_config_arguments(parser)
    args = parser.parse_args(["--config", str(path), "--set", "planner.beta=3", "--set", "seed=6"])
    cfg = config_from_args(ExpCfg, args)
    assert cfg.seed == 6 and cfg.planner.beta == 3.0


def test_config_to_dict_is_toml_ready() -> None:
    data = config_to_dict(load_config(ExpCfg, overrides=["n_steps=none"]))
    assert data["n_steps"] == "none"  # a None whose default is not None is spelled out
    assert "out" not in data  # a None whose default is None is left out
    assert data["planner"]["goal"] == [0.5, 0.2]
    assert data["objects"][1] == {"mass": 0.2, "name": "bottle", "shape": "box"}
