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
