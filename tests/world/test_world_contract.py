"""The World contract: every world passes the same tests (ocgp's MuJoCo table and a replay)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.world import Observation, Truth, World, WorldDescription

pytest.importorskip("mujoco")

TARGETS = [np.array([-0.10 + 0.02 * k, 0.01 * (-1) ** k]) for k in range(6)]


def _sim_world(seed: int = 3, perception: Any = None) -> Any:
    from ocgp.sim import ObjectSpec, TabletopPushEnv
    from ocgp.world.sim_world import SimWorld

    specs = [ObjectSpec.tipping(x=0.0, y=0.0), ObjectSpec.pushing(x=0.05, y=0.12)]
    return SimWorld(TabletopPushEnv(objects=specs, seed=seed, ee_start=(-0.14, 0.0)),
                    perception=perception, seed=seed)


def _perceived_world(seed: int = 3) -> Any:
    """The table seen by a noisy, late tracker whose camera the pusher can hide objects
    from."""
    from ocgp.world.perception import PerceptionConfig

    return _sim_world(seed, PerceptionConfig(pose_noise_m=0.003, yaw_noise_deg=3.0,
                                             latency_steps=1, occlusion=True))


def _tracked_world(seed: int = 3) -> Any:
    """The noisy tracker's estimates fused over time where nothing touched an object."""
    from ocgp.world.perception import PerceptionConfig

    return _sim_world(seed, PerceptionConfig(pose_noise_m=0.003, yaw_noise_deg=3.0,
                                             occlusion=True, tracker="static"))


def _recorded_log(seed: int = 3) -> Any:
    """A robot log of a short SimWorld run along :data:`TARGETS`."""
    from ocgp.robotlog import RobotLog

    world = _sim_world(seed)
    moments = [world.reset(seed=seed)] + [world.step(t) for t in TARGETS]
    world.close()
    return RobotLog([m.time for m in moments], [m.robot_pose for m in moments],
                    [m.object_poses for m in moments], [m.tip_angles for m in moments],
                    ["a", "b"], object_radii=[0.04, 0.04], source="recorded")


def _replay_world(seed: int = 3) -> Any:
    from ocgp.world.replay import ReplayWorld

    return ReplayWorld(_recorded_log(seed), tip_noise_std=0.01)


WORLDS: dict[str, Callable[..., Any]] = {"sim": _sim_world, "replay": _replay_world,
                                         "perceived": _perceived_world,
                                         "tracked": _tracked_world}


@pytest.fixture(params=sorted(WORLDS))
def make_world(request: pytest.FixtureRequest) -> Callable[..., Any]:
    return WORLDS[request.param]


def _check_observation(obs: Observation, n: int, step: int) -> None:
    assert isinstance(obs, Observation)
    assert obs.step == step and obs.n_objects == n
    assert obs.robot_pose.shape == (7,) and obs.object_poses.shape == (n, 7)
    assert np.allclose(np.linalg.norm(obs.object_poses[:, 3:], axis=1), 1.0)
    cov = obs.pose_cov
    assert cov.shape == (n, 6, 6) and np.allclose(cov, np.swapaxes(cov, 1, 2))
    assert np.all(np.linalg.eigvalsh(cov) >= -1e-12)
    assert obs.tip_angles.shape == (n,) and np.all(np.isfinite(obs.tip_angles))
    assert obs.tip_var.shape == (n,) and np.all(obs.tip_var >= 0)
    assert obs.seen.dtype == np.bool_ and obs.seen.shape == (n,)
    for name in ("robot_pose", "object_poses", "pose_cov", "tip_angles", "tip_var", "seen"):
        with pytest.raises(ValueError):  # read-only: a model cannot change what it was given
            getattr(obs, name)[...] = 0


def test_world_speaks_the_protocol(make_world: Callable[..., Any]) -> None:
    world = make_world()
    assert isinstance(world, World)
    described = world.description
    assert isinstance(described, WorldDescription)
    n = described.n_objects
    assert described.object_radii.shape == (n,) and np.all(described.object_radii > 0)
    assert described.object_heights.shape == (n,) and described.ee_height > 0
    assert described.max_step > 0 and described.tip_noise_std >= 0
    obs = world.reset(seed=3)
    _check_observation(obs, n, 0)
    assert described.robot_workspace.contains(obs.ee_xy)
    times = [obs.time]
    for k, target in enumerate(TARGETS, start=1):
        obs = world.step(target)
        _check_observation(obs, n, k)
        times.append(obs.time)
        truth = world.evaluation.truth()
        assert isinstance(truth, Truth)
        assert truth.object_poses.shape == (n, 7) and truth.tip_angles.shape == (n,)
        assert truth.tip_peaks.shape == (n,) and np.all(truth.tip_peaks >= truth.tip_angles - 1e-12)
        assert truth.fallen.dtype == np.bool_ and truth.fallen.shape == (n,)
    assert np.all(np.diff(times) > 0)
    world.close()


def test_world_is_reproducible_from_its_seed(make_world: Callable[..., Any]) -> None:
    runs = []
    for _ in range(2):
        world = make_world(5)
        moments = [world.reset(seed=5)] + [world.step(t) for t in TARGETS]
        runs.append(np.concatenate([np.concatenate([m.robot_pose, m.object_poses.ravel(),
                                                    m.tip_angles]) for m in moments]))
        world.close()
    assert runs[0].tobytes() == runs[1].tobytes()


def test_world_refuses_a_step_before_reset_and_a_bad_target(
        make_world: Callable[..., Any]) -> None:
    world = make_world()
    with pytest.raises(InvalidInputError, match="before reset"):
        world.step(TARGETS[0])
    world.reset(seed=3)
    with pytest.raises(InvalidInputError, match="target_xy"):
        world.step(np.array([np.nan, 0.0]))
    world.close()


def test_sim_world_observes_what_the_environment_gives() -> None:
    world = _sim_world()
    obs = world.reset(seed=3)
    assert np.array_equal(obs.object_poses, world.obs["object_poses"])
    assert np.array_equal(obs.tip_angles, world.obs["tip_angles"])
    assert not obs.pose_cov.any() and obs.seen.all()
    obs = world.step(TARGETS[0])
    truth = world.evaluation.truth()
    assert np.array_equal(truth.tip_angles, world.info["tip_angles_true"])
    assert np.array_equal(truth.object_poses, world.env.physics.object_poses())
    assert "contacts" in truth.extras and "tip_angles_true" not in truth.extras
    moved = world.controls.place_ee(-0.14, 0.1)
    assert np.allclose(moved.ee_xy, [-0.14, 0.1], atol=2e-3) and world.latest is moved
    world.close()


def test_replay_plays_the_recording_back() -> None:
    from ocgp.world.replay import ReplayWorld

    log = _recorded_log()
    world = ReplayWorld(log)
    first = world.reset()
    assert np.array_equal(first.object_poses, log.object_poses[0])
    for k, target in enumerate(TARGETS, start=1):
        obs = world.step(target + 0.01)
        assert np.array_equal(obs.robot_pose, log.ee_poses[k])
        assert np.array_equal(obs.tip_angles, log.values[k])
    assert len(world.target_error_m) == len(TARGETS) and min(world.target_error_m) > 0
    with pytest.raises(InvalidInputError, match="all were played"):
        world.step(TARGETS[0])
    assert world.reset().step == 0  # and again from the start


def test_replay_of_a_same_row_log_pairs_as_its_rows_say() -> None:
    """A same-row log's training pairs (ee[k], poses[k], value[k]) are the replay's
    (moment k + 1's end effector and value, moment k's object poses)."""
    from ocgp.robotlog import RobotLog
    from ocgp.world.replay import ReplayWorld

    rng = np.random.default_rng(0)
    T = 5
    ee = np.tile([0.0, 0.0, 0.05, 0, 0, 0, 1.0], (T, 1))
    ee[:, 0] = np.arange(T) * 0.01
    poses = np.tile([0.1, 0.0, 0.1, 0, 0, 0, 1.0], (T, 1, 1))
    poses[:, 0, 1] = rng.uniform(-0.01, 0.01, T)
    values = rng.uniform(0, 0.1, (T, 1))
    log = RobotLog(np.arange(T, dtype=float), ee, poses, values, ["a"], pairing="same-row")
    world = ReplayWorld(log)
    moments = [world.reset()] + [world.step(e[:2]) for e in ee]
    for k in range(T):
        assert np.array_equal(moments[k + 1].robot_pose, ee[k])
        assert np.array_equal(moments[k].object_poses, poses[k])
        assert np.array_equal(moments[k + 1].tip_angles, values[k])
    assert max(world.target_error_m) == 0.0


def test_a_perceived_world_shows_estimates_and_keeps_the_truth_for_the_evaluation() -> None:
    exact, seen = _sim_world(), _perceived_world()
    a, b = exact.reset(seed=3), seen.reset(seed=3)
    assert np.array_equal(a.robot_pose, b.robot_pose)
    assert not np.array_equal(a.object_poses, b.object_poses)  # noisy estimates
    assert np.all(np.abs(a.object_poses[:, :2] - b.object_poses[:, :2]) < 0.02)
    assert np.allclose(b.pose_cov[:, 0, 0], 0.003**2) and b.pose_cov.any()
    for target in TARGETS:
        exact.step(target)
        seen.step(target)
    ta, tb = exact.evaluation.truth(), seen.evaluation.truth()
    assert np.array_equal(ta.object_poses, tb.object_poses)  # perception never moves the table
    assert np.array_equal(ta.tip_peaks, tb.tip_peaks)
    other = _perceived_world(4)
    assert not np.array_equal(other.reset(seed=4).object_poses, b.object_poses)


def test_a_camera_without_opengl_says_so_once_and_perceives_with_the_truth(monkeypatch) -> None:
    import ocgp.world.sensing as sensing
    from ocgp.errors import RenderUnavailableError
    from ocgp.world.perception import PerceptionConfig

    real = sensing.SceneSensor

    def no_gl(config: Any, *args: Any, **kw: Any) -> Any:
        if config.estimator == "camera":
            raise RenderUnavailableError("no OpenGL context (test)")
        return real(config, *args, **kw)

    monkeypatch.setattr(sensing, "SceneSensor", no_gl)
    world = _sim_world(3, PerceptionConfig(estimator="camera", pose_noise_m=0.002))
    assert "needs OpenGL" in world.perception_note and "no OpenGL context" in world.perception_note
    assert world.perception.estimator == "truth" and world.perception.pose_noise_m == 0.002
    obs = world.reset(seed=3)
    assert np.allclose(obs.pose_cov[:, 0, 0], 0.002**2)


def test_replay_reads_a_log_file_and_a_run_directory(tmp_path) -> None:
    from ocgp.robotlog import write_log
    from ocgp.world.replay import ReplayWorld

    log = _recorded_log()
    path = write_log(log, tmp_path / "episode.csv")
    world = ReplayWorld.from_file(path, tip_noise_std=0.01)
    assert world.n_moments == log.n_rows and world.description.tip_noise_std == 0.01
    assert np.allclose(world.reset().object_poses, log.object_poses[0])
    run = tmp_path / "run"
    run.mkdir()
    np.savez(run / "data.npz", ee=log.ee_poses[:, :2], poses=log.object_poses,
             tips_obs=log.values, tips_true=log.values, mode=np.array(["start"] * log.n_rows))
    replay = ReplayWorld.from_file(run)
    assert replay.n_moments == log.n_rows and replay.reset().n_objects == 2
    with pytest.raises(InvalidInputError, match="RobotLog"):
        ReplayWorld("not a log")  # type: ignore[arg-type]


def test_a_camera_alone_without_opengl_falls_back_to_exact_poses_and_the_tip_sensor(
        monkeypatch) -> None:
    import ocgp.world.camera as camera
    from ocgp.errors import RenderUnavailableError
    from ocgp.world.perception import PerceptionConfig

    def no_gl(*args: Any, **kw: Any) -> Any:
        raise RenderUnavailableError("no OpenGL context (test)")

    monkeypatch.setattr(camera.CameraEstimator, "__init__", no_gl)
    world = _sim_world(3, PerceptionConfig(estimator="camera"))
    exact = _sim_world(3)
    assert world.sensor is None and "needs OpenGL" in world.perception_note
    a, b = world.reset(seed=3), exact.reset(seed=3)
    for _ in range(3):
        assert np.array_equal(a.tip_angles, b.tip_angles)  # the sensor's noisy angles
        assert a.tip_var[0] > 0
        a, b = world.step(TARGETS[0]), exact.step(TARGETS[0])
