"""Own-robot data: a log of end-effector poses, object poses and measured attribute values.

A :class:`RobotLog` holds ``T`` time-stamped rows: the end-effector pose, one pose per object and
one measured value per object (the tipping angle, or any scalar interaction attribute). It reads
and writes CSV and NPZ (:func:`read_log`, :func:`write_log`; the format is in
``docs/robot_logs.md``), and rejects malformed logs with the row and column named, repairing only
what is unambiguous (non-unit quaternions are normalised, with a :class:`LogRepairWarning`).

Data convention: each row is a snapshot at time ``t[k]``: the end-effector pose, the object
poses and the values measured then. The models pair the end-effector pose at the end of a move
with the value it produced and the object poses *before* that move (what the robot saw when it
chose the move), so the training pairs are ``(ee_poses[k], object_poses[k - 1], values[k])`` for
``k >= 1`` (:meth:`RobotLog.pairs`). For logs whose rows already hold the pre-move object poses,
``same_row=True`` pairs each row with its own object poses instead.

Size: each object's GP holds at most :data:`ocgp.gp.online.MAX_POINTS` points.
:func:`check_fit_size` refuses a log that would give it more, from the row count alone, before
anything is allocated; :func:`peek_rows` gives that count without parsing the file.

Example::

    log = read_log("episode.csv")
    model = fit_model(log, interaction_radius=0.10)
    mean, var, source = model.predict(robot_poses, log.object_poses[-1])
"""

from __future__ import annotations

import csv
import math
import re
import struct
import warnings
import zipfile
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ocgp.errors import InvalidInputError, LogFormatError, describe
from ocgp.gp import fit as gp_fit
from ocgp.gp import online as gp_online
from ocgp.gp.online import Record, npz_shapes, read_npz
from ocgp.models import (
    FullStateModel,
    GPDefaults,
    Model,
    MultiObjectModel,
    ObjectCentricModel,
    boundary_count,
    model_from_arrays,
    read_model_file,
)

__all__ = [
    "DEFAULT_GP",
    "FORMAT_VERSION",
    "LogRepairWarning",
    "POSE_SUFFIXES",
    "RobotLog",
    "check_fit_size",
    "fit_full_state",
    "fit_model",
    "load_model_file",
    "log_columns",
    "model_metadata",
    "observe_log",
    "peek_rows",
    "read_log",
    "save_model",
    "write_log",
]

FORMAT_VERSION = 1
"""Version of the log format: the ``format_version`` array of an NPZ log, or a CSV comment
line ``# format_version: 1``. Logs without one read as version 1; newer ones are refused."""

POSE_SUFFIXES = ("x", "y", "z", "qx", "qy", "qz", "qw")
"""Column suffixes of a pose group: position (m) and scalar-last quaternion."""

EE_COLUMNS = tuple(f"ee_{s}" for s in POSE_SUFFIXES)
RADIUS_SUFFIX = "radius"
DEFAULT_ATTRIBUTE = "tip_angle"

UNIT_TOLERANCE = 1e-4
"""Quaternions whose norm differs from 1 by more than this are normalised with a warning;
smaller rounding errors are normalised silently."""

ZERO_NORM = 1e-8
"""A quaternion with a norm below this has no direction: an error, not a repair."""

DEFAULT_GP = GPDefaults(lengthscale=0.02, signal_std=math.radians(17.0),
                        noise_std=math.radians(0.6))
"""GP hyperparameters of :func:`fit_model` and ``ocgp fit`` (2 cm, 17 deg, 0.6 deg)."""

MIN_FIT_POINTS = 10
"""Hyperparameters are fitted only for objects with at least this many logged points."""

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_RESERVED = {"t", "ee"}


class LogRepairWarning(UserWarning):
    """A log was repaired where the fix is unambiguous (e.g. quaternions normalised)."""


def _is_angle(attribute: str) -> bool:
    return attribute.endswith("angle")


def log_columns(object_names: Sequence[str], attribute: str = DEFAULT_ATTRIBUTE,
                radii: bool = False) -> list[str]:
    """The CSV header of a log with these objects: ``t``, ``ee_x`` .. ``ee_qw``, then per object
    ``<name>_x`` .. ``<name>_qw``, ``<name>_<attribute>`` (and ``<name>_radius``)."""
    cols = ["t", *EE_COLUMNS]
    for name in object_names:
        cols += [f"{name}_{s}" for s in POSE_SUFFIXES] + [f"{name}_{attribute}"]
        if radii:
            cols.append(f"{name}_{RADIUS_SUFFIX}")
    return cols


@dataclass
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
        object_radii: optional ``(N,)`` base radii (m), the pivot of the rest frame.
        source: where the log came from (named in error messages).

    Construction validates everything (shapes, finite values, zero quaternions, strictly
    increasing time; :class:`~ocgp.errors.LogFormatError` naming row and column) and
    normalises non-unit quaternions with a :class:`LogRepairWarning`. Rows in messages are
    1-based data rows (the header is not counted).
    """

    t: Any
    ee_poses: Any
    object_poses: Any
    values: Any
    object_names: Sequence[str]
    attribute: str = DEFAULT_ATTRIBUTE
    object_radii: Any = None
    source: str = field(default="RobotLog", compare=False, repr=False)

    def __post_init__(self) -> None:
        src = self.source
        self.t = _array(self.t, "t", src)
        T = self.t.shape[0] if self.t.ndim == 1 else -1
        if self.t.ndim != 1 or T < 1:
            raise LogFormatError(f"{src}: t has shape {self.t.shape}; expected (T,) with T >= 1 "
                                 "rows of seconds")
        self.ee_poses = _array(self.ee_poses, "ee_poses", src)
        if self.ee_poses.shape != (T, 7):
            raise LogFormatError(f"{src}: ee_poses has shape {self.ee_poses.shape}; expected "
                                 f"({T}, 7) as [x, y, z, qx, qy, qz, qw] per row")
        self.object_poses = _array(self.object_poses, "object_poses", src)
        obj = self.object_poses
        if obj.ndim != 3 or obj.shape[0] != T or obj.shape[2] != 7 or obj.shape[1] < 1:
            raise LogFormatError(f"{src}: object_poses has shape {obj.shape}; expected "
                                 f"({T}, N, 7) with N >= 1 objects")
        n = obj.shape[1]
        self.values = _array(self.values, "values", src)
        if self.values.shape != (T, n):
            raise LogFormatError(f"{src}: values has shape {self.values.shape}; expected "
                                 f"({T}, {n}): one {self.attribute} per row and object")
        names = [self.object_names] if isinstance(self.object_names, str) else self.object_names
        names = tuple(str(v) for v in np.asarray(names, dtype=object).reshape(-1))
        if len(names) != n:
            raise LogFormatError(f"{src}: object_names has {len(names)} names; object_poses "
                                 f"has {n} objects")
        for name in names:
            if not _NAME.match(name) or name in _RESERVED:
                raise LogFormatError(
                    f"{src}: object name {name!r} is not allowed; use letters, digits, '_', "
                    "'.', '-' (not 't' or 'ee'), starting with a letter or digit")
        if len(set(names)) != n:
            dup = next(v for v in names if names.count(v) > 1)
            raise LogFormatError(f"{src}: object name {dup!r} appears twice")
        self.object_names = names
        self.attribute = str(self.attribute)
        if not _NAME.match(self.attribute):
            raise LogFormatError(f"{src}: attribute {self.attribute!r} is not a valid column "
                                 "suffix; use letters, digits, '_', '.', '-'")
        if self.object_radii is not None:
            radii = _array(self.object_radii, "object_radii", src).reshape(-1)
            if radii.shape != (n,) or not np.all(np.isfinite(radii)) or np.any(radii <= 0):
                raise LogFormatError(f"{src}: object_radii is {describe(radii)}; expected {n} "
                                     "positive radii in m")
            self.object_radii = radii
        self._check_cells()

    # ------------------------------------------------------------------ validation
    def _check_cells(self, lines: Sequence[int] | None = None) -> None:
        src = self.source
        cols = log_columns(self.object_names, self.attribute)
        table = self.table()
        bad = ~np.isfinite(table)
        if bad.any():
            r, c = (int(v) for v in np.argwhere(bad)[0])
            raise LogFormatError(f"{src}: {_where(r, lines)}, column {cols[c]} is "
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
                    f"{src}: {_where(r, lines)}: quaternion {prefix}_qx..{prefix}_qw ({group}) "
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
                f"({listed}; largest |norm - 1| = {worst[0]:.3g} at {_where(worst[1], lines)}, "
                f"{worst[2]})", LogRepairWarning, stacklevel=4)
        steps = np.diff(self.t)
        if np.any(steps <= 0):
            r = int(np.argmax(steps <= 0)) + 1
            raise LogFormatError(
                f"{src}: {_where(r, lines)}, column t = {float(self.t[r])!r} is not after "
                f"{_where(r - 1, lines)}'s t = {float(self.t[r - 1])!r}; time must be strictly "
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
        return _is_angle(self.attribute)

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
        return log_columns(self.object_names, self.attribute, self.object_radii is not None)

    def table(self) -> np.ndarray:
        """``(T, C)`` values in the order of :func:`log_columns` (without radii)."""
        per_object = np.concatenate([self.object_poses, self.values[:, :, None]], axis=2)
        return np.hstack([self.t[:, None], self.ee_poses,
                          per_object.reshape(self.n_rows, -1)])

    def pairs(self, same_row: bool = False, stride: int = 1
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Training pairs ``robot (K, 7)``, ``objects (K, N, 7)``, ``values (K, N)``.

        By default ``(ee_poses[k], object_poses[k - 1], values[k])`` for ``k >= 1``: the move
        that ended at row k's end-effector pose was made from the scene of row k - 1.
        ``same_row=True`` pairs every row with its own object poses (for logs whose rows
        already hold the object poses from before the move). ``stride`` keeps every
        ``stride``-th pair (for logs recorded faster than the robot moves).
        """
        _check_stride(stride)
        if same_row:
            robot, objects, values = self.ee_poses, self.object_poses, self.values
        else:
            if self.n_rows < 2:
                raise LogFormatError(
                    f"{self.source}: has 1 row; pairing each row with the previous row's object "
                    "poses needs at least 2 (or use same_row=True / --same-row)")
            robot, objects, values = self.ee_poses[1:], self.object_poses[:-1], self.values[1:]
        return robot[::stride].copy(), objects[::stride].copy(), values[::stride].copy()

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


def _check_stride(stride: object) -> None:
    if isinstance(stride, bool) or not isinstance(stride, int | np.integer) or stride < 1:
        raise InvalidInputError(f"stride must be an integer >= 1; got {describe(stride)}")


def _where(r: int, lines: Sequence[int] | None) -> str:
    return f"row {r + 1}" + (f" (line {lines[r]})" if lines is not None else "")


def _array(value: Any, name: str, source: str) -> np.ndarray:
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise LogFormatError(f"{source}: {name} is not numeric ({describe(value)})") from exc


# ---------------------------------------------------------------------------- reading
def read_log(path: str | Path, attribute: str | None = None) -> RobotLog:
    """Read a ``.csv`` or ``.npz`` log (format: ``docs/robot_logs.md``).

    ``attribute`` picks the value column suffix when a CSV has several per object (default:
    the one every object has, ``tip_angle`` if there are several). Raises
    :class:`~ocgp.errors.LogFormatError` naming the row and column of what is wrong, and
    :class:`~ocgp.errors.InvalidInputError` for a missing file or an unknown suffix.
    """
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"log file {path} does not exist")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return _read_csv(path, attribute)
    if suffix == ".npz":
        return _read_npz(path, attribute)
    raise InvalidInputError(f"log file {path}: unknown format {path.suffix or '(no suffix)'!r}; "
                            "expected .csv or .npz")


@dataclass
class _Layout:
    t: int
    ee: list[int]
    poses: list[list[int]]
    values: list[int]
    radii: list[int] | None
    names: list[str]
    attribute: str
    ignored: list[str]


def _layout(header: list[str], attribute: str | None, src: str) -> _Layout:
    index: dict[str, int] = {}
    for i, col in enumerate(header):
        if not col:
            raise LogFormatError(f"{src}: header column {i + 1} has no name")
        if col in index:
            raise LogFormatError(f"{src}: column {col} appears twice in the header (columns "
                                 f"{index[col] + 1} and {i + 1})")
        index[col] = i
    missing = [c for c in ("t", *EE_COLUMNS) if c not in index]
    if missing:
        group = "time" if missing == ["t"] else "end-effector group ee_x..ee_qw"
        raise LogFormatError(f"{src}: missing column(s) {', '.join(missing)} ({group})")
    names = [c[:-3] for c in header if c.endswith("_qw") and c != "ee_qw"]
    if not names:
        raise LogFormatError(
            f"{src}: no object column group found; expected per object <name>_x, <name>_y, "
            f"<name>_z, <name>_qx, <name>_qy, <name>_qz, <name>_qw and <name>_{DEFAULT_ATTRIBUTE}")
    for name in names:
        absent = [f"{name}_{s}" for s in POSE_SUFFIXES if f"{name}_{s}" not in index]
        if absent:
            raise LogFormatError(f"{src}: missing column(s) {', '.join(absent)} (object group "
                                 f"'{name}')")
    used = {"t", *EE_COLUMNS} | {f"{n}_{s}" for n in names for s in POSE_SUFFIXES}
    extra: dict[str, dict[str, str]] = {n: {} for n in names}
    unowned = []
    for col in header:
        if col in used:
            continue
        owners = [n for n in names if col.startswith(n + "_")]
        if not owners:
            unowned.append(col)
            continue
        owner = max(owners, key=len)
        extra[owner][col[len(owner) + 1:]] = col
    suffixes = [set(extra[n]) - {RADIUS_SUFFIX} for n in names]
    if attribute is None:
        common = set.intersection(*suffixes)
        if len(common) == 1:
            attribute = common.pop()
        elif DEFAULT_ATTRIBUTE in common:
            attribute = DEFAULT_ATTRIBUTE
        elif common:
            raise LogFormatError(
                f"{src}: every object has several value columns ({', '.join(sorted(common))}); "
                "choose one with attribute=... (CLI: --attribute NAME)")
        else:
            counts: dict[str, int] = {}
            for s in suffixes:
                for v in s:
                    counts[v] = counts.get(v, 0) + 1
            attribute = max(sorted(counts), key=counts.get) if counts else DEFAULT_ATTRIBUTE
    for name in names:
        if attribute not in extra[name]:
            raise LogFormatError(
                f"{src}: missing column {name}_{attribute} (object group '{name}': its measured "
                f"{attribute})")
    has_radius = [RADIUS_SUFFIX in extra[n] for n in names]
    if any(has_radius) and not all(has_radius):
        lacking = names[has_radius.index(False)]
        raise LogFormatError(
            f"{src}: missing column {lacking}_{RADIUS_SUFFIX} (object group '{lacking}'); give "
            "a radius column for every object or for none")
    ignored = unowned + [col for n in names for s, col in extra[n].items()
                         if s not in (attribute, RADIUS_SUFFIX)]
    return _Layout(
        t=index["t"], ee=[index[c] for c in EE_COLUMNS],
        poses=[[index[f"{n}_{s}"] for s in POSE_SUFFIXES] for n in names],
        values=[index[extra[n][attribute]] for n in names],
        radii=[index[extra[n][RADIUS_SUFFIX]] for n in names] if all(has_radius) else None,
        names=names, attribute=attribute, ignored=ignored)


def _read_csv(path: Path, attribute: str | None) -> RobotLog:
    src = str(path)
    header: list[str] | None = None
    rows: list[list[str]] = []
    lines: list[int] = []
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            reader = csv.reader(fh)
            for cells in reader:
                if not cells or all(not c.strip() for c in cells):
                    continue
                if cells[0].lstrip().startswith("#"):
                    _check_csv_version(",".join(cells), src, reader.line_num)
                    continue
                if header is None:
                    header = [c.strip() for c in cells]
                    continue
                if len(cells) != len(header):
                    line = reader.line_num
                    cut = " (the file ends there: was it cut short?)" if _at_end(reader) else ""
                    raise LogFormatError(
                        f"{src}: row {len(rows) + 1} (line {line}) has {len(cells)} cells; the "
                        f"header has {len(header)} columns{cut}")
                rows.append(cells)
                lines.append(reader.line_num)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise LogFormatError(f"{src}: not a readable CSV text file ({exc})") from exc
    except OSError as exc:
        raise LogFormatError(f"{src} cannot be read ({exc.strerror or exc})") from exc
    if header is None:
        raise LogFormatError(f"{src}: empty file; expected a header row "
                             f"({', '.join(log_columns(['bottle1'])[:3])}, ...) and data rows")
    layout = _layout(header, attribute, src)
    if not rows:
        raise LogFormatError(f"{src}: has a header but no data rows")
    if layout.ignored:
        warnings.warn(f"{src}: ignored column(s) {', '.join(layout.ignored)}", LogRepairWarning,
                      stacklevel=3)
    order = [layout.t, *layout.ee]
    for pose, value in zip(layout.poses, layout.values, strict=True):
        order += [*pose, value]
    if layout.radii is not None:
        order += layout.radii
    table = _numbers(rows, order, header, lines, src)
    n = len(layout.names)
    body = table[:, 8:8 + 8 * n].reshape(-1, n, 8)
    radii = None
    if layout.radii is not None:
        r_table = table[:, 8 + 8 * n:]
        for i, name in enumerate(layout.names):
            col = r_table[:, i]
            changed = np.flatnonzero(col != col[0])
            if changed.size:
                r = int(changed[0])
                raise LogFormatError(
                    f"{src}: {_where(r, lines)}, column {name}_{RADIUS_SUFFIX} = "
                    f"{float(col[r])!r} differs from row 1's {float(col[0])!r}; an object's "
                    "radius is constant")
            if not col[0] > 0:
                raise LogFormatError(
                    f"{src}: row 1 (line {lines[0]}), column {name}_{RADIUS_SUFFIX} = "
                    f"{float(col[0])!r}; expected a radius > 0 m")
        radii = r_table[0]
    log = RobotLog.__new__(RobotLog)
    log.t, log.ee_poses = table[:, 0].copy(), table[:, 1:8].copy()
    log.object_poses, log.values = body[:, :, :7].copy(), body[:, :, 7].copy()
    log.object_names, log.attribute = tuple(layout.names), layout.attribute
    log.object_radii, log.source = radii, src
    for name in layout.names:
        if not _NAME.match(name) or name in _RESERVED:
            raise LogFormatError(f"{src}: object column group '{name}' has a name that is not "
                                 "allowed; use letters, digits, '_', '.', '-' (not 't' or 'ee')")
    log._check_cells(lines)
    return log


def _at_end(reader: Any) -> bool:
    """Whether the CSV ``reader`` has no row left (a damaged rest counts as a row)."""
    try:
        return next(reader, None) is None
    except (csv.Error, UnicodeDecodeError):
        return False


_VERSION_COMMENT = re.compile(r"^#\s*format_version\s*[:=]\s*(\S*)\s*$")


def _check_csv_version(comment: str, src: str, line: int) -> None:
    """Refuse a CSV log whose ``# format_version: N`` comment names a version this ocgp does
    not read (other comments are skipped)."""
    match = _VERSION_COMMENT.match(comment.strip())
    if match is None:
        return
    text = match.group(1)
    if not text.isdigit() or not 1 <= int(text) <= FORMAT_VERSION:
        newer = text.isdigit() and int(text) > FORMAT_VERSION
        raise LogFormatError(
            f"{src}: line {line} gives format_version {text!r}; "
            + (f"newer than this ocgp reads (up to {FORMAT_VERSION}); upgrade ocgp" if newer
               else f"expected an integer 1 to {FORMAT_VERSION}"))


def _numbers(rows: list[list[str]], order: list[int], header: list[str], lines: list[int],
             src: str) -> np.ndarray:
    """The cells of columns ``order`` as floats; the first non-number is named."""
    picked = [[row[i] for i in order] for row in rows]
    try:
        table = np.array(picked, dtype=np.float64)
    except ValueError:
        for r, cells in enumerate(picked):
            for c, cell in enumerate(cells):
                try:
                    float(cell)
                except ValueError:
                    what = "is empty" if not cell.strip() else f"is {cell!r}, not a number"
                    raise LogFormatError(f"{src}: {_where(r, lines)}, column "
                                         f"{header[order[c]]} {what}") from None
        raise
    # Finite checks (nan, inf) happen in RobotLog._check_cells, in the canonical column order;
    # report them by the header's names.
    return table


_NPZ_REQUIRED = ("t", "ee_poses", "object_poses", "values", "object_names")


def _read_npz(path: Path, attribute: str | None) -> RobotLog:
    """An NPZ log: the archive checked by :func:`~ocgp.gp.online.read_npz` (truncated,
    corrupt, pickled), each array's dtype and the format version here, shapes and values by
    :class:`RobotLog` (with rows and columns named)."""
    src = str(path)
    data = read_npz(path, "a robot log", "re-export the log", error=LogFormatError)
    rec = Record(data, src, error=LogFormatError)
    rec.version(FORMAT_VERSION)
    missing = [k for k in _NPZ_REQUIRED if k not in data]
    if missing:
        raise LogFormatError(f"{src}: missing array(s) {', '.join(missing)}; expected "
                             f"{', '.join(_NPZ_REQUIRED)} (and optional attribute, object_radii)")
    known = set(_NPZ_REQUIRED) | {"attribute", "object_radii", "format_version"}
    ignored = sorted(set(data) - known)
    if ignored:
        warnings.warn(f"{src}: ignored array(s) {', '.join(ignored)}", LogRepairWarning,
                      stacklevel=3)
    stored = rec.text("attribute") if "attribute" in data else DEFAULT_ATTRIBUTE
    if attribute is not None and attribute != stored:
        raise LogFormatError(f"{src}: holds attribute {stored!r}, not {attribute!r}")
    names = rec.get("object_names")
    if names.dtype.kind != "U":
        rec.fail(f"array 'object_names' has dtype {names.dtype}; expected strings (one name "
                 "per object)")
    radii = rec.numeric("object_radii") if "object_radii" in data else None
    if radii is not None and radii.size and np.all(np.isnan(radii)):
        radii = None
    return RobotLog(*(rec.numeric(k) for k in ("t", "ee_poses", "object_poses", "values")),
                    [str(v) for v in names.reshape(-1)],
                    attribute=stored, object_radii=radii, source=src)


# ---------------------------------------------------------------------------- size
_COUNT_BYTES = 256 * 2**20
"""CSV logs up to this size have their lines counted; larger ones are estimated."""
_PEEK_BYTES = 2**20


def peek_rows(path: str | Path) -> tuple[int, bool] | None:
    """How many data rows the log at ``path`` has, found without parsing it, and whether
    that is a count (True) or an estimate (False). Fast for any size (a fraction of a second).

    A CSV log of up to 256 MiB has its lines counted (an upper bound: comment and blank
    lines count too); a larger one is estimated from the length of its first lines. An NPZ
    log's rows are read from the header of its ``t`` array. None when the file cannot be
    peeked at; reading it then says what is wrong.
    """
    path = Path(path)
    try:
        if path.suffix.lower() == ".npz":
            shape = npz_shapes(path).get("t")
            return (int(shape[0]), True) if shape is not None and len(shape) == 1 else None
        size = path.stat().st_size
        with open(path, "rb") as fh:
            if size <= _COUNT_BYTES:
                lines, last = 0, b"\n"
                for chunk in iter(lambda: fh.read(2**23), b""):
                    lines, last = lines + chunk.count(b"\n"), chunk[-1:]
                return max(0, lines + (last != b"\n") - 1), True  # minus the header
            head = fh.read(_PEEK_BYTES)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error, struct.error):
        return None
    complete = head[: head.rfind(b"\n") + 1]
    if complete.count(b"\n") < 2:
        return None
    return max(0, int(size * complete.count(b"\n") / len(complete)) - 1), False


def check_fit_size(source: str, n_rows: int, *, same_row: bool = False, stride: int = 1,
                   interaction_radius: float | None = None,
                   boundary_spacing: float | None = None, fit_hyperparameters: bool = False,
                   estimated: bool = False, cli: bool = False) -> None:
    """Raise, before anything is allocated, if a log of ``n_rows`` rows would give one
    object's GP more points than it may hold.

    Each object's GP gets at most every training pair (:meth:`RobotLog.pairs` after
    ``stride``; which pairs fall within the interaction radius is known only after reading)
    plus the boundary samples on its interaction circle. The limit is
    :data:`ocgp.gp.online.MAX_POINTS`, or :data:`ocgp.gp.fit.MAX_FIT_POINTS` when fitting
    hyperparameters. The message says which stride would fit, as the CLI option if ``cli``;
    ``estimated`` marks ``n_rows`` as an estimate (:func:`peek_rows`).
    """
    _check_stride(stride)
    limit = gp_fit.MAX_FIT_POINTS if fit_hyperparameters else gp_online.MAX_POINTS
    boundary = (boundary_count(interaction_radius, boundary_spacing)
                if interaction_radius is not None and boundary_spacing is not None else 0)
    pairs = max(0, n_rows - (0 if same_row else 1))
    points = -(-pairs // stride) + boundary
    if points <= limit:
        return
    flag = {"stride": "--stride ", "spacing": "--boundary-spacing ",
            "fit": "--fit-hyperparameters"} if cli else {
            "stride": "stride=", "spacing": "boundary_spacing=", "fit": "fit_hyperparameters"}
    over = (f"over the limit of {limit:,} points per GP"
            + (f" for {flag['fit']}" if fit_hyperparameters else ""))
    if boundary >= limit:  # no stride helps: thin the circle (to half the limit)
        spacing = 2 * math.pi * float(interaction_radius or 0.0) / (limit // 2)
        raise InvalidInputError(
            f"{boundary:,} boundary samples on each interaction circle alone are {over}; use "
            f"{flag['spacing']}{spacing:.2g} or more")
    need = -(-pairs // (limit - boundary))
    instead = (f" or leave out {flag['fit']}" if fit_hyperparameters
               and points <= gp_online.MAX_POINTS else " or the bounded-cost GP once it exists")
    what = f"{'about ' if estimated else ''}{n_rows:,} rows"
    parts = f"{-(-pairs // stride):,} training pairs" + (
        f" (one in {stride})" if stride > 1 else "") + (
        f" + {boundary:,} boundary samples" if boundary else "")
    raise InvalidInputError(
        f"{source} has {what}: each object's GP would get up to {points:,} points ({parts}), "
        f"{over}; use {flag['stride']}{need}{instead}")


# ---------------------------------------------------------------------------- writing
def write_log(log: RobotLog, path: str | Path) -> Path:
    """Write ``log`` to ``.csv`` or ``.npz`` (by suffix), atomically; returns the path.

    CSV numbers are written with full precision (``repr``), so reading gives back the same
    arrays bit for bit.
    """
    from ocgp.io.rundir import atomic_open

    if not isinstance(log, RobotLog):
        raise InvalidInputError(f"log must be a RobotLog; got {describe(log)}")
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz"):
        raise InvalidInputError(f"log file {path}: unknown format {path.suffix or '(no suffix)'!r}"
                                "; expected .csv or .npz")
    if not path.parent.is_dir():
        raise InvalidInputError(f"directory {path.parent} of log file {path.name} does not exist")
    if suffix == ".npz":
        arrays: dict[str, np.ndarray] = dict(
            t=log.t, ee_poses=log.ee_poses, object_poses=log.object_poses, values=log.values,
            object_names=np.array(log.object_names, dtype=str), attribute=np.array(log.attribute),
            format_version=np.array(FORMAT_VERSION))
        if log.object_radii is not None:
            arrays["object_radii"] = log.object_radii
        with atomic_open(path, "wb") as fh:
            np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
        return path
    table = log.table()
    if log.object_radii is not None:
        n = log.n_objects
        blocks = [table[:, :8]]
        for i in range(n):
            blocks += [table[:, 8 + 8 * i: 16 + 8 * i],
                       np.full((log.n_rows, 1), log.object_radii[i])]
        table = np.hstack(blocks)
    with atomic_open(path, "w") as fh:
        fh.write(",".join(log.columns()) + "\n")
        for row in table.tolist():
            fh.write(",".join(map(repr, row)) + "\n")
    return path


# ---------------------------------------------------------------------------- fitting
def observe_log(model: Any, log: RobotLog, same_row: bool = False, stride: int = 1
                ) -> np.ndarray:
    """Feed every training pair of ``log`` (:meth:`RobotLog.pairs`) to ``model``.

    Works for :class:`MultiObjectModel` (each object's GP learns its own column, in one batch
    per object unless the model gates updates by ``update_radius``), :class:`FullStateModel`
    (one batch of the scene's largest value) and :class:`ObjectCentricModel` (one object).
    Returns the points added per object ``(N,)`` (full-state: ``(1,)``).
    """
    robot, objects, values = log.pairs(same_row, stride)
    if isinstance(model, MultiObjectModel):
        if model.n_objects != log.n_objects:
            raise InvalidInputError(f"model has {model.n_objects} objects; {log.source} has "
                                    f"{log.n_objects}")
        if model.update_radius is not None:
            added = np.zeros(log.n_objects, dtype=np.int64)
            for k in range(robot.shape[0]):
                added += model.observe(robot[k], objects[k], values[k])
            return added
        return np.array([int(np.sum(m.observe_many(robot, objects[:, i], values[:, i])))
                         for i, m in enumerate(model.models)])
    if isinstance(model, ObjectCentricModel):
        if log.n_objects != 1:
            raise InvalidInputError(f"an ObjectCentricModel learns one object; {log.source} has "
                                    f"{log.n_objects} (use MultiObjectModel)")
        return np.array([int(np.sum(model.observe_many(robot, objects[:, 0], values[:, 0])))])
    if isinstance(model, FullStateModel):
        if model.n_objects != log.n_objects:
            raise InvalidInputError(f"model has {model.n_objects} objects; {log.source} has "
                                    f"{log.n_objects}")
        if robot.shape[0] == 0:
            return np.zeros(1, dtype=np.int64)
        X = np.vstack([model.inputs(robot[k], objects[k]) for k in range(robot.shape[0])])
        model.gp.add(X, np.max(values, axis=1))
        return np.array([robot.shape[0]])
    raise InvalidInputError(f"model is {describe(model)}; expected a MultiObjectModel, "
                            "ObjectCentricModel or FullStateModel")


def _radii(log: RobotLog, object_radii: Any) -> np.ndarray:
    if object_radii is None:
        return log.object_radii if log.object_radii is not None else np.full(log.n_objects, 0.04)
    radii = np.atleast_1d(np.asarray(object_radii, dtype=np.float64)).reshape(-1)
    if radii.size == 1:
        radii = np.full(log.n_objects, float(radii[0]))
    if radii.shape != (log.n_objects,) or not np.all(np.isfinite(radii)) or np.any(radii <= 0):
        raise InvalidInputError(f"object_radii is {describe(object_radii)}; expected one radius "
                                f"> 0 m or {log.n_objects} (one per object)")
    return radii


def fit_model(
    log: RobotLog,
    *,
    defaults: GPDefaults | None = None,
    features: str = "xy",
    frame: str = "rest",
    interaction_radius: float | None = 0.10,
    boundary_spacing: float | None = 0.01,
    object_radii: Any = None,
    beta: float = 2.0,
    same_row: bool = False,
    stride: int = 1,
    fit_hyperparameters: bool = False,
    n_restarts: int = 0,
    rng: Any = None,
) -> MultiObjectModel:
    """One object-centric GP per object of ``log``, composed by the largest upper bound.

    Args:
        log: the data.
        defaults: GP hyperparameters (default :data:`DEFAULT_GP`).
        features, frame: see :class:`ObjectCentricModel`.
        interaction_radius: beyond it (m) an object is taken as unaffected; None: off.
        boundary_spacing: spacing (m) of known-zero samples on the interaction circle, added
            before the data (None: none); needs an interaction radius.
        object_radii: one radius (m) or one per object; default the log's, else 0.04 m.
        beta: upper-bound multiplier of the composition.
        same_row, stride: how rows become training pairs (:meth:`RobotLog.pairs`).
        fit_hyperparameters: maximum-likelihood hyperparameters after learning, for each
            object with at least :data:`MIN_FIT_POINTS` logged points in range.
        n_restarts, rng: restarts of that fit and their random starts.
    """
    check_fit_size(log.source, log.n_rows, same_row=same_row, stride=stride,
                   interaction_radius=interaction_radius, boundary_spacing=boundary_spacing,
                   fit_hyperparameters=fit_hyperparameters)
    radii = _radii(log, object_radii)
    model = MultiObjectModel.build(log.n_objects, radii, defaults or DEFAULT_GP,
                                   features=features, frame=frame,  # type: ignore[arg-type]
                                   interaction_radius=interaction_radius, beta=beta)
    if interaction_radius is not None and boundary_spacing is not None:
        robot, objects, _ = log.pairs(same_row, stride)
        for i, m in enumerate(model.models):
            # Boundary samples sit at the end effector's usual height in the object's frame.
            height = float(np.median(m.local_poses(robot, objects[:, i])[:, 2]))
            m.initialise_boundary(height, boundary_spacing)
    added = observe_log(model, log, same_row, stride)
    if fit_hyperparameters:
        rng = np.random.default_rng(rng)
        for m, n_data in zip(model.models, added, strict=True):
            # Fit on real data only: an object seen only through its boundary samples (all
            # zero) would drive the signal variance to its bound.
            if n_data >= MIN_FIT_POINTS:
                m.fit_hyperparameters(n_restarts=n_restarts, rng=rng)
    return model


def fit_full_state(
    log: RobotLog,
    *,
    defaults: GPDefaults | None = None,
    object_state: str = "xy",
    same_row: bool = False,
    stride: int = 1,
    fit_hyperparameters: bool = False,
    n_restarts: int = 0,
    rng: Any = None,
) -> FullStateModel:
    """The paper's baseline on ``log``: one GP on the robot's and all objects' world states,
    learning the largest value of each row."""
    check_fit_size(log.source, log.n_rows, same_row=same_row, stride=stride,
                   fit_hyperparameters=fit_hyperparameters)
    model = FullStateModel(log.n_objects, object_state=object_state)  # type: ignore[arg-type]
    model.gp = (defaults or DEFAULT_GP).make_gp(model.input_dim)
    observe_log(model, log, same_row, stride)
    if fit_hyperparameters and model.gp.n >= MIN_FIT_POINTS:
        model.fit_hyperparameters(n_restarts=n_restarts, rng=rng)
    return model


# ---------------------------------------------------------------------------- model files
META = "meta/"
"""Prefix of the log's metadata stored next to a model's arrays by :func:`save_model`."""


def save_model(model: Any, path: str | Path, log: RobotLog | None = None,
               same_row: bool = False) -> Path:
    """Save ``model`` like its ``save`` method (one ``.npz``, no pickle), atomically, with
    the log's metadata: object names and radii, attribute, end-effector height, the last
    row's object poses and values and the end-effector path (``meta/...`` arrays, which
    :func:`ocgp.models.load_model` ignores; :func:`model_metadata` reads them back). The
    CLI's ``predict`` and ``report`` use them to name objects and to default the scene.
    """
    from ocgp.io.rundir import atomic_open

    path = Path(path)
    if not hasattr(model, "to_arrays"):
        raise InvalidInputError(f"model is {describe(model)}; expected an ocgp model")
    arrays = dict(model.to_arrays())
    if log is not None:
        stride = max(1, log.n_rows // 5000)
        radii = _radii(log, None)
        if isinstance(model, MultiObjectModel):
            radii = np.array([m.object_radius for m in model.models])
        arrays.update({
            f"{META}object_names": np.array(log.object_names, dtype=str),
            f"{META}attribute": np.array(log.attribute),
            f"{META}ee_height": np.array(log.ee_height),
            f"{META}object_radii": radii,
            f"{META}object_poses": log.object_poses[-1],
            f"{META}values": log.values[-1],
            f"{META}ee_path": log.ee_poses[::stride, :2],
            f"{META}log": np.array(log.source),
            f"{META}pairing": np.array("same-row" if same_row else "previous-row"),
        })
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
    return path


def model_metadata(path: str | Path) -> dict[str, Any]:
    """The ``meta/...`` arrays :func:`save_model` stored with a model (``{}`` if none),
    checked like the model (:func:`load_model_file` reads both at once)."""
    return _metadata(_meta_record(read_model_file(path), str(path)))


def load_model_file(path: str | Path) -> tuple[Model, dict[str, Any]]:
    """The model at ``path`` (:func:`ocgp.models.load_model`) and its metadata
    (:func:`model_metadata`), from one read of the file; every array checked, and the
    metadata's objects must be the model's."""
    data = read_model_file(path)
    model = model_from_arrays(data, str(path))
    rec = _meta_record(data, str(path))
    meta = _metadata(rec)
    n = int(getattr(model, "n_objects", 1))
    if "N" in rec.sizes and rec.sizes["N"][0] != n:
        size, key = rec.sizes["N"]
        rec.fail(f"array {rec.name(key)} describes {size} object(s) but the model has {n}")
    return model, meta


_META_KINDS: dict[str, tuple[str, tuple[int | str, ...]]] = {
    "object_names": ("texts", ("N",)), "attribute": ("text", ()), "log": ("text", ()),
    "pairing": ("text", ()), "ee_height": ("number", ()), "object_radii": ("array", ("N",)),
    "object_poses": ("array", ("N", 7)), "values": ("array", ("N",)),
    "ee_path": ("array", ("k", 2)),
}
"""What each metadata array of :func:`save_model` must be: accessor and shape."""


def _meta_record(data: dict[str, np.ndarray], source: str) -> Record:
    """A :class:`Record` of the ``meta/...`` arrays of a model file's ``data``."""
    return Record({k[len(META):]: v for k, v in data.items() if k.startswith(META)}, source,
                  META)


def _metadata(rec: Record) -> dict[str, Any]:
    """The metadata arrays of a model file (:func:`_meta_record`): strings as ``str`` or
    lists of them, scalars as floats; the known ones checked (dtype, shape, finite values,
    positive radii, object counts that agree)."""
    out: dict[str, Any] = {}
    for key in sorted(rec.data):
        kind, shape = _META_KINDS.get(key, ("", ()))
        if kind == "texts":
            out[key] = rec.texts(key, shape)
        elif kind == "text":
            out[key] = rec.text(key)
        elif kind == "number":
            out[key] = rec.number(key)
        elif kind == "array":
            out[key] = rec.array(key, shape)
            if key == "object_radii" and np.any(out[key] <= 0):
                rec.fail(f"array {rec.name(key)} is {describe(out[key])}; expected radii > 0 m")
        else:
            value = rec.get(key)
            out[key] = (value.tolist() if value.dtype.kind == "U" and value.ndim else
                        str(value) if value.dtype.kind == "U" else
                        float(value) if value.ndim == 0 else value)
    return out
