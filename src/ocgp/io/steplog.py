"""An append-only log of an episode's steps that survives a kill: ``steps.jsonl``.

An episode's observations reach disk as it runs: :class:`StepLog` appends one JSON line per
step and flushes it to the operating system at once, so a SIGKILL at step k loses at most the
line being written. :func:`read_steps` reads the lines back into stacked arrays, skipping a
final line cut short by the kill. Floats are written with Python's shortest round-trip repr,
so the arrays read back equal the ones recorded bit for bit (``data.npz``, written at the end
of a run, holds the same arrays).

Each line is an object of named values: numbers, strings, or nested lists of numbers
(arrays); a key's shape and kind must stay the same from line to line.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from ocgp.errors import InvalidInputError
from ocgp.io.limits import STEP_LOG_BYTES, check_depth, depth_error, read_text

__all__ = ["StepLog", "read_records", "read_steps"]


def _plain(value: Any) -> Any:
    """``value`` as JSON data: numbers, strings, bools, None, and (nested) lists and dicts
    of them; numpy arrays become nested lists (float64 exactly, via ``repr``)."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    arr = np.asarray(value)
    if arr.dtype.kind not in "iufbUS":
        raise InvalidInputError(f"step value of dtype {arr.dtype} cannot be logged; expected "
                                "numbers, bools or strings")
    return arr.tolist()


class StepLog:
    """Append episode steps to ``path`` as JSON lines, each flushed as it is written.

    Use as a context manager or call :meth:`close`; closing also ``fsync``\\ s the file.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._fh: IO[str] | None = open(self.path, "w", encoding="utf-8")  # noqa: SIM115
        self.n = 0

    def append(self, **values: Any) -> None:
        """Write one step: named scalars or arrays (float64 in, float64 out, exactly)."""
        if self._fh is None:
            raise InvalidInputError(f"step log {self.path} is closed")
        line = json.dumps({k: _plain(v) for k, v in values.items()}, allow_nan=True,
                          separators=(",", ":"))
        self._fh.write(line + "\n")
        self._fh.flush()
        self.n += 1

    def close(self) -> None:
        """Flush, fsync and close the file (idempotent)."""
        if self._fh is None:
            return
        fh, self._fh = self._fh, None
        fh.flush()
        os.fsync(fh.fileno())
        fh.close()

    def __enter__(self) -> StepLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """The lines of ``path`` as dicts. A last line cut short (a kill mid-write) is skipped;
    a bad line anywhere else is an error naming the file and the line."""
    path = Path(path)
    text = read_text(path, "step log", STEP_LOG_BYTES)
    lines = text.split("\n")
    complete = text.endswith("\n")
    rows: list[dict[str, Any]] = []
    for i, line in enumerate(lines):
        if not line:
            continue
        last = i == len(lines) - 1
        try:
            row = json.loads(line)
            if not isinstance(row, dict):
                raise ValueError("not an object")
            check_depth(row, f"{path}, line {i + 1}")
        except RecursionError:
            raise depth_error(line, f"{path}, line {i + 1}", InvalidInputError) from None
        except InvalidInputError:
            raise
        except ValueError as exc:
            if last and not complete:
                break  # the line a kill cut short
            raise InvalidInputError(f"{path}, line {i + 1}: not a step record ({exc})") from None
        rows.append(row)
    return rows


def read_steps(path: str | Path) -> dict[str, np.ndarray]:
    """The steps of ``path`` as ``{key: array stacked over steps}`` (see
    :func:`read_records` for cut lines); a key whose shape changes is an error."""
    path = Path(path)
    rows = read_records(path)
    if not rows:
        return {}
    keys = list(rows[0])
    out: dict[str, np.ndarray] = {}
    for key in keys:
        try:
            values = [row[key] for row in rows]
        except KeyError:
            bad = next(j for j, row in enumerate(rows) if key not in row)
            raise InvalidInputError(f"{path}, line {bad + 1}: key {key!r} missing") from None
        try:
            arr = np.array(values)
        except ValueError:
            raise InvalidInputError(f"{path}: key {key!r} changes shape between lines") from None
        if arr.dtype == object:
            raise InvalidInputError(f"{path}: key {key!r} changes shape between lines")
        out[key] = arr
    return out
