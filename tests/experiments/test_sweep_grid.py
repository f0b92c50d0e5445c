"""``--grid``: items parsed, the product expanded in order, every value checked by the config
engine with one line naming the key and value."""

from __future__ import annotations

import pytest

from ocgp.errors import ConfigError
from ocgp.experiments.plan.episode import PlanConfig
from ocgp.experiments.sweep.grid import expand_grid, parse_grid, parse_grid_item
from ocgp.io.config import load_config


def test_an_item_splits_at_commas_outside_brackets() -> None:
    axis = parse_grid_item("safe.threshold_deg=7, 10")
    assert axis.key == "safe.threshold_deg" and axis.texts == ("7", "10")
    axis = parse_grid_item("gp.init_half_extent=[0.04, 0.1],[0.05, 0.12]")
    assert axis.texts == ("[0.04, 0.1]", "[0.05, 0.12]")
    assert parse_grid_item('scene="paper",crowded').texts == ('"paper"', "crowded")


def test_expansion_is_the_product_in_order_with_validated_values() -> None:
    base = PlanConfig(figures=False, fall_angle_deg=40.0)
    cells = expand_grid(base, ["scene=paper,random", "safe.threshold_deg=7,35"])
    assert [c.values for c in cells] == [
        {"scene": "paper", "safe.threshold_deg": 7.0},
        {"scene": "paper", "safe.threshold_deg": 35.0},
        {"scene": "random", "safe.threshold_deg": 7.0},
        {"scene": "random", "safe.threshold_deg": 35.0}]
    for cell in cells:  # the base's own settings are kept (35 < fall_angle_deg=40 of base)
        assert cell.config.fall_angle_deg == 40.0 and cell.config.figures is False
        assert cell.config.scene == cell.values["scene"]
        assert cell.config.safe.threshold_deg == cell.values["safe.threshold_deg"]
        assert cell.config.safe.beta == base.safe.beta
    assert cells[1].label == "scene=paper, safe.threshold_deg=35"
    assert cells[1].slug == "scene=paper_threshold_deg=35"
    assert len({c.ident for c in cells}) == 4
    # the cell equals what --set of the same values gives
    assert cells[3].config == load_config(PlanConfig, None, [
        "figures=false", "fall_angle_deg=40", "scene=random", "safe.threshold_deg=35"])


def test_no_grid_is_one_cell_of_the_base() -> None:
    base = PlanConfig(figures=False)
    (cell,) = expand_grid(base, [])
    assert cell.config is base and cell.values == {} and cell.ident == "[]"


@pytest.mark.parametrize(("items", "fragments"), [
    (["safe.treshold_deg=7,10"], ["--grid", "safe.treshold_deg", "did you mean",
                                   "safe.threshold_deg"]),
    (["safe.threshold_deg=7,x"], ["--grid", "safe.threshold_deg", '"x"', "wrong type"]),
    (["safe.threshold_deg=7,45"], ["--grid", "safe.threshold_deg=45", "fall_angle_deg"]),
    (["safe.beta=2,1e9"], ["--grid", "safe.beta", "1e9", "out of range"]),
    (["scene=paper,moon"], ["--grid", "scene", "moon"]),
    (["scene=paper", "safe.threshold_deg=7,45"], ["safe.threshold_deg=45", "in the cell",
                                                  "scene=paper"]),
    (["seed=1,2"], ["'seed'", "--seeds"]),
    (["model=oc,fs"], ["'model'", "pairs"]),
    (["safe.beta"], ["'safe.beta'", "key=v1,v2"]),
    (["safe.beta=2,,3"], ["safe.beta", "empty value"]),
    (["safe.beta=2,2"], ["'2' twice"]),
    (["safe.beta=2", "safe.beta=3"], ["'safe.beta' is given twice"]),
    (["safe.threshold_deg=7,7.0"], ["same cell"]),
])
def test_bad_items_are_one_line_naming_key_and_value(items: list[str],
                                                     fragments: list[str]) -> None:
    with pytest.raises(ConfigError) as info:
        expand_grid(PlanConfig(figures=False), items)
    message = str(info.value)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, message


def test_parse_grid_keeps_order() -> None:
    assert [a.key for a in parse_grid(["b.c=1,2", "a=x,y"])] == ["b.c", "a"]


def test_ray_start_up_keeps_ocgps_termination_handlers() -> None:
    """Ray's init installs SIGTERM/SIGHUP handlers that end the process at once; ocgp's own
    (a stopped sweep says ``interrupted``) are put back after it."""
    import signal
    from types import SimpleNamespace

    from ocgp.experiments.sweep.backends import _ray_init

    def ours(signum, frame):  # pragma: no cover - never delivered here
        raise AssertionError

    def init(**_: object) -> None:  # what ray.init does to the handlers
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        signal.signal(signal.SIGHUP, signal.SIG_DFL)

    saved = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        signal.signal(signal.SIGTERM, ours)
        signal.signal(signal.SIGHUP, ours)
        _ray_init(SimpleNamespace(init=init), 1, None)
        assert signal.getsignal(signal.SIGTERM) is ours
        assert signal.getsignal(signal.SIGHUP) is ours
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)
