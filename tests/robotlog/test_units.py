"""ocgp.robotlog.units: degrees and millimetres converted, and caught when not declared."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError, LogFormatError
from ocgp.robotlog import RobotLog
from ocgp.robotlog.units import MAX_POSITION_M, check_units, convert_units


def _in_units(log: RobotLog, deg: bool, mm: bool) -> RobotLog:
    """``log`` as a robot that logged degrees and/or millimetres would write it."""
    ee, objects = log.ee_poses.copy(), log.object_poses.copy()
    scale = 1e3 if mm else 1.0
    ee[:, :3] *= scale
    objects[:, :, :3] *= scale
    values = np.degrees(log.values) if deg else log.values
    return RobotLog(log.t, ee, objects, values, log.object_names, source="robot.csv")


def test_an_si_log_passes_silently(make_log):
    assert check_units(make_log()) == []


def test_degrees_are_caught_with_the_cause_and_the_fix(make_log):
    log = make_log()
    log.values[4, 1] = 0.6146  # 35.2 deg
    lines = check_units(_in_units(log, deg=True, mm=False))
    assert lines == ["robot.csv: tip_angle values look like degrees: largest 35.21 > pi (row 5, "
                     "column bottle2_tip_angle); convert to radians or pass --angle-unit deg "
                     "(Python: angle_unit='deg')"]


def test_millimetres_are_caught_with_the_column(make_log):
    lines = check_units(_in_units(make_log(), deg=False, mm=True))
    assert len(lines) == 1 and lines[0].startswith(
        "robot.csv: positions look like millimetres: largest |bottle2_x|")
    assert lines[0].endswith("m (row 12); convert to metres or pass --length-unit mm "
                             "(Python: length_unit='mm')")


# make_log is a pure factory: sharing it across examples is safe.
@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(deg=st.booleans(), mm=st.booleans(), seed=st.integers(0, 1000))
def test_declared_units_convert_back_to_si(make_log, deg, mm, seed):
    log = make_log(seed=seed)
    log.values[0, 0] = 0.2  # at least one angle beyond pi when written in degrees
    written = _in_units(log, deg, mm)
    units = dict(angle_unit="deg" if deg else "rad", length_unit="mm" if mm else "m")
    assert check_units(written, **units) == []
    back = convert_units(written, **units)
    np.testing.assert_allclose(back.table(), log.table(), rtol=1e-12, atol=1e-15)
    assert back.pairing == log.pairing


def test_radii_are_converted_with_the_positions(make_log):
    log = make_log(radii=[0.04, 0.05])
    mm = RobotLog(log.t, log.ee_poses, log.object_poses, log.values, log.object_names,
                  object_radii=[40.0, 50.0])
    np.testing.assert_allclose(convert_units(mm, length_unit="mm").object_radii, [0.04, 0.05])


def test_values_no_unit_explains_are_errors(make_log):
    log = make_log()
    log.values[2, 0] = 1000.0
    with pytest.raises(LogFormatError, match=r"row 3, column bottle1_tip_angle = 1000: more than "
                                             "a full turn in rad or in deg"):
        check_units(log)
    log.values[2, 0] = 200.0
    with pytest.raises(LogFormatError, match="cannot exceed 180 deg"):
        check_units(log, angle_unit="deg")
    log = make_log()
    log.ee_poses[3, 0] = MAX_POSITION_M * 1e3 + 1
    with pytest.raises(LogFormatError, match=r"row 4, column ee_x = 5001 m: beyond 5 m from the "
                                             "origin even in millimetres"):
        check_units(log)


def test_unknown_units_and_degrees_of_a_non_angle_are_refused(make_log):
    with pytest.raises(InvalidInputError, match="angle unit must be one of rad, deg; got 'grad'"):
        check_units(make_log(), angle_unit="grad")
    with pytest.raises(InvalidInputError, match="length unit must be one of m, mm"):
        convert_units(make_log(), length_unit="inch")
    force = make_log(attribute="force")
    with pytest.raises(InvalidInputError, match="attribute 'force' is not an angle"):
        convert_units(force, angle_unit="deg")
    assert check_units(force) == [] and convert_units(force) is force
    assert math.isclose(convert_units(make_log(), "deg").values[0, 0],
                        math.radians(make_log().values[0, 0]))
