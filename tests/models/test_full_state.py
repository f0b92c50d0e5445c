"""The full-state baseline: inputs stack the robot's and every object's world state; the
target is the scene's largest tip angle; settings are checked by name."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp import InvalidInputError, pose_from_xy_yaw
from ocgp.models import DEFAULT_GP, FullStateModel

EE_Z = 0.1


def test_full_state_target_is_the_largest_angle_and_inputs_stack_objects():
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.5, 0.1)])
    fs = FullStateModel(n_objects=2, object_state="xy")
    assert fs.input_dim == 6
    robot = pose_from_xy_yaw(0.1, 0.2, EE_Z)
    np.testing.assert_allclose(fs.inputs(robot, objs)[0], [0.1, 0.2, 0.0, 0.0, 0.5, 0.1])
    fs.observe(robot, objs, [0.1, 0.3])
    assert fs.gp.y[0] == pytest.approx(0.3)
    assert FullStateModel(n_objects=2, object_state="pose").input_dim == 2 + 14
    with pytest.raises(InvalidInputError, match="built for 2"):
        fs.predict(robot, objs[:1])


def test_pose_state_is_sign_invariant_and_the_gp_must_fit():
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0, 0.0, 0.3), pose_from_xy_yaw(0.5, 0.1)])
    flipped = objs.copy()
    flipped[:, 3:] *= -1
    fs = FullStateModel(n_objects=2, object_state="pose", robot_state="xyz")
    robot = pose_from_xy_yaw(0.1, 0.2, EE_Z)
    np.testing.assert_array_equal(fs.inputs(robot, objs), fs.inputs(robot, flipped))
    assert fs.input_dim == 3 + 14
    with pytest.raises(InvalidInputError, match="gp has input_dim=6; expected 17"):
        FullStateModel(2, DEFAULT_GP.make_gp(6), object_state="pose", robot_state="xyz")
    with pytest.raises(InvalidInputError, match="object_state must be one of"):
        FullStateModel(2, object_state="quat")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="n_objects must be >= 1"):
        FullStateModel(0)


@pytest.mark.parametrize("gated", [False, True])
def test_a_step_with_an_unseen_object_is_not_learnt(gated):
    # The target is the scene's largest angle: with an object unseen it was not measured.
    from ocgp.models import GatedFullStateModel

    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.1, 0.0)])
    fs = GatedFullStateModel(2, interaction_radius=0.2) if gated else FullStateModel(2)
    robot = pose_from_xy_yaw(-0.05, 0.0, EE_Z)
    n = fs.gp.n
    assert fs.observe(robot, objs, [0.1, 0.3], seen=np.array([True, False])) is False
    assert fs.gp.n == n and fs.n_unseen == 1
    assert fs.observe_step(robot, objs, objs, [0.1, 0.3], seen=np.array([False, True])) is False
    assert fs.n_unseen == 2
    assert fs.observe(robot, objs, [0.1, 0.3], seen=np.array([True, True])) is True
    assert fs.gp.n == n + 1
