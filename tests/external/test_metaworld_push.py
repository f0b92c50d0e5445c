"""metaworld-push: Meta-World's push-v3 behind the World interface, against the package's
own observation, state and success signal."""

from __future__ import annotations

import numpy as np
import pytest

from external_checks import EXTERNAL_ONLY, check_observation

pytest.importorskip("metaworld", reason=EXTERNAL_ONLY)

from ocgp.errors import InvalidInputError  # noqa: E402
from ocgp.geometry import tip_angle  # noqa: E402
from ocgp.world import World  # noqa: E402
from ocgp.world.external import make_world  # noqa: E402
from ocgp.world.external.baselines import run_baseline  # noqa: E402
from ocgp.world.perception import PerceptionConfig  # noqa: E402


@pytest.fixture(scope="module")
def pushed():
    """A world after a reset and a push of the puck along +y (the hand starts in front)."""
    world = make_world("metaworld-push")
    first = world.reset(seed=0)
    puck = first.object_poses[0, :2]
    moments = [first]
    for target in ([puck[0], first.ee_xy[1]], [puck[0], puck[1] + 0.05]):
        for _ in range(12):
            moments.append(world.step(np.array(target)))
    yield world, moments
    world.close()


def test_reset_and_step_speak_the_protocol(pushed) -> None:
    world, moments = pushed
    assert isinstance(world, World)
    assert world.description.n_objects == 1 and world.description.robot == "sawyer"
    for k, obs in enumerate(moments):
        check_observation(obs, k)
    assert np.all(np.diff([m.time for m in moments]) > 0)
    first = moments[0]
    assert abs(first.robot_pose[2] - world.backend.push_z) < 0.005  # at the pushing height
    assert np.linalg.norm(first.ee_xy - world.backend.start_xy()) < 0.005


def test_pose_is_the_env_observation_and_the_body_state(pushed) -> None:
    world, moments = pushed
    raw = world.controls.raw_observation()
    obs = moments[-1]
    assert np.allclose(obs.object_poses[0, :3], raw[4:7])
    assert np.allclose(obs.object_poses[0, 3:], raw[7:11] / np.linalg.norm(raw[7:11]))
    assert np.allclose(obs.robot_pose[:3], raw[0:3])
    body = world.controls.env.data.body("obj")  # the simulator's own state
    assert np.allclose(obs.object_poses[0, :3], body.xpos, atol=1e-9)
    truth = world.evaluation.truth()
    assert np.allclose(truth.object_poses[0, :3], body.xpos)
    assert np.all(obs.pose_cov == 0) and obs.tip_angles[0] == pytest.approx(
        float(tip_angle(truth.object_poses[0])), abs=1e-6)
    # the push moved the puck along +y, and the world saw it move
    assert obs.object_poses[0, 1] - moments[0].object_poses[0, 1] > 0.02


def test_the_controller_reaches_its_target() -> None:
    world = make_world("metaworld-push")
    obs = world.reset(seed=1)
    target = obs.ee_xy + np.array([-0.03, -0.04])
    for _ in range(5):
        obs = world.step(target)
    assert np.linalg.norm(obs.ee_xy - target) < 0.005
    assert abs(obs.robot_pose[2] - world.backend.push_z) < 0.005
    # a target beyond max_step is shortened to it
    before = obs.ee_xy
    obs = world.step(before + np.array([0.3, 0.0]))
    assert np.linalg.norm(obs.ee_xy - before) < world.max_step + 0.005
    world.close()


def test_seeds_fix_the_task() -> None:
    a, b = make_world("metaworld-push"), make_world("metaworld-push")
    pa, pb = a.reset(seed=3).object_poses, b.reset(seed=3).object_poses
    assert np.array_equal(pa, pb) and np.array_equal(a.task.goal, b.task.goal)
    assert not np.allclose(a.reset(seed=4).object_poses, pa)
    a.close()
    b.close()


def test_success_is_the_environments_signal() -> None:
    world = make_world("metaworld-push", approach=False)
    world.reset(seed=2)
    from metaworld.policies import SawyerPushV3Policy

    policy = SawyerPushV3Policy()
    flags = []
    for _ in range(120):
        world.controls.raw_step(np.clip(policy.get_action(world.controls.raw_observation()),
                                        -1, 1))
        truth = world.evaluation.truth()
        # push-v3's own criterion: the puck within 5 cm of the goal (3-D)
        near = np.linalg.norm(world.controls.raw_observation()[4:7] - world.task.goal) <= 0.05
        assert truth.extras["env_success"] == near
        flags.append(truth.extras["env_success"])
    assert any(flags) and not flags[0]
    world.close()


def test_expert_baseline_succeeds() -> None:
    episode = run_baseline("metaworld-push", 0)
    assert episode.success and episode.env_steps < 100 and episode.final_distance <= 0.05


def test_perception_noise_reaches_the_observation() -> None:
    world = make_world("metaworld-push", perception=PerceptionConfig(pose_noise_m=0.004),
                       seed=5)
    obs = world.reset(seed=0)
    truth = world.evaluation.truth()
    assert obs.pose_cov[0, 0, 0] == pytest.approx(0.004 ** 2)
    error = np.linalg.norm(obs.object_poses[0, :2] - truth.object_poses[0, :2])
    assert 0 < error < 5 * 0.004 * np.sqrt(2)
    world.close()
    with pytest.raises(InvalidInputError, match="perception.occlusion"):
        make_world("metaworld-push", perception=PerceptionConfig(occlusion=True))
