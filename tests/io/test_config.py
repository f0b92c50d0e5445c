"""The declarative config engine: declarations, TOML round trip, overrides, one-line errors."""

from __future__ import annotations

import dataclasses
import enum
import textwrap
import tomllib
from pathlib import Path
from typing import Literal, Self

import pytest
from pydantic import model_validator

import ocgp.io.config
from ocgp.errors import ConfigError
from ocgp.io.config import (
    INT_LIMIT,
    config_class,
    config_help,
    config_to_dict,
    config_to_toml,
    dump_config,
    format_config_help,
    load_config,
    parse_override,
    setting,
)


class Shape(enum.Enum):
    CYLINDER = "cylinder"
    BOX = "box"


@config_class
class ObjectCfg:
    mass: float = setting(default=0.5, gt=0, unit="kg", help="object mass")
    name: str = "cup"
    shape: Shape = Shape.CYLINDER


@config_class
class PlannerCfg:
    """A planner.

    Attributes:
        goal: where to go (m). Second sentence is dropped.
    """

    beta: float = setting(default=2.0, ge=0, help="confidence scale")
    threshold_deg: float = setting(default=20.0, gt=0, lt=90, unit="deg")
    kind: Literal["safe", "straight"] = "safe"
    goal: tuple[float, float] = (0.5, 0.2)
    weights: list[float] = setting(default_factory=lambda: [1.0, 2.0], ge=0)
    horizon: int | None = None

    @model_validator(mode="after")
    def _straight_has_no_horizon(self) -> Self:
        if self.kind == "straight" and self.horizon is not None:
            raise ValueError("horizon must be none for the straight planner")
        return self


@config_class
class ExpCfg:
    seed: int = setting(default=0, ge=0, help="random seed")
    name: str = "demo"
    verbose: bool = False
    out: Path | None = None
    n_steps: int | None = 100
    gains: dict[str, float] = setting(default_factory=lambda: {"kp": 1.0})
    planner: PlannerCfg = setting(default_factory=PlannerCfg)
    objects: list[ObjectCfg] = setting(
        default_factory=lambda: [ObjectCfg(), ObjectCfg(mass=0.2, name="bottle", shape=Shape.BOX)])


@config_class
class Required:
    steps: int
    rate: float = 1.0


@config_class
class Bounded:
    """Numbers of the open-loop experiments' kind: bounded ints and floats, a section."""

    seed: int = setting(default=0, ge=0, le=2**32 - 1)
    moments: int = setting(default=4, ge=1, le=12)
    noise_std_deg: float = setting(default=0.6, gt=0, lt=90, unit="deg")
    beta: float = setting(default=2.0, ge=0, le=10)
    half_extent: tuple[float, float] = setting(default=(0.03, 0.08), gt=0, le=0.5, unit="m")
    radius: float | None = setting(default=0.1, gt=0, le=1.0)


@config_class
class Free:
    n: int = 0
    x: float = 0.0


@config_class(frozen=True)
class Frozen:
    beta: float = setting(default=2.0, le=10)

    def __post_init__(self) -> None:
        if self.beta <= 0:
            raise ValueError(f"Frozen.beta must be > 0; got {self.beta}")


@config_class
class WithFrozen:
    fall_angle_deg: float = setting(default=30.0, gt=0, lt=90)
    safe: Frozen = setting(default_factory=lambda: Frozen(beta=3.0))

    @model_validator(mode="after")
    def _below_fall(self) -> Self:
        if self.safe.beta >= self.fall_angle_deg:
            raise ValueError(f"safe.beta={self.safe.beta:g} must be below "
                             f"fall_angle_deg={self.fall_angle_deg:g}")
        return self


@config_class
class Child(Free):
    extra: Literal["a", "b"] = setting(default="a", help="a choice")


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Run in a temporary directory so messages show the short relative file name."""
    monkeypatch.chdir(tmp_path)


def write(tmp_path: Path, text: str, name: str = "config.toml") -> Path:
    (tmp_path / name).write_text(text, encoding="utf-8")
    return Path(name)  # relative, as a user would type it


def error_of(cls: type, path: Path | None = None, overrides: list[str] | None = None) -> str:
    with pytest.raises(ConfigError) as info:
        load_config(cls, path, overrides or [])
    message = str(info.value)
    assert "\n" not in message, "errors are one line"
    assert "pydantic" not in message and "validation error" not in message
    return message


# -- declarations -------------------------------------------------------------------------


def test_config_classes_are_dataclasses() -> None:
    cfg = ExpCfg()
    assert dataclasses.is_dataclass(cfg) and cfg.planner.beta == 2.0
    again = dataclasses.replace(cfg, seed=3)
    assert again.seed == 3 and again.planner == cfg.planner
    assert Child().extra == "a" and Child(n=2).n == 2
    assert [f.name for f in dataclasses.fields(Child)] == ["n", "x", "extra"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        Frozen().beta = 1.0  # type: ignore[misc]


def test_direct_construction_errors_are_one_config_error_line() -> None:
    with pytest.raises(ConfigError) as info:
        PlannerCfg(beta=-1)
    assert str(info.value) == "PlannerCfg: key 'beta' = -1 is out of range (expected >= 0)"
    with pytest.raises(ValueError) as error:  # a ConfigError is a ValueError
        Frozen(beta=-1)
    assert str(error.value) == "Frozen: Frozen.beta must be > 0; got -1.0"
    with pytest.raises(ConfigError, match="^PlannerCfg: unknown key 'bta'"):
        PlannerCfg(bta=1)  # type: ignore[call-arg]
    with pytest.raises(ConfigError, match="^ExpCfg: key 'seed' = 1.5 has the wrong type"):
        dataclasses.replace(ExpCfg(), seed=1.5)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="^PlannerCfg: horizon must be none"):
        PlannerCfg(kind="straight", horizon=3)


def test_item_bounds_apply_to_every_item() -> None:
    assert Bounded(half_extent=(0.1, 0.5)).half_extent == (0.1, 0.5)
    message = error_of(Bounded, overrides=["half_extent=[0.1, 0.6]"])
    assert message == ("--set: key 'half_extent' = [0.1, 0.6] is out of range "
                       "(expected every item > 0 and <= 0.5)")
    message = error_of(Bounded, overrides=["half_extent=[0.1, 1e300]"])
    assert "every item > 0 and <= 0.5" in message


# -- loading and round trip ---------------------------------------------------------------


def test_defaults_without_file_or_overrides() -> None:
    assert load_config(ExpCfg) == ExpCfg()
    assert load_config(WithFrozen).safe.beta == 3.0  # a section's factory values are defaults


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


def test_toml_text_is_what_earlier_runs_wrote() -> None:
    """The layout of config.toml as the engine this one replaced (the hand-written
    ocgp.experiments.config) wrote it; tests/io/test_old_configs.py checks real runs' files."""
    cfg = load_config(ExpCfg, overrides=["n_steps=none", "objects.0.shape=box"])
    assert config_to_toml(cfg, header="h") == (
        '# h\n\nseed = 0\nname = "demo"\nverbose = false\nn_steps = "none"\nobjects = [\n'
        '    { mass = 0.5, name = "cup", shape = "box" },\n'
        '    { mass = 0.2, name = "bottle", shape = "box" },\n]\n\n'
        "[gains]\nkp = 1.0\n\n"
        '[planner]\nbeta = 2.0\nthreshold_deg = 20.0\nkind = "safe"\ngoal = [0.5, 0.2]\n'
        "weights = [1.0, 2.0]\n")


def test_an_earlier_runs_file_loads(tmp_path: Path) -> None:
    path = write(tmp_path, '# resolved config\n\nseed = 2\nn_steps = "none"\nout = "none"\n'
                           '[planner]\ngoal = [0.1, 0.2]\nhorizon = "none"\n'
                           'weights = [3, 4.5]\n[[objects]]\nmass = 1\n')
    cfg = load_config(ExpCfg, path)
    assert cfg.seed == 2 and cfg.n_steps is None and cfg.out is None
    assert cfg.planner.goal == (0.1, 0.2) and cfg.planner.weights == [3.0, 4.5]
    assert cfg.objects == [ObjectCfg(mass=1.0)]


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
    assert cfg.objects == [ObjectCfg(mass=0.1, name="mug")]  # a list of tables is replaced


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
    assert load_config(ExpCfg, overrides=["verbose=True"]).verbose is True
    assert load_config(ExpCfg, overrides=["objects.0.shape=BOX"]).objects[0].shape is Shape.BOX


def test_parse_override() -> None:
    assert parse_override("a.b=[1, 2]") == ("a.b", [1, 2], "[1, 2]")
    assert parse_override(" seed = 3 ") == ("seed", 3, "3")
    assert parse_override("x=a=b") == ("x", "a=b", "a=b")
    assert parse_override('s="q"') == ("s", "q", '"q"')


def test_required_keys(tmp_path: Path) -> None:
    assert load_config(Required, overrides=["steps=3"]) == Required(steps=3)
    message = error_of(Required, write(tmp_path, "rate = 2.0\n"))
    assert message == "config.toml: missing required key 'steps'"


# -- errors -------------------------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    message = error_of(ExpCfg, tmp_path / "nope.toml")
    assert "nope.toml" in message and "not found" in message
    assert "is a directory" in error_of(ExpCfg, tmp_path)


def test_malformed_toml(tmp_path: Path) -> None:
    message = error_of(ExpCfg, write(tmp_path, "seed = = 3\n"))
    assert "config.toml" in message and "not valid TOML" in message and "line 1" in message
    (tmp_path / "bad.toml").write_bytes(b"name = \"\xff\"\n")
    assert "not valid" in error_of(ExpCfg, Path("bad.toml"))


def test_unknown_key_suggests(tmp_path: Path) -> None:
    message = error_of(ExpCfg, overrides=["planner.bta=1"])
    assert message == "--set: unknown key 'planner.bta' (did you mean 'planner.beta'?)"
    message = error_of(ExpCfg, write(tmp_path, "[planner]\nbta = 1\n"))
    assert message.startswith("config.toml: unknown key 'planner.bta'")
    assert "did you mean 'planner.beta'" in message
    message = error_of(ExpCfg, overrides=["plannr.beta=2"])
    assert "unknown key 'plannr.beta'" in message and "'planner.beta'" in message
    message = error_of(ExpCfg, overrides=["objects.0.mas=2"])
    assert "unknown key 'objects.0.mas'" in message


def test_unknown_key_comes_before_other_errors() -> None:
    message = error_of(ExpCfg, overrides=["seed=-1", "sed=3"])
    assert message == "--set: unknown key 'sed' (did you mean 'seed'?)"


def test_unknown_key_without_close_match_lists_valid_keys() -> None:
    message = error_of(ExpCfg, overrides=["zzzz=1"])
    assert "unknown key 'zzzz'" in message and "seed, name, verbose" in message
    message = error_of(ExpCfg, overrides=["objects.0.zzzzzzzzzzzzzzzzzzzz=1"])
    assert message.endswith("(valid keys in [objects.0]: mass, name, shape)")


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
    assert "expected an integer" in error_of(ExpCfg, overrides=['seed="3"'])
    assert "expected a number" in error_of(ExpCfg, overrides=["planner.beta=high"])
    assert "expected true or false" in error_of(ExpCfg, overrides=["verbose=1"])
    assert "expected true or false" in error_of(ExpCfg, overrides=["verbose=yes"])
    message = error_of(ExpCfg, write(tmp_path, "name = 3\n"))
    assert message.startswith("config.toml: key 'name' = 3 has the wrong type")
    message = error_of(ExpCfg, overrides=["planner.goal=[1, 2, 3]"])
    assert message == ("--set: key 'planner.goal' = [1, 2, 3] has 3 items (expected a list of 2 "
                       "items (a number, a number))")
    message = error_of(ExpCfg, overrides=["planner.goal=[1, x]"])
    assert "'planner.goal'" in message and "wrong type" in message
    message = error_of(ExpCfg, overrides=["planner=3"])
    assert message == ("--set: key 'planner' = 3 should be a table of PlannerCfg keys "
                       "(set them as planner.KEY)")
    message = error_of(ExpCfg, overrides=["seed.x=1"])
    assert "'seed' is a value" in message
    message = error_of(ExpCfg, overrides=["planner.weights.0.x=1"])
    assert "'planner.weights.0' is a value" in message
    message = error_of(ExpCfg, overrides=["objects=3"])
    assert "'objects' = 3 has the wrong type (expected a list of tables of ObjectCfg keys)" \
        in message
    message = error_of(ExpCfg, overrides=["n_steps=abc"])
    assert "'n_steps' = \"abc\" has the wrong type (expected an integer)" in message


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


def test_class_checks_name_the_source(tmp_path: Path) -> None:
    path = write(tmp_path, '[planner]\nkind = "straight"\n')
    message = error_of(ExpCfg, path, ["planner.horizon=3"])
    assert message == (
        "config.toml (with --set overrides): [planner] horizon must be none for the "
        "straight planner"
    )
    assert load_config(ExpCfg, path).planner.kind == "straight"
    message = error_of(WithFrozen, overrides=["safe.beta=-1"])
    assert message == "--set: [safe] Frozen.beta must be > 0; got -1.0"
    message = error_of(WithFrozen, overrides=["fall_angle_deg=2"])
    assert message == "--set: safe.beta=3 must be below fall_angle_deg=2"
    assert error_of(WithFrozen, overrides=["safe.beta=11"]) == (
        "--set: key 'safe.beta' = 11 is out of range (expected <= 10)")


def test_errors_are_value_errors() -> None:
    with pytest.raises(ValueError):
        load_config(ExpCfg, overrides=["seed=-1"])


def test_not_a_config_class() -> None:
    with pytest.raises(TypeError):
        load_config(dict)

    @dataclasses.dataclass
    class Plain:
        x: int = 0

    with pytest.raises(TypeError, match="@config_class"):
        load_config(Plain)


# -- numbers never overflow ---------------------------------------------------------------


@pytest.mark.parametrize("text", ["1e300", "1e30", str(10**30), "-1e300"])
@pytest.mark.parametrize("key", ["seed", "moments", "noise_std_deg", "beta", "radius"])
def test_absurd_numbers_are_out_of_range(key: str, text: str) -> None:
    message = error_of(Bounded, overrides=[f"{key}={text}"])
    assert message.startswith(f"--set: key '{key}' = {text} is out of range (expected "), message


def test_numbers_never_overflow_in_the_engine(tmp_path: Path) -> None:
    cases = {
        "beta=1" + "0" * 400: "is out of range",  # an int beyond the float range
        "noise_std_deg=inf": "'noise_std_deg' = inf is not a finite number",
        "radius=1e400": "'radius' = 1e400 is not a finite number",
        "beta=nan": "'beta' = nan is not a finite number",
        "seed=" + "9" * 5000: "integer of 5000 digits is far beyond any option's range",
        "moments=" + "9" * 400: "'moments' = an integer of 400 digits is out of range",
        "moments=inf": "'moments' = inf has the wrong type (expected an integer)",
    }
    for item, fragment in cases.items():
        message = error_of(Bounded, overrides=[item])
        assert fragment in message and len(message) < 300, item
    message = error_of(Bounded, overrides=["noise_std_deg=1e300"])
    assert message == ("--set: key 'noise_std_deg' = 1e300 is out of range "
                       "(expected > 0 and < 90)")
    big = write(tmp_path, "seed = " + "9" * 5000 + "\n", "big.toml")
    with pytest.raises(ConfigError, match="big.toml: not valid TOML: .* thousands of digits"):
        load_config(Bounded, big)


def test_int_fields_without_a_max_still_fit_64_bits() -> None:
    assert load_config(Free, None, [f"n={INT_LIMIT}"]).n == INT_LIMIT
    for text in (str(INT_LIMIT + 1), "1e300", f"-{INT_LIMIT + 2}"):
        message = error_of(Free, overrides=[f"n={text}"])
        assert f"'n' = {text} is too large for an integer" in message
    message = error_of(Free, overrides=["x=1" + "0" * 400])
    assert "'x' = an integer of 401 digits is too large for a number" in message
    assert load_config(Free, None, ["x=1e300"]).x == 1e300  # finite: no bound, no error


# -- help ---------------------------------------------------------------------------------


def test_config_help_rows() -> None:
    rows = {key: (default, unit, text) for key, default, unit, text in config_help(ExpCfg)}
    assert rows["seed"] == (0, "", "random seed (>= 0)")
    assert rows["planner.beta"] == (2.0, "", "confidence scale (>= 0)")
    assert rows["planner.threshold_deg"] == (20.0, "deg", "(> 0, < 90)")
    assert rows["planner.kind"] == ("safe", "", '(one of "safe", "straight")')
    assert rows["planner.goal"] == ([0.5, 0.2], "", "where to go (m)")
    assert rows["planner.weights"] == ([1.0, 2.0], "", "(>= 0)")
    assert rows["objects.1.mass"] == (0.2, "kg", "object mass (> 0)")
    assert rows["objects.1.name"][0] == "bottle"
    assert config_help(Required)[0][1] is dataclasses.MISSING
    assert dict((k, d) for k, d, _, _ in config_help(WithFrozen))["safe.beta"] == 3.0
    text = format_config_help(ExpCfg)
    assert "planner.threshold_deg = 20.0 [deg]" in text
    assert "(required)" in format_config_help(Required)
    rows = {key: text for key, _, _, text in config_help(Bounded)}
    assert rows["half_extent"] == "(> 0, <= 0.5)"


def test_config_to_dict_is_toml_ready() -> None:
    data = config_to_dict(load_config(ExpCfg, overrides=["n_steps=none"]))
    assert data["n_steps"] == "none"  # a None whose default is not None is spelled out
    assert "out" not in data  # a None whose default is None is left out
    assert data["planner"]["goal"] == [0.5, 0.2]
    assert data["objects"][1] == {"mass": 0.2, "name": "bottle", "shape": "box"}
    assert tomllib.loads(config_to_toml(ExpCfg()))["planner"]["weights"] == [1.0, 2.0]


def test_configs_pickle_for_worker_processes() -> None:
    import pickle

    cfg = load_config(ExpCfg, overrides=["planner.beta=3", "objects.0.shape=box"])
    assert pickle.loads(pickle.dumps(cfg)) == cfg
    assert pickle.loads(pickle.dumps(Frozen(beta=4.0))) == Frozen(beta=4.0)


def test_the_documented_example_runs(tmp_path: Path) -> None:
    doc = ocgp.io.config.__doc__ or ""
    code = doc.split("::\n", 1)[1].split("\nField types", 1)[0]
    write(tmp_path, "seed = 1\n[planner]\nkind = \"straight\"\n", "exp.toml")
    namespace: dict[str, object] = {}
    exec(compile(textwrap.dedent(code), "example", "exec", dont_inherit=True), namespace)
    cfg = namespace["cfg"]
    assert (cfg.seed, cfg.planner.beta, cfg.planner.kind) == (3, 2.5, "straight")  # type: ignore[attr-defined]
    with pytest.raises(ConfigError, match=r"^exp.toml \(with --set overrides\): \[planner\] "):
        load_config(namespace["PlanningConfig"], Path("exp.toml"),  # type: ignore[arg-type]
                    ["planner.horizon=3"])


@config_class(aliases={"plan": "planner"})
class Aliased:
    seed: int = setting(default=0, ge=0)
    planner: PlannerCfg = setting(default_factory=PlannerCfg)


@config_class
class AliasedChild(Aliased):
    extra: int = 1


def test_an_alias_names_its_section_in_overrides_and_files(tmp_path: Path) -> None:
    for cls in (Aliased, AliasedChild):  # a subclass keeps its base's aliases
        assert load_config(cls, overrides=["plan.beta=2.5"]).planner.beta == 2.5
        path = tmp_path / "a.toml"
        path.write_text("seed = 3\n[plan]\nbeta = 1.5\n")
        cfg = load_config(cls, path)
        assert (cfg.seed, cfg.planner.beta) == (3, 1.5)
        assert "[planner]" in config_to_toml(cfg) and "[plan]" not in config_to_toml(cfg)
    path.write_text("[plan]\nbeta = 1.5\n[planner]\nbeta = 2.0\n")
    with pytest.raises(ConfigError, match=r"\[plan\] and \[planner\] are the same section"):
        load_config(Aliased, path)
    with pytest.raises(ConfigError, match=r"out of range.*\('plan' is another name of 'planner'\)"):
        load_config(Aliased, overrides=["plan.beta=-1"])
    path.write_text("[plan]\nbeta = -1\n")
    with pytest.raises(ConfigError, match=r"a.toml: key 'planner.beta'.*another name"):
        load_config(Aliased, path)
    with pytest.raises(ConfigError, match=r"unknown key 'planner.nonsense'.*another name"):
        load_config(Aliased, overrides=["plan.nonsense=1"])
    with pytest.raises(ConfigError) as info:  # no alias given: no note
        load_config(Aliased, overrides=["planner.beta=-1"])
    assert "another name" not in str(info.value)


def test_an_alias_must_name_a_field_by_another_name() -> None:
    with pytest.raises(TypeError, match="alias"):
        @config_class(aliases={"plan": "nowhere"})
        class Bad:
            seed: int = 0
    with pytest.raises(TypeError, match="alias"):
        @config_class(aliases={"seed": "planner"})
        class Clash:
            seed: int = 0
            planner: PlannerCfg = setting(default_factory=PlannerCfg)
