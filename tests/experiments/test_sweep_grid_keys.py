"""Key forms of a sweep: an episode key written with or without ``episode.`` in ``--set``
(:func:`sweep_override`) and ``--grid`` (:func:`grid_items`), the sweep's own keys never read
as episode keys, and the ambiguous ones refused with the spelling to use."""

from __future__ import annotations

import pytest

from ocgp.errors import ConfigError
from ocgp.experiments.sweep.config import SWEEP_KEYS, SweepConfig, grid_items, sweep_override
from ocgp.experiments.sweep.grid import EPISODE_KEYS, expand_grid, parse_grid_item
from ocgp.io.config import config_to_toml, load_config


def assert_one_line(error: Exception, fragments: list[str]) -> None:
    """The error's message is one line holding every fragment."""
    message = str(error)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, message


def test_the_prefix_is_never_an_episode_key_and_the_key_sets_are_disjoint() -> None:
    # The forms are told apart by the first key alone; that needs these two facts.
    assert "episode" not in EPISODE_KEYS and "episode" in SWEEP_KEYS
    assert not SWEEP_KEYS & EPISODE_KEYS


@pytest.mark.parametrize(("item", "expected"), [
    ("safe.threshold_deg=7", "episode.safe.threshold_deg=7"),
    ("gp.budget=100", "episode.gp.budget=100"),
    ("scene=crowded", "episode.scene=crowded"),
    (" safe.beta = 2.5", "episode.safe.beta= 2.5"),
    ("episode.safe.beta=2.5", "episode.safe.beta=2.5"),   # the sweep's spelling: as today
    ('pairs=["straight"]', 'pairs=["straight"]'),         # the sweep's own keys stay
    ("seeds=0-3", "seeds=0-3"),
    ("jobs=2", "jobs=2"),
    ('grid=["safe.beta=2,3"]', 'grid=["safe.beta=2,3"]'),
    ("bogus=1", "bogus=1"),                               # unknown: the engine says so
    ("safe.beta", "safe.beta"),                           # malformed: the engine says so
])
def test_a_set_item_gets_the_sweeps_spelling(item: str, expected: str) -> None:
    assert sweep_override(item) == expected


def test_both_set_spellings_give_the_same_config() -> None:
    short = load_config(SweepConfig, None, [sweep_override("safe.threshold_deg=7"),
                                            sweep_override("gp.kind=sparse")])
    long = load_config(SweepConfig, None, ["episode.safe.threshold_deg=7",
                                           "episode.gp.kind=sparse"])
    assert short == long
    assert short.episode.safe.threshold_deg == 7.0 and short.episode.gp.kind == "sparse"


@pytest.mark.parametrize(("item", "fragments"), [
    ("seed=3", ["--set", "'seed'", "ambiguous", "--seeds 3", "--set seeds=3"]),
    ("planner=safe", ["--set", "'planner'", "ambiguous", "pairs=[", "safe/oc"]),
    ("model=oc", ["--set", "'model'", "pairs"]),
    ("episode.seed=3", ["--set", "'seed'", "--seeds 3"]),  # the sweep would overwrite it
    ("episode.planner=straight", ["--set", "'planner'", "pairs=["]),
])
def test_keys_the_sweep_sets_per_episode_are_refused_in_one_line(item: str,
                                                                 fragments: list[str]) -> None:
    with pytest.raises(ConfigError) as info:
        sweep_override(item)
    assert_one_line(info.value, fragments)


def test_grid_items_lose_the_prefix_and_keep_their_values() -> None:
    assert grid_items(["episode.safe.threshold_deg=7,10", "gp.kind=exact,sparse",
                       "episode.gp.init_half_extent=[0.04, 0.1],[0.05, 0.1]"]) == [
        "safe.threshold_deg=7,10", "gp.kind=exact,sparse",
        "gp.init_half_extent=[0.04, 0.1],[0.05, 0.1]"]
    assert parse_grid_item("episode.safe.beta=2,3").key == "safe.beta"
    short = expand_grid(SweepConfig().episode, ["safe.beta=2,3"])
    long = expand_grid(SweepConfig().episode, ["episode.safe.beta=2,3"])
    assert [c.values for c in long] == [c.values for c in short] == [
        {"safe.beta": 2.0}, {"safe.beta": 3.0}]


def test_a_config_names_its_grid_one_way() -> None:
    cfg = load_config(SweepConfig, None, ['grid=["episode.safe.beta=2,3"]'])
    assert cfg.grid == ["safe.beta=2,3"]
    assert 'grid = ["safe.beta=2,3"]' in config_to_toml(cfg)


@pytest.mark.parametrize(("items", "fragments"), [
    (["pairs=safe/oc,straight"], ["--grid", "'pairs'", "the sweep's", "--set pairs="]),
    (["episode.jobs=1,2"], ["--grid", "'jobs'", "the sweep's"]),
    (["episode.seed=1,2"], ["--grid", "'seed'", "--seeds"]),
    (["safe.beta=2", "episode.safe.beta=3"], ["'safe.beta' is given twice"]),
    (["episode.safe.beta"], ["key=v1,v2"]),
])
def test_bad_grid_items_are_one_line(items: list[str], fragments: list[str]) -> None:
    with pytest.raises(ConfigError) as info:
        grid_items(items)
    assert_one_line(info.value, fragments)
