"""The push task in the external worlds (``ocgp experiment push --world ...``), end to end at a
small size: the object-centric planner and the scripted policy of each world, what their
metrics and data say against the environment's own judge and state, and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from external_checks import EXTERNAL_ONLY

pytest.importorskip("metaworld", reason=EXTERNAL_ONLY)  # the marker of .venv-external

from cli_runner import run as run_cli  # noqa: E402
from ocgp.experiments.push.config import PushConfig  # noqa: E402
from ocgp.experiments.push.external import (  # noqa: E402
    ExternalPushEpisode,
    run_world_push,
    world_overrides,
)
from ocgp.io.config import load_config  # noqa: E402

WORLDS = ["metaworld-push", "fetch-push", "fetch-tallbox"]
KEYS = {"success", "pushes", "learning_pushes", "final_pos_err_m", "final_yaw_err_deg",
        "violations", "fallen", "planner_ms_median", "calibration", "env_success",
        "env_steps", "env_step_limit", "final_distance_m", "cpu_s", "world"}
SMALL = ["mpc.samples=24", "mpc.iterations=2", "mpc.horizon=2", "figures=false"]


def _cfg(world: str, *sets: str) -> PushConfig:
    return load_config(PushConfig, None, [*world_overrides(world), f"world={world}", *SMALL,
                                          *sets])


@pytest.mark.parametrize("world", WORLDS)
def test_a_short_object_centric_episode_per_world(world, tmp_path) -> None:
    out = tmp_path / world
    metrics = run_world_push(_cfg(world, "model=oc", "seed=1", "push.max_pushes=2"), out,
                             progress=False)
    assert KEYS <= set(metrics)
    assert metrics["world"] == world and metrics["final_yaw_err_deg"] is None
    assert 1 <= metrics["pushes"] <= 2
    assert 0 < metrics["env_steps"] <= metrics["env_step_limit"]
    assert metrics["success"] == (metrics["env_success"] and (
        world != "fetch-tallbox" or (metrics["violations"] == 0 and metrics["fallen"] == 0)))
    assert set(metrics["calibration"]) == {"dx", "dy", "dyaw"}
    on_disk = json.loads((out / "metrics.json").read_text())
    assert on_disk["env_steps"] == metrics["env_steps"]
    assert on_disk["figures"] == "off"  # .venv-external has no matplotlib
    with np.load(out / "data.npz") as data:
        n = metrics["pushes"]
        assert data["push"].shape == (n, 3) and data["moved"].shape == (n, 3)
        # per world step: the environment's step count never goes back, ends at the metric
        steps = data["step_env_steps"]
        assert np.all(np.diff(steps) >= 0) and steps[-1] == metrics["env_steps"]
        assert np.allclose(data["env_goal"][:2], data["goal"][:2])
    assert (out / "config.toml").is_file() and (out / "pushes.jsonl").is_file()


@pytest.mark.parametrize("world", WORLDS)
def test_the_scripted_policy_per_world_is_judged_by_the_environment(world) -> None:
    episode = ExternalPushEpisode(_cfg(world, "model=scripted", "seed=0"))
    try:
        episode.run()
        metrics = episode.metrics(0.0)
        truth = episode.world.evaluation.truth()
        assert metrics["pushes"] is None and metrics["calibration"] is None
        assert metrics["env_steps"] == episode.world.env_steps
        assert metrics["env_success"] == bool(truth.extras["env_success"])
        # the episode stops at the environment's first success, or at its step limit
        assert metrics["env_success"] or episode.world.truncated
        distance = float(np.linalg.norm(truth.object_poses[0, :3] - episode.world.task.goal))
        assert metrics["final_distance_m"] == pytest.approx(distance, abs=1e-5)
    finally:
        episode.close()
    if world != "fetch-tallbox":  # the known behaviour on seed 0 (docs/external.md)
        assert metrics["success"] and metrics["env_success"]
        assert metrics["final_distance_m"] <= 0.05


def test_the_planner_sees_the_environments_goal_and_the_yaw_is_free() -> None:
    episode = ExternalPushEpisode(_cfg("fetch-push", "model=oc", "seed=3"))
    try:
        goal = episode.world.task.goal
        assert np.allclose(episode.scene.goal[:2], goal[:2])
        inner = episode.planner.planner
        state = np.array([*episode.scene.start[:2], 1.234])
        episode.planner.decide(episode.obs.ee_xy, state)
        assert inner.goal[2] == pytest.approx(1.234)  # the goal's yaw follows the object's
        assert np.allclose(inner.goal[:2], goal[:2])
        # the Fetch defaults: the robot's side of the step (3 cm, gain 1.6)
        assert episode.world.max_step == pytest.approx(0.03)
        assert episode.world.controller.gain == pytest.approx(1.6)
    finally:
        episode.close()


def test_the_cli_runs_a_world_and_refuses_its_object(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    code, stdout, _ = run_cli(["experiment", "push", "--world", "fetch-push", "--model",
                               "scripted", "--seed", "2", "--out", out], capsys)
    assert code == 0 and "fetch-push scripted seed 2" in stdout
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["world"] == "fetch-push" and KEYS <= set(metrics)
    config = (out / "config.toml").read_text()
    assert 'world = "fetch-push"' in config and "gain = 1.6" in config
    code, _, err = run_cli(["experiment", "push", "--world", "fetch-push", "--object",
                            "lshape", "--out", tmp_path / "bad"], capsys)
    assert code != 0 and "--object lshape" in err and len(err.strip().splitlines()) == 1


def test_the_tall_boxs_friction_and_the_pushing_height_reach_the_model() -> None:
    episode = ExternalPushEpisode(_cfg("fetch-tallbox", "model=oc", "seed=0",
                                       "external.box_friction=0.3",
                                       "external.push_height_m=0.1"))
    try:
        model = episode.world.controls.env.model
        assert model.geom("object0").friction[0] == pytest.approx(0.3)
        assert episode.world.backend.push_z == pytest.approx(0.4 + 0.1)
        assert episode.ee_height == pytest.approx(0.5)
    finally:
        episode.close()


def test_an_episode_at_its_goal_before_any_step_lets_the_environment_judge() -> None:
    # seed 126 of FetchPush starts 2.1 cm from its goal: within the planner's 3 cm at once
    episode = ExternalPushEpisode(_cfg("fetch-push", "model=oc", "seed=126"))
    try:
        episode.run()
        metrics = episode.metrics(0.0)
    finally:
        episode.close()
    assert metrics["pushes"] == 0
    assert metrics["env_steps"] == 1 and metrics["env_success"] and metrics["success"]
