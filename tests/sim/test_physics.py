"""TabletopPhysics on its own (no environment): queries, quasi-static moves, state, lying."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.sim import MotionConfig, ObjectSpec, SceneConfig, TabletopPhysics
from ocgp.sim.physics import LYING_ROLLING_FRICTION


def _physics(*specs: ObjectSpec) -> TabletopPhysics:
    physics = TabletopPhysics(SceneConfig(objects=specs or (ObjectSpec.tipping(),)))
    physics.reset(np.array([-0.1, 0.0]))
    return physics


def test_reset_puts_everything_at_rest_where_the_scene_says() -> None:
    physics = _physics(ObjectSpec.tipping(x=0.05, y=0.02, yaw=0.3))
    assert physics.at_rest()
    np.testing.assert_allclose(physics.ee_xy, [-0.1, 0.0], atol=1e-6)
    np.testing.assert_allclose(physics.ee_pose(), [-0.1, 0.0, 0.12, 0, 0, 0, 1], atol=1e-6)
    pose = physics.object_poses()[0]
    np.testing.assert_allclose(pose[:3], [0.05, 0.02, 0.0], atol=1e-3)
    np.testing.assert_allclose(pose[3:], [0, 0, math.sin(0.15), math.cos(0.15)], atol=1e-4)
    assert physics.tip_angles()[0] < 1e-3
    np.testing.assert_allclose(physics.com_positions()[0], [0.05, 0.02, 0.055], atol=1e-3)
    assert not physics.off_table()[0]


def test_a_push_tips_the_bottle_and_is_reported_as_a_contact() -> None:
    physics = _physics()
    start = physics.ee_xy
    assert physics.clear_fraction(start, start + [0.08, 0.0], margin=0.01) == pytest.approx(
        (0.1 - 0.04 - 0.012 - 0.01) / 0.08, abs=0.02
    )
    for k in range(1, 8):
        result = physics.move_ee(start + [0.01 * k + 0.02, 0.0])
    assert result.converged and result.substeps > 0
    ee_contacts, pairs = physics.contacts()
    assert ee_contacts[0] and not pairs.any()
    assert physics.tip_angles()[0] > math.radians(5.0)
    assert physics.clearance(physics.ee_xy)[0] < 1e-3  # touching it


def test_state_round_trip_is_bitwise() -> None:
    physics = _physics()
    physics.move_ee(np.array([-0.03, 0.0]))
    state = physics.get_state()
    physics.move_ee(np.array([-0.02, 0.0]))
    after = physics.get_state()
    physics.set_state(state)
    physics.move_ee(np.array([-0.02, 0.0]))
    assert np.array_equal(physics.get_state(), after)
    with pytest.raises(InvalidInputError, match="physics state has shape"):
        physics.set_state(state[:-1])


def test_lying_objects_get_rolling_friction_and_placing_stands_them_up() -> None:
    physics = _physics(ObjectSpec.tipping(), ObjectSpec.pushing(x=0.15))
    physics.set_lying(np.array([True, False]))
    geom = physics.model.geom("obj0_geom").id
    assert physics.model.geom_condim[geom] == 6
    assert physics.model.geom_friction[geom, 2] == LYING_ROLLING_FRICTION
    physics.place(0, 0.0, -0.1, 0.5)  # upright again: the flag follows the pose
    assert not physics.lying[0] and physics.model.geom_condim[geom] == 4
    assert physics.settle().converged
    np.testing.assert_allclose(physics.object_poses()[0, :2], [0.0, -0.1], atol=1e-3)


def test_a_tiny_substep_budget_reports_no_convergence() -> None:
    motion = MotionConfig(max_substeps=5)
    physics = TabletopPhysics(SceneConfig(), motion)
    physics.reset(np.array([-0.3, 0.0]))
    result = physics.move_ee(np.array([-0.2, 0.0]))
    assert result.substeps == 5 and not result.converged
