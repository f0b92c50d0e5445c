"""Declarative checks for the simulator's descriptions, with one-line errors.

The scene, the bottles, the motion and the task are pydantic dataclasses: each field declares its
type and range (``Field(gt=0, ...)``). :func:`validated` makes a pydantic ``ValidationError`` from
their constructor (and from :func:`dataclasses.replace`) an :class:`~ocgp.errors.InvalidInputError`
of one line that names the field, what was expected and what came, e.g.
``ObjectSpec.mass must be > 0; got -1.0``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import Annotated, Any, TypeVar

import numpy as np
from pydantic import BeforeValidator, ConfigDict, Field, ValidationError

from ocgp.errors import InvalidInputError, describe

__all__ = ["CONFIG", "XY", "Count", "Real", "bounded", "input_error", "validated"]

CONFIG = ConfigDict(extra="forbid", arbitrary_types_allowed=True)
"""The pydantic configuration of every simulator description: unknown fields are an error."""


def _real_number(value: object) -> float:
    """A finite real number (Python or NumPy, not bool) as a float; anything else is refused."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError("must be a real number")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError("must be finite")  # before any bound: nan > 0 is merely False
    return out


Real = Annotated[float, BeforeValidator(_real_number)]
"""A float field that takes any finite real number (NumPy scalars included), no bool or string."""


def _integer(value: object) -> object:
    """An integer (Python or NumPy, not bool) as an int; anything else is refused."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ValueError("must be an int")
    return int(value)


Count = Annotated[int, BeforeValidator(_integer)]
"""An int field that takes Python and NumPy integers but no bool, float or string."""



def bounded(
    description: str, *, gt: float | None = None, ge: float | None = None
) -> Any:
    """A finite number's ``Field``: its description and bounds (``> gt``, ``>= ge``)."""
    return Field(gt=gt, ge=ge, allow_inf_nan=False, description=description)


def _xy(value: object) -> tuple[float, float]:
    """A finite point ``(x, y)`` from any array-like of shape ``(2,)``."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("must be a point (x, y) in metres") from None
    if arr.shape != (2,):
        raise ValueError(f"must have shape (2,) as (x, y), not {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("must be finite")
    return (float(arr[0]), float(arr[1]))


XY = Annotated[tuple[float, float], BeforeValidator(_xy)]
"""A finite point ``(x, y)`` (m), given as any array-like of shape ``(2,)``."""

_BOUNDS = {
    "greater_than": ("gt", ">"),
    "greater_than_equal": ("ge", ">="),
    "less_than": ("lt", "<"),
    "less_than_equal": ("le", "<="),
}
_KINDS = {
    "finite_number": "must be finite",
    "bool_type": "must be a bool",
    "bool_parsing": "must be a bool",
    "int_type": "must be an int",
    "int_from_float": "must be an int",
    "int_parsing": "must be an int",
    "string_type": "must be a string",
    "string_too_short": "must be a non-empty string",
    "tuple_type": "must be a sequence",
    "missing": "is required",
    "missing_argument": "is required",
}


def _where(owner: str, loc: tuple[str | int, ...], names: list[str]) -> str:
    """``Owner.field[0].sub`` from pydantic's error location (positional indices named)."""
    text = owner
    for k, part in enumerate(loc):
        if isinstance(part, int):
            if k == 0 and part < len(names):
                text += f".{names[part]}"
            else:
                text += f"[{part}]"
        else:
            text += f".{part}"
    return text


def input_error(exc: ValidationError, owner: str, names: list[str]) -> InvalidInputError:
    """The first error of ``exc`` as one line: ``Owner.field must be ...; got value``.

    ``owner`` is the class name, ``names`` its fields in positional order (to name a positional
    argument). An :class:`InvalidInputError` raised by a validator is returned as it is.
    """
    err = exc.errors(include_url=False)[0]
    kind = str(err["type"])
    loc = tuple(err["loc"])
    ctx: dict[str, Any] = err.get("ctx") or {}
    given = describe(err.get("input"))
    if kind == "value_error" and isinstance(ctx.get("error"), InvalidInputError):
        return ctx["error"]
    if kind in ("unexpected_keyword_argument", "extra_forbidden"):
        return InvalidInputError(
            f"{_where(owner, loc[:-1], names)} has no field {loc[-1]!r}; expected some of {names}"
        )
    if kind == "unexpected_positional_argument":
        return InvalidInputError(
            f"{owner} takes at most {len(names)} positional arguments; got {given} as one more"
        )
    where = _where(owner, loc, names)
    if kind in _BOUNDS:
        key, op = _BOUNDS[kind]
        return InvalidInputError(f"{where} must be {op} {ctx[key]:g}; got {given}")
    if kind == "value_error":
        return InvalidInputError(f"{where} {ctx['error']}; got {given}")
    if kind == "literal_error":
        return InvalidInputError(f"{where} must be one of {ctx.get('expected')}; got {given}")
    if kind in ("dataclass_type", "dataclass_exact_type", "is_instance_of"):
        expected = ctx.get("class_name") or ctx.get("class") or "the declared type"
        return InvalidInputError(f"{where} must be an instance of {expected}; got {given}")
    what = _KINDS.get(kind, str(err["msg"]).replace("Input should", "should"))
    return InvalidInputError(f"{where} {what}; got {given}")


T = TypeVar("T")


def validated(cls: type[T]) -> type[T]:
    """Class decorator for a pydantic dataclass: construction errors become one-line
    :class:`InvalidInputError` s (see :func:`input_error`); the signature stays as declared."""
    init: Callable[..., None] = cls.__init__
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]

    @functools.wraps(init)
    def __init__(self: T, *args: Any, **kwargs: Any) -> None:
        try:
            init(self, *args, **kwargs)
        except ValidationError as exc:
            raise input_error(exc, cls.__name__, names) from None

    setattr(cls, "__init__", __init__)  # noqa: B010 - mypy refuses assigning to a method
    return cls
