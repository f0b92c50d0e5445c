"""RobotLog itself: the constructor names the bad field; training pairs follow the models'
convention (row k's EE pose with row k-1's object poses); 1-based rows."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ocgp.errors import InvalidInputError, LogFormatError
from ocgp.robotlog import RobotLog


def test_constructor_checks_name_the_field(make_log):
    log = make_log(T=4)
    with pytest.raises(LogFormatError, match=r"values has shape \(4, 3\); expected \(4, 2\)"):
        RobotLog(log.t, log.ee_poses, log.object_poses, np.zeros((4, 3)), log.object_names)
    with pytest.raises(LogFormatError, match="object name 'ee' is not allowed"):
        RobotLog(log.t, log.ee_poses, log.object_poses, log.values, ["ee", "b"])
    with pytest.raises(LogFormatError, match="object name 'b' appears twice"):
        RobotLog(log.t, log.ee_poses, log.object_poses, log.values, ["b", "b"])
    with pytest.raises(LogFormatError, match="object_radii"):
        RobotLog(log.t, log.ee_poses, log.object_poses, log.values, log.object_names,
                 object_radii=[0.04, -1.0])


def test_pairs_follow_the_model_convention(make_log):
    log = make_log(T=6)
    robot, objects, values = log.pairs()
    np.testing.assert_array_equal(robot, log.ee_poses[1:])
    np.testing.assert_array_equal(objects, log.object_poses[:-1])
    np.testing.assert_array_equal(values, log.values[1:])
    robot, objects, values = log.pairs(same_row=True, stride=2)
    np.testing.assert_array_equal(objects, log.object_poses[::2])
    assert robot.shape == (3, 7) and values.shape == (3, 2)
    one = RobotLog(log.t[:1], log.ee_poses[:1], log.object_poses[:1], log.values[:1],
                   log.object_names)
    with pytest.raises(LogFormatError, match="at least 2"):
        one.pairs()
    assert log.row(1) == 0 and log.row(-1) == 5
    with pytest.raises(InvalidInputError, match=r"row 7 is out of range.*6 rows"):
        log.row(7)


def test_a_repair_warning_points_at_the_constructor_call(make_log):
    log = make_log(T=3)
    objects = log.object_poses.copy()
    objects[1, 0, 3:] *= 2.0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        RobotLog(log.t, log.ee_poses, objects, log.values, log.object_names)
    assert len(caught) == 1 and caught[0].filename == __file__
    assert "normalised 1 non-unit quaternion(s) in 1 row(s) (2;" in str(caught[0].message)


def test_a_single_name_and_lists_become_float64_arrays():
    log = RobotLog([0.0, 1.0], [[0, 0, 0.1, 0, 0, 0, 1]] * 2, [[[0, 0, 0, 0, 0, 0, 1]]] * 2,
                   [[0.0], [0.1]], "cup", attribute="slip")
    assert log.object_names == ("cup",) and log.t.dtype == np.float64
    assert log.ee_poses.shape == (2, 7) and log.units == "" and not log.is_angle
    assert log.ee_height == pytest.approx(0.1)
