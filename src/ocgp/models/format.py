"""The model-file format shared by every model's ``save`` and ``from_arrays``: one ``.npz``
of plain arrays (no pickle) with a ``kind`` and a ``format_version``.

Files written before versions existed have none; they load if they are otherwise valid. A
newer version is refused by name. A composite model stores each part under a key prefix
(``obj0/gp/...``).
"""

from __future__ import annotations

from collections.abc import Mapping

from numpy.typing import ArrayLike

from ocgp.io.npz import Prefixed, Record

__all__ = ["FORMAT_VERSION", "model_record", "part"]

FORMAT_VERSION = 1
"""Version of the model file format, saved as ``format_version``."""


def part(data: Mapping[str, ArrayLike], prefix: str) -> Mapping[str, ArrayLike]:
    """The arrays of ``data`` under ``prefix``, with the prefix taken off their keys (a view:
    an array is read from ``data`` only when asked for)."""
    return Prefixed(data, prefix)


def model_record(data: Mapping[str, ArrayLike], source: str, prefix: str, kind: str) -> Record:
    """A :class:`~ocgp.io.npz.Record` of a saved model of ``kind``, its kind and format
    version checked."""
    rec = Record(data, source, prefix)
    rec.version(FORMAT_VERSION)
    rec.text("kind", (kind,))
    return rec
