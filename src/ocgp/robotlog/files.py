"""Read and write a robot log by its file suffix: ``.csv`` (:mod:`~ocgp.robotlog.csvlog`)
or ``.npz`` (:mod:`~ocgp.robotlog.npzlog`); the format is in ``docs/robot_logs.md``."""

from __future__ import annotations

from pathlib import Path

from ocgp.errors import InvalidInputError, describe
from ocgp.robotlog.csvlog import read_csv, write_csv
from ocgp.robotlog.npzlog import read_npz_log, write_npz_log
from ocgp.robotlog.schema import RobotLog
from ocgp.robotlog.units import apply_units

__all__ = ["read_log", "write_log"]


def read_log(path: str | Path, attribute: str | None = None, *, angle_unit: str | None = None,
             length_unit: str | None = None) -> RobotLog:
    """Read a ``.csv`` or ``.npz`` log (format: ``docs/robot_logs.md``), in rad and m.

    ``attribute`` picks the value column suffix when a CSV has several per object (default:
    the one every object has, ``tip_angle`` if there are several). ``angle_unit`` (``rad``,
    ``deg``) and ``length_unit`` (``m``, ``mm``) say how the log is written; the log is
    converted to rad and m. Left None they are rad and m, and a log that looks like degrees
    or millimetres is an error (:func:`ocgp.robotlog.units.apply_units`). Raises
    :class:`~ocgp.errors.LogFormatError` naming the row and column of what is wrong, and
    :class:`~ocgp.errors.InvalidInputError` for a missing file or an unknown suffix.
    """
    path = Path(path)
    if not path.exists():
        raise InvalidInputError(f"log file {path} does not exist")
    if path.is_dir():
        raise InvalidInputError(f"log file {path} is a directory, not a .csv or .npz log")
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz"):
        raise InvalidInputError(f"log file {path}: unknown format "
                                f"{path.suffix or '(no suffix)'!r}; expected .csv or .npz")
    log = read_csv(path, attribute) if suffix == ".csv" else read_npz_log(path, attribute)
    return apply_units(log, angle_unit, length_unit)


def write_log(log: RobotLog, path: str | Path) -> Path:
    """Write ``log`` to ``.csv`` or ``.npz`` (by suffix), atomically; returns the path.

    CSV numbers are written with full precision (``repr``), so reading gives back the same
    arrays bit for bit.
    """
    if not isinstance(log, RobotLog):
        raise InvalidInputError(f"log must be a RobotLog; got {describe(log)}")
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz"):
        raise InvalidInputError(f"log file {path}: unknown format {path.suffix or '(no suffix)'!r}"
                                "; expected .csv or .npz")
    if not path.parent.is_dir():
        raise InvalidInputError(f"directory {path.parent} of log file {path.name} does not exist")
    return write_npz_log(log, path) if suffix == ".npz" else write_csv(log, path)
