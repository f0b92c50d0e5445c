"""Outcomes (tip, displacement, both): the displacement's algebra and the lookup by name."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ocgp.errors import InvalidInputError
from ocgp.geometry import pose_from_xy_yaw, tip_angle, yaw_of
from ocgp.geometry.outcomes import (
    DISPLACEMENT,
    OUTCOME_NAMES,
    TIP,
    TIP_DISPLACEMENT,
    Outcome,
    apply_displacement,
    combine,
    displacement,
    get_outcome,
    planar_yaw,
    wrap_angle,
)
from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply, rotate

coordinate = st.floats(-3.0, 3.0, allow_nan=False)
angle = st.floats(-10.0, 10.0, allow_nan=False)
quat_component = st.floats(-1.0, 1.0, allow_nan=False)


@st.composite
def poses(draw, m: int = 5):
    """``(m, 7)`` poses with any orientation (tilted and fallen too), away from upside down."""
    position = draw(arrays(np.float64, (m, 3), elements=coordinate))
    quat = draw(arrays(np.float64, (m, 4), elements=quat_component))
    norms = np.linalg.norm(quat, axis=-1, keepdims=True)
    quat = np.where(norms < 1e-2, np.array([0.0, 0.0, 0.0, 1.0]), quat)
    quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    # Away from the one pose without a yaw: upside down by 180 deg (qz = qw = 0).
    twist = np.hypot(quat[:, 2], quat[:, 3])
    quat = np.where(twist[:, None] < 1e-2, np.array([0.6, 0.0, 0.0, 0.8]), quat)
    return np.concatenate([position, quat], axis=-1)


def _angle_close(a, b, atol=1e-9):
    return np.allclose(wrap_angle(np.asarray(a) - np.asarray(b)), 0.0, atol=atol)


def test_outcome_types():
    assert (TIP.dim, TIP.unit, TIP.output_names) == (1, "rad", ("tip",))
    assert DISPLACEMENT.dim == 3 and DISPLACEMENT.output_names == ("dx", "dy", "dyaw")
    assert DISPLACEMENT.units == ("m", "m", "rad") and DISPLACEMENT.frame == "object-before-step"
    assert TIP_DISPLACEMENT.dim == 4
    assert TIP_DISPLACEMENT.output_names == ("tip", "dx", "dy", "dyaw")
    assert TIP_DISPLACEMENT.unit == "rad, m, m, rad"
    assert TIP_DISPLACEMENT.frame == "world-vertical, object-before-step"
    assert OUTCOME_NAMES == ("tip", "displacement", "tip+displacement")
    for name in OUTCOME_NAMES:
        assert get_outcome(name).name == name


@pytest.mark.parametrize("bad", ["push", "", None, 3, "Tip"])
def test_unknown_outcome_is_one_line_naming_the_field(bad):
    with pytest.raises(InvalidInputError) as err:
        get_outcome(bad)
    text = str(err.value)
    assert "\n" not in text and text.startswith("gp.outcome is ")
    assert "'tip', 'displacement', 'tip+displacement'" in text


def test_outcomes_refuse_repeated_or_mismatched_outputs():
    with pytest.raises(InvalidInputError, match="repeated output names"):
        combine(TIP, TIP)
    with pytest.raises(InvalidInputError, match="one unit and one frame per output"):
        Outcome("x", ("a", "b"), ("m",), ("f", "f"))


def test_wrap_angle_interval():
    values = wrap_angle(np.array([-math.pi, math.pi, 3 * math.pi, -3 * math.pi, 0.0, 7.0]))
    assert np.all(values > -math.pi) and np.all(values <= math.pi)
    assert values[0] == math.pi and values[1] == math.pi
    assert math.isclose(values[5], 7.0 - 2 * math.pi)


@settings(max_examples=100, deadline=None)
@given(poses())
def test_displacement_of_the_identity_is_zero(p):
    assert np.array_equal(displacement(p, p), np.zeros((p.shape[0], 3)))


@settings(max_examples=100, deadline=None)
@given(poses(), poses())
def test_composing_before_with_the_displacement_gives_after(before, after):
    moved = displacement(before, after)
    assert np.all(moved[:, 2] > -math.pi) and np.all(moved[:, 2] <= math.pi)
    planar = apply_displacement(before[:, 0], before[:, 1], planar_yaw(before), moved)
    assert np.allclose(planar[:, :2], after[:, :2], atol=1e-9)
    assert _angle_close(planar[:, 2], planar_yaw(after))


@settings(max_examples=100, deadline=None)
@given(poses(), poses(), angle, coordinate, coordinate, coordinate)
def test_displacement_is_invariant_to_a_common_rigid_motion_of_the_table(before, after, turn,
                                                                         tx, ty, tz):
    q = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.array(turn))

    def moved(p):
        out = p.copy()
        out[:, :3] = rotate(q, p[:, :3]) + np.array([tx, ty, tz])
        out[:, 3:] = quat_multiply(np.broadcast_to(q, p[:, 3:].shape), p[:, 3:])
        return out

    d0, d1 = displacement(before, after), displacement(moved(before), moved(after))
    assert np.allclose(d0[:, :2], d1[:, :2], atol=1e-9)
    assert _angle_close(d0[:, 2], d1[:, 2])


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, (5,), elements=angle))
def test_planar_yaw_is_the_heading_of_an_upright_object(yaws):
    poses_ = pose_from_xy_yaw(0.0, 0.0, 0.0, yaws)
    assert _angle_close(planar_yaw(poses_), yaw_of(poses_))
    assert _angle_close(planar_yaw(poses_), yaws)
    flipped = poses_.copy()
    flipped[:, 3:] *= -1.0  # the same rotation
    assert _angle_close(planar_yaw(flipped), yaws)


def test_planar_yaw_of_a_fallen_object_whose_x_axis_points_up():
    # Rotated -90 deg about world y (x axis up), then turned by 0.7 about world z.
    lie = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), np.array(-math.pi / 2))
    turn = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.array(0.7))
    pose = np.r_[0.0, 0.0, 0.0, quat_multiply(turn, lie)]
    assert math.isclose(float(planar_yaw(pose)), 0.7, abs_tol=1e-12)


def test_displacement_by_hand():
    # Facing +y (yaw 90 deg), moving 1 cm along world +y is 1 cm forward (object x).
    before = pose_from_xy_yaw(0.2, 0.1, 0.05, math.pi / 2)
    after = pose_from_xy_yaw(0.2, 0.11, 0.05, math.pi / 2 + 0.1)
    assert np.allclose(displacement(before, after), [0.01, 0.0, 0.1], atol=1e-12)
    # Turning across +-pi: from 179 deg to -179 deg is +2 deg.
    b, a = pose_from_xy_yaw(0, 0, 0, math.radians(179)), pose_from_xy_yaw(0, 0, 0,
                                                                         math.radians(-179))
    assert math.isclose(displacement(b, a)[2], math.radians(2), abs_tol=1e-12)


def test_targets_stack_the_outputs_in_order():
    before = pose_from_xy_yaw([0.0, 0.3], [0.0, -0.2], 0.05, [0.0, 1.0])
    after = pose_from_xy_yaw([0.02, 0.3], [0.0, -0.25], 0.05, [0.2, 1.0])
    tips = np.array([0.1, 0.2])
    out = TIP_DISPLACEMENT.targets(before, after, tips)
    assert out.shape == (2, 4)
    assert np.array_equal(out[:, 0], tips)
    assert np.array_equal(out[:, 1:], displacement(before, after))
    assert DISPLACEMENT.targets(before, after).shape == (2, 3)
    assert np.array_equal(TIP.targets(before, after, tips)[:, 0], tips)
    assert np.allclose(tip_angle(after), 0.0)


def test_targets_bad_input_names_the_field():
    before = pose_from_xy_yaw([0.0, 0.3], [0.0, 0.0])
    with pytest.raises(InvalidInputError, match="^tip_angles is None"):
        TIP.targets(before, before)
    with pytest.raises(InvalidInputError, match="^tip_angles must be 2 finite"):
        TIP.targets(before, before, [0.1, np.nan])
    with pytest.raises(InvalidInputError, match=r"^after has shape \(1, 7\)"):
        DISPLACEMENT.targets(before, before[:1])
    with pytest.raises(InvalidInputError, match="^before has shape"):
        displacement(np.zeros((2, 6)), before)
