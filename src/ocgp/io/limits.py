"""Reading a file ocgp did not write itself, with limits: the one gate every loader goes through.

A path on the command line can name anything: ``/dev/zero``, ``/dev/urandom``, a FIFO that
never ends, a directory, a file of many gigabytes, or text nested thousands of levels deep.
Read naively each of these hangs, grows without bound, or ends in a ``MemoryError`` or
``RecursionError`` traceback. Every loader (config TOML, ``status.json``, ``steps.jsonl``,
``metrics.json``, CSV and NPZ logs, model and GP ``.npz`` files, ROS bags) therefore opens
its file here:

* :func:`open_regular` opens without blocking (a FIFO cannot hang the open), then checks,
  on the open descriptor (no race with a renamed file), that it is a regular file of at most
  the byte cap given; :func:`read_bytes` and :func:`read_text` read such a file whole, and
  never more than the cap even if the file grows while it is read;
* :func:`check_depth` refuses data nested deeper than :data:`MAX_DEPTH`, and
  :func:`parse_json` turns JSON text into data with the same limit, so that no parser's or
  walker's recursion can overflow;
* each refusal is one line of the caller's error class naming the file and the size, kind or
  depth, against the limit.

The caps (:data:`CONFIG_BYTES`, :data:`JSON_BYTES`, :data:`STEP_LOG_BYTES`,
:data:`LOG_BYTES`, :data:`NPZ_BYTES`, :data:`BAG_BYTES`) are far above what ocgp writes
(``docs/robot_logs.md``, "Size limits"). This module imports only :mod:`ocgp.errors`.
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from ocgp.errors import InvalidInputError

__all__ = [
    "BAG_BYTES", "CONFIG_BYTES", "JSON_BYTES", "LOG_BYTES", "MAX_DEPTH", "NPZ_BYTES",
    "STATUS_BYTES",
    "STEP_LOG_BYTES", "check_depth", "check_regular", "depth_error", "fmt_bytes",
    "open_regular", "parse_json", "read_bytes", "read_json", "read_text", "text_depth",
]

MiB = 2**20
GiB = 2**30

CONFIG_BYTES = 4 * MiB
"""Largest TOML config read (``--config``, a run's ``config.toml``); ocgp writes a few kB."""
JSON_BYTES = 64 * MiB
"""Largest ``metrics.json`` read; ocgp writes a few kB (a sweep's a few MB)."""
STATUS_BYTES = 1 * MiB
"""Largest ``status.json`` read: ocgp writes under a kB (its file list, the versions), and
every report, resume and ``--overwrite`` reads it, so it is held well below what a parser of
small nested objects would turn into gigabytes (64 MiB of ``{}`` took 3.2 GB)."""
STEP_LOG_BYTES = 4 * GiB
"""Largest ``steps.jsonl`` read (about 1 kB a step: millions of steps)."""
LOG_BYTES = 16 * GiB
"""Largest CSV or NPZ robot log read; its row count is checked against the GP's limit too."""
NPZ_BYTES = 16 * GiB
"""Largest ``.npz`` archive (model, GP, run data) opened; what it may decompress to has its
own caps (:data:`ocgp.io.npz.MAX_ARRAY_BYTES`, :data:`ocgp.io.npz.MAX_TOTAL_BYTES`)."""
BAG_BYTES = 64 * GiB
"""Largest ROS bag file read (bags are streamed, message by message)."""

MAX_DEPTH = 64
"""Deepest nesting of lists and tables (TOML) or arrays and objects (JSON) read; ocgp's
own files nest at most 4 levels."""

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def fmt_bytes(nbytes: int) -> str:
    """``nbytes`` for people, in binary units: ``"4 MiB"``, ``"1.5 GiB"``, ``"812 bytes"``."""
    for unit, scale in (("GiB", GiB), ("MiB", MiB), ("KiB", 2**10)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes} bytes"


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def _check_stat(st: os.stat_result, path: Path, what: str, limit: int,
                error: type[InvalidInputError]) -> int:
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{what} {path} is {_kind(st.st_mode)}, not a regular file; ocgp reads "
                    "only regular files")
    if st.st_size > limit:
        raise error(f"{what} {path} is {fmt_bytes(st.st_size)}, over the limit of "
                    f"{fmt_bytes(limit)} for {what}s")
    return int(st.st_size)


def check_regular(path: str | Path, what: str, limit: int,
                  error: type[InvalidInputError] = InvalidInputError) -> int:
    """The size of the regular file at ``path``; raise ``error`` (naming ``what``, e.g.
    ``"config file"``) if it is missing, is not a regular file or is over ``limit`` bytes."""
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise error(f"{what} {path} does not exist") from None
    except OSError as exc:
        raise error(f"{what} {path} cannot be read ({exc.strerror or exc})") from None
    return _check_stat(st, path, what, limit, error)


@contextmanager
def open_regular(path: str | Path, what: str, limit: int,
                 error: type[InvalidInputError] = InvalidInputError) -> Iterator[IO[bytes]]:
    """The file at ``path`` open for binary reading, after checking on the open descriptor
    that it is a regular file of at most ``limit`` bytes (see :func:`check_regular`).

    The open does not block (``O_NONBLOCK``), so a FIFO is refused instead of waiting for a
    writer; the flag is cleared before the file is handed back.
    """
    path = Path(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise error(f"{what} {path} does not exist") from None
    except IsADirectoryError:
        raise error(f"{what} {path} is a directory, not a regular file") from None
    except OSError as exc:
        raise error(f"{what} {path} cannot be read ({exc.strerror or exc})") from None
    try:
        _check_stat(os.fstat(fd), path, what, limit, error)
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        fh = os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
    with fh:
        yield fh


def read_bytes(path: str | Path, what: str, limit: int,
               error: type[InvalidInputError] = InvalidInputError) -> bytes:
    """The bytes of the regular file at ``path``, at most ``limit`` of them (a file that grew
    past ``limit`` while it was read is refused, not cut)."""
    with open_regular(path, what, limit, error) as fh:
        try:
            # As much as the file holds (never a buffer of ``limit`` bytes for a small file),
            # then on while it grows, up to one byte past the cap.
            want = min(os.fstat(fh.fileno()).st_size, limit) + 1
            parts = [fh.read(want)]
            total = len(parts[0])
            while total <= limit and len(parts[-1]) == want:
                want = min(2**20, limit + 1 - total)
                parts.append(fh.read(want))
                total += len(parts[-1])
        except OSError as exc:
            raise error(f"{what} {path} cannot be read ({exc.strerror or exc})") from None
    data = parts[0] if len(parts) == 1 else b"".join(parts)
    if len(data) > limit:
        raise error(f"{what} {path} is over the limit of {fmt_bytes(limit)} for {what}s")
    return data


def read_text(path: str | Path, what: str, limit: int,
              error: type[InvalidInputError] = InvalidInputError) -> str:
    """The UTF-8 text of the regular file at ``path`` (see :func:`read_bytes`), without a
    leading byte-order mark; text that is not UTF-8 is one ``error`` naming the byte."""
    data = read_bytes(path, what, limit, error)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not valid UTF-8 text ({exc.reason} at byte {exc.start})") from None


def check_depth(data: Any, source: str, error: type[InvalidInputError] = InvalidInputError,
                limit: int = MAX_DEPTH) -> None:
    """Raise ``error`` naming ``source`` if lists/tuples and dicts in ``data`` nest deeper
    than ``limit``. Iterative: it cannot itself overflow the stack."""
    stack: list[tuple[Any, int]] = [(data, 0)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, dict):
            children: Any = node.values()
        elif isinstance(node, (list, tuple)):
            children = node
        else:
            continue
        if depth >= limit:
            raise error(f"{source}: nested more than {limit} levels deep (lists or tables "
                        f"within each other), the most ocgp reads")
        stack.extend((child, depth + 1) for child in children)


def text_depth(text: str) -> int:
    """The deepest nesting of ``[``/``{`` in ``text``, strings skipped (roughly: quotes are
    taken as JSON's and TOML's basic and literal strings). For messages about text a parser
    could not nest into."""
    depth = deepest = 0
    quote = ""
    escaped = False
    for ch in text:
        if quote:
            if escaped:
                escaped = False
            elif ch == "\\" and quote == '"':
                escaped = True
            elif ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth = max(0, depth - 1)
    return deepest


def depth_error(text: str, source: str, error: type[InvalidInputError]) -> InvalidInputError:
    """The error for ``text`` that a parser could not nest into (``RecursionError``)."""
    return error(f"{source}: nested {text_depth(text):,} levels deep (lists or tables within "
                 f"each other); ocgp reads at most {MAX_DEPTH}")


def parse_json(text: str, source: str, error: type[InvalidInputError] = InvalidInputError,
               hint: str = "") -> Any:
    """The JSON ``text`` as data, refusing (one ``error`` naming ``source``, ``hint``
    appended) text that is not JSON or nests deeper than :data:`MAX_DEPTH`. ``NaN`` and
    ``Infinity`` are read, as :func:`json.loads` does."""
    try:
        data = json.loads(text)
    except RecursionError:
        raise depth_error(text, source, error) from None
    except ValueError as exc:  # JSONDecodeError, and an integer over Python's digit limit
        raise error(f"{source} is not readable JSON ({str(exc).splitlines()[0]}){hint}") from None
    check_depth(data, source, error)
    return data


def read_json(path: str | Path, what: str, limit: int = JSON_BYTES,
              error: type[InvalidInputError] = InvalidInputError, hint: str = "") -> Any:
    """The JSON file at ``path``: :func:`read_text` then :func:`parse_json`."""
    return parse_json(read_text(path, what, limit, error), str(path), error, hint)
