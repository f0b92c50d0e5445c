"""What ``ocgp fit | predict | report`` share: the value types of their options (each a
one-line error naming the value and the expected range), reading a log with its repair
warnings as ``ocgp: warning:`` lines, and the scene the options describe.

Only the standard library is imported at module level; ocgp's layers are imported inside the
functions that need them.
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from ocgp.errors import InvalidInputError

if TYPE_CHECKING:
    from ocgp.models import Model
    from ocgp.robotlog import RobotLog, Scene

__all__ = [
    "BETA",
    "LogUnits",
    "BOUNDARY_SPACING_M",
    "INTERACTION_RADIUS_M",
    "LENGTHSCALE_M",
    "OBJECT_RADIUS_M",
    "STD_DEG",
    "STD_OWN_UNITS",
    "add_unit_options",
    "bounded",
    "bounds",
    "check_out",
    "int_at_least",
    "int_range",
    "load_model",
    "log_units",
    "objects",
    "offset",
    "positive",
    "prepare_log",
    "radii",
    "read_log",
    "robot",
    "row",
    "scene_for",
]

# Physically sensible ranges of the fit options (units in the names). Squares of any of them
# stay finite, and the GP layer refuses anything beyond POSITIVE_RANGE by itself.
LENGTHSCALE_M = (1e-4, 10.0)
STD_DEG = (1e-3, 180.0)
STD_OWN_UNITS = (1e-9, 1e9)
BETA = (0.0, 10.0)
INTERACTION_RADIUS_M = (1e-3, 10.0)
BOUNDARY_SPACING_M = (1e-4, 1.0)
OBJECT_RADIUS_M = (1e-3, 1.0)


# ---------------------------------------------------------------------------- value types
def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive(unit: str, allow_none: bool = False, bounds: tuple[float, float] | None = None
             ) -> Callable[[str], float | None]:
    """A type for a number > 0 in ``unit``, within ``bounds`` if given (a physically
    sensible range, so that squares of it stay finite), or 'none' if ``allow_none``."""
    def convert(text: str) -> float | None:
        if allow_none and text.strip().lower() == "none":
            return None
        value = _number(text)
        if value <= 0:
            raise argparse.ArgumentTypeError(f"must be > 0 {unit}; got {text!r}".rstrip())
        if bounds is not None:
            _check_range(text, value, bounds, unit)
        return value

    convert.__name__ = "positive number"
    return convert


def bounded(low: float, high: float, unit: str = "") -> Callable[[str], float]:
    """A type for a number in ``[low, high]`` (in ``unit``)."""
    def convert(text: str) -> float:
        value = _number(text)
        _check_range(text, value, (low, high), unit)
        return value

    convert.__name__ = "number"
    return convert


def _check_range(text: str, value: float, bounds: tuple[float, float], unit: str) -> None:
    low, high = bounds
    if not low <= value <= high:
        raise argparse.ArgumentTypeError(
            f"{text} is out of range; expected {low:g} to {high:g} {unit}".rstrip())


def int_at_least(low: int) -> Callable[[str], int]:
    """A type for an integer ``>= low``."""
    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}; got {text!r}")
        return value

    return convert


def int_range(low: int, high: int) -> Callable[[str], int]:
    """A type for an integer in ``[low, high]``."""
    at_least = int_at_least(low)

    def convert(text: str) -> int:
        value = at_least(text)
        if value > high:
            raise argparse.ArgumentTypeError(f"must be <= {high}; got {text!r}")
        return value

    return convert


def row(text: str) -> int:
    """A type for a 1-based data row number (negative counts from the end; not 0)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer row number") from None
    if value == 0:
        raise argparse.ArgumentTypeError("rows count from 1 (or -1 for the last); got '0'")
    return value


def _numbers(text: str, counts: Sequence[int], what: str) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in counts:
        raise argparse.ArgumentTypeError(
            f"{text!r} has {len(parts)} number(s); expected {what}")
    try:
        return [_number(p) for p in parts]
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None


def radii(text: str) -> list[float]:
    """A type for one base radius or a comma-separated list, each within
    :data:`OBJECT_RADIUS_M`."""
    values = [_number(p) for p in text.split(",")]
    if any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError(f"radii must be > 0 m; got {text!r}")
    for part, value in zip(text.split(","), values, strict=True):
        _check_range(part.strip(), value, OBJECT_RADIUS_M, "m")
    return values


def robot(text: str) -> list[float]:
    """A type for an end-effector pose: ``x,y`` or ``x,y,z`` or all 7 numbers."""
    return _numbers(text, (2, 3, 7), "x,y or x,y,z or x,y,z,qx,qy,qz,qw (m)")


def objects(text: str) -> list[list[float]]:
    """A type for ';'-separated object poses, each ``x,y,z`` or all 7 numbers."""
    poses = [p for p in text.split(";") if p.strip()]
    if not poses:
        raise argparse.ArgumentTypeError("expected one pose per object, ';'-separated")
    return [_numbers(p, (3, 7), "x,y,z or x,y,z,qx,qy,qz,qw per object (m)") for p in poses]


def bounds(text: str) -> list[float]:
    """A type for a map extent ``xmin,xmax,ymin,ymax`` (m)."""
    b = _numbers(text, (4,), "xmin,xmax,ymin,ymax (m)")
    if not (b[0] < b[1] and b[2] < b[3]):
        raise argparse.ArgumentTypeError(f"{text!r} needs xmin < xmax and ymin < ymax")
    return b


# ---------------------------------------------------------------------------- shared work
def read_log(path: Path, attribute: str | None = None, units: LogUnits | None = None
             ) -> RobotLog:
    """:func:`ocgp.robotlog.read_log`, printing repair warnings as ``ocgp: warning:`` lines. A
    simulated run directory (or its ``data.npz`` / ``steps.jsonl``) is read as the log
    ``ocgp export-log`` would write (:func:`ocgp.robotlog.export.log_from_run`). With
    ``units``, the log is checked (:func:`prepare_log`) and brought to rad, m and the object
    frame. Without ``units`` the log must look like rad and m (as :func:`read_log` checks)."""
    from ocgp.robotlog import LogRepairWarning
    from ocgp.robotlog import read_log as read
    from ocgp.robotlog.export import is_run_data, log_from_run
    from ocgp.robotlog.offset import apply_object_offset
    from ocgp.robotlog.units import apply_units

    units = units or LogUnits(None, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LogRepairWarning)
        if is_run_data(path):
            if attribute not in (None, "tip_angle"):
                raise InvalidInputError(f"{path} is a run; its attribute is tip_angle, not "
                                        f"{attribute!r}")
            log = apply_units(log_from_run(path), units.angle_unit, units.length_unit)
        else:
            log = read(path, attribute, angle_unit=units.angle_unit,
                       length_unit=units.length_unit)
    for w in caught:
        if issubclass(w.category, LogRepairWarning):
            print(f"ocgp: warning: {w.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return apply_object_offset(log, units.object_offset)


class LogUnits(NamedTuple):
    """How a log is read: its angle and length units (None: rad / m, and the log must look
    like it) and the object frame's offset from the logged pose (m, in that pose's frame;
    None: none)."""

    angle_unit: str | None = None
    length_unit: str | None = None
    object_offset: list[float] | None = None


def log_units(args: argparse.Namespace, meta: dict[str, Any] | None = None) -> LogUnits:
    """The units of ``--angle-unit``, ``--length-unit`` and ``--object-offset``; each one not
    given comes from a model file's ``meta`` (how its log was read), else None (rad and m,
    checked), and no offset."""
    meta = meta or {}
    offset = getattr(args, "object_offset", None)
    if offset is None and "object_offset" in meta:
        offset = [float(v) for v in meta["object_offset"]]
    angle = getattr(args, "angle_unit", None) or meta.get("angle_unit")
    length = getattr(args, "length_unit", None) or meta.get("length_unit")
    return LogUnits(None if angle is None else str(angle),
                    None if length is None else str(length), offset)


def prepare_log(log: RobotLog, units: LogUnits, strict: bool = True) -> RobotLog:
    """``log`` checked for likely unit mistakes (:func:`ocgp.robotlog.units.apply_units`: an
    error for a unit not given if ``strict``, else one ``ocgp: warning:`` line each),
    converted to rad and m, and its object poses moved to the object frame
    (:mod:`ocgp.robotlog.offset`)."""
    from ocgp.robotlog.offset import apply_object_offset
    from ocgp.robotlog.units import UnitWarning, apply_units

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UnitWarning)
        log = apply_units(log, units.angle_unit, units.length_unit, strict=strict)
    for w in caught:
        print(f"ocgp: warning: {w.message}", file=sys.stderr)
    return apply_object_offset(log, units.object_offset)


def offset(text: str) -> list[float]:
    """A type for the object frame's offset ``x,y,z`` (m) from the logged pose."""
    return _numbers(text, (3,), "x,y,z in m, in the logged pose's frame")


def add_unit_options(p: argparse.ArgumentParser, from_model: bool) -> None:
    """``--angle-unit``, ``--length-unit`` and ``--object-offset`` on parser ``p``; with
    ``from_model`` their defaults are those the model file records."""
    where = "the model's (as its log was read by ocgp fit)"
    checked = "and a log that looks otherwise is an error; give the unit to accept it"
    p.add_argument("--angle-unit", choices=["rad", "deg"], default=None,
                   help="unit of the log's angle attribute; deg is converted to rad (default: "
                        + (f"{where}, else rad)" if from_model else f"rad, {checked})"))
    p.add_argument("--length-unit", choices=["m", "mm"], default=None,
                   help="unit of the log's positions and radii; mm is converted to m (default: "
                        + (f"{where}, else m)" if from_model else f"m, {checked})"))
    p.add_argument("--object-offset", type=offset, default=None, metavar="X,Y,Z",
                   help="where the object frame (the centre of the object's base) sits in each "
                        "logged object pose's own frame, in m, e.g. 0,0,-0.2 for a marker on "
                        "the cap of a 20 cm bottle; applied to every logged pose and to "
                        "--objects (default: "
                        + (f"{where}, else none)" if from_model else "none)"))


def load_model(path: Path) -> tuple[Model, dict[str, Any]]:
    """The model at ``path`` and its metadata, from one read in which every array is checked:
    a missing, damaged or altered file is one InvalidInputError naming it and what is wrong
    (:func:`ocgp.robotlog.load_model_file`)."""
    from ocgp.robotlog import load_model_file

    return load_model_file(path)


def check_out(path: Path, overwrite: bool, flag: str) -> None:
    """Refuse an output file ``path`` (option ``flag``) that is a directory, or that exists
    unless ``overwrite``."""
    if path.is_dir():
        raise InvalidInputError(f"{flag} {path} is a directory; expected a file name (.npz)")
    if path.exists() and not overwrite:
        raise InvalidInputError(f"{flag} {path} already exists; choose another name or pass "
                                "--overwrite to replace it")


def scene_for(args: argparse.Namespace, model: Model, meta: dict[str, Any]) -> Scene:
    """The scene ``predict`` and ``report`` ask about: from ``--objects`` (with the path of
    ``--log`` if given), ``--objects-from LOG`` / ``--log LOG`` at ``--row K``, or the last
    row the model file keeps; poses checked, one per object of the model. Logs and
    ``--objects`` are read as the model's log was (:func:`log_units`): units converted, the
    object offset applied; the model's own last row is stored that way already."""
    from ocgp.geometry import check_pose
    from ocgp.robotlog.offset import offset_poses
    from ocgp.robotlog.scene import (
        check_scene,
        model_object_names,
        n_objects_of,
        scene_at_row,
        scene_from_metadata,
        scene_of_poses,
        with_identity_orientation,
    )

    n = n_objects_of(model)
    names = model_object_names(model, meta)
    units = log_units(args, meta)
    objects_from = getattr(args, "objects_from", None)
    log_path = objects_from or getattr(args, "log", None)
    if args.objects is not None:
        if log_path is not None and objects_from is not None:
            raise InvalidInputError("give --objects or --objects-from, not both")
        path = (read_log(args.log, units=units).ee_poses[:, :2]
                if getattr(args, "log", None) is not None else None)
        poses = offset_poses(check_pose(with_identity_orientation(args.objects), "--objects"),
                             units.object_offset)
        scene = scene_of_poses(poses, "from --objects", path)
    elif log_path is not None:
        log = read_log(Path(log_path), units=units)
        k = log.row(args.row)
        if log.n_objects != n:
            raise InvalidInputError(f"{log_path} has {log.n_objects} object(s); the model has {n}")
        scene = scene_at_row(log, k + 1, str(log_path))
    else:
        found = scene_from_metadata(meta)
        if found is None:
            raise InvalidInputError("the model file holds no object poses (it was saved without "
                                    "its log); pass --objects or --objects-from LOG, or save it "
                                    "with ocgp.robotlog.save_model(model, path, log)")
        scene = found
    return check_scene(scene, model, names, "--objects")
