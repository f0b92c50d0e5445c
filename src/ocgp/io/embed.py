"""Read a run directory's own file for a report or a recording, and nothing else.

A report embeds the run's figures (base64) and shows its ``config.toml`` verbatim; a run
directory may be shared, so a file in it may have been replaced by a symbolic link to any file
its reader can read (``paths.png -> ~/.ssh/id_ed25519``), or by a FIFO or a device that never
ends. :func:`read_run_file` reads a file only when it is a regular file, is not a symbolic link
(nor is any directory between it and the run directory), lies inside the run directory, and
is at most ``max_bytes`` long; otherwise it raises :class:`EmbedRefused` with one line saying
why, which the report shows in the figure's place. ocgp itself never writes a symbolic link
into a run directory (its atomic writes replace one), so refusing every link costs nothing.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ocgp.errors import InvalidInputError

__all__ = [
    "MAX_CONFIG_BYTES",
    "MAX_IMAGE_BYTES",
    "EmbedRefused",
    "check_own_file",
    "is_own_file",
    "read_run_file",
    "read_run_text",
]

MAX_IMAGE_BYTES = 32 * 1024 * 1024
"""The largest figure a report embeds (the largest ocgp writes, a 900 px GIF of a long
episode, is a few MB)."""

MAX_CONFIG_BYTES = 1024 * 1024
"""The largest text file (``config.toml``, ``metrics.json``) a report shows."""


class EmbedRefused(InvalidInputError):
    """A run directory's file was not read: it is a link, not a regular file, outside the run
    directory, or too large; the message says which, in one line."""


def _size_text(n: int) -> str:
    return f"{n / 1024 / 1024:.1f} MB" if n >= 1024 * 1024 else f"{n:,} bytes"


def _check_path(run_dir: Path, rel: str | Path) -> Path:
    """``run_dir / rel`` after checking that ``rel`` stays inside ``run_dir`` through no link."""
    rel_path = Path(rel)
    if rel_path.is_absolute() or ".." in rel_path.parts or not rel_path.parts:
        raise EmbedRefused(f"{rel_path} is not a file of the run directory {run_dir}")
    current = run_dir
    for part in rel_path.parts:
        current = current / part
        if current.is_symlink():
            raise EmbedRefused(f"{current.relative_to(run_dir)} is a symbolic link (to "
                               f"{os.readlink(current)!s}); "
                               "only the run's own files are read")
    try:
        inside = current.resolve().is_relative_to(run_dir.resolve())
    except OSError as exc:
        raise EmbedRefused(f"{rel_path} cannot be read ({exc.strerror or exc})") from None
    if not inside:
        raise EmbedRefused(f"{rel_path} lies outside the run directory {run_dir}")
    return current


def check_own_file(run_dir: str | Path, rel: str | Path) -> Path:
    """``run_dir / rel`` when it is a regular file of the run directory that
    :func:`read_run_file` would read (size aside): not a link, inside the directory.

    Raises:
        EmbedRefused: it is not (one line saying why; a missing file says so too).
    """
    path = _check_path(Path(run_dir), rel)
    try:
        mode = os.lstat(path).st_mode
    except OSError as exc:
        raise EmbedRefused(f"{Path(rel)} cannot be read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(mode):
        raise EmbedRefused(f"{Path(rel)} is not a regular file; only the run's own files "
                           "are read")
    return path


def is_own_file(run_dir: str | Path, rel: str | Path) -> bool:
    """Whether :func:`check_own_file` accepts ``run_dir / rel``."""
    try:
        check_own_file(run_dir, rel)
    except EmbedRefused:
        return False
    return True


def read_run_file(run_dir: str | Path, rel: str | Path, max_bytes: int) -> bytes:
    """The bytes of the run directory's file ``rel`` (relative to ``run_dir``).

    Raises:
        EmbedRefused: ``rel`` is absolute or climbs out (``..``), it or a directory on the way
            is a symbolic link, it is not a regular file (a FIFO, a device, a directory), it
            is missing or unreadable, or it is longer than ``max_bytes``.
    """
    root = Path(run_dir)
    path = _check_path(root, rel)
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags)  # no link followed, a FIFO not waited on
    except OSError as exc:
        raise EmbedRefused(f"{Path(rel)} cannot be read ({exc.strerror or exc})") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise EmbedRefused(f"{Path(rel)} is not a regular file; a report embeds only the "
                               "run's own files")
        if info.st_size > max_bytes:
            raise EmbedRefused(f"{Path(rel)} is {_size_text(info.st_size)}, more than the "
                               f"{_size_text(max_bytes)} a report embeds")
        with os.fdopen(os.dup(fd), "rb") as fh:
            data = fh.read(max_bytes + 1)
    finally:
        os.close(fd)
    if len(data) > max_bytes:  # it grew while being read
        raise EmbedRefused(f"{Path(rel)} is more than the {_size_text(max_bytes)} a report "
                           "embeds")
    return data


def read_run_text(run_dir: str | Path, rel: str | Path,
                  max_bytes: int = MAX_CONFIG_BYTES) -> str:
    """:func:`read_run_file` of a UTF-8 text file (``config.toml``, ``metrics.json``).

    Raises:
        EmbedRefused: as :func:`read_run_file`, or the file is not UTF-8 text.
    """
    data = read_run_file(run_dir, rel, max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise EmbedRefused(f"{Path(rel)} is not UTF-8 text (byte {exc.start})") from None
