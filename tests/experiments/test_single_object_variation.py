"""Per-seed bottles of the open-loop experiments: drawn around the preset within the documented
ranges, the probe's depths following the drawn radius; ``vary_bottle = false`` keeps the
preset."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.experiments.open_loop.multi import MultiObjectConfig, multi_probe, multi_scene
from ocgp.experiments.open_loop.single import (
    SingleObjectConfig,
    pushing_probe,
    single_scene,
    tipping_probe,
)
from ocgp.experiments.scene.families import PRESET_SPREAD
from ocgp.sim import ObjectSpec


def in_range(spec, kind):
    base = getattr(ObjectSpec, kind)()
    return all(abs(getattr(spec, k) / getattr(base, k) - 1) <= s + 1e-12
               for k, s in PRESET_SPREAD.items())


@pytest.mark.parametrize("kind", ["tipping", "pushing"])
def test_single_bottle_varies_with_seed_within_the_ranges(kind):
    specs = [single_scene(SingleObjectConfig(object=kind, seed=s)).specs[0] for s in range(8)]
    assert all(in_range(s, kind) for s in specs)
    assert len({s.mass for s in specs}) == 8 and len({s.radius for s in specs}) == 8
    assert all(s.tips_at(0.12) == (kind == "tipping") for s in specs)
    assert single_scene(SingleObjectConfig(object=kind, seed=3)).specs[0] == specs[3]
    fixed = single_scene(SingleObjectConfig(object=kind, seed=3, vary_bottle=False)).specs[0]
    assert fixed == getattr(ObjectSpec, kind)(x=0.0, y=0.0, yaw=0.0)


@pytest.mark.parametrize("radius", [0.036, 0.04, 0.044])
def test_probes_reach_as_far_past_the_surface_for_any_radius(radius):
    shift = 0.04 - radius
    tip = tipping_probe(0.01, radius)
    pushes = tip[(tip[:, 1] > -0.1) & (np.abs(tip[:, 0]) > 1e-12)]  # the four +x pushes
    assert pushes[:, 0].max() == pytest.approx(-0.02 + shift)
    side = tip[(np.abs(tip[:, 0]) < 1e-12) & (tip[:, 1] < 0)]  # the push along +y
    assert side[:, 1].max() == pytest.approx(-0.025 + shift)
    push = pushing_probe(0.01, radius)
    assert push[:, 0].max() == pytest.approx(-0.02 + 0.035 * 3 + shift)


def test_multi_bottles_vary_within_the_ranges_and_probes_follow_radii():
    scene = multi_scene(MultiObjectConfig(objects=4, seed=2))
    kinds = ["tipping", "pushing", "tipping", "pushing"]
    assert all(in_range(s, k) for s, k in zip(scene.specs, kinds, strict=True))
    radii = [s.radius for s in scene.specs]
    np.testing.assert_allclose(scene.probe, multi_probe(kinds, 0.01, radii))
    deepest = multi_probe(kinds, 0.01, radii)[:, 0].max()  # pass 2 on a pushing bottle
    assert deepest == pytest.approx(0.10 + 0.04 - min(radii[1], radii[3]))
    other = multi_scene(MultiObjectConfig(objects=4, seed=3))
    assert [s.mass for s in other.specs] != [s.mass for s in scene.specs]


@pytest.mark.parametrize(("command", "module", "runner"),
                         [("single", "open_loop.single", "run_single"),
                          ("multi", "open_loop.multi", "run_multi")])
def test_robot_flag_reaches_the_open_loop_config(command, module, runner, monkeypatch,
                                                 tmp_path, capsys):
    import importlib

    from ocgp.cli import main

    mod = importlib.import_module(f"ocgp.experiments.{module}")
    seen = []

    def fake(cfg, out, overwrite=False, progress=True):
        seen.append((cfg, str(out)))
        raise SystemExit(0)

    monkeypatch.setattr(mod, runner, fake)
    with pytest.raises(SystemExit):
        main(["experiment", command, "--robot", "panda", "--quiet"])
    cfg, out = seen[0]
    assert cfg.robot == "panda" and "-panda-s0" in out
