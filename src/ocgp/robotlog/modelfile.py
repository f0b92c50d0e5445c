"""Model files with the log's metadata: what ``ocgp fit`` writes and ``predict``/``report``
read.

A model file is the model's own arrays (:meth:`to_arrays`; :func:`ocgp.models.load_model`
reads them) plus ``meta/...`` arrays describing the log it was fitted on: object names and
radii, attribute, end-effector height, the last row's scene and the end-effector path. Every
array is checked as it is read back.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError, describe
from ocgp.io.npz import Prefixed, Record
from ocgp.io.rundir import atomic_open
from ocgp.models import Model, MultiObjectModel, model_from_arrays, read_model_file
from ocgp.robotlog.fit import object_radii_of
from ocgp.robotlog.offset import check_offset
from ocgp.robotlog.schema import RobotLog, check_object_names, valid_attribute

__all__ = ["META", "load_model_file", "model_metadata", "save_model"]

META = "meta/"
"""Prefix of the log's metadata stored next to a model's arrays by :func:`save_model`."""

_PATH_POINTS = 5000
"""The stored end-effector path keeps about this many points at most (every k-th row)."""


def save_model(model: Model, path: str | Path, log: RobotLog | None = None,
               same_row: bool | None = None, *, angle_unit: str = "rad",
               length_unit: str = "m", object_offset: ArrayLike | None = None,
               threshold_deg: float | None = None) -> Path:
    """Save ``model`` like its ``save`` method (one ``.npz``, no pickle), atomically, with
    the log's metadata: object names and radii, attribute, end-effector height, the last
    row's object poses and values and the end-effector path (``meta/...`` arrays, which
    :func:`ocgp.models.load_model` ignores; :func:`model_metadata` reads them back). The
    CLI's ``predict`` and ``report`` use them to name objects and to default the scene.
    ``angle_unit``, ``length_unit`` and ``object_offset`` record how the log was read
    (:mod:`ocgp.robotlog.units`, :mod:`ocgp.robotlog.offset`; the stored scene is already
    converted), so that ``predict`` and ``report`` read other logs of that robot the same way.
    ``threshold_deg`` (the safe-set threshold of the run the log came from, when known) is
    what ``ocgp report`` draws by default.
    """
    path = Path(path)
    if not hasattr(model, "to_arrays"):
        raise InvalidInputError(f"model is {describe(model)}; expected an ocgp model")
    arrays = dict(model.to_arrays())
    offset = check_offset(object_offset)
    if log is not None:
        stride = max(1, log.n_rows // _PATH_POINTS)
        radii = object_radii_of(log)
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
            f"{META}pairing": np.array("same-row" if log.same_row(same_row)
                                       else "previous-row"),
            f"{META}angle_unit": np.array(angle_unit),
            f"{META}length_unit": np.array(length_unit),
            f"{META}object_offset": np.zeros(3) if offset is None else offset,
        })
    if threshold_deg is not None:
        if not (math.isfinite(threshold_deg) and threshold_deg > 0):
            raise InvalidInputError(f"threshold_deg is {threshold_deg!r}; expected a positive "
                                    "angle in deg")
        arrays[f"{META}threshold_deg"] = np.array(float(threshold_deg))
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
    "angle_unit": ("text", ()), "length_unit": ("text", ()), "object_offset": ("array", (3,)),
    "threshold_deg": ("number", ()),
}
"""What each metadata array of :func:`save_model` must be: accessor and shape."""


def _meta_record(data: Mapping[str, np.ndarray], source: str) -> Record:
    """A :class:`Record` of the ``meta/...`` arrays of a model file's ``data``."""
    return Record(Prefixed(data, META), source, META)


def _metadata(rec: Record) -> dict[str, Any]:
    """The metadata arrays of a model file (:func:`_meta_record`): strings as ``str`` or
    lists of them, scalars as floats; the known ones checked (dtype, shape, finite values,
    positive radii, object counts that agree)."""
    out: dict[str, Any] = {}
    for key in sorted(rec.data):
        kind, shape = _META_KINDS.get(key, ("", ()))
        if kind == "texts":
            out[key] = rec.texts(key, shape)
            if key == "object_names":  # the same names a log may have
                check_object_names(out[key], f"{rec.source}: array {rec.name(key)}",
                                   InvalidInputError)
        elif kind == "text":
            out[key] = rec.text(key)
            if key == "attribute" and not valid_attribute(out[key]):
                rec.fail(f"array {rec.name(key)} is {out[key]!r}; expected a column suffix "
                         "(letters, digits, '_', '.', '-')")
        elif kind == "number":
            out[key] = rec.number(key, positive=key == "threshold_deg")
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
