"""TOML spellings to Python values, before pydantic validates them.

TOML has no null, ``--set`` values are TOML literals or bare words, and a config number must
be a number: this walk over the raw data and the field types turns ``"none"`` into None
(for ``X | None`` fields that take no strings), ``"true"``/``"false"`` into booleans, the
``--set`` text back into a string for ``str`` and ``Literal`` fields (``--set name=007``),
an enum member's name into its value, and refuses what pydantic's lax mode would take but a
user never means (``true`` or ``"3"`` as a number, ``1`` as a boolean). Numbers are checked
against their bounds as written (``1e300`` for an ``int`` field of at most 1000 is out of
range, not a huge integer), and those no bound limits must still fit 64 bits (integers) or a
float. Each section refuses an unknown key before it looks at its values, so that the
nearest-key hint comes first. Types, bounds, missing keys and a class's own checks are then
pydantic's.
"""

from __future__ import annotations

import enum
import math
import sys
from collections.abc import Mapping, Sequence
from typing import Any, Literal, get_args, get_origin

from ocgp.io.config_errors import (
    Sources,
    out_of_range,
    too_large,
    unknown_key,
    wrong_length,
    wrong_type,
)
from ocgp.io.config_schema import (
    INT_LIMIT,
    NONE_WORDS,
    bounds_of,
    config_fields,
    fixed_length,
    is_config_class,
    is_union,
    sequence_item_types,
    strip_annotated,
    strip_optional,
)

__all__ = ["prepare"]

_TESTS = {">=": lambda v, b: v >= b, ">": lambda v, b: v > b,
          "<=": lambda v, b: v <= b, "<": lambda v, b: v < b}


def prepare(cls: type, data: Any, sources: Sources) -> Any:
    """``data`` (raw, TOML-shaped) for config class ``cls``, spellings turned into values;
    raises :class:`~ocgp.errors.ConfigError` for what must not reach pydantic."""
    return _Walk(cls, sources).section(cls, data, "")


class _Walk:
    """One walk over the raw data of config class ``root``."""

    def __init__(self, root: type, sources: Sources) -> None:
        self.root = root
        self.sources = sources

    def section(self, cls: type, data: Any, prefix: str) -> Any:
        if not isinstance(data, Mapping):
            return data  # pydantic says it should be a table
        fields = config_fields(cls)
        for name, value in data.items():
            if name not in fields:
                raise unknown_key(self.sources, self.root, cls, prefix, str(name), value)
        return {name: self.value(value, fields[name].annotation,
                                 bounds_of(fields[name].metadata), prefix + name)
                for name, value in data.items()}

    def value(self, value: Any, tp: Any, bounds: list[tuple[str, Any]], key: str,
              whole: tuple[str, Any] | None = None) -> Any:
        """One value for annotation ``tp``; ``whole`` is ``(key, value)`` of the list or
        tuple field it is an item of, for 'every item' range messages."""
        tp, outer = strip_annotated(tp)
        tp, allows_none = strip_optional(tp)
        tp, inner = strip_annotated(tp)
        bounds = bounds + outer + inner
        if allows_none and (value is None or (isinstance(value, str)
                                              and value.strip().lower() in NONE_WORDS
                                              and not _takes_str(tp))):
            return None
        if is_union(tp):
            return value  # several types: pydantic picks
        if is_config_class(tp):
            return self.section(tp, value, key + ".")
        text = self.sources.override_text(key)
        if get_origin(tp) is Literal:
            choices = get_args(tp)
            chosen = any(type(c) is type(value) and c == value for c in choices)
            return text if text is not None and not chosen and text in choices else value
        if tp is str:
            return text if text is not None and not isinstance(value, str) else value
        if tp is bool:
            if isinstance(value, str) and value.strip().lower() in ("true", "false"):
                return value.strip().lower() == "true"
            if not isinstance(value, bool):
                raise wrong_type(self.sources, key, value, tp)
            return value
        if tp in (int, float):
            _check_number(value, tp, bounds, key, whole, self.sources)
            return value
        if isinstance(tp, type) and issubclass(tp, enum.Enum) and isinstance(value, str):
            by_name = {m.name: m.value for m in tp}
            values = {m.value for m in tp}
            return by_name[value] if value in by_name and value not in values else value
        return self.container(value, tp, key)

    def container(self, value: Any, tp: Any, key: str) -> Any:
        """A list, tuple or table value: its items walked."""
        items = sequence_item_types(tp)
        if items and isinstance(value, (list, tuple)):
            length = fixed_length(tp)
            if length is not None and len(value) != length:
                raise wrong_length(self.sources, key, value, tp)
            return [self.value(v, items[i] if length else items[0], [], f"{key}.{i}",
                               (key, value)) for i, v in enumerate(value)]
        if get_origin(tp) in (dict, Mapping) and isinstance(value, Mapping):
            inner = get_args(tp)[-1] if get_args(tp) else Any
            return {k: self.value(v, inner, [], f"{key}.{k}") for k, v in value.items()}
        return value


def _takes_str(tp: Any) -> bool:
    return tp is str or (is_union(tp) and str in get_args(tp))


def _check_number(value: Any, tp: type, bounds: Sequence[tuple[str, Any]], key: str,
                  whole: tuple[str, Any] | None, sources: Sources) -> None:
    """A number for an ``int`` or ``float`` field: not a boolean or string (nor inf/nan for
    an ``int``), inside its bounds as written, and representable."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise wrong_type(sources, key, value, tp)
    finite = isinstance(value, int) or math.isfinite(value)
    if tp is int and not finite:
        raise wrong_type(sources, key, value, tp)
    if finite and not all(_TESTS[symbol](value, bound) for symbol, bound in bounds):
        if whole is not None:
            raise out_of_range(sources, whole[0], whole[1], bounds, every_item=True)
        raise out_of_range(sources, key, value, bounds)
    if tp is int and abs(value) > INT_LIMIT:
        raise too_large(sources, key, value, integer=True)
    if tp is float and isinstance(value, int) and abs(value) > sys.float_info.max:
        raise too_large(sources, key, value, integer=False)
