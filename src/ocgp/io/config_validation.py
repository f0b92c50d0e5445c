"""pydantic's ``ValidationError`` as one config error line, so its report never reaches a user.

The first error (an unknown key first) is placed by its ``loc`` in the config class (dotted
key, annotation, bounds, the list an item is of) and worded as the loader words its own
checks (:mod:`ocgp.io.config_errors`), showing the value as the user wrote it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, get_args, get_origin

from pydantic import ValidationError
from pydantic_core import ArgsKwargs, ErrorDetails

from ocgp.errors import ConfigError
from ocgp.io.config_errors import (
    Sources,
    fmt,
    invalid_section,
    missing_key,
    not_a_choice,
    not_a_table,
    out_of_range,
    unknown_key,
    wrong_length,
    wrong_type,
)
from ocgp.io.config_schema import (
    BOUND_SYMBOLS,
    MISSING,
    bounds_of,
    config_fields,
    fixed_length,
    is_config_class,
    sequence_item_types,
    strip_annotated,
    strip_optional,
)

__all__ = ["construction_error", "from_validation_error"]

_RANGE_ERRORS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}
_TABLE_ERRORS = {"dataclass_type", "dataclass_exact_type", "dataclass_args_type"}
_UNKNOWN_ERRORS = {"unexpected_keyword_argument", "extra_forbidden"}


class _Place:
    """Where a pydantic error ``loc`` points: the dotted key as far as it names real keys,
    the annotation there, the bounds that apply, and the list/tuple field an item is of."""

    def __init__(self, root: type, loc: tuple[int | str, ...]) -> None:
        self.parts: list[str] = []
        self.tp: Any = root
        self.bounds: list[tuple[str, Any]] = []
        self.item_of: str | None = None
        self.owner: type = root
        self.rest = loc
        for i, part in enumerate(loc):
            base, _ = strip_optional(strip_annotated(self.tp)[0])
            base, _ = strip_annotated(base)
            if is_config_class(base) and isinstance(part, str):
                fields = config_fields(base)
                self.owner = base
                if part not in fields:
                    break
                self.tp, self.bounds = fields[part].annotation, bounds_of(fields[part].metadata)
                self.item_of = None
            elif isinstance(part, int) and sequence_item_types(base):
                items = sequence_item_types(base)
                item = items[part] if fixed_length(base) and part < len(items) else items[0]
                self.item_of = self.key
                self.tp, self.bounds = item, strip_annotated(item)[1]
            elif get_origin(base) in (dict, Mapping) and isinstance(part, str):
                self.tp, self.bounds, self.item_of = get_args(base)[-1], [], None
            else:
                break
            self.parts.append(str(part))
            self.rest = loc[i + 1:]

    @property
    def key(self) -> str:
        return ".".join(self.parts)

    @property
    def base(self) -> Any:
        """The annotation with ``Annotated`` and a single ``| None`` taken off."""
        base, _ = strip_optional(strip_annotated(self.tp)[0])
        return strip_annotated(base)[0]


def _raw_at(data: Any, parts: Sequence[str]) -> Any:
    """The raw value at dotted ``parts`` of ``data`` (dicts and lists), or MISSING."""
    node = data
    for part in parts:
        if isinstance(node, Mapping) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return MISSING
    return node


def from_validation_error(exc: ValidationError, root: type, data: Any,
                          sources: Sources) -> ConfigError:
    """The first error of ``exc`` (unknown keys first) as one line; ``data`` is the raw
    input, for showing values as they were written."""
    errors = exc.errors()
    errors.sort(key=lambda e: e["type"] not in _UNKNOWN_ERRORS)
    return _one(errors[0], root, data, sources)


def _one(err: ErrorDetails, root: type, data: Any, sources: Sources) -> ConfigError:
    kind, place = err["type"], _Place(root, tuple(err["loc"]))
    key = place.key
    raw = _raw_at(data, place.parts)
    value = err["input"] if raw is MISSING else raw
    ctx = err.get("ctx") or {}
    if kind in _UNKNOWN_ERRORS and place.rest:
        name = str(place.rest[0])
        raw = _raw_at(data, [*place.parts, name])
        return unknown_key(sources, root, place.owner, key + "." if key else "", name,
                           err["input"] if raw is MISSING else raw)
    if kind in ("missing_argument", "missing"):
        if place.item_of is not None:  # a tuple with too few items
            whole = _raw_at(data, place.item_of.split("."))
            parent = _Place(root, tuple(err["loc"])[:-1])
            if whole is not MISSING:
                return wrong_length(sources, place.item_of, whole, parent.tp)
        return missing_key(sources, key)
    if kind in _RANGE_ERRORS:
        bounds = place.bounds or [(s, ctx[n]) for n, s in BOUND_SYMBOLS if n in ctx]
        if place.item_of is not None:
            whole = _raw_at(data, place.item_of.split("."))
            if whole is not MISSING:
                return out_of_range(sources, place.item_of, whole, bounds, every_item=True)
        return out_of_range(sources, key, value, bounds)
    if kind == "finite_number":
        return sources.error(key, f"key '{key}' = {sources.shown(value, key)} is not a finite "
                                  "number")
    if kind in ("too_long", "too_short"):
        return wrong_length(sources, key, value, place.tp)
    if kind in ("literal_error", "enum"):
        return not_a_choice(sources, key, value, place.base)
    if kind in _TABLE_ERRORS and is_config_class(place.base):
        return not_a_table(sources, key, value, place.base)
    if kind in ("value_error", "assertion_error"):
        cause = ctx.get("error")
        message = " ".join(str(cause if cause is not None else err["msg"]).split())  # one line
        if is_config_class(place.base) and not place.rest:
            return invalid_section(sources, key, message)
        return sources.error(key, f"key '{key}' = {fmt(value)}: {message}")
    if kind.endswith(("_type", "_parsing", "_parsing_size")) or kind == "int_from_float":
        return wrong_type(sources, key, value, place.base)
    shown = "" if isinstance(value, ArgsKwargs) else f" = {fmt(value)}"
    return sources.error(key, f"key '{key}'{shown}: {' '.join(err['msg'].split()) or kind}")


def construction_error(cls: type, exc: ValidationError) -> ConfigError:
    """An error of a direct construction ``cls(...)`` (or ``dataclasses.replace``) as one
    line, labelled with the class name."""
    return from_validation_error(exc, cls, MISSING, Sources(None, 0, default_label=cls.__name__))
