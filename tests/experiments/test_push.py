"""The push episode in real MuJoCo scenes, at a small size: every model end to end, what it
records against the world's truth, reproducibility from seed and config, bottles kept below
the threshold, and the sweep's rows."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ocgp.experiments.push.config import PushConfig
from ocgp.experiments.push.episode import PushEpisode, run_push
from ocgp.experiments.push.scene import BOTTLE_CLEARANCE, NOMINAL_CONTACT_FRICTION, push_scene
from ocgp.experiments.push.sweep import parse_variant, run_push_sweep
from ocgp.geometry.outcomes import displacement
from ocgp.io.config import load_config

pytest.importorskip("mujoco")

SMALL = ["push.max_pushes=3", "mpc.samples=24", "mpc.iterations=2", "mpc.horizon=2",
         "figures=false"]
KEYS = {"success", "pushes", "learning_pushes", "final_pos_err_m", "final_yaw_err_deg",
        "violations", "fallen", "planner_ms_median", "calibration"}


def _cfg(*sets: str) -> PushConfig:
    return load_config(PushConfig, None, [*SMALL, *sets])


@pytest.mark.parametrize("model", ["oc", "fs", "analytic", "scripted"])
def test_a_short_episode_of_each_model_runs_and_reports(model, tmp_path) -> None:
    out = tmp_path / model
    metrics = run_push(_cfg(f"model={model}", "seed=1"), out, progress=False)
    assert KEYS <= set(metrics)
    assert metrics["pushes"] == 3 and metrics["violations"] == 0
    assert metrics["planner_ms_median"] >= 0
    on_disk = json.loads((out / "metrics.json").read_text())
    assert on_disk["pushes"] == 3
    with np.load(out / "data.npz") as data:
        assert data["push"].shape == (3, 3) and data["moved"].shape == (3, 3)
        assert data["step_poses"].shape[1] == 1
    if model in ("oc", "fs", "analytic"):
        assert set(metrics["calibration"]) == {"dx", "dy", "dyaw"}
        assert all(metrics["calibration"][o]["n"] == 3 for o in ("dx", "dy", "dyaw"))
    else:
        assert metrics["calibration"] is None and metrics["learning_pushes"] == 0


def test_the_recorded_displacement_is_the_worlds_and_pushes_move_the_box() -> None:
    episode = PushEpisode(_cfg("model=scripted", "seed=2", "push.max_pushes=2"))
    episode.run()
    data = episode.arrays()
    index = data["step_push_index"]
    true = data["step_poses_true"][:, 0]
    for k in range(2):
        steps = np.flatnonzero(index == k)
        # without perception the observed poses are the truth; the stroke is inside the push
        np.testing.assert_allclose(data["step_poses"][:, 0], true)
        moved_whole = displacement(true[steps[0] - 1], true[steps[-1]])
        assert np.all(np.abs(data["moved"][k] - moved_whole) < [0.01, 0.01, 0.2])
    assert float(np.hypot(*data["moved"][0, :2])) > 0.01  # the first push moved the box


def test_a_run_is_reproducible_from_its_seed_and_config(tmp_path) -> None:
    cfg = _cfg("model=oc", "seed=3", "push.max_pushes=2")
    run_push(cfg, tmp_path / "a", progress=False)
    run_push(load_config(PushConfig, tmp_path / "a" / "config.toml"), tmp_path / "b",
             progress=False)
    assert (tmp_path / "a" / "data.npz").read_bytes() == (tmp_path / "b" / "data.npz").read_bytes()


def test_the_scene_is_drawn_from_the_seed() -> None:
    a, b = push_scene(_cfg("seed=4")), push_scene(_cfg("seed=4"))
    np.testing.assert_array_equal(a.goal, b.goal)
    assert not np.array_equal(a.goal, push_scene(_cfg("seed=5")).goal)
    dist = float(np.hypot(*a.goal[:2]))
    assert 0.10 <= dist <= 0.20
    assert abs(math.remainder(a.goal[2] - a.start[2], 2 * math.pi)) <= math.radians(45) + 1e-9
    scene = push_scene(_cfg("seed=4", "scene=bottles", "push.bottles=3", "object=lshape"))
    assert 2 <= len(scene.specs) <= 4 and scene.specs[0].name == "lshape"
    way = scene.goal[:2] - scene.start[:2]
    for spec in scene.specs[1:]:  # clear of the object's straight way to the goal
        p = np.array([spec.x, spec.y])
        t = np.clip(np.dot(p - scene.start[:2], way) / np.dot(way, way), 0.0, 1.0)
        gap = np.hypot(*(p - scene.start[:2] - t * way))
        assert gap >= scene.shape.circumradius + BOTTLE_CLEARANCE


def test_bottles_stay_below_the_threshold_and_bound_the_paths(tmp_path) -> None:
    metrics = run_push(_cfg("model=oc", "seed=0", "scene=bottles", "push.bottles=3"),
                       tmp_path / "run", progress=False)
    assert metrics["violations"] == 0 and metrics["fallen"] == 0
    assert metrics["max_tip_deg"] < 10.0
    assert 1 <= metrics["bottles"] <= 3
    with np.load(tmp_path / "run" / "data.npz") as data:
        assert data["step_poses"].shape[1] == 1 + metrics["bottles"]


def test_the_analytic_models_nominal_friction_is_the_simulators() -> None:
    from ocgp.sim import SceneConfig

    assert NOMINAL_CONTACT_FRICTION == SceneConfig().ee_friction


def test_the_sweep_writes_its_rows_and_reads_finished_runs_back(tmp_path) -> None:
    base = _cfg("push.max_pushes=2")
    summary = run_push_sweep(base, ["scripted", "analytic@0.5"], [0, 1], tmp_path, False)
    assert [r["variant"] for r in summary["rows"]] == ["scripted"] * 2 + ["analytic@0.5"] * 2
    cell = summary["variants"]["analytic@0.5"]
    assert cell["n"] == 2 and 0.0 <= cell["wilson95"][0] <= cell["wilson95"][1] <= 1.0
    config = (tmp_path / "analytic@0.5-s1" / "config.toml").read_text()
    assert "analytic_friction_scale = 0.5" in config
    stamp = (tmp_path / "scripted-s0" / "metrics.json").stat().st_mtime_ns
    again = run_push_sweep(base, ["scripted"], [0], tmp_path, False)
    assert (tmp_path / "scripted-s0" / "metrics.json").stat().st_mtime_ns == stamp
    assert again["rows"][0]["pushes"] == summary["rows"][0]["pushes"]
    assert (tmp_path / "table.md").read_text().startswith("| model | success |")
    assert parse_variant("analytic@1.5") == ("analytic", 1.5)


def test_the_bottle_bound_asks_only_near_the_bottles_and_answers_the_same() -> None:
    from ocgp.experiments.push.episode import BottleTipBound
    from ocgp.experiments.push.scene import BOTTLE_INTERACTION
    from ocgp.geometry import pose_from_xy_yaw
    from ocgp.models import MultiObjectModel

    tips = MultiObjectModel.build(2, [0.03, 0.04], interaction_radius=BOTTLE_INTERACTION,
                                  beta=2.0)
    tips.initialise_boundary(0.12)
    poses = np.stack([pose_from_xy_yaw(0.1, 0.05, 0.0, 0.0),
                      pose_from_xy_yaw(-0.12, 0.0, 0.0, 0.4)])
    for x in np.linspace(0.0, 0.06, 7):  # a few steps near the first bottle
        tips.observe(pose_from_xy_yaw(x, 0.05, 0.12), poses, np.array([0.01 * x, 0.0]))
    full = BottleTipBound(tips, 0.12, math.radians(10.0), 2.0)
    near = BottleTipBound(tips, 0.12, math.radians(10.0), 2.0, reach=BOTTLE_INTERACTION + 0.02)
    full.poses = near.poses = poses
    points = np.random.default_rng(3).uniform([-0.3, -0.2], [0.3, 0.2], (400, 2))
    np.testing.assert_allclose(near.upper(points), full.upper(points), rtol=0, atol=1e-12)
    far = points[np.min(np.hypot(points[:, None, 0] - poses[None, :, 0],
                                 points[:, None, 1] - poses[None, :, 1]), axis=1) > 0.13]
    assert far.shape[0] > 100 and np.all(near.upper(far) == 0.0)
    assert np.any(full.upper(points) > math.radians(10.0))  # unknown zones stay forbidden
