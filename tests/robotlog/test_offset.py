"""ocgp.robotlog.offset: the object frame is the logged pose composed with a translation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from ocgp.errors import InvalidInputError
from ocgp.robotlog.offset import apply_object_offset, check_offset, offset_poses

_offsets = st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3)


@settings(max_examples=50, deadline=None)
@given(offset=_offsets, seed=st.integers(0, 10_000))
def test_the_offset_is_in_the_logged_poses_own_frame(offset, seed):
    rng = np.random.default_rng(seed)
    rot = Rotation.random(4, random_state=seed)
    poses = np.hstack([rng.normal(0, 0.3, (4, 3)), rot.as_quat()])
    out = offset_poses(poses, offset)
    np.testing.assert_allclose(out[:, :3], poses[:, :3] + rot.apply(offset), atol=1e-12)
    # Same orientation (up to the quaternion's sign).
    np.testing.assert_allclose(np.abs(np.sum(out[:, 3:] * poses[:, 3:], axis=1)), 1.0,
                               atol=1e-12)


def test_a_marker_on_the_cap_of_a_tilted_bottle():
    tilt = Rotation.from_euler("y", 30, degrees=True)
    cap = np.array([0.1, 0.0, 0.2 * np.cos(np.radians(30)), *tilt.as_quat()])
    base = offset_poses(cap, [0, 0, -0.2])
    np.testing.assert_allclose(base[:3], [0.1 - 0.2 * np.sin(np.radians(30)), 0.0, 0.0],
                               atol=1e-12)


def test_applied_to_a_log(make_log):
    log = make_log()
    moved = apply_object_offset(log, [0.01, 0.0, -0.1])
    np.testing.assert_allclose(moved.object_poses, offset_poses(log.object_poses,
                                                                [0.01, 0.0, -0.1]))
    np.testing.assert_array_equal(moved.ee_poses, log.ee_poses)
    assert apply_object_offset(log, None) is log and apply_object_offset(log, [0, 0, 0]) is log


@pytest.mark.parametrize("bad", [[0, 0], [0, 0, float("nan")], "a,b,c", [3.0, 0, 0]])
def test_bad_offsets_are_named(bad):
    with pytest.raises(InvalidInputError, match="object offset"):
        check_offset(bad)
