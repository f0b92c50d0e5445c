"""CSV robot logs: find the column groups of a header, read the rows, write a log back.

The header names the columns (any order): ``t``, ``ee_x`` .. ``ee_qw`` and per object
``<name>_x`` .. ``<name>_qw``, ``<name>_<attribute>`` and optionally ``<name>_radius`` (a
cylinder's radius) and ``<name>_shape`` (the object's shape as JSON, the same in every row,
:data:`~ocgp.robotlog.schema.SHAPE_SUFFIX`; ``docs/robot_logs.md``). Errors name the data
row, its line in the file and the column.
Comment lines may state ``# format_version: 1`` and ``# pairing: same-row`` (how rows become
training pairs; the default is ``previous-row``).
"""

from __future__ import annotations

import csv
import io
import re
import warnings
from collections.abc import Container, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ocgp.errors import LogFormatError
from ocgp.geometry import Shape
from ocgp.io.config_errors import near_match
from ocgp.io.limits import LOG_BYTES, open_regular
from ocgp.io.rundir import atomic_open
from ocgp.robotlog.schema import (
    DEFAULT_ATTRIBUTE,
    EE_COLUMNS,
    FORMAT_VERSION,
    PAIRINGS,
    POSE_SUFFIXES,
    RADIUS_SUFFIX,
    SHAPE_SUFFIX,
    Floats,
    LogRepairWarning,
    RobotLog,
    log_columns,
    shape_cell,
    shape_from_cell,
    valid_name,
    where,
)

__all__ = ["read_csv", "write_csv"]


@dataclass
class _Layout:
    """Where a header keeps each group: column indices of ``t``, the end effector, each
    object's pose, value and radius; the object names, the attribute, the unused columns."""

    t: int
    ee: list[int]
    poses: list[list[int]]
    values: list[int]
    radii: list[int] | None
    shapes: list[int | None] | None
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
        raise LogFormatError(f"{src}: missing column(s) {', '.join(missing)} ({group})"
                             + _hint(missing, header, {"t", *EE_COLUMNS}))
    # An object group is named by its quaternion columns (no other log column ends so): a
    # group that lacks one of them is an error naming it, not a group silently ignored.
    names = list(dict.fromkeys(c.rsplit("_", 1)[0] for c in header
                               if c.rsplit("_", 1)[-1] in _QUATERNION and "_" in c
                               and not c.startswith("ee_")))
    if not names:
        raise LogFormatError(
            f"{src}: no object column group found; expected per object <name>_x, <name>_y, "
            f"<name>_z, <name>_qx, <name>_qy, <name>_qz, <name>_qw and <name>_{DEFAULT_ATTRIBUTE}")
    used = {"t", *EE_COLUMNS} | {f"{n}_{s}" for n in names for s in POSE_SUFFIXES}
    for name in names:
        absent = [f"{name}_{s}" for s in POSE_SUFFIXES if f"{name}_{s}" not in index]
        if absent:
            raise LogFormatError(f"{src}: missing column(s) {', '.join(absent)} (object group "
                                 f"'{name}')" + _hint(absent, header, used))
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
    suffixes = [set(extra[n]) - {RADIUS_SUFFIX, SHAPE_SUFFIX} for n in names]
    attribute = attribute if attribute is not None else _pick_attribute(suffixes, src)
    for name in names:
        if attribute not in extra[name]:
            raise LogFormatError(
                f"{src}: missing column {name}_{attribute} (object group '{name}': its measured "
                f"{attribute})" + _hint([f"{name}_{attribute}"], header,
                                        used | {f"{n}_{attribute}" for n in names}))
    has_radius = [RADIUS_SUFFIX in extra[n] for n in names]
    if any(has_radius) and not all(has_radius):
        lacking = names[has_radius.index(False)]
        raise LogFormatError(
            f"{src}: missing column {lacking}_{RADIUS_SUFFIX} (object group '{lacking}'); give "
            "a radius column for every object or for none")
    ignored = unowned + [col for n in names for s, col in extra[n].items()
                         if s not in (attribute, RADIUS_SUFFIX, SHAPE_SUFFIX)]
    has_shape = [SHAPE_SUFFIX in extra[n] for n in names]
    return _Layout(
        t=index["t"], ee=[index[c] for c in EE_COLUMNS],
        poses=[[index[f"{n}_{s}"] for s in POSE_SUFFIXES] for n in names],
        values=[index[extra[n][attribute]] for n in names],
        radii=[index[extra[n][RADIUS_SUFFIX]] for n in names] if all(has_radius) else None,
        shapes=([index[extra[n][SHAPE_SUFFIX]] if SHAPE_SUFFIX in extra[n] else None
                 for n in names] if any(has_shape) else None),
        names=names, attribute=attribute, ignored=ignored)


_QUATERNION = ("qx", "qy", "qz", "qw")


def _hint(missing: list[str], header: list[str], known: Container[str]) -> str:
    """`` (did you mean 'x'?)`` for the first of the ``missing`` columns that a header column
    not already ``known`` (a container of names) nearly spells, else nothing
    (:func:`ocgp.io.config_errors.near_match`, as for config keys)."""
    spare = [c for c in header if c not in known]
    for col in missing:
        match = near_match(col, spare)
        if match is not None:
            return f" (did you mean '{match}'?)"
    return ""


def _pick_attribute(suffixes: list[set[str]], src: str) -> str:
    """The value column suffix when none is named: the one every object has (``tip_angle``
    among several), else the most common one."""
    common = set.intersection(*suffixes)
    if len(common) == 1:
        return common.pop()
    if DEFAULT_ATTRIBUTE in common:
        return DEFAULT_ATTRIBUTE
    if common:
        raise LogFormatError(
            f"{src}: every object has several value columns ({', '.join(sorted(common))}); "
            "choose one with attribute=... (CLI: --attribute NAME)")
    counts: dict[str, int] = {}
    for s in suffixes:
        for v in s:
            counts[v] = counts.get(v, 0) + 1
    return max(sorted(counts), key=lambda v: counts[v]) if counts else DEFAULT_ATTRIBUTE


def read_csv(path: Path, attribute: str | None) -> RobotLog:
    """The CSV log at ``path`` (``attribute``: as for :func:`ocgp.robotlog.read_log`)."""
    src = str(path)
    header: list[str] | None = None
    rows: list[list[str]] = []
    lines: list[int] = []
    pairing = "previous-row"
    try:
        with open_regular(path, "robot log", LOG_BYTES, LogFormatError) as raw, \
                io.TextIOWrapper(raw, newline="", encoding="utf-8-sig") as fh:
            reader = csv.reader(fh)
            for cells in reader:
                if not cells or all(not c.strip() for c in cells):
                    continue
                if cells[0].lstrip().startswith("#"):
                    _check_version(",".join(cells), src, reader.line_num)
                    pairing = _pairing(",".join(cells), src, reader.line_num) or pairing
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
    radii = None if layout.radii is None else _radii(table[:, 8 + 8 * n:], layout.names,
                                                     lines, src)
    for name in layout.names:
        if not valid_name(name):
            raise LogFormatError(f"{src}: object column group '{name}' has a name that is not "
                                 "allowed; use letters, digits, '_', '.', '-' (not 't' or 'ee')")
    shapes = None if layout.shapes is None else tuple(
        _shape(rows, col, header, lines, src) for col in layout.shapes)
    # stacklevel 4: a repair warning points at the caller of read_log (read_log -> read_csv).
    return RobotLog.from_checked_arrays(
        table[:, 0].copy(), table[:, 1:8].copy(), body[:, :, :7].copy(), body[:, :, 7].copy(),
        tuple(layout.names), layout.attribute, radii, src, lines, stacklevel=4,
        pairing=pairing, object_shapes=shapes)


def _shape(rows: list[list[str]], col: int | None, header: list[str], lines: list[int],
           src: str) -> Shape | None:
    """The shape of column ``col`` (None: the object has no shape column): one text in every
    row, read by :func:`~ocgp.robotlog.schema.shape_from_cell`; errors name row and column."""
    if col is None:
        return None
    first = rows[0][col].strip()
    for r, row in enumerate(rows):
        if row[col].strip() != first:
            raise LogFormatError(
                f"{src}: {where(r, lines)}, column {header[col]} differs from row 1's; an "
                "object's shape is constant")
    return shape_from_cell(first, header[col], f"{src}: row 1 (line {lines[0]})")


def _radii(r_table: Floats, names: list[str], lines: list[int], src: str) -> Floats:
    """The ``(N,)`` radii of the ``<name>_radius`` columns ``r_table (T, N)``: constant and
    positive, or an error naming the row and column."""
    for i, name in enumerate(names):
        col = r_table[:, i]
        changed = np.flatnonzero(col != col[0])
        if changed.size:
            r = int(changed[0])
            raise LogFormatError(
                f"{src}: {where(r, lines)}, column {name}_{RADIUS_SUFFIX} = "
                f"{float(col[r])!r} differs from row 1's {float(col[0])!r}; an object's "
                "radius is constant")
        if not col[0] > 0:
            raise LogFormatError(
                f"{src}: row 1 (line {lines[0]}), column {name}_{RADIUS_SUFFIX} = "
                f"{float(col[0])!r}; expected a radius > 0 m")
    radii: Floats = r_table[0]
    return radii


def _at_end(reader: Iterator[list[str]]) -> bool:
    """Whether the CSV ``reader`` has no row left (a damaged rest counts as a row)."""
    try:
        return next(reader, None) is None
    except (csv.Error, UnicodeDecodeError):
        return False


_VERSION_COMMENT = re.compile(r"^#\s*format_version\s*[:=]\s*(\S*)\s*$")


def _check_version(comment: str, src: str, line: int) -> None:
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


_PAIRING_COMMENT = re.compile(r"^#\s*pairing\s*[:=]\s*(\S*)\s*$")


def _pairing(comment: str, src: str, line: int) -> str | None:
    """The pairing a ``# pairing: same-row`` comment states (None for other comments); an
    unknown one is an error naming the line."""
    match = _PAIRING_COMMENT.match(comment.strip())
    if match is None:
        return None
    if match.group(1) not in PAIRINGS:
        raise LogFormatError(f"{src}: line {line} gives pairing {match.group(1)!r}; expected "
                             f"one of {', '.join(PAIRINGS)}")
    return match.group(1)


def _numbers(rows: list[list[str]], order: list[int], header: list[str], lines: list[int],
             src: str) -> Floats:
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
                    raise LogFormatError(f"{src}: {where(r, lines)}, column "
                                         f"{header[order[c]]} {what}") from None
        raise
    # Finite checks (nan, inf) happen in RobotLog's cell checks, in the canonical column
    # order; report them by the header's names.
    return table


def write_csv(log: RobotLog, path: Path) -> Path:
    """Write ``log`` as CSV at ``path``, atomically, numbers in full precision (``repr``), so
    that reading it gives back the same arrays bit for bit."""
    table = log.table()
    if log.object_radii is not None:
        blocks = [table[:, :8]]
        for i in range(log.n_objects):
            blocks += [table[:, 8 + 8 * i: 16 + 8 * i],
                       np.full((log.n_rows, 1), log.object_radii[i])]
        table = np.hstack(blocks)
    with atomic_open(path, "w") as fh:
        if log.pairing != "previous-row":  # the default needs no line (files stay as before)
            fh.write(f"# pairing: {log.pairing}\n")
        fh.write(",".join(log.columns()) + "\n")
        if log.object_shapes is None:
            for row in table.tolist():
                fh.write(",".join(map(repr, row)) + "\n")
            return path
        # each object's cells, then its shape cell (quoted CSV: the JSON holds commas)
        width = 9 if log.object_radii is not None else 8
        cells = [_quoted(shape_cell(s)) for s in log.object_shapes]
        for row in table.tolist():
            out = list(map(repr, row[:8]))
            for i, cell in enumerate(cells):
                out += map(repr, row[8 + width * i: 8 + width * (i + 1)])
                out.append(cell)
            fh.write(",".join(out) + "\n")
    return path


def _quoted(text: str) -> str:
    """``text`` as one CSV cell (quoted, inner quotes doubled; empty stays empty)."""
    return '"' + text.replace('"', '""') + '"' if text else ""
