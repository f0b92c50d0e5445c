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

__all__ = ["FORMAT_VERSION", "OUTCOME_FORMAT_VERSION", "model_record", "part"]

FORMAT_VERSION = 1
"""Version of the model file format, saved as ``format_version`` by every tip-only model of a
cylinder (every model file written before outcomes and shapes: such files stay as they were)."""

OUTCOME_FORMAT_VERSION = 2
"""The version a model of several outputs, of a shape or with symmetry writes (its
``outcome``, ``shape`` and ``symmetry`` arrays): an ocgp that reads only version 1 refuses it
by name instead of taking its ``k`` outputs for a tip angle. This ocgp reads both."""


def part(data: Mapping[str, ArrayLike], prefix: str) -> Mapping[str, ArrayLike]:
    """The arrays of ``data`` under ``prefix``, with the prefix taken off their keys (a view:
    an array is read from ``data`` only when asked for)."""
    return Prefixed(data, prefix)


def model_record(data: Mapping[str, ArrayLike], source: str, prefix: str, kind: str) -> Record:
    """A :class:`~ocgp.io.npz.Record` of a saved model of ``kind``, its kind and format
    version checked."""
    rec = Record(data, source, prefix)
    rec.version(OUTCOME_FORMAT_VERSION)
    rec.text("kind", (kind,))
    return rec
