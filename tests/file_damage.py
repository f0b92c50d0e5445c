"""Ways to damage a saved file, shared by the loader tests (gp, models, io, robotlog).

Byte damage works on a whole archive (``truncated``, ``bit_flipped``, ``not_a_zip``, with the
message fragment each loader must give in :data:`BYTE_DAMAGE`); array edits change one entry
of a loaded archive before it is written back (``nan_at``, ``set_array``, ``drop_array``,
``edited``); ``assert_refused`` checks the one-line error every loader must give.
"""

from __future__ import annotations

import io
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ocgp.errors import InvalidInputError

Arrays = dict[str, Any]
Edit = Callable[[Arrays], None]


def truncated(raw: bytes) -> bytes:
    """The first half of the file: a download or copy cut short."""
    return raw[: len(raw) // 2]


def bit_flipped(raw: bytes) -> bytes:
    """Eight bytes inverted in the middle of the compressed data of the largest entry."""
    with zipfile.ZipFile(io.BytesIO(raw)) as archive:
        info = max(archive.infolist(), key=lambda i: i.compress_size)
    local = raw[info.header_offset:]
    start = (info.header_offset + 30 + int.from_bytes(local[26:28], "little")
             + int.from_bytes(local[28:30], "little"))
    mid = start + info.compress_size // 2
    out = bytearray(raw)
    out[mid:mid + 8] = bytes(b ^ 0xFF for b in out[mid:mid + 8])
    return bytes(out)


def not_a_zip(raw: bytes) -> bytes:
    """Plain text where an archive should be."""
    return b"t,ee_x,ee_y\nthis is plain text, not an archive\n" * 4


BYTE_DAMAGE = {
    "truncated": (truncated, "is truncated or corrupt (no archive directory at its end: it "
                             "was cut short); "),
    "bit_flipped": (bit_flipped, "is truncated or corrupt ("),
    "not_a_zip": (not_a_zip, "(not an .npz archive; it starts with b't,ee_x,e')"),
}
"""name -> (damage, the fragment every loader's one-line error must contain)."""


def nan_at(key: str, index: Any) -> Edit:
    """Put NaN at ``index`` of array ``key``."""
    def edit(arrays: Arrays) -> None:
        arr = arrays[key].astype(np.float64)
        arr[index] = np.nan
        arrays[key] = arr
    return edit


def set_array(key: str, value: Any) -> Edit:
    """Replace array ``key`` by ``value`` (or by ``value(old)`` if it is callable)."""
    def edit(arrays: Arrays) -> None:
        arrays[key] = value(arrays[key]) if callable(value) else value
    return edit


def drop_array(key: str) -> Edit:
    """Remove array ``key``."""
    def edit(arrays: Arrays) -> None:
        del arrays[key]
    return edit


def edited(good: Path, out: Path, edit: Edit) -> Path:
    """A copy of the archive ``good`` at ``out`` with ``edit`` done to its arrays (object
    arrays are pickled on save, as a hand-made file might be)."""
    with np.load(good) as npz:
        arrays = {k: npz[k] for k in npz.files}
    edit(arrays)
    np.savez_compressed(out, **arrays)
    return out


def assert_refused(call: Callable[[], Any], path: Path, fragment: str,
                   error: type[Exception] = InvalidInputError, remedy: str | None = None) -> None:
    """``call()`` raises ``error``: one line naming ``path``, containing ``fragment`` (and
    ending with ``remedy`` if given)."""
    with pytest.raises(error) as info:
        call()
    message = str(info.value)
    assert len(message.splitlines()) == 1, message
    assert str(path) in message
    assert fragment in message, message
    if remedy is not None:
        assert message.endswith(remedy), message
