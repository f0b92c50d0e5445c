"""ocgp.world.external in the main venv: the controller and the frames (no package needed),
lazy imports, and one-line errors; the worlds themselves are tested in tests/external, run
by .venv-external."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from ocgp.errors import InvalidInputError, MissingExtraError
from ocgp.geometry import Workspace
from ocgp.world.external import make_world
from ocgp.world.external.controller import CartesianController
from ocgp.world.external.frames import pose_from_position_quat, quat_from_intrinsic_xyz

angles = st.floats(-3.1, 3.1, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(angles, angles, angles)
def test_intrinsic_xyz_matches_scipy(a: float, b: float, c: float) -> None:
    ours = quat_from_intrinsic_xyz([a, b, c])
    theirs = Rotation.from_euler("XYZ", [a, b, c]).as_quat()  # scalar-last too
    assert abs(abs(float(ours @ theirs)) - 1.0) < 1e-12


def test_pose_from_position_quat_normalises() -> None:
    pose = pose_from_position_quat([1, 2, 3], [0, 0, 0, 2.0])
    assert np.array_equal(pose, [1, 2, 3, 0, 0, 0, 1])


class _LaggingMocap:
    """A mocap hand: actions move the command by ``action * scale``; the hand follows it a
    fraction of the way each step and sags ``sag`` below it at rest."""

    def __init__(self, scale: float, follow: float = 0.4, sag: float = 0.004) -> None:
        self.scale, self.follow, self.sag = scale, follow, np.array([0.0, 0.0, -sag])
        self.mocap = np.zeros(3)
        self.hand_pos = self.mocap + self.sag

    def hand(self) -> np.ndarray:
        return self.hand_pos.copy()

    def command(self) -> np.ndarray:
        return self.mocap.copy()

    def act(self, action: np.ndarray) -> None:
        assert np.all(np.abs(action) <= 1.0)
        self.mocap = self.mocap + action * self.scale
        self.hand_pos += self.follow * (self.mocap + self.sag - self.hand_pos)


def test_controller_reaches_a_target_through_a_lagging_weld() -> None:
    arm = _LaggingMocap(0.01)
    ctl = CartesianController(0.01)
    target = np.array([0.05, -0.03, 0.02])
    done = ctl.drive(arm.hand, arm.command, arm.act, target, 60)
    assert done.reached and done.error <= ctl.tolerance
    assert np.linalg.norm(arm.hand() - target) <= ctl.tolerance
    # the command never overshoots the target plus the weld's offset
    assert np.all(np.abs(arm.command() - (target - arm.sag)) < 0.011)


def test_controller_respects_its_budget_and_minimum() -> None:
    arm = _LaggingMocap(0.01)
    ctl = CartesianController(0.01)
    done = ctl.drive(arm.hand, arm.command, arm.act, np.array([1.0, 0, 0]), 5)
    assert done.env_steps == 5 and not done.reached
    rest = _LaggingMocap(0.01)
    held = ctl.drive(rest.hand, rest.command, rest.act, rest.hand(), 5, min_env_steps=1)
    assert held.env_steps == 1 and held.reached
    assert ctl.action([0, 0, 0], [1, -1, 0.001]).tolist() == [1.0, -1.0, pytest.approx(0.1)]


def test_controller_refuses_bad_settings() -> None:
    with pytest.raises(InvalidInputError, match="CartesianController.gain"):
        CartesianController(0.01, gain=0.0)


def test_importing_the_adapters_imports_no_simulator() -> None:
    code = ("import sys, ocgp.world.external, ocgp.world.external.baselines, "
            "ocgp.world.external.metaworld_push, ocgp.world.external.fetch_push; "
            "print(sorted(m for m in ('metaworld', 'gymnasium_robotics', 'mujoco', "
            "'gymnasium') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_unknown_world_is_one_line() -> None:
    with pytest.raises(InvalidInputError, match="world must be one of metaworld-push"):
        make_world("mujoco-push")


def test_missing_metaworld_says_where_to_run() -> None:
    try:
        import metaworld  # noqa: F401
    except ModuleNotFoundError:
        with pytest.raises(MissingExtraError, match="make external"):
            make_world("metaworld-push")
    else:
        pytest.skip("metaworld is installed here (the external venv)")


class _BoxedMocapArm:
    """A backend whose mocap the environment clips to a box (z >= 5 cm, as Meta-World's) and
    whose hand hangs at a posture-dependent offset from it: the farther the reach, the more
    the hand trails in y and sits above the command in z (Meta-World's Sawyer near the far
    edge: 4.9 cm and -1.3 cm at y = 0.8)."""

    name = "boxed-arm"
    action_scale = 0.01
    step_limit = 2000
    push_z = 0.06
    lift_z = None
    workspace = Workspace(-0.3, 0.3, 0.4, 1.0)
    object_radius = 0.02
    object_height = 0.04
    object_shape = None
    ee_radius = 0.015
    robot = "arm"
    dt = 0.01
    max_step = 0.02
    env_steps_per_step = 4
    low, high = np.array([-1.0, -1.0, 0.05]), np.array([1.0, 1.0, 1.0])

    def __init__(self) -> None:
        self.mocap = np.array([0.0, 0.5, 0.06])
        self.hand_pos = self.mocap.copy()

    def _rest(self) -> np.ndarray:
        reach = max(self.mocap[1] - 0.5, 0.0)
        return self.mocap + np.array([0.0, -0.16 * reach, 0.045 * reach])

    def reset(self, seed) -> None:
        self.__init__()

    def act(self, action) -> None:
        self.mocap = np.clip(self.mocap + np.asarray(action[:3]) * self.action_scale,
                             self.low, self.high)
        self.hand_pos += 0.5 * (self._rest() - self.hand_pos)

    def hand(self) -> np.ndarray:
        return self.hand_pos.copy()

    def command(self) -> np.ndarray:
        return self.mocap.copy()

    def command_bounds(self):
        return self.low, self.high

    def start_xy(self) -> np.ndarray:
        return self.hand_pos[:2].copy()

    def gripper(self) -> float:
        return 1.0

    def object_pose(self) -> np.ndarray:
        return np.array([0.2, 0.5, 0.02, 0.0, 0.0, 0.0, 1.0])

    body_pose = object_pose

    def goal(self) -> np.ndarray:
        return np.array([0.2, 0.6, 0.02])

    def success(self) -> bool:
        return False

    def raw_observation(self):
        return None

    def env(self):
        return None

    def close(self) -> None:
        pass


def test_the_hand_comes_back_from_the_far_edge_where_the_mocap_is_clipped() -> None:
    from ocgp.world.external.world import ExternalWorld

    world = ExternalWorld(_BoxedMocapArm())
    world.reset(seed=0)
    for target in ((0.0, 0.85), (0.0, 0.6), (0.1, 0.7)):
        for _ in range(40):
            obs = world.step(np.array(target))
        # the command stays in the environment's box, so the weld's offset is measured
        # again there and the hand reaches each target
        assert np.linalg.norm(obs.ee_xy - np.array(target)) < 0.006, (target, obs.ee_xy)
        assert world.backend.command()[2] >= 0.05
