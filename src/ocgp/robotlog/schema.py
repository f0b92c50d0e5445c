"""The robot log itself: :class:`RobotLog`, its columns, its checks and its training pairs.

A log holds ``T`` time-stamped rows: the end-effector pose, one pose per object and one
measured value per object. Construction validates everything and names the row and column of
what is wrong; non-unit quaternions are the one thing repaired (normalised, with a
:class:`LogRepairWarning`). Reading and writing files is in :mod:`ocgp.robotlog.files`.
"""

from __future__ import annotations

import json
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, LogFormatError, describe
from ocgp.geometry import Shape, shape_from_dict, shape_to_dict

__all__ = [
    "DEFAULT_ATTRIBUTE",
    "check_object_names",
    "valid_attribute",
    "EE_COLUMNS",
    "FORMAT_VERSION",
    "POSE_SUFFIXES",
    "RADIUS_SUFFIX",
    "SHAPE_SUFFIX",
    "UNIT_TOLERANCE",
    "ZERO_NORM",
    "PAIRINGS",
    "LogRepairWarning",
    "RobotLog",
    "is_angle_attribute",
    "log_columns",
    "shape_cell",
    "shape_from_cell",
]

FORMAT_VERSION = 1
"""Version of the log format: the ``format_version`` array of an NPZ log, or a CSV comment
line ``# format_version: 1``. Logs without one read as version 1; newer ones are refused."""

POSE_SUFFIXES = ("x", "y", "z", "qx", "qy", "qz", "qw")
"""Column suffixes of a pose group: position (m) and scalar-last quaternion."""

EE_COLUMNS = tuple(f"ee_{s}" for s in POSE_SUFFIXES)
RADIUS_SUFFIX = "radius"
SHAPE_SUFFIX = "shape"
"""Column suffix (CSV) of an object's shape: the JSON of :func:`ocgp.geometry.shape_to_dict`
(lengths in metres, whatever the log's length unit), the same in every row; an empty cell is
an object without a shape (a cylinder of its ``<name>_radius``, or unknown). ``<name>_radius``
keeps its meaning: a cylinder's radius."""
DEFAULT_ATTRIBUTE = "tip_angle"

PAIRINGS = ("previous-row", "same-row")
"""How a log's rows become training pairs (:meth:`RobotLog.pairs`): row k's end effector
and value with row k-1's object poses (snapshots, the default), or with row k's own (rows
that already hold the object poses from before the move; a simulated open-loop run exported
by ``ocgp export-log`` is one)."""

UNIT_TOLERANCE = 1e-4
"""Quaternions whose norm differs from 1 by more than this are normalised with a warning;
smaller rounding errors are normalised silently."""

ZERO_NORM = 1e-8
"""A quaternion with a norm below this has no direction: an error, not a repair."""

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_RESERVED = {"t", "ee"}

Floats = NDArray[np.float64]


class LogRepairWarning(UserWarning):
    """A log was repaired where the fix is unambiguous (e.g. quaternions normalised)."""


def is_angle_attribute(attribute: str) -> bool:
    """Whether an attribute of this name is an angle in radians (its name ends in ``angle``)."""
    return attribute.endswith("angle")


def valid_name(name: str) -> bool:
    """Whether ``name`` may name an object (a CSV column-group prefix)."""
    return bool(_NAME.match(name)) and name not in _RESERVED


def valid_attribute(attribute: str) -> bool:
    """Whether ``attribute`` can be a log's value column suffix (``tip_angle``)."""
    return bool(_NAME.match(attribute))


def check_object_names(names: Sequence[str], source: str,
                       error: type[InvalidInputError] = LogFormatError) -> None:
    """Raise ``error`` naming ``source`` unless every name of ``names`` is :func:`valid_name`
    and none appears twice: the one check of object names, in logs and in model files."""
    for name in names:
        if not valid_name(name):
            raise error(f"{source}: object name {name!r} is not allowed; use letters, digits, "
                        "'_', '.', '-' (not 't' or 'ee'), starting with a letter or digit")
    if len(set(names)) != len(names):
        dup = next(v for v in names if list(names).count(v) > 1)
        raise error(f"{source}: object name {dup!r} appears twice")


def log_columns(object_names: Sequence[str], attribute: str = DEFAULT_ATTRIBUTE,
                radii: bool = False, shapes: bool = False) -> list[str]:
    """The CSV header of a log with these objects: ``t``, ``ee_x`` .. ``ee_qw``, then per object
    ``<name>_x`` .. ``<name>_qw``, ``<name>_<attribute>`` (and ``<name>_radius``, and
    ``<name>_shape``)."""
    cols = ["t", *EE_COLUMNS]
    for name in object_names:
        cols += [f"{name}_{s}" for s in POSE_SUFFIXES] + [f"{name}_{attribute}"]
        if radii:
            cols.append(f"{name}_{RADIUS_SUFFIX}")
        if shapes:
            cols.append(f"{name}_{SHAPE_SUFFIX}")
    return cols


def shape_cell(shape: Shape | None) -> str:
    """The text of a shape cell (CSV) or entry (NPZ): compact JSON, or ``""`` for None."""
    if shape is None:
        return ""
    return json.dumps(shape_to_dict(shape), separators=(",", ":"))


def shape_from_cell(text: str, column: str, src: str) -> Shape | None:
    """The shape of a cell's text (``""``: None); a :class:`LogFormatError` of one line naming
    ``column`` (``box1_shape.half_extents must be ...``) when it is not one."""
    if not text.strip():
        return None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise LogFormatError(
            f"{src}: column {column} is not JSON ({exc.msg} at character {exc.pos}); expected "
            'a shape such as {"kind": "box", "half_extents": [hx, hy, hz]} (m)') from None
    try:
        return shape_from_dict(data, column)
    except InvalidInputError as exc:
        raise LogFormatError(f"{src}: {exc}") from None


def _shapes(value: object, n: int, src: str) -> tuple[Shape | None, ...] | None:
    """Per-object shapes from None or ``n`` entries (a shape, its dict form, or None)."""
    if value is None:
        return None
    if isinstance(value, str | bytes) or not isinstance(value, Sequence) or len(value) != n:
        raise LogFormatError(f"{src}: object_shapes is {describe(value)}; expected {n} "
                             "entries, each a shape, its dict form or None")
    out: list[Shape | None] = []
    for i, item in enumerate(value):
        if item is None or isinstance(item, Shape):
            out.append(item)
            continue
        try:
            out.append(shape_from_dict(item, f"object_shapes[{i}]"))
        except InvalidInputError as exc:
            raise LogFormatError(f"{src}: {exc}") from None
    return tuple(out)


@dataclass(init=False)
class RobotLog:
    """``T`` time-stamped rows of end-effector poses, object poses and measured values.

    Attributes:
        t: ``(T,)`` time in seconds, strictly increasing.
        ee_poses: ``(T, 7)`` end-effector poses ``[x, y, z, qx, qy, qz, qw]`` (m, world frame).
        object_poses: ``(T, N, 7)`` object poses (m, world frame) at ``t``.
        values: ``(T, N)`` the attribute measured for each object at ``t`` (finite).
        object_names: ``N`` names, the CSV column-group prefixes.
        attribute: what ``values`` measure; a name ending in ``angle`` is an angle in radians
            (shown in degrees), any other is used in its own units.
        object_radii: optional ``(N,)`` base radii (m), the pivot of the rest frame: a
            cylinder's radius.
        object_shapes: optional ``N`` object shapes (:mod:`ocgp.geometry.shapes`, in metres),
            None for an object without one (a cylinder of its radius, or unknown); None: no
            object has one (every log before shapes).
        source: where the log came from (named in error messages).
        pairing: one of :data:`PAIRINGS`, how :meth:`pairs` pairs rows by default.

    Construction validates everything (shapes, finite values, zero quaternions, strictly
    increasing time; :class:`~ocgp.errors.LogFormatError` naming row and column) and
    normalises non-unit quaternions with a :class:`LogRepairWarning`. Rows in messages are
    1-based data rows (the header is not counted).
    """

    t: Floats
    ee_poses: Floats
    object_poses: Floats
    values: Floats
    object_names: tuple[str, ...]
    attribute: str
    object_radii: Floats | None
    source: str = field(compare=False, repr=False)
    pairing: str = "previous-row"
    object_shapes: tuple[Shape | None, ...] | None = None

    def __init__(self, t: ArrayLike, ee_poses: ArrayLike, object_poses: ArrayLike,
                 values: ArrayLike, object_names: str | Sequence[str],
                 attribute: str = DEFAULT_ATTRIBUTE, object_radii: ArrayLike | None = None,
                 source: str = "RobotLog", pairing: str = "previous-row",
                 object_shapes: Sequence[object] | None = None) -> None:
        self.source = src = source
        self.pairing = check_pairing(pairing, src)
        self.t = _array(t, "t", src)
        T = self.t.shape[0] if self.t.ndim == 1 else -1
        if self.t.ndim != 1 or T < 1:
            raise LogFormatError(f"{src}: t has shape {self.t.shape}; expected (T,) with T >= 1 "
                                 "rows of seconds")
        self.ee_poses = _array(ee_poses, "ee_poses", src)
        if self.ee_poses.shape != (T, 7):
            raise LogFormatError(f"{src}: ee_poses has shape {self.ee_poses.shape}; expected "
                                 f"({T}, 7) as [x, y, z, qx, qy, qz, qw] per row")
        self.object_poses = obj = _array(object_poses, "object_poses", src)
        if obj.ndim != 3 or obj.shape[0] != T or obj.shape[2] != 7 or obj.shape[1] < 1:
            raise LogFormatError(f"{src}: object_poses has shape {obj.shape}; expected "
                                 f"({T}, N, 7) with N >= 1 objects")
        n = obj.shape[1]
        self.values = _array(values, "values", src)
        if self.values.shape != (T, n):
            raise LogFormatError(f"{src}: values has shape {self.values.shape}; expected "
                                 f"({T}, {n}): one {attribute} per row and object")
        given = [object_names] if isinstance(object_names, str) else object_names
        names = tuple(str(v) for v in np.asarray(given, dtype=object).reshape(-1))
        if len(names) != n:
            raise LogFormatError(f"{src}: object_names has {len(names)} names; object_poses "
                                 f"has {n} objects")
        check_object_names(names, src)
        self.object_names = names
        self.attribute = str(attribute)
        if not valid_attribute(self.attribute):
            raise LogFormatError(f"{src}: attribute {self.attribute!r} is not a valid column "
                                 "suffix; use letters, digits, '_', '.', '-'")
        self.object_radii = None
        if object_radii is not None:
            radii = _array(object_radii, "object_radii", src).reshape(-1)
            if radii.shape != (n,) or not np.all(np.isfinite(radii)) or np.any(radii <= 0):
                raise LogFormatError(f"{src}: object_radii is {describe(radii)}; expected {n} "
                                     "positive radii in m")
            self.object_radii = radii
        self.object_shapes = _shapes(object_shapes, n, src)
        self._check_cells(stacklevel=3)

    @classmethod
    def from_checked_arrays(cls, t: Floats, ee_poses: Floats, object_poses: Floats,
                            values: Floats, object_names: tuple[str, ...], attribute: str,
                            object_radii: Floats | None, source: str, lines: Sequence[int],
                            stacklevel: int = 2, pairing: str = "previous-row",
                            object_shapes: tuple[Shape | None, ...] | None = None) -> RobotLog:
        """A log from arrays a file reader has already shaped, named and checked: float64
        ``(T,)``, ``(T, 7)``, ``(T, N, 7)``, ``(T, N)`` and radii ``(N,)`` or None, valid
        names. Only the cells are checked here (finite, quaternions, time), with each row
        named by its ``lines`` in the file. ``stacklevel`` places a repair warning as
        :func:`warnings.warn` would if this method called it (2: this method's caller)."""
        log = cls.__new__(cls)
        log.t, log.ee_poses, log.object_poses, log.values = t, ee_poses, object_poses, values
        log.object_names, log.attribute = object_names, attribute
        log.object_radii, log.source = object_radii, source
        log.object_shapes = _shapes(object_shapes, len(object_names), source)
        log.pairing = check_pairing(pairing, source)
        log._check_cells(lines, stacklevel=stacklevel + 1)
        return log

    # ------------------------------------------------------------------ validation
    def _check_cells(self, lines: Sequence[int] | None = None, *, stacklevel: int) -> None:
        """Finite cells, no zero quaternion, strictly increasing time; non-unit quaternions
        normalised in place, with one warning (``stacklevel`` as for :func:`warnings.warn`
        called here)."""
        src = self.source
        cols = log_columns(self.object_names, self.attribute)
        table = self.table()
        bad = ~np.isfinite(table)
        if bad.any():
            r, c = (int(v) for v in np.argwhere(bad)[0])
            raise LogFormatError(f"{src}: {where(r, lines)}, column {cols[c]} is "
                                 f"{float(table[r, c])!r}; expected a finite number")
        quats = [("ee", self.ee_poses[:, 3:], "end-effector group")]
        quats += [(name, self.object_poses[:, i, 3:], f"object group '{name}'")
                  for i, name in enumerate(self.object_names)]
        repaired_rows = np.zeros(self.t.shape[0], dtype=bool)
        count, worst = 0, (0.0, 0, "")
        for prefix, q, group in quats:
            norms = np.linalg.norm(q, axis=1)
            zero = norms < ZERO_NORM
            if zero.any():
                r = int(np.argmax(zero))
                raise LogFormatError(
                    f"{src}: {where(r, lines)}: quaternion {prefix}_qx..{prefix}_qw ({group}) "
                    f"is zero; a pose needs a rotation (identity: 0, 0, 0, 1)")
            dev = np.abs(norms - 1.0)
            off = dev > UNIT_TOLERANCE
            if off.any():
                count += int(off.sum())
                repaired_rows |= off
                r = int(np.argmax(dev))
                if dev[r] > worst[0]:
                    worst = (float(dev[r]), r, f"{prefix}_qx..{prefix}_qw")
            fix = dev > 1e-12  # leave exact-enough rows bit for bit (round trips stay exact)
            q[fix] /= norms[fix, None]
        if count:
            rows = np.flatnonzero(repaired_rows) + 1
            listed = ", ".join(str(r) for r in rows[:5]) + (", ..." if rows.size > 5 else "")
            warnings.warn(
                f"{src}: normalised {count} non-unit quaternion(s) in {rows.size} row(s) "
                f"({listed}; largest |norm - 1| = {worst[0]:.3g} at {where(worst[1], lines)}, "
                f"{worst[2]})", LogRepairWarning, stacklevel=stacklevel)
        steps = np.diff(self.t)
        if np.any(steps <= 0):
            r = int(np.argmax(steps <= 0)) + 1
            raise LogFormatError(
                f"{src}: {where(r, lines)}, column t = {float(self.t[r])!r} is not after "
                f"{where(r - 1, lines)}'s t = {float(self.t[r - 1])!r}; time must be strictly "
                "increasing")

    # ------------------------------------------------------------------ views
    @property
    def n_rows(self) -> int:
        return int(self.t.shape[0])

    @property
    def n_objects(self) -> int:
        return int(self.object_poses.shape[1])

    @property
    def is_angle(self) -> bool:
        """Whether the attribute is an angle in radians (its name ends in ``angle``)."""
        return is_angle_attribute(self.attribute)

    @property
    def units(self) -> str:
        """``"rad"`` for an angle attribute, else ``""`` (the log's own units)."""
        return "rad" if self.is_angle else ""

    @property
    def ee_height(self) -> float:
        """Median end-effector height (m) over the log."""
        return float(np.median(self.ee_poses[:, 2]))

    def columns(self) -> list[str]:
        """The CSV header of this log."""
        return log_columns(self.object_names, self.attribute, self.object_radii is not None,
                           self.object_shapes is not None)

    def table(self) -> Floats:
        """``(T, C)`` values in the order of :func:`log_columns` (without radii or shapes)."""
        per_object = np.concatenate([self.object_poses, self.values[:, :, None]], axis=2)
        return np.hstack([self.t[:, None], self.ee_poses,
                          per_object.reshape(self.n_rows, -1)])

    def pairs(self, same_row: bool | None = None, stride: int = 1
              ) -> tuple[Floats, Floats, Floats]:
        """Training pairs ``robot (K, 7)``, ``objects (K, N, 7)``, ``values (K, N)``.

        Previous-row pairing gives ``(ee_poses[k], object_poses[k - 1], values[k])`` for
        ``k >= 1``: the move that ended at row k's end-effector pose was made from the scene
        of row k - 1. ``same_row=True`` pairs every row with its own object poses (for logs
        whose rows already hold the object poses from before the move). ``stride`` keeps every
        ``stride``-th pair (for logs recorded faster than the robot moves). ``same_row=None``
        (the default) follows the log's own :attr:`pairing`.
        """
        check_stride(stride)
        if self.same_row(same_row):
            robot, objects, values = self.ee_poses, self.object_poses, self.values
        else:
            if self.n_rows < 2:
                raise LogFormatError(
                    f"{self.source}: has 1 row; pairing each row with the previous row's object "
                    "poses needs at least 2 (or use same_row=True / --same-row)")
            robot, objects, values = self.ee_poses[1:], self.object_poses[:-1], self.values[1:]
        return robot[::stride].copy(), objects[::stride].copy(), values[::stride].copy()

    def same_row(self, same_row: bool | None = None) -> bool:
        """Whether rows pair with their own object poses: ``same_row`` if given, else as the
        log's :attr:`pairing` says."""
        return self.pairing == "same-row" if same_row is None else bool(same_row)

    def row(self, k: int) -> int:
        """The 0-based index of 1-based data row ``k`` (negative counts from the end)."""
        if isinstance(k, bool) or not isinstance(k, int | np.integer):
            raise InvalidInputError(f"row must be an integer; got {describe(k)}")
        if 1 <= k <= self.n_rows:
            return int(k) - 1
        if -self.n_rows <= k <= -1:
            return self.n_rows + int(k)
        raise InvalidInputError(f"row {k} is out of range; {self.source} has {self.n_rows} rows "
                                f"(1..{self.n_rows}, or -1 for the last)")


def check_pairing(pairing: str, source: str) -> str:
    """``pairing`` if it is one of :data:`PAIRINGS`, else a LogFormatError naming it."""
    if pairing not in PAIRINGS:
        raise LogFormatError(f"{source}: pairing is {pairing!r}; expected one of "
                             f"{', '.join(PAIRINGS)}")
    return str(pairing)


def check_stride(stride: int) -> None:
    """Raise unless ``stride`` is an integer >= 1 (every how many training pairs to keep)."""
    if isinstance(stride, bool) or not isinstance(stride, int | np.integer) or stride < 1:
        raise InvalidInputError(f"stride must be an integer >= 1; got {describe(stride)}")


def where(r: int, lines: Sequence[int] | None) -> str:
    """Data row ``r`` (0-based) for messages: ``row 3``, or ``row 3 (line 5)`` with its file
    line from ``lines``."""
    return f"row {r + 1}" + (f" (line {lines[r]})" if lines is not None else "")


def _array(value: ArrayLike, name: str, source: str) -> Floats:
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise LogFormatError(f"{source}: {name} is not numeric ({describe(value)})") from exc
