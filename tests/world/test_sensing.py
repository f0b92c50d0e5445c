"""SceneSensor on the real tabletop: inactive is the truth; occlusion from ray casts holds a
hidden bottle's estimate; the camera estimator's poses are the fitted ones."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError, RenderUnavailableError
from ocgp.sim import ObjectSpec, TabletopPushEnv
from ocgp.world.perception import PerceptionConfig
from ocgp.world.sensing import SceneSensor


def _env() -> tuple[TabletopPushEnv, np.ndarray]:
    front = ObjectSpec.pushing(x=0.0, y=-0.05, height=0.26, name="front")
    back = ObjectSpec.pushing(x=0.12, y=0.1, height=0.16, name="back")
    env = TabletopPushEnv(objects=[front, back], seed=0)
    env.reset()
    cam = env.data.cam_xpos[env.model.camera("oblique").id]
    sight = np.array([0.0, -0.05]) - cam[:2]
    sight /= np.linalg.norm(sight)
    return env, np.array([0.0, -0.05]) + 0.10 * sight  # right behind the front bottle


def _sensor(env: TabletopPushEnv, cfg: PerceptionConfig, seed: int = 0) -> SceneSensor:
    specs = env.object_specs
    return SceneSensor(cfg, env.model, env.data, env.physics.object_geoms,
                       [s.radius for s in specs], [s.height for s in specs], seed)


def test_inactive_is_the_truth() -> None:
    env, _ = _env()
    sensor = _sensor(env, PerceptionConfig())
    truth = env.physics.object_poses()
    est = sensor.reset(truth)
    assert np.array_equal(est.poses, truth) and not est.cov.any() and sensor.camera is None
    env.close()


def test_occlusion_holds_a_hidden_bottle_and_grows_its_covariance() -> None:
    env, behind = _env()
    sensor = _sensor(env, PerceptionConfig(pose_noise_m=0.003, occlusion=True), seed=4)
    first = sensor.reset(env.physics.object_poses())
    assert first.seen.all()
    env.place_object(1, *behind)
    est = sensor.update(env.physics.object_poses())
    assert est.seen.tolist() == [True, False] and est.age_steps.tolist() == [0, 1]
    assert np.array_equal(est.poses[1], first.poses[1])  # where it was last seen
    assert est.cov[1, 0, 0] > first.cov[1, 0, 0]
    env.place_object(1, 0.12, 0.1)
    est = sensor.update(env.physics.object_poses())
    assert est.seen.all()
    assert np.abs(est.poses[1, :2] - [0.12, 0.1]).max() < 0.015
    # same seed, same noise (the settled truth differs by a few micrometres)
    env.close()
    env, _ = _env()
    truth = env.physics.object_poses()
    again = _sensor(env, PerceptionConfig(pose_noise_m=0.003, occlusion=True), seed=4)
    assert np.array_equal(again.reset(truth).poses, first.poses)
    env.close()


def test_the_camera_estimator_reports_the_fitted_poses() -> None:
    env, behind = _env()
    try:
        sensor = _sensor(env, PerceptionConfig(estimator="camera"))
    except RenderUnavailableError as exc:
        pytest.skip(f"no OpenGL here: {exc}")
    try:
        truth = env.physics.object_poses()
        est = sensor.reset(truth)
        assert est.seen.all() and np.abs(est.poses[:, :3] - truth[:, :3]).max() < 0.002
        assert np.allclose(est.poses[:, 3:], truth[:, 3:], atol=1e-3)  # yaw kept from reset
        env.place_object(1, *behind)
        est = sensor.update(env.physics.object_poses())
        assert est.seen.tolist() == [True, False]
        assert np.abs(est.poses[1, :2] - truth[1, :2]).max() < 0.002
    finally:
        sensor.close()
    env.close()


def test_an_unknown_camera_is_one_line() -> None:
    env, _ = _env()
    with pytest.raises(InvalidInputError, match="perception.camera='front'"):
        _sensor(env, PerceptionConfig(camera="front"))
    env.close()
