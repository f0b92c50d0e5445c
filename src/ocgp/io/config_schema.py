"""Reading a config declaration back: its fields, defaults, bounds, units and types.

The loader, the error messages and the help text of :mod:`ocgp.io.config` see a config
class only through these functions, so what :func:`~ocgp.io.config_declare.setting`
stores (pydantic ``FieldInfo``: annotated-types bounds, ``description``, the unit in
``json_schema_extra``) is read in one place.
"""

from __future__ import annotations

import dataclasses
import enum
import types
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types
import pydantic.dataclasses
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

__all__ = [
    "BOUND_SYMBOLS",
    "BOUND_TYPES",
    "INT_LIMIT",
    "MISSING",
    "NONE_WORDS",
    "bounds_of",
    "config_fields",
    "field_bounds",
    "field_default",
    "field_help",
    "field_unit",
    "is_choice",
    "is_config_class",
    "sequence_item_types",
    "strip_optional",
]

#: Marks a field without a default (the same object as :data:`dataclasses.MISSING`).
MISSING: Any = dataclasses.MISSING

#: Largest magnitude of an ``int`` field's value (64-bit, what numpy and the simulator take);
#: a field's own bounds are checked first and are usually much tighter.
INT_LIMIT = 2**63 - 1

#: Strings that mean "no value" for an ``X | None`` field (TOML has no null).
NONE_WORDS = ("none", "null")

#: Bound names of ``setting`` and how messages and help show them, in display order.
BOUND_SYMBOLS = (("ge", ">="), ("gt", ">"), ("le", "<="), ("lt", "<"))

#: The annotated-types classes pydantic stores those bounds as.
BOUND_TYPES = (annotated_types.Ge, annotated_types.Gt, annotated_types.Le, annotated_types.Lt)


def is_config_class(tp: object) -> bool:
    """``tp`` is a class declared as a config (a pydantic dataclass type)."""
    return isinstance(tp, type) and pydantic.dataclasses.is_pydantic_dataclass(tp)


def config_fields(cls: type) -> dict[str, FieldInfo]:
    """The init fields of config class ``cls`` in declaration order (parents first), with
    their annotations resolved. Raises ``TypeError`` for any other class."""
    if not is_config_class(cls):
        raise TypeError(f"expected a config class (declared with @config_class), got {cls!r}")
    if not getattr(cls, "__pydantic_complete__", True):
        pydantic.dataclasses.rebuild_dataclass(cls)
    fields: dict[str, FieldInfo] = cls.__pydantic_fields__  # type: ignore[attr-defined]
    return {name: info for name, info in fields.items() if info.init is not False}


def field_default(info: FieldInfo) -> Any:
    """The field's default value (a fresh one from its factory), or :data:`MISSING`."""
    if info.default_factory is not None:
        return info.default_factory()  # type: ignore[call-arg]
    if info.default is PydanticUndefined:
        return MISSING
    return info.default


def field_unit(info: FieldInfo) -> str:
    """The ``unit`` given to ``setting``, or ``""``."""
    extra = info.json_schema_extra
    return str(extra.get("unit", "")) if isinstance(extra, dict) else ""


def field_help(info: FieldInfo) -> str:
    """The ``help`` given to ``setting`` (pydantic's ``description``), or ``""``."""
    return info.description or ""


def field_bounds(info: FieldInfo) -> tuple[list[tuple[str, Any]], bool]:
    """``([(symbol, bound), ...], every_item)`` of a field: its own bounds, or those of the
    items of a list/tuple field (then ``every_item`` is True)."""
    own = bounds_of(info.metadata)
    if own:
        return own, False
    for item in sequence_item_types(info.annotation):
        if get_origin(item) is Annotated:
            found = bounds_of(get_args(item)[1:])
            if found:
                return found, True
    return [], False


def bounds_of(metadata: Any) -> list[tuple[str, Any]]:
    """``[(symbol, bound), ...]`` of the annotated-types bounds among ``metadata``."""
    values: dict[str, Any] = {}
    for m in metadata:
        if isinstance(m, BOUND_TYPES):
            for name, _ in BOUND_SYMBOLS:
                if hasattr(m, name):
                    values[name] = getattr(m, name)
    return [(symbol, values[name]) for name, symbol in BOUND_SYMBOLS if name in values]


def strip_annotated(tp: Any) -> tuple[Any, list[tuple[str, Any]]]:
    """``(X, bounds)`` for ``Annotated[X, ...]``, ``(tp, [])`` for anything else."""
    if get_origin(tp) is Annotated:
        args = get_args(tp)
        return args[0], bounds_of(args[1:])
    return tp, []


def strip_optional(tp: Any) -> tuple[Any, bool]:
    """``(X, True)`` for ``X | None``, ``(tp, False)`` for anything else; several
    non-None members stay a union."""
    if get_origin(tp) in (Union, types.UnionType):
        args = get_args(tp)
        members = tuple(a for a in args if a is not type(None))
        if len(members) < len(args):
            if len(members) == 1:
                return members[0], True
            return Union[members], True  # noqa: UP007 - built from a tuple
    return tp, False


def is_union(tp: Any) -> bool:
    """``tp`` is a union of several types (after :func:`strip_optional`)."""
    return get_origin(tp) in (Union, types.UnionType)


def sequence_item_types(tp: Any) -> list[Any]:
    """The item annotations of a list/tuple type (``X | None`` looked through), else ``[]``;
    ``tuple[X, ...]`` and ``list[X]`` give ``[X]``."""
    tp, _ = strip_optional(tp)
    origin, args = get_origin(tp), get_args(tp)
    if origin is list and args:
        return [args[0]]
    if origin is tuple and args:
        return [args[0]] if args[-1] is Ellipsis else list(args)
    return []


def fixed_length(tp: Any) -> int | None:
    """The number of items of a fixed-length ``tuple[X, Y, ...]``, else None."""
    args = get_args(tp)
    if get_origin(tp) is tuple and args and args[-1] is not Ellipsis:
        return len(args)
    return None


def is_choice(tp: Any) -> bool:
    """``tp`` is a ``Literal[...]`` or an enum: a value must be one of a few."""
    return get_origin(tp) is Literal or (isinstance(tp, type) and issubclass(tp, enum.Enum))
