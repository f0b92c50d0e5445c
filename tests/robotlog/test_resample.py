"""ocgp.robotlog.resample: streams at their own stamps onto one clock."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

from ocgp.errors import InvalidInputError
from ocgp.robotlog.resample import Stream, resample, uniform_clock


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(2, 12))
def test_poses_are_linear_in_position_and_slerp_in_rotation(seed, k):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.01, 1.0, k))
    rot = Rotation.random(k, random_state=seed)
    poses = np.hstack([rng.normal(0, 1, (k, 3)), rot.as_quat()])
    stream = Stream.of("/p", "pose", t, poses)
    at = rng.uniform(t[0], t[-1], 7)
    got = stream.at(at)
    for j in range(3):
        np.testing.assert_allclose(got[:, j], np.interp(at, t, poses[:, j]))
    want = Slerp(t, rot)(at)
    assert np.max((Rotation.from_quat(got[:, 3:]).inv() * want).magnitude()) < 1e-9
    np.testing.assert_allclose(stream.at(t)[:, :3], poses[:, :3], atol=1e-12)


def test_the_clock_is_cut_to_the_common_span_and_counted():
    a = Stream.of("/a", "scalar", [1.0, 2.0, 3.0], [[0.0], [1.0], [2.0]])
    b = Stream.of("/b", "scalar", [1.5, 4.0], [[10.0], [35.0]])
    done = resample([0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5], [a, b])
    np.testing.assert_array_equal(done.t, [1.5, 2.0, 2.5, 3.0])
    assert (done.dropped_before, done.dropped_after, done.span) == (2, 1, (1.5, 3.0))
    np.testing.assert_allclose(done.values[0][:, 0], [0.5, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(done.values[1][:, 0], [10.0, 15.0, 20.0, 25.0])
    np.testing.assert_allclose(uniform_clock([a, b], 4.0), [1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0])


def test_unsorted_and_repeated_stamps():
    s = Stream.of("/s", "scalar", [2.0, 1.0, 2.0, 3.0], [[5.0], [1.0], [6.0], [7.0]])
    np.testing.assert_array_equal(s.t, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(s.values[:, 0], [1.0, 6.0, 7.0])  # the last of t = 2 kept
    assert s.duplicates == 1


def test_streams_that_do_not_overlap_or_are_broken_are_named():
    a = Stream.of("/a", "scalar", [1.0, 2.0], [0.0, 1.0])
    b = Stream.of("/b", "scalar", [3.0, 4.0], [0.0, 1.0])
    with pytest.raises(InvalidInputError, match="do not overlap in time: /a ends at 2.000000 s "
                                                "before /b starts at 3.000000 s"):
        resample([1.5], [a, b])
    with pytest.raises(InvalidInputError, match="no clock stamp lies in the span"):
        resample([9.0], [a])
    with pytest.raises(InvalidInputError, match="/z has no messages"):
        Stream.of("/z", "scalar", [], [])
    with pytest.raises(InvalidInputError, match="message 2 has a zero quaternion"):
        Stream.of("/q", "pose", [0.0, 1.0], [[0, 0, 0, 0, 0, 0, 1], [0, 0, 0, 0, 0, 0, 0]])
    with pytest.raises(InvalidInputError, match="message 1 holds a value that is not finite"):
        Stream.of("/n", "scalar", [0.0], [np.nan])
    with pytest.raises(InvalidInputError, match="rate must be"):
        uniform_clock([a], 0.0)
