"""NPZ robot logs: arrays named like the :class:`~ocgp.robotlog.RobotLog` fields.

``t (T,)``, ``ee_poses (T, 7)``, ``object_poses (T, N, 7)``, ``values (T, N)``,
``object_names (N,)`` (strings); optional ``attribute``, ``object_radii (N,)``,
``object_shapes (N,)`` (strings: each the JSON of a shape, ``""`` for none;
:data:`~ocgp.robotlog.schema.SHAPE_SUFFIX`), ``pairing`` (``previous-row`` or ``same-row``)
and ``format_version``. Read without pickle, every array
checked (``docs/robot_logs.md``).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ocgp.errors import LogFormatError
from ocgp.io.npz import Record, open_npz
from ocgp.io.rundir import atomic_open
from ocgp.robotlog.export import run_data_hint, run_kind
from ocgp.robotlog.schema import (
    DEFAULT_ATTRIBUTE,
    FORMAT_VERSION,
    PAIRINGS,
    LogRepairWarning,
    RobotLog,
    shape_cell,
    shape_from_cell,
)

__all__ = ["read_npz_log", "write_npz_log"]

_REQUIRED = ("t", "ee_poses", "object_poses", "values", "object_names")


def read_npz_log(path: Path, attribute: str | None) -> RobotLog:
    """An NPZ log: the archive checked by :func:`ocgp.io.npz.open_npz` (truncated, corrupt,
    pickled), each array's dtype and the format version here, shapes and values by
    :class:`RobotLog` (with rows and columns named)."""
    src = str(path)
    data = open_npz(path, "a robot log", "re-export the log", error=LogFormatError)
    rec = Record(data, src, error=LogFormatError)
    rec.version(FORMAT_VERSION)
    missing = [k for k in _REQUIRED if k not in data]
    if missing and run_kind(data) is not None:
        raise LogFormatError(run_data_hint(src))
    if missing:
        raise LogFormatError(f"{src}: missing array(s) {', '.join(missing)}; expected "
                             f"{', '.join(_REQUIRED)} (and optional attribute, object_radii)")
    known = set(_REQUIRED) | {"attribute", "object_radii", "object_shapes", "format_version",
                              "pairing"}
    ignored = sorted(set(data) - known)
    if ignored:
        warnings.warn(f"{src}: ignored array(s) {', '.join(ignored)}", LogRepairWarning,
                      stacklevel=3)
    stored = rec.text("attribute") if "attribute" in data else DEFAULT_ATTRIBUTE
    pairing = rec.text("pairing", PAIRINGS) if "pairing" in data else "previous-row"
    if attribute is not None and attribute != stored:
        raise LogFormatError(f"{src}: holds attribute {stored!r}, not {attribute!r}")
    names = rec.get("object_names")
    if names.dtype.kind != "U":
        rec.fail(f"array 'object_names' has dtype {names.dtype}; expected strings (one name "
                 "per object)")
    radii = rec.numeric("object_radii") if "object_radii" in data else None
    if radii is not None and radii.size and np.all(np.isnan(radii)):
        radii = None
    # Shapes from the headers first: a large array that does not fit the others is refused
    # before anything is decompressed (RobotLog names rows and columns for the rest).
    for key, shape in (("t", ("T",)), ("ee_poses", ("T", 7)), ("object_poses", ("T", "N", 7)),
                       ("values", ("T", "N"))):
        rec.check_header(key, "fiu", shape, bind=True)
    t, ee, objects, values = (rec.numeric(k) for k in ("t", "ee_poses", "object_poses",
                                                       "values"))
    shapes = None
    if "object_shapes" in data:
        texts = rec.get("object_shapes")
        n = int(names.size)
        if texts.dtype.kind != "U" or texts.shape != (n,):
            rec.fail(f"array 'object_shapes' has dtype {texts.dtype} and shape {texts.shape}; "
                     f"expected ({n},) strings, each a shape's JSON or ''")
        shapes = [shape_from_cell(str(text), f"object_shapes[{i}]", src)
                  for i, text in enumerate(texts)]
    return RobotLog(t, ee, objects, values, [str(v) for v in names.reshape(-1)],
                    attribute=stored, object_radii=radii, source=src, pairing=pairing,
                    object_shapes=shapes)


def write_npz_log(log: RobotLog, path: Path) -> Path:
    """Write ``log`` as a compressed NPZ at ``path``, atomically, with its format version."""
    arrays: dict[str, np.ndarray] = dict(
        t=log.t, ee_poses=log.ee_poses, object_poses=log.object_poses, values=log.values,
        object_names=np.array(log.object_names, dtype=str), attribute=np.array(log.attribute),
        format_version=np.array(FORMAT_VERSION))
    if log.pairing != "previous-row":
        arrays["pairing"] = np.array(log.pairing)
    if log.object_radii is not None:
        arrays["object_radii"] = log.object_radii
    if log.object_shapes is not None:
        arrays["object_shapes"] = np.array([shape_cell(s) for s in log.object_shapes], dtype=str)
    with atomic_open(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
    return path
