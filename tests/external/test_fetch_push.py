"""fetch-push and fetch-tallbox: gymnasium-robotics' FetchPush-v4 behind the World
interface, against the package's own observation, state and success signal; the tall box
edited through MjSpec."""

from __future__ import annotations

import numpy as np
import pytest

from external_checks import EXTERNAL_ONLY, check_observation

pytest.importorskip("metaworld", reason=EXTERNAL_ONLY)  # the marker of .venv-external
mujoco = pytest.importorskip("mujoco")

from ocgp.geometry import tip_angle  # noqa: E402
from ocgp.world.external import make_world  # noqa: E402
from ocgp.world.external.baselines import ScriptedPusher, run_baseline  # noqa: E402
from ocgp.world.external.frames import quat_from_intrinsic_xyz  # noqa: E402


def _wxyz_to_xyzw(q):
    return np.array([q[1], q[2], q[3], q[0]])


def _same_rotation(p, q) -> bool:
    return abs(abs(float(np.dot(p, q))) - 1.0) < 1e-9


def test_euler_observation_maps_to_the_body_quaternion() -> None:
    world = make_world("fetch-push")
    world.reset(seed=0)
    env = world.controls.env
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        env.data.joint("object0:joint").qpos[3:] = q  # MuJoCo's w-first order
        mujoco.mj_forward(env.model, env.data)
        euler = env._get_obs()["observation"][11:14]  # the package's own observation
        assert _same_rotation(quat_from_intrinsic_xyz(euler),
                              _wxyz_to_xyzw(env.data.body("object0").xquat))
    world.close()


def test_pushed_block_pose_is_the_body_pose() -> None:
    world = make_world("fetch-push")
    obs = world.reset(seed=4)
    pusher = ScriptedPusher()
    moments = [obs]
    for _ in range(12):
        obs = world.step(pusher.target(world, obs.ee_xy, obs.object_poses[0, :2],
                                       world.task.goal[:2]))
        moments.append(obs)
    for k, m in enumerate(moments):
        check_observation(m, k)
    body = world.controls.env.data.body("object0")
    assert np.allclose(obs.object_poses[0, :3], body.xpos, atol=1e-9)
    assert _same_rotation(obs.object_poses[0, 3:], _wxyz_to_xyzw(body.xquat))
    raw = world.controls.raw_observation()["observation"]
    assert np.allclose(obs.robot_pose[:3], raw[0:3])
    assert np.linalg.norm(obs.object_poses[0, :2] - moments[0].object_poses[0, :2]) > 0.03
    world.close()


def test_the_controller_reaches_its_target_and_the_step_limit_holds() -> None:
    world = make_world("fetch-push")
    obs = world.reset(seed=2)
    target = obs.ee_xy + np.array([0.0, 0.04]) * np.sign(0.75 - obs.ee_xy[1] + 1e-9)
    for _ in range(4):
        obs = world.step(target)
    assert np.linalg.norm(obs.ee_xy - target) < 0.005
    assert abs(obs.robot_pose[2] - world.backend.push_z) < 0.01
    assert world.env_steps == 4  # one environment step per world step
    for _ in range(60):
        last = world.step(target)
    truth = world.evaluation.truth()
    assert world.env_steps == 50 and truth.extras["env_truncated"]
    assert truth.extras["env_step_limit"] == 50
    assert np.array_equal(world.step(target).object_poses, last.object_poses)
    world.close()


def test_success_is_the_environments_signal() -> None:
    world = make_world("fetch-push")
    obs = world.reset(seed=0)
    pusher, flags = ScriptedPusher(), []
    while not world.truncated:
        obs = world.step(pusher.target(world, obs.ee_xy, obs.object_poses[0, :2],
                                       world.task.goal[:2]))
        truth = world.evaluation.truth()
        near = np.linalg.norm(obs.object_poses[0, :3] - world.task.goal) < 0.05
        assert truth.extras["env_success"] == near  # FetchPush's own criterion, in 3-D
        flags.append(truth.extras["env_success"])
    assert any(flags) and not flags[0]
    world.close()


def test_scripted_pusher_succeeds() -> None:
    episode = run_baseline("fetch-push", 1)
    assert episode.success and episode.env_steps <= 50


def test_tallbox_is_edited_at_load_and_stands() -> None:
    world = make_world("fetch-tallbox", half_size=(0.025, 0.025, 0.1))
    obs = world.reset(seed=0)
    env = world.controls.env
    assert np.allclose(env.model.geom("object0").size, [0.025, 0.025, 0.1])
    assert env.model.geom("object0").priority == 1
    assert obs.object_poses[0, 2] == pytest.approx(0.5, abs=0.002)  # standing on the table
    assert np.degrees(obs.tip_angles[0]) < 1.0
    assert world.task.goal[2] == pytest.approx(obs.object_poses[0, 2], abs=1e-6)
    world.close()


def _push_into(name: str, **options):
    """Go behind the object (the scripted pusher's approach), then push it along +y, 1 cm a
    step; the tip angles seen and the truth."""
    world = make_world(name, **options)
    obs = world.reset(seed=4)
    pusher = ScriptedPusher()
    reach = float(world.description.object_radii[0]) + world.description.ee_radius
    for _ in range(30):
        obj = obs.object_poses[0, :2]
        if obs.ee_xy[1] < obj[1] - reach and abs(obs.ee_xy[0] - obj[0]) < 0.015:
            break  # behind it, on the pushing line
        obs = world.step(pusher.target(world, obs.ee_xy, obj, obj + np.array([0.0, 0.3])))
    else:
        pytest.fail("the pusher did not get behind the object")
    assert np.degrees(obs.tip_angles[0]) < 1.0  # not touched on the way
    world.max_step = 0.01
    seen = []
    for _ in range(8):
        obs = world.step(obs.ee_xy + np.array([0.0, 0.01]))
        truth = world.evaluation.truth()
        seen.append(float(obs.tip_angles[0]))
        assert obs.tip_angles[0] == pytest.approx(float(tip_angle(truth.object_poses[0])),
                                                  abs=1e-9)
        # and against MuJoCo's own rotation matrix: the body's z axis against the world's
        xmat = world.controls.env.data.body("object0").xmat.reshape(3, 3)
        assert obs.tip_angles[0] == pytest.approx(float(np.arccos(np.clip(xmat[2, 2], -1, 1))),
                                                  abs=1e-6)
    assert not world.truncated
    world.close()
    return np.degrees(seen), truth


def test_tallbox_tips_when_pushed_high_and_the_angle_is_measured() -> None:
    tips, truth = _push_into("fetch-tallbox", push_height=0.13)
    assert tips[-1] > 5.0  # pushed 13 cm up, the 20 cm box tips, more with every step
    assert np.all(np.diff(tips[-4:]) > 0.5)
    assert np.degrees(truth.tip_peaks[0]) >= tips[-1] - 1e-6
    cube, _ = _push_into("fetch-push")
    assert cube.max() < 3.0  # the same push moves the cube flat
