"""Units of a robot log: convert degrees and millimetres to the radians and metres ocgp uses
inside, and catch the logs that look like they were written in the other unit.

A log written in degrees or millimetres reads without a format error (the numbers are
finite), but learns nonsense: a tip angle of 35 read as radians is 2005 deg, and positions in
millimetres put every end-effector pose metres away from the objects, beyond the interaction
radius, so the GPs learn no data at all. :func:`check_units` says so in one line per problem,
with the likely cause and the option that fixes it; values that no unit makes plausible are
an error. :func:`convert_units` applies ``--angle-unit deg`` / ``--length-unit mm``.

:func:`apply_units` does both, for :func:`ocgp.robotlog.read_log` and every CLI command
alike: a unit not given is taken as rad / m, and a log that does not look like it is then an
error (a model fitted to it would be useless); a unit given explicitly is trusted, and what
looks wrong is a :class:`UnitWarning`.

What can be noticed: angles beyond pi cannot be radians (likely degrees), and a tip beyond
pi/2 (90 deg, past lying on its side) is unusual (a warning: maybe degrees). A log written in
degrees whose tips all stay below 90 / (180 / pi) = 1.57 deg is indistinguishable from one in
radians by its values: give ``--angle-unit`` whenever the unit is not certain.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ocgp.errors import InvalidInputError, LogFormatError
from ocgp.robotlog.schema import DEFAULT_ATTRIBUTE, LogRepairWarning, RobotLog, log_columns

__all__ = [
    "ANGLE_UNITS",
    "LENGTH_UNITS",
    "MAX_POSITION_M",
    "UnitWarning",
    "apply_units",
    "check_units",
    "convert_units",
]


class UnitWarning(LogRepairWarning):
    """A log's values look unlike the unit it was read in, which was given explicitly."""

ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
"""Angle units a log may be written in, with the factor to radians."""

LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
"""Length units a log may be written in, with the factor to metres."""

MAX_POSITION_M = 5.0
"""A tabletop log whose positions reach beyond this many metres from the world origin is
not in metres (or its world frame is far away: then move the origin)."""


def _largest(log: RobotLog, block: np.ndarray, columns: list[str]) -> tuple[float, int, str]:
    """The largest ``|value|`` of ``block (T, C)``, its 0-based row and its column name."""
    flat = int(np.argmax(np.abs(block)))
    r, c = divmod(flat, block.shape[1])
    return float(np.abs(block[r, c])), r, columns[c]


def _positions(log: RobotLog) -> tuple[np.ndarray, list[str]]:
    """Every position cell ``(T, 3 + 3N)`` and its column names."""
    block = np.hstack([log.ee_poses[:, :3], log.object_poses[:, :, :3].reshape(log.n_rows, -1)])
    names = ["ee_x", "ee_y", "ee_z"] + [f"{n}_{s}" for n in log.object_names for s in "xyz"]
    return block, names


def check_units(log: RobotLog, angle_unit: str = "rad", length_unit: str = "m") -> list[str]:
    """One line per likely unit mistake in ``log`` (see :func:`unit_problems`)."""
    return [line for _, line in unit_problems(log, angle_unit, length_unit)]


def unit_problems(log: RobotLog, angle_unit: str = "rad",
                  length_unit: str = "m") -> list[tuple[str, str]]:
    """``(kind, line)`` per likely unit mistake in ``log``, read as written in ``angle_unit``
    and ``length_unit`` (before :func:`convert_units`); ``kind`` is ``"angle"``, ``"length"``
    or ``"unusual"`` (a tip beyond 90 deg: only ever a warning).

    Warns when angles read as radians exceed pi (likely degrees) and when positions read as
    metres exceed :data:`MAX_POSITION_M` (likely millimetres). Raises a
    :class:`~ocgp.errors.LogFormatError` naming the row and column when no unit makes them
    plausible: an angle beyond 360 (neither rad nor deg) or beyond 180 deg given as degrees,
    positions beyond 5 m even as millimetres.
    """
    _check_choice(angle_unit, ANGLE_UNITS, "angle unit")
    _check_choice(length_unit, LENGTH_UNITS, "length unit")
    out: list[tuple[str, str]] = []
    src = log.source
    if log.is_angle:
        cols = [c for c in log_columns(log.object_names, log.attribute)
                if c.endswith(f"_{log.attribute}")]
        value, r, col = _largest(log, log.values, cols)
        if angle_unit == "deg" and value > 180.0:
            raise LogFormatError(f"{src}: row {r + 1}, column {col} = {value:g} deg: a tip angle "
                                 "cannot exceed 180 deg; check that column")
        if angle_unit == "rad" and value > 360.0:
            raise LogFormatError(f"{src}: row {r + 1}, column {col} = {value:g}: more than a full "
                                 "turn in rad or in deg; check that column")
        if angle_unit == "rad" and value > math.pi:
            out.append(("angle", f"{src}: {log.attribute} values look like degrees: largest "
                        f"{value:.4g} > pi (row {r + 1}, column {col}); convert to radians or "
                        "pass --angle-unit deg (Python: angle_unit='deg')"))
        elif (angle_unit == "rad" and value > math.pi / 2
              and log.attribute == DEFAULT_ATTRIBUTE):
            out.append(("unusual", f"{src}: a tip angle of {value:.4g} rad = "
                        f"{math.degrees(value):.0f} deg (row {r + 1}, column {col}) is past "
                        "lying on its side; if the log is in degrees, pass --angle-unit deg"))
    elif angle_unit != "rad":
        raise InvalidInputError(f"--angle-unit {angle_unit} applies to angle attributes; "
                                f"{src}'s attribute {log.attribute!r} is not an angle")
    block, names = _positions(log)
    value, r, col = _largest(log, block, names)
    metres = value * LENGTH_UNITS[length_unit]
    if metres > MAX_POSITION_M * 1e3 or (length_unit == "mm" and metres > MAX_POSITION_M):
        raise LogFormatError(
            f"{src}: row {r + 1}, column {col} = {value:g} {length_unit}: beyond "
            f"{MAX_POSITION_M:g} m from the origin even in millimetres; check that column or "
            "move the world origin to the table")
    if metres > MAX_POSITION_M:
        out.append(("length", f"{src}: positions look like millimetres: largest |{col}| = "
                    f"{value:.4g} > {MAX_POSITION_M:g} m (row {r + 1}); convert to metres or "
                    "pass --length-unit mm (Python: length_unit='mm')"))
    return out


def apply_units(log: RobotLog, angle_unit: str | None = None,
                length_unit: str | None = None, *, strict: bool = True) -> RobotLog:
    """``log`` checked (:func:`unit_problems`) and converted (:func:`convert_units`) to rad
    and m. A unit left None is rad / m, and a log that looks otherwise is a
    :class:`~ocgp.errors.LogFormatError` (a model fitted to it would learn nonsense); a unit
    given explicitly is trusted, what looks wrong then being a :class:`UnitWarning`. A tip
    beyond 90 deg read as radians is always just a warning; without ``strict`` (a format
    conversion, ``ocgp import-bag``, whose log is checked again when it is fitted) every
    problem is."""
    for kind, line in unit_problems(log, angle_unit or "rad", length_unit or "m"):
        given = {"angle": angle_unit, "length": length_unit}.get(kind, "unusual")
        if given is None and strict:
            option = "--angle-unit rad" if kind == "angle" else "--length-unit m"
            raise LogFormatError(f"{line}; if the values are right as they are, say so with "
                                 f"{option}")
        warnings.warn(line, UnitWarning, stacklevel=3)  # at the caller of read_log
    return convert_units(log, angle_unit or "rad", length_unit or "m")


def convert_units(log: RobotLog, angle_unit: str = "rad", length_unit: str = "m") -> RobotLog:
    """``log`` in radians and metres: angles (of an angle attribute) times pi/180 if written
    in ``deg``, positions and radii times 1e-3 if written in ``mm``; the same log if both are
    already SI."""
    to_rad = _check_choice(angle_unit, ANGLE_UNITS, "angle unit")
    to_m = _check_choice(length_unit, LENGTH_UNITS, "length unit")
    if to_rad != 1.0 and not log.is_angle:
        raise InvalidInputError(f"--angle-unit {angle_unit} applies to angle attributes; "
                                f"{log.source}'s attribute {log.attribute!r} is not an angle")
    if to_rad == 1.0 and to_m == 1.0:
        return log
    ee, objects = log.ee_poses.copy(), log.object_poses.copy()
    ee[:, :3] *= to_m
    objects[:, :, :3] *= to_m
    radii = None if log.object_radii is None else log.object_radii * to_m
    return RobotLog(log.t.copy(), ee, objects, log.values * to_rad, log.object_names,
                    log.attribute, radii, log.source, log.pairing,
                    object_shapes=log.object_shapes)  # shapes are in metres already


def _check_choice(unit: str, units: dict[str, float], what: str) -> float:
    if unit not in units:
        raise InvalidInputError(f"{what} must be one of {', '.join(units)}; got {unit!r}")
    return units[unit]
