"""The checked ``.npz`` reader of every ocgp loader, checked access to what it read, and the
writer that goes with it.

:func:`read_npz` reads each array of an archive with numpy's ``.npy`` reader, after checking
what a damaged or hostile file could do: a missing or empty file, one that is not an archive,
a truncated or corrupt one (cut short, a failed CRC check, bad compressed data), pickled
Python objects, and a header asking for more than :data:`MAX_ARRAY_BYTES`. :class:`Record`
then checks each array's dtype, shape and values, so that every loader (saved GPs, model
files, robot logs, run data) reports a bad entry the same way: one line naming the file and
the key, what was expected and what came.

This module is I/O only: it imports :mod:`ocgp.errors` and libraries, nothing of the GP.
"""

from __future__ import annotations

import math
import struct
import zipfile
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, NoReturn

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.io.limits import NPZ_BYTES, open_regular

__all__ = ["MAX_ARRAY_BYTES", "MAX_TOTAL_BYTES", "NpzArchive", "Prefixed", "Record", "header_of",
           "npz_shapes", "open_npz", "read_npz", "write_npz"]

_LARGEST_GP = 20_000
"""The most points one :class:`ocgp.gp.OnlineGP` holds (``ocgp.gp.online.MAX_POINTS``; this
layer cannot import it, and a test keeps the two equal)."""

MAX_ARRAY_BYTES = 8 * _LARGEST_GP * (_LARGEST_GP + 1) // 2
"""Largest array :func:`read_npz` decompresses: the row-packed Cholesky factor of the largest
GP (1.6 GB). Anything larger is refused before it is allocated."""

_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")
_NPY_MAGIC = b"\x93NUMPY"
_READ_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, struct.error,
                NotImplementedError, OverflowError)
"""What reading a damaged archive raises: zipfile, zlib and numpy each have their own."""

Shape = tuple[int | str, ...]
"""An expected shape: sizes and names, ``("n", 2)``; a name binds to the first size seen."""


MAX_TOTAL_BYTES = 2 * MAX_ARRAY_BYTES
"""Most bytes the arrays read from one archive may take together (3.2 GB: the largest GP's
factor twice over); checked, from the sizes the archive's directory records, before each
array is decompressed."""

_SMALL_BYTES = 2**20
"""An array this small is read even when its header already shows the wrong shape, so that
the message can show its values; a larger one is refused from its header alone."""


def read_npz(
    path: str | Path,
    kind: str,
    remedy: str,
    error: type[InvalidInputError] = InvalidInputError,
) -> dict[str, NDArray[Any]]:
    """Every array of the ``.npz`` archive at ``path``, each checked as it is read: the
    arrays of :func:`open_npz`, all of them read now (a damaged entry anywhere is an error
    here). Loaders that need only some of a file's arrays use :func:`open_npz`."""
    archive = open_npz(path, kind, remedy, error)
    return {key: archive[key] for key in archive}


def open_npz(
    path: str | Path,
    kind: str,
    remedy: str,
    error: type[InvalidInputError] = InvalidInputError,
) -> NpzArchive:
    """The ``.npz`` archive at ``path``, its directory read and its arrays read only when
    asked for (:class:`NpzArchive`).

    ``kind`` says what the file should be, with its article (``"an ocgp model file"``), and
    ``remedy`` how to get a good one (``"re-create it with ocgp fit"``). A missing or empty
    file, one that is not a regular file (a FIFO, a device) or is larger than
    :data:`ocgp.io.limits.NPZ_BYTES`, one that is not an archive and one whose directory is
    damaged (cut short) each raise one ``error`` naming the file and what is wrong; damage
    inside an array is found when that array is read.
    """
    path = Path(path)
    noun = kind.split(" ", 1)[-1]
    if not path.exists():
        raise error(f"{noun} {path} does not exist")
    if path.is_dir():
        raise error(f"{path} is a directory; expected {kind} (.npz)")
    with open_regular(path, noun, NPZ_BYTES, error) as fh:
        try:
            head = fh.read(8)
        except OSError as exc:
            raise error(f"{path} cannot be read ({exc.strerror or exc})") from exc
        if not head:
            raise error(f"{path} is empty; expected {kind} (.npz); {remedy}")
        if head.startswith(_NPY_MAGIC):
            raise error(f"{path} is a single .npy array, not {kind} (an .npz archive)")
        if not head.startswith(_ZIP_MAGIC):
            raise error(f"{path} is not {kind} (not an .npz archive; it starts with {head!r})")
        try:
            fh.seek(0)
            with zipfile.ZipFile(fh) as archive:
                infos = archive.infolist()
        except _READ_ERRORS as exc:
            raise error(f"{path} is truncated or corrupt ({_damage(exc, None)}); "
                        f"{remedy}") from exc
    return NpzArchive(path, infos, kind, remedy, error)


class NpzArchive(Mapping[str, NDArray[Any]]):
    """The arrays of one ``.npz`` archive by key, each decompressed only when it is first
    asked for, and then kept: a loader that needs a few arrays of a file never decompresses
    the others (:func:`open_npz` makes one).

    Before an array is decompressed, the size its entry's directory record gives
    (``ZipInfo.file_size``) is added to what was read before and checked against
    :data:`MAX_TOTAL_BYTES`, and its ``.npy`` header is checked (no pickled objects, at most
    :data:`MAX_ARRAY_BYTES`, the size the directory gives). :meth:`header` gives an array's
    shape and dtype from its header alone, which :class:`Record` uses to refuse a wrongly
    shaped array before it is decompressed. Every failure is one ``error`` naming the file.
    """

    def __init__(self, path: Path, infos: Sequence[zipfile.ZipInfo], kind: str, remedy: str,
                 error: type[InvalidInputError]) -> None:
        self.path, self.kind, self.remedy, self.error = path, kind, remedy, error
        self._infos = {_key(info.filename): info for info in infos}
        self._arrays: dict[str, NDArray[Any]] = {}
        self._headers: dict[str, tuple[tuple[int, ...], np.dtype[Any]]] = {}
        self._read = 0

    def __iter__(self) -> Iterator[str]:
        return iter(self._infos)

    def __len__(self) -> int:
        return len(self._infos)

    def __contains__(self, key: object) -> bool:
        return key in self._infos

    def header(self, key: str) -> tuple[tuple[int, ...], np.dtype[Any]]:
        """The shape and dtype of the array at ``key``, from its ``.npy`` header only."""
        if key not in self._headers:
            info = self._infos[key]
            with self._archive(info.filename) as archive, archive.open(info) as fh:
                shape, dtype, _ = _npy_header(fh)
            self._headers[key] = (shape, dtype)
        return self._headers[key]

    def __getitem__(self, key: str) -> NDArray[Any]:
        if key in self._arrays:
            return self._arrays[key]
        info = self._infos[key]
        if self._read + info.file_size > MAX_TOTAL_BYTES:
            raise self.error(
                f"{self.path}: array '{key}' would take {_size(info.file_size)} on top of the "
                f"{_size(self._read)} already read; ocgp reads at most "
                f"{_size(MAX_TOTAL_BYTES)} from one file")
        with self._archive(info.filename) as archive:
            arr = _read_member(archive, info, self.path, key, self.remedy, self.error)
        self._read += info.file_size
        self._arrays[key] = arr
        return arr

    @contextmanager
    def _archive(self, member: str) -> Iterator[zipfile.ZipFile]:
        """The archive open again (no file handle is kept between reads), its read errors
        turned into one ``error``."""
        try:
            with open_regular(self.path, self.kind.split(" ", 1)[-1], NPZ_BYTES,
                              self.error) as fh, zipfile.ZipFile(fh) as archive:
                yield archive
        except InvalidInputError:  # already says what is wrong (and is a ValueError)
            raise
        except _READ_ERRORS as exc:
            raise self.error(f"{self.path} is truncated or corrupt ({_damage(exc, member)}); "
                             f"{self.remedy}") from exc


class Prefixed(Mapping[str, Any]):
    """The entries of ``data`` under ``prefix``, the prefix taken off their keys, read from
    ``data`` only when asked for (so a lazy :class:`NpzArchive` stays lazy)."""

    def __init__(self, data: Mapping[str, Any], prefix: str) -> None:
        self.data, self.prefix = data, prefix
        self._keys = [k[len(prefix):] for k in data if k.startswith(prefix)]

    def __iter__(self) -> Iterator[str]:
        return iter(self._keys)

    def __len__(self) -> int:
        return len(self._keys)

    def __contains__(self, key: object) -> bool:
        return isinstance(key, str) and self.prefix + key in self.data

    def __getitem__(self, key: str) -> Any:
        if key not in self:
            raise KeyError(key)  # the key as this view names it, not the full one
        return self.data[self.prefix + key]

    def header(self, key: str) -> tuple[tuple[int, ...], np.dtype[Any]] | None:
        """What :meth:`NpzArchive.header` says of ``prefix + key`` (None for plain arrays)."""
        return header_of(self.data, self.prefix + key)


def header_of(data: Mapping[str, Any], key: str) -> tuple[tuple[int, ...], np.dtype[Any]] | None:
    """The shape and dtype of ``data[key]`` without reading it where ``data`` is lazy (an
    :class:`NpzArchive` or a :class:`Prefixed` view of one); None otherwise."""
    if isinstance(data, (NpzArchive, Prefixed)) and key in data:
        return data.header(key)
    return None


_savez: Callable[..., None] = np.savez_compressed
"""numpy's writer, typed loosely: its stubs reserve the keyword ``allow_pickle``, which a
``**arrays`` could hold (ours never does; older numpy has no such keyword at all)."""


def write_npz(path: str | Path, arrays: Mapping[str, ArrayLike]) -> None:
    """Write ``arrays`` to one compressed ``.npz`` at ``path``, each under its key; the
    counterpart of :func:`read_npz` (object arrays are never written by ocgp)."""
    _savez(path, **arrays)


def npz_shapes(path: str | Path) -> dict[str, tuple[int, ...]]:
    """The shape of every array in the ``.npz`` archive at ``path``, read from the arrays'
    headers only (cheap for any size). Raises what zipfile and numpy raise on a damaged file;
    :func:`read_npz` is the checked reader."""
    with open_regular(path, "npz archive", NPZ_BYTES) as raw, zipfile.ZipFile(raw) as archive:
        shapes = {}
        for info in archive.infolist():
            with archive.open(info) as fh:
                shapes[_key(info.filename)] = _npy_header(fh)[0]
    return shapes


def _key(member: str) -> str:
    """The array name of archive entry ``member`` (``"X.npy"`` holds ``"X"``, as np.load)."""
    return member[: -len(".npy")] if member.endswith(".npy") else member


def _npy_header(fh: IO[bytes]) -> tuple[tuple[int, ...], np.dtype[Any], int]:
    """Shape, dtype and header length of the ``.npy`` stream ``fh``, read up to its data."""
    fmt = np.lib.format
    version = fmt.read_magic(fh)
    if version == (1, 0):
        shape, _, dtype = fmt.read_array_header_1_0(fh)
    elif version == (2, 0):
        shape, _, dtype = fmt.read_array_header_2_0(fh)
    else:
        raise ValueError(f"unsupported .npy version {version}")
    return shape, dtype, fh.tell()


def _read_member(archive: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path, key: str,
                 remedy: str, error: type[InvalidInputError]) -> NDArray[Any]:
    """One ``.npy`` member of ``archive``, its header checked before its data is allocated."""
    with archive.open(info) as fh:
        shape, dtype, header_bytes = _npy_header(fh)
    if dtype.hasobject:
        raise error(f"{path}: array '{key}' holds pickled Python objects ({dtype}), which ocgp "
                    f"never loads; {remedy}")
    nbytes = math.prod(shape) * dtype.itemsize
    if nbytes > MAX_ARRAY_BYTES:
        raise error(f"{path}: array '{key}' of shape {shape} would take {_size(nbytes)}; ocgp "
                    f"reads at most {_size(MAX_ARRAY_BYTES)} per array (the factor of a GP of "
                    f"{_LARGEST_GP:,} points)")
    if header_bytes + nbytes != info.file_size:
        raise ValueError(f"'{info.filename}' declares {shape} {dtype} but holds "
                         f"{info.file_size - header_bytes} bytes of data")
    with archive.open(info) as fh:
        try:
            arr: NDArray[Any] = np.lib.format.read_array(fh, allow_pickle=False)
        except MemoryError:
            raise error(f"{path}: array '{key}' of shape {shape} ({_size(nbytes)}) does not fit "
                        "in the memory this process may use") from None
        if fh.read(1):  # also reads to the end, where zipfile checks the CRC
            raise ValueError(f"'{info.filename}' has data after its array")
    return arr


def _size(nbytes: int) -> str:
    """``nbytes`` for people: ``"1.6 GB"``, ``"6.6 kB"``."""
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= scale:
            return f"{nbytes / scale:.1f} {unit}"
    return f"{nbytes} bytes"


def _damage(exc: BaseException, member: str | None) -> str:
    """What ``exc``, raised while reading an archive (``member``: the entry), says is wrong."""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    where = f" in '{member}'" if member else ""
    if isinstance(exc, zipfile.BadZipFile) and "CRC" in text:
        return f"CRC check failed{where}"
    if isinstance(exc, zlib.error):
        return f"bad compressed data{where}"
    if isinstance(exc, EOFError):
        return f"data ends early{where}"
    if member is None and text == "File is not a zip file":
        return "no archive directory at its end: it was cut short"
    return f"{text}{where}"


class Record:
    """Checked access to the arrays of one saved record: an ``.npz`` archive, or the part of
    one under a key ``prefix``. Every loader reports a bad entry the same way, in one line
    naming the source and the key, what was expected and what came.

    A shape is a tuple of sizes and names: ``("n", 2)``. The first array that uses a name
    binds it, and later arrays must agree (``y`` must have as many rows as ``X``).

    Args:
        data: the arrays (or array-likes) by key, as :func:`read_npz` returns them.
        source: what to name in messages, usually the file's path.
        prefix: the keys' prefix in the file, for messages (``"obj0/gp/"``).
        error: the error raised (:class:`~ocgp.errors.InvalidInputError` or a subclass).
    """

    def __init__(self, data: Mapping[str, ArrayLike], source: str, prefix: str = "",
                 error: type[InvalidInputError] = InvalidInputError) -> None:
        self.data, self.source, self.prefix, self.error = data, source, prefix, error
        self.sizes: dict[str, tuple[int, str]] = {}

    def fail(self, message: str) -> NoReturn:
        """Raise the record's error: ``"<source>: <message>"``."""
        raise self.error(f"{self.source}: {message}")

    def name(self, key: str) -> str:
        """``key`` as it is named in the file, quoted."""
        return f"'{self.prefix}{key}'"

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def require(self, keys: Sequence[str], what: str) -> None:
        """Raise naming every key of ``keys`` that is missing from a record of ``what``."""
        missing = [self.name(k) for k in keys if k not in self.data]
        if missing:
            self.fail(f"missing array(s) {', '.join(missing)} of {what}")

    def get(self, key: str) -> NDArray[Any]:
        """The array at ``key`` as it is, or a failure naming it if it is missing."""
        if key not in self.data:
            self.fail(f"missing array {self.name(key)}")
        return np.asarray(self.data[key])

    def shape(self, key: str) -> tuple[int, ...]:
        """The shape of the array at ``key``, from its header where the data is a lazy
        archive (nothing is decompressed), else from the array."""
        head = header_of(self.data, key)
        return head[0] if head is not None else self.get(key).shape

    def check_header(self, key: str, kinds: str, shape: Shape | None, why: str = "",
                     bind: bool = False) -> None:
        """Refuse, from its header alone, a large array of a lazy archive whose dtype is not
        of ``kinds`` or whose shape is not ``shape`` (None: any), before it is decompressed.
        A small array (up to 1 MiB) is left to the checks after reading, which show values;
        with ``bind`` its sizes still bind ``shape``'s names, for the large arrays after it."""
        head = header_of(self.data, key)
        if head is None:
            return
        have, dtype = head
        if math.prod(have) * dtype.itemsize <= _SMALL_BYTES:
            if bind and shape is not None and len(have) == len(shape):
                for size, want in zip(have, shape, strict=True):
                    if isinstance(want, str):
                        self.sizes.setdefault(want, (size, key))
            return
        if dtype.kind not in kinds:
            self.fail(f"array {self.name(key)} has dtype {dtype} and shape {have}; expected "
                      + ("strings" if kinds == "U" else "numbers"))
        if shape == ():
            self.fail(f"array {self.name(key)} has shape {have}; expected one value")
        if shape is not None:
            self._check_shape(key, have, shape, why)

    @contextmanager
    def checking(self) -> Iterator[None]:
        """Re-raise an InvalidInputError of a constructor fed this record's values with the
        source named (constructors name the argument, not the file)."""
        try:
            yield
        except InvalidInputError as exc:
            if str(exc).startswith(self.source):
                raise
            raise self.error(f"{self.source}: {exc}") from exc

    def text(self, key: str, choices: Sequence[str] | None = None) -> str:
        """A string scalar, optionally one of ``choices``."""
        self.check_header(key, "U", ())
        arr = self.get(key)
        if arr.dtype.kind != "U" or arr.shape != ():
            self.fail(f"array {self.name(key)} is {describe(arr)}; expected one string")
        value = str(arr)
        if choices is not None and value not in choices:
            self.fail(f"array {self.name(key)} is {value!r}; expected one of "
                      f"{', '.join(map(repr, choices))}")
        return value

    def texts(self, key: str, shape: Shape) -> list[str]:
        """A 1-D array of strings of ``shape``."""
        self.check_header(key, "U", shape)
        arr = self.get(key)
        if arr.dtype.kind != "U":
            self.fail(f"array {self.name(key)} has dtype {arr.dtype}; expected strings")
        self._check_shape(key, arr.shape, shape, "")
        return [str(v) for v in arr]

    def array(self, key: str, shape: Shape, *, integer: bool = False,
              low: float | None = None, why: str = "") -> NDArray[Any]:
        """A numeric array of ``shape`` as float64 (int64 if ``integer``), all finite and at
        least ``low`` if given; ``why`` explains an unusual expected shape."""
        self.check_header(key, "iu" if integer else "fiu", shape, why)
        arr = self.get(key)
        if arr.dtype.kind not in ("iu" if integer else "fiu"):
            self.fail(f"array {self.name(key)} has dtype {arr.dtype}; expected "
                      f"{'integers' if integer else 'numbers'}")
        self._check_shape(key, arr.shape, shape, why)
        out = arr.astype(np.int64 if integer else np.float64)
        bad = ~np.isfinite(out)
        if bad.any():
            self.fail(f"array {self.name(key)} holds {self._first(out, bad)}; expected finite "
                      "numbers")
        if low is not None and np.any(out < low):
            self.fail(f"array {self.name(key)} holds {self._first(out, out < low)}; expected "
                      f"values >= {low:g}")
        return out

    def numeric(self, key: str) -> NDArray[np.float64]:
        """A numeric array of any shape as float64, its values unchecked: for callers that
        check shapes and values themselves, with better names (a log's rows and columns)."""
        self.check_header(key, "fiu", None)
        arr = self.get(key)
        if arr.dtype.kind not in "fiu":
            self.fail(f"array {self.name(key)} has dtype {arr.dtype}; expected numbers")
        return arr.astype(np.float64)

    def number(self, key: str, *, integer: bool = False, low: float | None = None,
               positive: bool = False, allow_nan: bool = False) -> float:
        """A numeric scalar: finite (or NaN where ``allow_nan``: how a saved None is written),
        ``> 0`` if ``positive``, ``>= low`` if given. Returns an int if ``integer``."""
        self.check_header(key, "iu" if integer else "fiu", ())
        arr = self.get(key)
        if arr.dtype.kind not in ("iu" if integer else "fiu") or arr.shape != ():
            self.fail(f"array {self.name(key)} is {describe(arr)}; expected one "
                      f"{'integer' if integer else 'number'}")
        value = arr.item()
        if allow_nan and math.isnan(value):
            return float(value)
        if not math.isfinite(value):
            self.fail(f"array {self.name(key)} is {value!r}; expected a finite number")
        if positive and not value > 0:
            self.fail(f"array {self.name(key)} is {value!r}; expected a number > 0")
        if low is not None and value < low:
            self.fail(f"array {self.name(key)} is {value!r}; expected a number >= {low:g}")
        return int(value) if integer else float(value)

    def version(self, current: int, key: str = "format_version") -> int:
        """The record's integer format version; files from before versions existed have
        none and read as ``current``. A newer version than ``current`` is refused by name."""
        if key not in self.data:
            return current
        value = int(self.number(key, integer=True))
        if value > current:
            self.fail(f"{self.name(key)} is {value}, newer than this ocgp reads (up to "
                      f"{current}); upgrade ocgp")
        if value < 1:
            self.fail(f"{self.name(key)} is {value}; expected 1 to {current}")
        return value

    def _check_shape(self, key: str, have: tuple[int, ...], shape: Shape, why: str) -> None:
        ok = len(have) == len(shape)
        bound: dict[str, int] = {}
        for size, want in zip(have, shape, strict=False):
            if isinstance(want, str):
                known = self.sizes[want][0] if want in self.sizes else bound.get(want)
                ok = ok and (known is None or size == known)
                bound.setdefault(want, size)
            else:
                ok = ok and size == want
        if not ok:
            text = "(" + ", ".join(map(str, shape)) + ("," if len(shape) == 1 else "") + ")"
            names = [f"{w} = {self.sizes[w][0]} like {self.name(self.sizes[w][1])}"
                     for w in dict.fromkeys(shape) if isinstance(w, str) and w in self.sizes]
            detail = why or (f"with {', '.join(names)}" if names else "")
            self.fail(f"array {self.name(key)} has shape {have}; expected {text}"
                      + (f" {detail}" if detail else ""))
        for want, size in bound.items():
            self.sizes.setdefault(want, (size, key))

    @staticmethod
    def _first(arr: NDArray[Any], mask: NDArray[np.bool_]) -> str:
        """The first value of ``arr`` where ``mask`` holds, with its index."""
        idx = tuple(int(i) for i in np.argwhere(mask)[0])
        where = f" at {list(idx)}" if idx else ""
        return f"{arr[idx].item()!r}{where}"
