"""A model library on disk: a directory of checked entries, one file per object and episode.

What it is for (``docs/priors.md``): after each episode every object's observations and
fitted model are kept under a *key* the robot could know without touching the object (its
shape and size, never its mass, friction or centre of mass), so that the next object of that
kind starts from what the earlier ones taught (:mod:`ocgp.models.library_prior`). This
module is the storage only: arrays and a little JSON, no GP, no simulator.

Layout::

    DIR/ocgp-library.json             the marker: {"format": "ocgp-library/1"}
    DIR/<key>/<digest>.npz            one entry: arrays, "meta" (JSON), "checksum"

Integrity, as for run directories:

* every entry is written whole or not at all (:func:`ocgp.io.atomic.atomic_open`: a
  temporary file beside it, fsync, :func:`os.replace`); a write killed half-way leaves a
  hidden ``.<name>.*.tmp`` that readers never look at;
* an entry holds the SHA-256 of its own arrays (``checksum``) and is named by it, so a file
  altered or damaged after it was written is refused, in one line naming the file
  (:class:`LibraryError`), and so is one the ``.npz`` reader finds truncated;
* two runs may append at once: nothing is ever rewritten in place (no shared index), each
  entry's name is its content's digest, so two writers never write the same name with
  different content, and readers see each entry either complete or not at all.

Readers list the entries sorted by name, so every run reading the same directory sees them
in the same order.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.io.atomic import atomic_open, atomic_write_text, to_jsonable
from ocgp.io.atomic import write_npz as write_npz_to
from ocgp.io.limits import JSON_BYTES, read_json
from ocgp.io.npz import Record, open_npz

__all__ = ["ENTRY_FORMAT", "LIBRARY_FORMAT", "LibraryEntry", "LibraryError", "ModelLibrary",
           "check_key"]

LIBRARY_FORMAT = "ocgp-library/1"
"""What the marker file ``ocgp-library.json`` says a directory is."""
ENTRY_FORMAT = "ocgp-library-entry/1"
"""The ``format`` of one entry file."""
MARKER = "ocgp-library.json"

_KEY = re.compile(r"^[a-z][a-z0-9._-]{0,79}$")
_RESERVED = ("format", "meta", "checksum")
_DIGEST_CHARS = 24  # of the SHA-256 hex digest in an entry's file name


class LibraryError(InvalidInputError):
    """A library directory or entry that cannot be used: one line naming the file."""


def check_key(key: object) -> str:
    """``key`` if it is a library key (lower-case letters, digits, ``.``, ``_``, ``-``; a
    letter first; at most 80 characters: it names a folder), else an InvalidInputError."""
    if not isinstance(key, str) or not _KEY.match(key):
        raise InvalidInputError(f"library key {describe(key)} is not a key; expected lower-case "
                                "letters, digits, '.', '_' or '-', starting with a letter, at "
                                "most 80 characters")
    return key


def _digest(arrays: Mapping[str, NDArray[Any]]) -> str:
    """SHA-256 over every array, in key order: its key, dtype, shape and C-order bytes."""
    h = hashlib.sha256()
    for key in sorted(arrays):
        arr = np.ascontiguousarray(arrays[key])
        h.update(key.encode())
        h.update(b"\0" + arr.dtype.str.encode() + b"\0" + repr(arr.shape).encode() + b"\0")
        h.update(arr.tobytes())
    return h.hexdigest()


@dataclass(frozen=True)
class LibraryEntry:
    """One stored entry: its ``key``, its arrays (without the bookkeeping ones), its ``meta``
    (plain JSON data) and the file it came from."""

    key: str
    arrays: dict[str, NDArray[Any]]
    meta: dict[str, Any]
    path: Path

    @property
    def name(self) -> str:
        """The entry's file name without ``.npz`` (its digest)."""
        return self.path.stem


class ModelLibrary:
    """The library directory at ``path``: created (with its marker) when missing or empty,
    refused when it holds anything else (a directory that is not a library is never written
    into)."""

    def __init__(self, path: str | Path, *, create: bool = True) -> None:
        self.path = Path(path)
        marker = self.path / MARKER
        if self.path.exists() and not self.path.is_dir():
            raise LibraryError(f"library {self.path} is not a directory")
        if marker.exists():
            self._check_marker(marker)
            return
        if self.path.is_dir() and any(not p.name.startswith(".") for p in self.path.iterdir()):
            if marker.exists():  # another run made the library just now
                self._check_marker(marker)
                return
            raise LibraryError(f"{self.path} is not an ocgp model library (no {MARKER}); give "
                               "an empty or new directory, or a library")
        if not create:
            raise LibraryError(f"library {self.path} does not exist")
        self.path.mkdir(parents=True, exist_ok=True)
        atomic_write_text(marker, json.dumps({"format": LIBRARY_FORMAT}) + "\n")

    @staticmethod
    def _check_marker(marker: Path) -> None:
        data = read_json(marker, "library marker", JSON_BYTES, LibraryError)
        if not isinstance(data, dict) or data.get("format") != LIBRARY_FORMAT:
            raise LibraryError(f"{marker} says {describe(data)}; expected "
                               f"{{\"format\": \"{LIBRARY_FORMAT}\"}}")

    # ----------------------------------------------------------------- writing
    def add(self, key: str, arrays: Mapping[str, Any], meta: Mapping[str, Any]) -> Path:
        """Store one entry under ``key``: numeric or string arrays (none of the names
        ``format``, ``meta``, ``checksum``) and ``meta`` (JSON-able). Atomic; returns its
        path (an equal entry already there is the same file, left as it is)."""
        check_key(key)
        payload: dict[str, NDArray[Any]] = {}
        for name, value in arrays.items():
            if name in _RESERVED or not name or "/" in name:
                raise InvalidInputError(f"library entry array name {name!r} is reserved or "
                                        "not a plain name")
            arr = np.asarray(value)
            if arr.dtype.kind not in "biufU":
                raise InvalidInputError(f"library entry array {name!r} is {describe(arr)}; "
                                        "expected numbers or strings")
            payload[name] = arr
        payload["format"] = np.array(ENTRY_FORMAT)
        payload["meta"] = np.array(json.dumps(to_jsonable(dict(meta)), sort_keys=True))
        digest = _digest({**payload, "key": np.array(key)})
        folder = self.path / key
        folder.mkdir(exist_ok=True)
        path = folder / f"{digest[:_DIGEST_CHARS]}.npz"
        if path.exists():
            return path
        with atomic_open(path, "wb") as fh:
            write_npz_to(fh, {**payload, "checksum": np.array(digest)})
        return path

    # ----------------------------------------------------------------- reading
    def keys(self) -> list[str]:
        """The keys that have at least one entry, sorted."""
        return sorted(p.name for p in self.path.iterdir()
                      if p.is_dir() and _KEY.match(p.name) and any(self._files(p)))

    @staticmethod
    def _files(folder: Path) -> list[Path]:
        return sorted(p for p in folder.glob("*.npz") if not p.name.startswith("."))

    def entries(self, key: str | None = None) -> list[LibraryEntry]:
        """Every entry (of ``key`` only, if given), sorted by key and name, each checked: a
        damaged or altered file raises one :class:`LibraryError` naming it."""
        keys = self.keys() if key is None else [check_key(key)]
        out: list[LibraryEntry] = []
        for k in keys:
            folder = self.path / k
            if folder.is_dir():
                out.extend(self.read(p, k) for p in self._files(folder))
        return out

    def count(self, key: str) -> int:
        """How many entries ``key`` has (files only; not read)."""
        folder = self.path / check_key(key)
        return len(self._files(folder)) if folder.is_dir() else 0

    @staticmethod
    def read(path: Path, key: str) -> LibraryEntry:
        """The entry at ``path`` (in the folder of ``key``), checked: the archive, its
        format, its meta and its checksum (which must also match its name)."""
        remedy = "remove it from the library (the other entries stay usable)"
        archive = open_npz(path, "an ocgp library entry", remedy, LibraryError)
        try:
            data = {k: archive[k] for k in archive}
        except LibraryError as exc:
            raise LibraryError(f"library entry {exc}") from None
        rec = Record(data, f"library entry {path}", error=LibraryError)
        rec.text("format", (ENTRY_FORMAT,))
        stored = rec.text("checksum")
        body = {k: v for k, v in data.items() if k != "checksum"}
        actual = _digest({**body, "key": np.array(key)})
        if stored != actual or path.stem != actual[:_DIGEST_CHARS]:
            rec.fail(f"is corrupt (its checksum does not match its contents); {remedy}")
        try:
            meta = json.loads(rec.text("meta"))
        except ValueError:
            rec.fail(f"'meta' is not JSON; {remedy}")
        if not isinstance(meta, dict):
            rec.fail(f"'meta' is {describe(meta)}; expected a JSON object")
        arrays = {k: v for k, v in body.items() if k not in _RESERVED}
        return LibraryEntry(key, arrays, meta, path)
