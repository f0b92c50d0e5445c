"""PushTask: the action limit, noisy angles, latched falls and termination."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.sim import ObjectSpec, SceneConfig, TabletopPhysics, TaskConfig
from ocgp.sim.task import PushTask


def test_actions_longer_than_max_step_are_scaled_down() -> None:
    task = PushTask(TaskConfig(max_step=0.02), 0)
    np.testing.assert_allclose(task.clip_action(np.array([0.3, 0.4])), [0.012, 0.016])
    short = np.array([0.01, 0.0])
    assert task.clip_action(short) is short


def test_falls_latch_until_reset_and_end_the_episode_when_asked() -> None:
    scene = SceneConfig(objects=[ObjectSpec.tipping(), ObjectSpec.pushing(x=0.2)])
    physics = TabletopPhysics(scene)
    physics.reset(np.array([-0.3, 0.0]))
    task = PushTask(TaskConfig(obs_noise_std=0.0, terminate_on_fall=True), 2)
    obs, info = task.observe(physics, np.random.default_rng(0))
    assert not info["fallen"].any() and not task.terminated
    np.testing.assert_array_equal(obs["tip_angles"], info["tip_angles_true"])
    physics.place(0, 0.0, 0.0, 0.0)
    adr = physics.model.jnt_qposadr[physics.model.joint("obj0_free").id]
    physics.data.qpos[adr + 3 : adr + 7] = [math.cos(0.3), math.sin(0.3), 0.0, 0.0]  # 0.6 rad
    physics.set_state(physics.get_state())
    _, info = task.observe(physics, np.random.default_rng(0))
    assert info["fallen"].tolist() == [True, False] and task.terminated
    physics.place(0, 0.0, 0.0, 0.0)
    _, info = task.observe(physics, np.random.default_rng(0))
    assert info["fallen"][0], "the flag stays set until reset"
    task.reset()
    assert not task.fallen.any()


def test_noise_is_drawn_from_the_given_generator() -> None:
    physics = TabletopPhysics(SceneConfig())
    physics.reset(np.array([-0.3, 0.0]))
    task = PushTask(TaskConfig(obs_noise_std=0.1), 1)
    a, _ = task.observe(physics, np.random.default_rng(5))
    b, info = task.observe(physics, np.random.default_rng(5))
    assert a["tip_angles"] == b["tip_angles"] != info["tip_angles_true"]


def test_task_config_declares_its_ranges() -> None:
    assert TaskConfig().fall_angle == pytest.approx(math.radians(30.0))
    with pytest.raises(InvalidInputError, match="TaskConfig.obs_noise_std must be >= 0; got -0.1"):
        TaskConfig(obs_noise_std=-0.1)
    with pytest.raises(InvalidInputError, match="TaskConfig.terminate_on_fall must be a bool"):
        TaskConfig(terminate_on_fall="yes")  # type: ignore[arg-type]
