"""The end-effector controller's target profile and the motion settings."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import Workspace
from ocgp.sim import MotionConfig
from ocgp.sim.controller import smoothstep, target_path

WS = Workspace(-0.35, 0.35, -0.25, 0.25)


def test_smoothstep_runs_from_0_to_1_with_flat_ends() -> None:
    s = np.linspace(0.0, 1.0, 101)
    y = smoothstep(s)
    assert y[0] == 0.0 and y[-1] == 1.0 and np.all(np.diff(y) >= 0.0)
    assert smoothstep(np.array([1e-4]))[0] < 1e-7


def test_path_takes_as_many_substeps_as_the_speed_asks_and_ends_on_target() -> None:
    p0, p1 = np.array([0.0, 0.0]), np.array([0.02, 0.01])
    path = target_path(p0, p1, speed=0.05, timestep=0.005, lead=0.01, budget=400, workspace=WS)
    dist = float(np.hypot(0.02, 0.01))
    assert path.shape == (int(np.ceil(dist / (0.05 * 0.005))), 2)
    np.testing.assert_array_equal(path[-1], p1)  # the lead vanishes where the profile stops
    # Every target lies on the line, ahead of the lead-free profile, which rises monotonically.
    plain = target_path(p0, p1, speed=0.05, timestep=0.005, lead=0.0, budget=400, workspace=WS)
    along, plain_along = path @ (p1 - p0) / dist**2, plain @ (p1 - p0) / dist**2
    across = path[:, 0] * (p1 - p0)[1] - path[:, 1] * (p1 - p0)[0]
    assert np.all(np.abs(across) < 1e-12) and np.all(along[:-1] > plain_along[:-1])
    assert np.all(np.diff(plain_along) > 0) and plain_along[-1] == 1.0


def test_path_is_capped_clipped_and_empty_for_no_move() -> None:
    p0 = np.array([0.3, 0.0])
    capped = target_path(p0, np.array([0.0, 0.0]), 0.01, 0.005, 0.0, budget=7, workspace=WS)
    assert capped.shape == (7, 2)
    clipped = target_path(p0, np.array([0.35, 0.0]), 0.05, 0.005, lead=1.0, budget=400,
                          workspace=WS)  # fmt: skip
    assert clipped[:, 0].max() == WS.x_max
    assert target_path(p0, p0 + 1e-12, 0.05, 0.005, 0.0, 400, WS).shape == (0, 2)
    assert target_path(p0, -p0, 0.05, 0.005, 0.0, 0, WS).shape == (0, 2)


def test_motion_config_declares_its_ranges() -> None:
    assert MotionConfig().max_substeps == 400
    assert MotionConfig(max_substeps=np.int64(9)).max_substeps == 9
    with pytest.raises(InvalidInputError, match="MotionConfig.ee_speed must be > 0; got 0.0"):
        MotionConfig(ee_speed=0.0)
    with pytest.raises(InvalidInputError, match="MotionConfig.check_every must be an int"):
        MotionConfig(check_every=2.5)  # type: ignore[arg-type]
