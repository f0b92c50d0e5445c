"""The harder scene families and the per-seed preset variation: the generation rules each
family documents (counts, ranges, no overlap, reproducible, the straight line blocked)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp.experiments.scene.catalog import make_scene
from ocgp.experiments.scene.families import (
    CLUTTER_COUNT,
    CLUTTER_MIN_GAP,
    CLUTTER_REGION,
    CROWDED_GAP,
    CROWDED_ROW,
    EE_RADIUS,
    PRESET_SPREAD,
    vary_preset,
)
from ocgp.sim import ObjectSpec

SEEDS = range(12)


def surface_gaps(specs):
    xy = np.array([(s.x, s.y) for s in specs])
    r = np.array([s.radius for s in specs])
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) - r[:, None] - r[None]
    return d[np.triu_indices(len(specs), 1)]


def blocks_line(scene):
    """Bottles the end effector's straight path (y = start y, start to goal) would touch."""
    y0 = scene.start_xy[1]
    return [s for s in scene.specs
            if abs(s.y - y0) < s.radius + EE_RADIUS and scene.start_xy[0] < s.x < scene.goal_x]


def check_preset_ranges(spec, kind):
    base = getattr(ObjectSpec, kind)()
    for key, spread in PRESET_SPREAD.items():
        ratio = getattr(spec, key) / getattr(base, key)
        assert 1 - spread - 1e-12 <= ratio <= 1 + spread + 1e-12, (key, ratio)
    # the kind holds over the ranges: tipping bottles tip, pushing bottles slide
    assert spec.tips_at(0.12) == (kind == "tipping")


@pytest.mark.parametrize("seed", SEEDS)
def test_crowded_rules(seed):
    scene = make_scene("crowded", seed)
    rows = {}
    for spec, kind in zip(scene.specs, scene.kinds, strict=True):
        rows.setdefault(spec.name.split("-")[0], []).append((spec, kind))
        check_preset_ranges(spec, kind)
    assert len(rows) == 2
    ws = scene.workspace
    for row in rows.values():
        specs = sorted((s for s, _ in row), key=lambda s: s.y)
        kinds = [k for _, k in sorted(row, key=lambda p: p[0].y)]
        assert CROWDED_ROW[0] <= len(specs) <= CROWDED_ROW[1]
        gaps = [b.y - a.y - a.radius - b.radius for a, b in zip(specs, specs[1:], strict=False)]
        assert min(gaps) > 0 and max(gaps) < 2 * EE_RADIUS  # no gap lets the end effector by
        assert CROWDED_GAP[0] - 1e-9 <= min(gaps) and max(gaps) <= CROWDED_GAP[1] + 0.01
        # no way around a row: the workspace ends inside the outer bottles' reach
        assert specs[0].y - specs[0].radius - EE_RADIUS < ws[2]
        assert specs[-1].y + specs[-1].radius + EE_RADIUS > ws[3]
        assert 1 <= kinds.count("pushing") <= 3
        nearest = min(range(len(specs)), key=lambda i: abs(specs[i].y - scene.start_xy[1]))
        assert kinds[nearest] == "tipping"
    assert min(surface_gaps(scene.specs)) > 0
    on_line = {s.name.split("-")[0] for s in blocks_line(scene)}
    assert on_line == set(rows)  # the straight line meets a bottle of each row
    assert ws[0] < scene.start_xy[0] < min(s.x for s in scene.specs)
    assert max(s.x for s in scene.specs) < scene.goal_x < ws[1]
    assert make_scene("crowded", seed) == scene


@pytest.mark.parametrize("seed", SEEDS)
def test_clutter_rules(seed):
    scene = make_scene("clutter", seed)
    assert CLUTTER_COUNT[0] <= len(scene.specs) <= CLUTTER_COUNT[1]
    x_min, x_max, y_min, y_max = CLUTTER_REGION
    for spec, kind in zip(scene.specs, scene.kinds, strict=True):
        check_preset_ranges(spec, kind)
        assert x_min <= spec.x <= x_max and y_min <= spec.y <= y_max
    assert min(surface_gaps(scene.specs)) >= CLUTTER_MIN_GAP - 1e-12
    line = blocks_line(scene)
    assert line and scene.kinds[scene.specs.index(line[0])] == "tipping"
    assert max(s.x + s.radius for s in scene.specs) < scene.goal_x
    assert make_scene("clutter", seed) == scene


def test_families_vary_with_seed_and_counts_cover_the_range():
    for name, (lo, hi) in (("crowded", (2 * CROWDED_ROW[0], 2 * CROWDED_ROW[1])),
                           ("clutter", CLUTTER_COUNT)):
        counts = {len(make_scene(name, s).specs) for s in range(30)}
        assert counts <= set(range(lo, hi + 1)) and len(counts) >= 2
        assert make_scene(name, 0).specs != make_scene(name, 1).specs


def test_vary_preset_draws_in_range_and_placement_wins():
    rng = np.random.default_rng(0)
    specs = [vary_preset("pushing", rng, x=0.1, name="p") for _ in range(200)]
    for s in specs:
        check_preset_ranges(s, "pushing")
        assert s.x == 0.1 and s.name == "p"
    assert np.std([s.mass for s in specs]) > 0.02
    fixed = vary_preset("tipping", np.random.default_rng(1), radius=0.041)
    assert fixed.radius == 0.041
    # the radius draw is still made: the next parameters drawn are the same either way
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    vary_preset("tipping", a, radius=0.041)
    vary_preset("tipping", b)
    assert a.random() == b.random()


def test_straight_push_in_a_crowded_scene_tips_the_bottle_on_the_line():
    from ocgp.sim import TabletopPushEnv

    scene = make_scene("crowded", 0)
    env = TabletopPushEnv(objects=list(scene.specs), seed=0, workspace=scene.workspace)
    obs, info = env.reset(options={"ee_xy": scene.start_xy})
    worst = 0.0
    while obs["ee_pose"][0] < -0.02 and info["steps"] < 40:
        obs, _, _, _, info = env.step([0.02, 0.0])
        worst = max(worst, float(np.rad2deg(info["tip_angles_true"].max())))
    assert worst > math.degrees(0.3)  # far past any threshold used (10 deg)
