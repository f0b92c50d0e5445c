"""TabletopPushEnv on small real MuJoCo scenes: tipping, pushing, falling, determinism, API."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from ocgp.errors import InvalidInputError
from ocgp.sim import ObjectSpec, TabletopPushEnv

DEG = math.pi / 180.0


def _single(spec: ObjectSpec, **kwargs: object) -> TabletopPushEnv:
    env = TabletopPushEnv(objects=[spec], seed=0, **kwargs)
    env.reset(options={"ee_xy": (-0.1, 0.0)})
    return env


def test_tipping_bottle_tips_before_sliding_and_returns_upright_when_released() -> None:
    env = _single(ObjectSpec.tipping(), obs_noise_std=0.0)
    start = env.physics.object_poses()[0, :2].copy()
    angle = 0.0
    for _ in range(40):
        obs, _, _, _, info = env.step([0.005, 0.0])  # through the centre, at the default height
        angle = info["tip_angles_true"][0]
        if angle > 20 * DEG:
            break
    assert angle > 20 * DEG, "the tipping bottle never tipped past 20 degrees"
    assert angle < env.fall_angle and not info["fallen"][0]
    base_moved = np.hypot(*(obs["object_poses"][0, :2] - start))
    assert base_moved < 0.02
    # The contact is reported while the bottle leans on the end effector.
    assert info["contacts"][0]
    # Release: back the end effector off; gravity brings the bottle upright.
    for _ in range(6):
        obs, _, _, _, info = env.step([-0.02, 0.0])
    assert info["tip_angles_true"][0] < 2 * DEG
    assert not info["contacts"][0] and not info["fallen"][0]


def test_pushing_bottle_slides_upright() -> None:
    env = _single(ObjectSpec.pushing(), obs_noise_std=0.0)
    start = env.physics.object_poses()[0, :2].copy()
    max_angle = 0.0
    for _ in range(12):
        obs, _, _, _, info = env.step([0.015, 0.0])
        max_angle = max(max_angle, info["tip_angles_true"][0])
    moved = np.hypot(*(obs["object_poses"][0, :2] - start))
    assert moved >= 0.05
    assert max_angle < 3 * DEG
    assert not info["fallen"][0]


def test_bottle_pushed_far_enough_falls_and_stays_fallen() -> None:
    env = _single(ObjectSpec.tipping())
    fell_at = None
    for k in range(25):
        _, reward, terminated, truncated, info = env.step([0.02, 0.0])
        assert not truncated
        # Past the threshold (by default the fall angle) the step is a failure.
        over = bool(info["tip_angles_peak"][0] > env.fall_angle)
        assert (terminated, reward) == ((True, -1.0) if over else (False, 0.0))
        if info["fallen"][0] and fell_at is None:
            fell_at = k
    assert fell_at is not None
    assert info["tip_angles_true"][0] > 60 * DEG  # really on its side, not just past the angle
    assert env.fallen[0]
    # place_object stands it up again and clears the flag.
    env.place_ee(-0.3, 0.2)
    obs, info = env.place_object(0, 0.1, -0.1, yaw=0.3)
    assert not info["fallen"][0]
    assert info["tip_angles_true"][0] < 0.5 * DEG
    np.testing.assert_allclose(obs["object_poses"][0, :2], [0.1, -0.1], atol=2e-3)


def test_object_pushed_off_the_table_counts_as_fallen() -> None:
    spec = ObjectSpec.pushing(x=0.25, y=0.0)
    env = TabletopPushEnv(objects=[spec], seed=0, table_margin=0.0, terminate_on_fall=True)
    env.reset(options={"ee_xy": (0.15, 0.0)})
    terminated = False
    for _ in range(12):
        _, _, terminated, _, info = env.step([0.02, 0.0])
    assert info["off_table"][0] and info["fallen"][0] and terminated
    # The end effector itself is held inside its workspace by hard limits.
    assert env.physics.ee_xy[0] <= env.workspace.x_max + 1e-3


def _rollout(env: TabletopPushEnv, actions: np.ndarray) -> list[np.ndarray]:
    out = []
    for a in actions:
        obs, _, _, _, info = env.step(a)
        out += [obs["ee_pose"], obs["object_poses"], obs["tip_angles"], info["tip_angles_true"]]
    return out


def _pair_scene() -> list[ObjectSpec]:
    return [ObjectSpec.tipping(x=0.0, y=0.0), ObjectSpec.pushing(x=0.0, y=0.1)]


def test_same_seed_gives_bitwise_identical_trajectories() -> None:
    actions = np.tile([[0.02, 0.004]], (14, 1))
    runs = []
    for _ in range(2):
        env = TabletopPushEnv(objects=_pair_scene(), seed=7)
        env.reset(options={"ee_xy": (-0.12, 0.03)})
        runs.append(_rollout(env, actions))
    for a, b in zip(*runs, strict=True):
        assert np.array_equal(a, b)
    env = TabletopPushEnv(objects=_pair_scene(), seed=8)
    env.reset(options={"ee_xy": (-0.12, 0.03)})
    other = _rollout(env, actions)
    assert np.array_equal(other[3], runs[0][3])  # same physics...
    assert not np.array_equal(other[2], runs[0][2])  # ...different observation noise


def test_different_seeds_give_different_random_objects() -> None:
    a = TabletopPushEnv(objects=3, seed=1).object_specs
    b = TabletopPushEnv(objects=3, seed=1).object_specs
    c = TabletopPushEnv(objects=3, seed=2).object_specs
    assert a == b and a != c


def test_state_restore_continues_bitwise_identically() -> None:
    env = TabletopPushEnv(objects=_pair_scene(), seed=3)
    env.reset(options={"ee_xy": (-0.12, 0.0)})
    for _ in range(5):
        env.step([0.02, 0.0])
    snapshot = env.state()
    actions = np.tile([[0.015, 0.002]], (6, 1))
    first = _rollout(env, actions)
    # "What if" it went another way: disturbs nothing once restored.
    env.restore(snapshot)
    _rollout(env, -actions)
    env.restore(snapshot)
    second = _rollout(env, actions)
    for a, b in zip(first, second, strict=True):
        assert np.array_equal(a, b)


def test_noise_is_gaussian_on_the_angles_only() -> None:
    env = TabletopPushEnv(objects=[ObjectSpec.pushing()], seed=0, obs_noise_std=0.05)
    env.reset(options={"ee_xy": (-0.3, 0.2)})
    errors = []
    for k in range(60):
        obs, _, _, _, info = env.step([0.01 if k % 2 == 0 else -0.01, 0.0])
        errors.append(obs["tip_angles"][0] - info["tip_angles_true"][0])
        assert np.array_equal(obs["ee_pose"][:2], env.physics.ee_xy)
    assert 0.03 < np.std(errors) < 0.07


def test_check_env_passes() -> None:
    env = TabletopPushEnv(objects=_pair_scene(), seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize(
    ("action", "needle"),
    [
        ([0.01, 0.0, 0.0], "shape"),
        ([[0.01, 0.0]], "shape"),
        ([np.nan, 0.0], "finite"),
        ([0.0, np.inf], "finite"),
        ("left", "action"),
    ],
)
def test_bad_actions_raise_and_leave_the_env_usable(action: object, needle: str) -> None:
    env = TabletopPushEnv(objects=_pair_scene(), seed=0)
    ref = TabletopPushEnv(objects=_pair_scene(), seed=0)
    for e in (env, ref):
        e.reset(options={"ee_xy": (-0.12, 0.0)})
        e.step([0.02, 0.0])
    with pytest.raises(InvalidInputError, match=needle):
        env.step(action)
    a = env.step([0.02, 0.0])
    b = ref.step([0.02, 0.0])
    assert np.array_equal(a[0]["object_poses"], b[0]["object_poses"])
    assert np.array_equal(a[0]["tip_angles"], b[0]["tip_angles"])


def test_actions_are_clipped_to_max_step_and_the_workspace() -> None:
    env = TabletopPushEnv(objects=[ObjectSpec.pushing(x=0.2, y=0.2)], seed=0, max_step=0.03)
    obs, _ = env.reset(options={"ee_xy": (-0.2, -0.1)})
    before = obs["ee_pose"][:2]
    obs, *_ = env.step([1.0, 0.0])
    np.testing.assert_allclose(obs["ee_pose"][:2] - before, [0.03, 0.0], atol=1e-3)
    for _ in range(8):
        obs, *_ = env.step([0.0, -0.03])
    assert obs["ee_pose"][1] >= env.workspace.y_min - 1e-3
    assert obs["ee_pose"][1] == pytest.approx(env.workspace.y_min, abs=2e-3)


def test_reset_places_the_end_effector_and_checks_options() -> None:
    env = TabletopPushEnv(objects=_pair_scene(), seed=0)
    obs, info = env.reset(seed=1, options={"ee_xy": (0.2, -0.15)})
    np.testing.assert_allclose(obs["ee_pose"][:3], [0.2, -0.15, env.ee_height], atol=1e-6)
    assert obs["object_poses"].shape == (2, 7) and obs["tip_angles"].shape == (2,)
    assert set(info) >= {"tip_angles_true", "fallen", "contacts"}
    assert env.observation_space.contains(obs)
    with pytest.raises(InvalidInputError, match="workspace"):
        env.reset(options={"ee_xy": (2.0, 0.0)})
    with pytest.raises(InvalidInputError, match="inside objects"):
        env.reset(options={"ee_xy": (0.0, 0.01)})
    with pytest.raises(InvalidInputError, match="unknown key"):
        env.reset(options={"ee": (0.0, 0.0)})
    with pytest.raises(InvalidInputError, match="inside objects"):
        env.place_ee(0.0, 0.1)
    with pytest.raises(InvalidInputError, match="overlaps objects"):
        env.place_object(0, 0.0, 0.09)
    with pytest.raises(InvalidInputError, match="overlap"):
        TabletopPushEnv(objects=[ObjectSpec.tipping(), ObjectSpec.pushing(x=0.05)])


def test_constructor_options_are_exposed() -> None:
    env = TabletopPushEnv(
        objects=_pair_scene(),
        seed=0,
        ee_height=0.1,
        max_step=0.015,
        fall_angle=0.4,
        obs_noise_std=0.0,
        workspace=(-0.3, 0.3, -0.2, 0.2),
    )
    assert env.n_objects == 2 and env.object_specs == tuple(_pair_scene())
    assert (env.ee_height, env.max_step, env.fall_angle, env.obs_noise_std) == (
        0.1,
        0.015,
        0.4,
        0.0,
    )
    assert env.workspace.as_tuple() == (-0.3, 0.3, -0.2, 0.2)
    with pytest.raises(InvalidInputError, match="max_step"):
        TabletopPushEnv(objects=_pair_scene(), max_step=-1.0)


def test_reset_after_a_bad_acceleration_error_works():
    """A SimulationError from MuJoCo's bad-acceleration reset must not poison the next reset."""
    import mujoco

    from ocgp.errors import SimulationError

    env = TabletopPushEnv(objects=[ObjectSpec.tipping()], seed=0)
    env.reset(seed=0)
    env.physics.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number += 1  # as MuJoCo would
    with pytest.raises(SimulationError, match="bad acceleration"):
        env.step([0.01, 0.0])
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step([0.01, 0.0])
    assert np.all(np.isfinite(obs["ee_pose"]))


def test_reward_is_plus_one_and_terminates_at_the_goal_line() -> None:
    spec = ObjectSpec.pushing(x=0.0, y=0.15)  # beside the path: never touched
    env = TabletopPushEnv(objects=[spec], seed=0, workspace=(-0.3, 0.3, -0.2, 0.2),
                          ee_start=(-0.25, 0.0), goal_x=-0.20, max_step=0.02)
    env.reset()
    rewards, ends = [], []
    for _ in range(4):
        obs, reward, terminated, _, info = env.step([0.02, 0.0])
        rewards.append(reward)
        ends.append((terminated, info["is_success"], bool(obs["ee_pose"][0] >= -0.20)))
    assert rewards == [0.0, 0.0, 1.0, 1.0]
    assert ends[:3] == [(False, False, False), (False, False, False), (True, True, True)]


def test_reward_is_minus_one_and_terminates_past_the_tip_threshold() -> None:
    env = _single(ObjectSpec.tipping(), obs_noise_std=0.0, goal_x=0.3,
                  tip_threshold=5 * DEG)
    seen = []
    for _ in range(20):
        _, reward, terminated, _, info = env.step([0.005, 0.0])
        seen.append((reward, terminated, info["is_success"]))
        if terminated:
            break
    assert seen[-1] == (-1.0, True, False)
    assert all(s == (0.0, False, False) for s in seen[:-1])
    assert info["tip_angles_peak"][0] > 5 * DEG
    assert not info["fallen"][0]  # failed well before it fell


def test_goal_x_must_lie_beyond_the_start_inside_the_workspace() -> None:
    with pytest.raises(InvalidInputError, match="SceneConfig.goal_x must lie beyond the start"):
        TabletopPushEnv(objects=_pair_scene(), seed=0, goal_x=0.5)
    with pytest.raises(InvalidInputError, match="SceneConfig.goal_x must lie beyond the start"):
        TabletopPushEnv(objects=_pair_scene(), seed=0, goal_x=-0.4)
    with pytest.raises(InvalidInputError, match="TaskConfig.tip_threshold must be > 0"):
        TabletopPushEnv(objects=_pair_scene(), seed=0, tip_threshold=0.0)


def test_check_env_passes_with_a_goal_and_a_threshold() -> None:
    env = TabletopPushEnv(objects=_pair_scene(), seed=0, goal_x=0.2, tip_threshold=0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)
