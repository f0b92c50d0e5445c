"""How a config class is declared: :func:`config_class` and :func:`setting`.

A config class is a pydantic dataclass: a real dataclass (attribute access,
``dataclasses.replace``, nesting, inheritance) that pydantic checks on construction, with
unknown keys refused and inf/nan never taken as numbers. :func:`setting` declares a field's
default, bounds, unit and help in one place; bounds on a ``list`` or ``tuple`` field apply to
every item. Checks of several fields are pydantic ``model_validator(mode="after")`` methods
(or ``__post_init__``) raising ``ValueError``.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import sys
from collections.abc import Callable
from typing import Annotated, Any, TypeVar, cast, dataclass_transform, get_args, get_origin

import pydantic.dataclasses
from pydantic import ConfigDict, Field, ValidationError
from pydantic.fields import FieldInfo

from ocgp.io.config_schema import BOUND_TYPES, MISSING, strip_optional
from ocgp.io.config_validation import construction_error

__all__ = ["CONFIG_DICT", "config_aliases", "config_class", "setting"]

T = TypeVar("T")

#: What every config class shares: unknown keys are errors, inf and nan are never numbers.
CONFIG_DICT = ConfigDict(extra="forbid", allow_inf_nan=False)


def setting(
    *,
    default: Any = MISSING,
    default_factory: Callable[[], Any] | None = None,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    unit: str = "",
    help: str = "",
) -> Any:
    """One config field: its default (or ``default_factory`` for lists and sections), its
    bounds (``ge``/``le`` inclusive, ``gt``/``lt`` exclusive; on a list or tuple, of every
    item), its ``unit`` and a one-line ``help`` for ``--help``. Keyword-only, so that type
    checkers see the default."""
    if default is not MISSING and default_factory is not None:
        raise TypeError("setting() takes default or default_factory, not both")
    kwargs: dict[str, Any] = {
        k: v for k, v in (("ge", ge), ("gt", gt), ("le", le), ("lt", lt)) if v is not None}
    if default_factory is not None:
        kwargs["default_factory"] = default_factory
    elif default is not MISSING:
        kwargs["default"] = default
    return Field(description=help or None, json_schema_extra={"unit": unit} if unit else None,
                 **kwargs)


@dataclass_transform(field_specifiers=(dataclasses.field, Field, setting))
def config_class(cls: type[T] | None = None, /, *, frozen: bool = False,
                 aliases: dict[str, str] | None = None) -> Any:
    """Class decorator: ``cls`` becomes a config class (see the module docstring);
    ``@config_class(frozen=True)`` makes an immutable one. A failed direct construction
    (``Cfg(beta=-1)``, ``dataclasses.replace``) raises one :class:`~ocgp.errors.ConfigError`
    line naming the class, the key and the value, never pydantic's report.

    ``aliases`` maps other names of top-level keys to the fields they stand for
    (``{"gp": "model"}``: ``--set gp.kind=sparse`` and a ``[gp]`` table mean ``model``), read
    by :func:`~ocgp.io.config.load_config`; what is written back uses the field's name."""
    def wrap(target: type[T]) -> type[T]:
        # A subclass keeps its bases' aliases and may add its own.
        names = {**getattr(target, "__config_aliases__", {}), **(aliases or {})}
        _move_item_bounds(target)
        made = pydantic.dataclasses.dataclass(target, config=CONFIG_DICT, frozen=frozen)
        _wrap_init(made)
        fields = {f.name for f in dataclasses.fields(made)}
        for alias, field in names.items():
            if field not in fields or alias in fields:
                raise TypeError(f"{target.__name__}: alias {alias!r} -> {field!r} must name a "
                                "field by a name that is not one")
        made.__config_aliases__ = names  # type: ignore[attr-defined]
        return cast("type[T]", made)

    return wrap if cls is None else wrap(cls)


def config_aliases(cls: type) -> dict[str, str]:
    """The ``aliases`` a config class was declared with (alias -> field name; empty if none)."""
    found: dict[str, str] = getattr(cls, "__config_aliases__", {})
    return dict(found)


def _wrap_init(cls: type) -> None:
    init = vars(cls)["__init__"]

    @functools.wraps(init)
    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
        try:
            init(self, *args, **kwargs)
        except ValidationError as exc:
            raise construction_error(type(self), exc) from None

    cls.__init__ = __init__  # type: ignore[misc]


def _move_item_bounds(cls: type) -> None:
    """Bounds given to a ``list``/``tuple`` field become bounds of its items (pydantic would
    apply them to the sequence itself, which it cannot compare with a number)."""
    annotations = cls.__dict__.get("__annotations__", {})
    for name, annotation in list(annotations.items()):
        info = cls.__dict__.get(name)
        if not isinstance(info, FieldInfo):
            continue
        bounds = [m for m in info.metadata if isinstance(m, BOUND_TYPES)]
        if not bounds:
            continue
        bounded = _with_item_bounds(_evaluate(annotation, cls), bounds)
        if bounded is None:
            continue
        annotations[name] = bounded
        stripped = copy.copy(info)
        stripped.metadata = [m for m in info.metadata if not isinstance(m, BOUND_TYPES)]
        setattr(cls, name, stripped)


def _evaluate(annotation: Any, cls: type) -> Any:
    """A field annotation as a type (annotations are text under ``from __future__ import
    annotations``); None when it names something the class's module does not define."""
    if not isinstance(annotation, str):
        return annotation
    module = sys.modules.get(cls.__module__)
    namespace = dict(vars(module)) if module is not None else {}
    try:
        return eval(annotation, namespace, dict(vars(cls)))
    except Exception:
        return None


def _with_item_bounds(tp: Any, bounds: list[Any]) -> Any:
    """``tp`` with ``bounds`` on every item when it is a list or tuple (or one of them
    ``| None``); None when it is not a sequence."""
    inner, allows_none = strip_optional(tp)
    if allows_none:
        bounded = _with_item_bounds(inner, bounds)
        return None if bounded is None else bounded | None
    origin, args = get_origin(tp), get_args(tp)
    if origin is list and len(args) == 1:
        return list[Annotated[args[0], *bounds]]  # type: ignore[valid-type]
    if origin is tuple and args:
        if args[-1] is Ellipsis:
            return tuple[Annotated[args[0], *bounds], ...]  # type: ignore[valid-type]
        items = tuple(Annotated[a, *bounds] for a in args)
        return tuple[items]  # type: ignore[valid-type]
    return None
