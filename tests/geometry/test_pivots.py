"""The rest frame of a tilted object of any shape: the cylinder's equals today's rest_pose,
and any shape tilted about its pivot returns to the pose it stood in."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from ocgp.geometry import Cylinder, pose_from_xy_yaw, rest_pose, shape_rest_pose, tip_angle
from shape_cases import shapes


@st.composite
def tilted_poses(draw, batch: int = 6):
    position = draw(arrays(np.float64, (batch, 3), elements=st.floats(-1.0, 1.0)))
    rotvec = draw(arrays(np.float64, (batch, 3), elements=st.floats(-1.2, 1.2)))
    return np.concatenate([position, Rotation.from_rotvec(rotvec).as_quat()], axis=1)


@settings(max_examples=150, deadline=None)
@given(tilted_poses(), st.floats(0.01, 0.2), st.floats(0.0, 0.1))
def test_a_cylinder_rests_where_rest_pose_says(poses, radius, base_offset) -> None:
    ours = shape_rest_pose(poses, Cylinder(radius, 0.2), base_offset)
    today = rest_pose(poses, radius, base_offset)
    assert np.allclose(ours[:, :3], today[:, :3], rtol=0, atol=1e-12)
    dots = np.abs(np.sum(ours[:, 3:] * today[:, 3:], axis=1))
    assert np.allclose(dots, 1.0, rtol=0, atol=1e-12)


@settings(max_examples=150, deadline=None)
@given(shapes(), st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-math.pi, math.pi),
       st.floats(-math.pi, math.pi), st.floats(0.01, 1.3))
def test_a_shape_tilted_about_its_pivot_returns_to_its_upright_pose(shape, x, y, yaw, push,
                                                                     tilt) -> None:
    """Stand the object at (x, y, yaw), push it along ``push`` (object frame) so it tips by
    ``tilt`` about the pivot for that push: its rest pose is where it stood."""
    upright = pose_from_xy_yaw(x, y, 0.0, yaw)
    direction = np.array([[math.cos(push), math.sin(push)]])
    pivot_body = shape.pivot(direction)[0]
    upright_rot = Rotation.from_quat(upright[3:])
    pivot = upright[:3] + upright_rot.apply(pivot_body)
    world_dir = upright_rot.apply([*direction[0], 0.0])
    axis = np.cross([0.0, 0.0, 1.0], world_dir)  # tips its top towards the push
    lean = Rotation.from_rotvec(tilt * axis / np.linalg.norm(axis))
    tilted = np.concatenate([pivot + lean.apply(upright[:3] - pivot),
                             (lean * upright_rot).as_quat()])
    assert float(tip_angle(tilted)) == pytest.approx(tilt, abs=1e-9)
    back = shape_rest_pose(tilted, shape)
    assert np.allclose(back[:3], upright[:3], rtol=0, atol=1e-9)
    assert abs(abs(float(back[3:] @ upright[3:])) - 1.0) <= 1e-9


def test_upright_poses_are_their_own_rest_pose(rng) -> None:
    poses = pose_from_xy_yaw(rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 5), 0.0,
                             rng.uniform(-3, 3, 5))
    shape = Cylinder(0.04, 0.2)
    assert np.array_equal(shape_rest_pose(poses, shape)[:, :3], poses[:, :3])
    assert shape_rest_pose(poses.reshape(5, 1, 7), shape).shape == (5, 1, 7)
