"""The Panda arm in the tabletop: model loading, IK reach, the env with ``robot="panda"``."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from ocgp.sim import ObjectSpec, SceneConfig, TabletopPushEnv, build_model
from ocgp.sim.arm_ik import ArmIK
from ocgp.sim.panda import ARM_JOINTS, ARM_PREFIX, franka_assets_dir, mount_pose

WORKSPACE = (-0.30, 0.30, -0.20, 0.20)
START = (-0.25, 0.0)


def _scene(**kw: object) -> SceneConfig:
    base = {"objects": [ObjectSpec.tipping(x=-0.05, y=0.0)], "workspace": WORKSPACE,
            "ee_start": START, "robot": "panda"}
    base.update(kw)
    return SceneConfig(**base)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def env() -> TabletopPushEnv:
    return TabletopPushEnv(_scene(), seed=0)


@pytest.fixture(scope="module")
def ik() -> ArmIK:
    return ArmIK(mount_pose(START), 0.012)


def test_model_is_loaded_from_the_installed_package_without_fingers() -> None:
    model = build_model(_scene())
    assert "site-packages" in str(franka_assets_dir()) or franka_assets_dir().is_dir()
    names = [model.body(i).name for i in range(model.nbody)]
    assert not any("finger" in n for n in names)
    assert model.nu == 7
    for joint in ARM_JOINTS:
        assert model.joint(ARM_PREFIX + joint).limited
    tool = model.geom(ARM_PREFIX + "tool")
    assert tool.size[0] == pytest.approx(0.012)
    assert model.site(ARM_PREFIX + "tool_tip").id >= 0


def test_ik_reaches_a_grid_over_the_reach_rectangle(ik: ArmIK) -> None:
    q = ik.solve(np.zeros(7) + [0, 0.2, 0, -2.0, 0, 2.2, 0], np.array([*START, 0.12])).q
    for x in np.linspace(-0.25, 0.22, 4):
        for y in np.linspace(-0.18, 0.18, 3):
            result = ik.solve(q, np.array([x, y, 0.12]))
            assert result.reachable, (x, y, result)
            assert result.error_m < 1e-3
            assert result.tilt < 0.01
            tip, rot = ik.tip(result.q)
            np.testing.assert_allclose(tip, [x, y, 0.12], atol=1e-3)
            assert rot[2, 2] > 0.999  # the tip frame's z runs up the rod: the rod points down


def test_unreachable_target_is_reported_not_clipped(ik: ArmIK) -> None:
    result = ik.solve(np.array([0, 0.2, 0, -2.0, 0, 2.2, 0.0]), np.array([0.9, 0.0, 0.12]))
    assert not result.reachable
    assert result.error_m > 0.1
    assert np.all(result.q >= ik.range[:, 0]) and np.all(result.q <= ik.range[:, 1])


def test_env_reports_an_unreachable_step() -> None:
    env = TabletopPushEnv(_scene(workspace=(-0.30, 0.60, -0.20, 0.20), objects=[]), seed=0)
    env.reset(seed=0, options={"ee_xy": (0.20, 0.0)})
    info: dict = {}
    obs: dict = {}
    for _ in range(12):
        before = env.physics.ee_xy
        obs, _, _, _, info = env.step([0.02, 0.0])
    # Commanded as asked (2 cm on from where the tip was), not pulled back into reach.
    assert info["ee_target"][0] == pytest.approx(before[0] + 0.02)
    assert not info["reachable"]
    assert info["ik_error_m"] > 0.01
    assert obs["ee_pose"][0] < info["ee_target"][0] - 0.01
    assert env.robot_workspace.x_max < obs["ee_pose"][0] + 0.03


def test_env_step_info_keys_and_tracking(env: TabletopPushEnv) -> None:
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(obs["ee_pose"][:3], [*START, 0.12], atol=2e-3)
    np.testing.assert_allclose(obs["ee_pose"][3:], [0.0, 0.0, 0.0, 1.0], atol=5e-3)  # as floating
    errors = []
    for _ in range(6):
        obs, _, _, _, info = env.step([0.02, 0.0])
        errors.append(info["ik_error_m"])
        assert info["reachable"]
    assert max(errors) < 3e-3
    assert info["tool_contacts"].shape == info["arm_contacts"].shape == (1,)
    assert info["tip_angles_peak"].shape == (1,)
    assert env.observation_space.contains(obs)
    links = env.arm_links()  # base (at the mount, on the table) to the tool tip
    assert links is not None and links.shape == (9, 3)
    np.testing.assert_allclose(links[-1], obs["ee_pose"][:3], atol=1e-9)
    assert abs(links[0, 2]) < 1e-9 and links[0, 0] < START[0]


def test_push_into_a_bottle_shows_tool_contacts_and_tip_angles(env: TabletopPushEnv) -> None:
    env.reset(seed=0)
    touched = False
    peak_ok = True
    angles = []
    for _ in range(30):
        _, _, _, _, info = env.step([0.01, 0.0])
        touched |= bool(info["tool_contacts"][0])
        peak_ok &= bool(np.all(info["tip_angles_peak"] >= info["tip_angles_true"]))
        angles.append(info["tip_angles_true"][0])
        assert not info["arm_contacts"].any()
    assert touched and peak_ok
    assert math.radians(5.0) < max(angles) < math.pi / 2 + 0.1  # it tips (or falls over)


def test_joint_limits_hold_over_random_actions(env: TabletopPushEnv) -> None:
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    physics = env.physics
    low, high = physics.joint_range[:, 0], physics.joint_range[:, 1]  # type: ignore[attr-defined]
    for _ in range(25):
        env.step(rng.uniform(-0.02, 0.02, 2))
        q = physics.arm_q  # type: ignore[attr-defined]
        assert np.all(q >= low - 1e-3) and np.all(q <= high + 1e-3)


def test_same_seed_same_actions_bitwise_identical(env: TabletopPushEnv) -> None:
    other = TabletopPushEnv(_scene(), seed=0)
    rng = np.random.default_rng(3)
    actions = rng.uniform(-0.02, 0.02, (8, 2)) + [0.01, 0.0]
    for e in (env, other):
        e.reset(seed=5)
    for a in actions:
        o1, *_, i1 = env.step(a)
        o2, *_, i2 = other.step(a)
        for key in o1:
            assert np.array_equal(o1[key], o2[key]), key
        assert i1["ik_error_m"] == i2["ik_error_m"]


def test_state_restore_continues_identically(env: TabletopPushEnv) -> None:
    env.reset(seed=2)
    env.step([0.02, 0.0])
    state = env.state()
    first = [env.step([0.015, 0.005])[0]["ee_pose"] for _ in range(3)]
    env.restore(state)
    again = [env.step([0.015, 0.005])[0]["ee_pose"] for _ in range(3)]
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("robot", ["floating", "panda"])
def test_check_env_passes_without_warnings(robot: str) -> None:
    env = TabletopPushEnv(_scene(robot=robot), seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)


def test_a_link_other_than_the_tool_is_reported_in_arm_contacts() -> None:
    # A tall bottle beside the hand: the hand (which spans about +-0.1 m along the world
    # direction (1, -1)/sqrt 2 at this orientation) reaches it before the rod does.
    direction = np.array([1.0, -1.0]) / math.sqrt(2.0)
    spot = np.array([-0.10, 0.0]) + 0.17 * direction
    tall = ObjectSpec.tipping(x=float(spot[0]), y=float(spot[1]), height=0.5, com_height=0.2,
                              radius=0.03, mass=2.0)
    env = TabletopPushEnv(_scene(objects=[tall], ee_start=(-0.10, 0.0)), seed=0)
    env.reset(seed=0)
    arm_first = None
    for _ in range(12):
        _, _, _, _, info = env.step(0.01 * direction)
        if info["arm_contacts"][0] or info["tool_contacts"][0]:
            arm_first = bool(info["arm_contacts"][0] and not info["tool_contacts"][0])
            break
    assert arm_first is True


def test_floating_robot_info_keys() -> None:
    env = TabletopPushEnv(objects=[ObjectSpec.tipping(x=0.0, y=0.0)], seed=0)
    env.reset(seed=0, options={"ee_xy": (-0.1, 0.0)})
    for _ in range(9):
        _, _, _, _, info = env.step([0.01, 0.0])
    assert info["reachable"] is True
    assert info["ik_error_m"] < 1e-3
    assert np.array_equal(info["tool_contacts"], info["contacts"])
    assert not info["arm_contacts"].any()
    assert np.all(info["tip_angles_peak"] >= info["tip_angles_true"])
    assert env.robot_workspace == env.workspace
    assert env.arm_links() is None
    _, _, _, _, info = env.step([-0.02, 0.0])
    # The bottle springs back upright when released: the peak keeps the step's largest angle.
    assert info["tip_angles_peak"][0] > info["tip_angles_true"][0] + math.radians(1.0)


def test_tip_colours_follow_the_top_view_map() -> None:
    from ocgp.sim.render import TIP_COLOURS, tip_colour

    fall = math.radians(30.0)
    rgb = tip_colour(np.array([0.0, fall / 2, fall, 2 * fall]), fall)
    np.testing.assert_allclose(rgb[0], TIP_COLOURS[0])  # green upright
    np.testing.assert_allclose(rgb[1], TIP_COLOURS[5])  # yellow halfway
    np.testing.assert_allclose(rgb[2], TIP_COLOURS[-1])  # red at the fall angle and past it
    np.testing.assert_allclose(rgb[3], TIP_COLOURS[-1])
    assert rgb[2][0] > rgb[2][1] and rgb[0][1] > rgb[0][0]


def test_rendered_frame_shows_the_arm_and_tip_coloured_bottles(env: TabletopPushEnv) -> None:
    from ocgp.errors import RenderUnavailableError

    env.reset(seed=0)
    try:
        frame = env.render_camera("oblique")
    except RenderUnavailableError as exc:
        pytest.skip(f"no OpenGL: {exc}")
    assert frame.ndim == 3 and frame.dtype == np.uint8
    # The upright bottle is drawn green (RdYlGn_r at 0): some pixels are clearly green.
    r, g, b = (frame[..., k].astype(int) for k in range(3))
    assert np.sum((g > r + 40) & (g > b + 40)) > 200


def test_place_ee_lifts_the_arm_to_a_far_spot(env: TabletopPushEnv) -> None:
    env.reset(seed=0)
    obs, info = env.place_ee(0.20, 0.15)
    np.testing.assert_allclose(obs["ee_pose"][:3], [0.20, 0.15, 0.12], atol=2e-3)
    assert info["reachable"]
    obs, info = env.place_ee(*START)
    np.testing.assert_allclose(obs["ee_pose"][:2], START, atol=2e-3)
