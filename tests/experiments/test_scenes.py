"""Planning scenes: the geometry rules every scene must keep, and one real straight push."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp import InvalidInputError
from ocgp.experiments.scene.catalog import make_scene

EE_RADIUS = 0.012


def check_row_rules(scene, narrow_gaps):
    ys = np.array([s.y for s in scene.specs])
    radii = np.array([s.radius for s in scene.specs])
    order = np.argsort(ys)
    gaps = np.diff(ys[order]) - radii[order][:-1] - radii[order][1:]
    assert np.all(gaps > 0), "bottles overlap"
    if narrow_gaps:
        assert np.all(gaps < 2 * EE_RADIUS), "a gap lets the end effector through untouched"
    x_min, x_max, y_min, y_max = scene.workspace
    reach = radii + EE_RADIUS
    assert ys[order][0] - reach[order][0] < y_min and ys[order][-1] + reach[order][-1] > y_max
    assert x_min < scene.start_xy[0] < min(s.x for s in scene.specs) < scene.goal_x < x_max


@pytest.mark.parametrize("seed", range(10))
def test_paper_scene_rules(seed):
    scene = make_scene("paper", seed)
    check_row_rules(scene, narrow_gaps=True)
    assert len(scene.specs) == 5
    assert scene.kinds[2] == "tipping"  # on the straight line from the start
    assert "pushing" in scene.kinds
    assert make_scene("paper", seed) == scene  # deterministic


@pytest.mark.parametrize("seed", range(10))
def test_random_scene_rules(seed):
    scene = make_scene("random", seed)
    check_row_rules(scene, narrow_gaps=False)
    assert 3 <= len(scene.specs) <= 7


def test_different_seeds_give_different_scenes():
    assert make_scene("paper", 0).specs != make_scene("paper", 1).specs


def test_straight_push_through_the_paper_row_tips_the_middle_bottle():
    from ocgp.sim import TabletopPushEnv

    scene = make_scene("paper", 0)
    env = TabletopPushEnv(objects=list(scene.specs), seed=0, workspace=scene.workspace)
    obs, info = env.reset(options={"ee_xy": scene.start_xy})
    worst = 0.0
    while obs["ee_pose"][0] < scene.goal_x and info["steps"] < 60:
        obs, _, _, _, info = env.step([0.02, 0.0])
        worst = max(worst, float(np.rad2deg(info["tip_angles_true"][2])))
    assert worst > 30.0 and info["fallen"][2]


def test_unknown_scene_is_named():
    with pytest.raises(InvalidInputError, match="'papr'"):
        make_scene("papr", 0)
