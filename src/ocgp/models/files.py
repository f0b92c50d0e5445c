"""Model files: load whichever model a ``save`` wrote, each array checked as it is read.

A missing, damaged or altered file raises one InvalidInputError naming it and what is wrong
(:func:`ocgp.io.npz.read_npz` for the archive, each model's ``from_arrays`` for its arrays);
:data:`~ocgp.models.format.FORMAT_VERSION` is the version they carry.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from numpy.typing import ArrayLike

from ocgp.io.npz import NpzArchive, Record, open_npz
from ocgp.models.composite import MultiObjectModel
from ocgp.models.full_state import FullStateModel, GatedFullStateModel
from ocgp.models.object_centric import ObjectCentricModel

__all__ = ["Model", "load_model", "model_from_arrays", "read_model_file"]

Model = MultiObjectModel | FullStateModel | ObjectCentricModel
"""Any tipping model a model file holds."""

_KINDS: dict[str, type[MultiObjectModel] | type[FullStateModel] | type[ObjectCentricModel]] = {
    "multi_object": MultiObjectModel, "full_state": FullStateModel,
    "full_state_gated": GatedFullStateModel,
    "object_centric": ObjectCentricModel}


def read_model_file(path: str | Path) -> NpzArchive:
    """The arrays of the model file at ``path`` by key, each read only when it is used, with
    the checks of :func:`ocgp.io.npz.open_npz` (missing, not an archive, truncated, corrupt,
    pickled, too large), so that arrays a model does not use are never decompressed."""
    return open_npz(path, "an ocgp model file", "re-create it with ocgp fit")


def model_from_arrays(data: Mapping[str, ArrayLike], source: str = "arrays") -> Model:
    """The model saved in ``data`` (the arrays of a model file), of whichever kind it is."""
    rec = Record(data, source)
    if "kind" not in rec:
        rec.fail("no array 'kind'; not an ocgp model file (expected the .npz written by "
                 "ocgp fit or a model's save)")
    return _KINDS[rec.text("kind", tuple(_KINDS))].from_arrays(data, source)


def load_model(path: str | Path) -> Model:
    """Load any model written by a ``save`` method (``.npz``, no pickle).

    A missing, damaged or altered file raises one InvalidInputError naming it and what is
    wrong: not an archive, truncated or corrupt, pickled, a missing key, a wrong dtype or
    shape, NaN or inf, an unknown format version, or a GP whose factor does not fit its data.
    """
    return model_from_arrays(read_model_file(path), str(path))
