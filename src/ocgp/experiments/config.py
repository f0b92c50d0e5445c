"""Dataclass configs with TOML in and out, ``--set key=value`` overrides, and clear errors.

An experiment declares its options as a (possibly nested) dataclass; this module turns a TOML
file plus command-line overrides into an instance of it, checks every value, and writes the
resolved instance back as TOML so that ``--config <run>/config.toml`` reproduces the run.

Declaring options::

    @dataclass
    class PlannerConfig:
        beta: float = field(default=2.0, metadata={"min": 0, "help": "confidence scale"})
        threshold_deg: float = field(default=20.0, metadata={"gt": 0, "lt": 90, "unit": "deg"})

    @dataclass
    class PlanningConfig:
        seed: int = 0
        planner: PlannerConfig = field(default_factory=PlannerConfig)

    cfg = load_config(PlanningConfig, "exp.toml", ["planner.beta=2.5", "seed=3"])

Supported field types: ``int`` (an integral float such as ``1e3`` is accepted; at most
:data:`INT_LIMIT` in magnitude), ``float`` (an int is accepted; inf and nan never are),
``bool``, ``str``, ``pathlib.Path``, ``Literal[...]`` choices, enums, ``X | None`` (written
``"none"`` in TOML, which has no null), ``list[X]``, ``tuple[X, ...]``, fixed-length
``tuple[X, Y]``, ``dict[str, X]``, nested dataclasses (TOML tables) and lists of dataclasses
(TOML arrays of tables). Field metadata may hold ``min``/``max`` (inclusive), ``gt``/``lt``
(exclusive) bounds, applied to every item of a list, plus ``help`` and ``unit`` for
:func:`config_help`; the bounds are checked on the value as written, too (``1e300`` given to
an ``int`` field with ``max`` 1000 is out of range, not a huge integer). A dataclass may
define ``validate(self)`` raising ``ValueError`` for checks that involve several fields; it
runs after the fields are checked.

Every error is a :class:`~ocgp.errors.ConfigError` whose one-line message names where the
value came from (the file, or ``--set``), the dotted key and the value.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import enum
import inspect
import json
import math
import re
import tomllib
import types
import typing
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path, PurePath
from typing import Any, Literal, TypeVar, Union, get_args, get_origin

from ocgp.errors import ConfigError, describe

__all__ = [
    "add_config_arguments",
    "config_from_args",
    "config_help",
    "config_to_dict",
    "config_to_toml",
    "dump_config",
    "format_config_help",
    "load_config",
    "parse_override",
]

T = TypeVar("T")

#: Strings that mean "no value" for an ``X | None`` field (TOML has no null).
NONE_WORDS = ("none", "null")
#: Largest magnitude of an ``int`` field's value (64-bit, what numpy and the simulator take);
#: a field's own ``max`` / ``min`` bounds are checked first and are usually much tighter.
INT_LIMIT = 2**63 - 1
_DEFAULTS_LABEL = "defaults"
_OVERRIDE_LABEL = "--set"


# --------------------------------------------------------------------------------------------
# formatting helpers


def _fmt(value: object) -> str:
    """A value as it would be written in TOML (``-1``, ``0.5``, ``"text"``, ``[1, 2]``)."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        text = json.dumps(value, ensure_ascii=False)
        return text if len(text) <= 80 else text[:76] + '..."'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        if value.bit_length() > 256:  # no thousand-digit numbers in a one-line message
            return f"{'-' if value < 0 else ''}an integer of {_digits(value)} digits"
        return str(value)
    if isinstance(value, PurePath):
        return _fmt(str(value))
    if isinstance(value, enum.Enum):
        return _fmt(value.value)
    if isinstance(value, (list, tuple)):
        text = "[" + ", ".join(_fmt(v) for v in value) + "]"
        return text if len(text) <= 80 else text[:77] + "..."
    if isinstance(value, Mapping):
        text = "{ " + ", ".join(f"{k} = {_fmt(v)}" for k, v in value.items()) + " }"
        return text if len(text) <= 80 else text[:77] + "..."
    return describe(value)


def _digits(value: int) -> str:
    """The number of decimal digits of ``value`` (approximate beyond ~4300 digits, where
    Python refuses ``str(int)``)."""
    try:
        return str(len(str(abs(value))))
    except ValueError:
        return f"about {int(abs(value).bit_length() * math.log10(2)) + 1}"


def _type_name(tp: Any) -> str:
    """A reader's name for a field type, used in 'expected ...' messages."""
    origin, args = get_origin(tp), get_args(tp)
    if tp is bool:
        return "true or false"
    if tp is int:
        return "an integer"
    if tp is float:
        return "a number"
    if tp is str:
        return "a string"
    if isinstance(tp, type) and issubclass(tp, PurePath):
        return "a path string"
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return "one of " + ", ".join(_fmt(m.value) for m in tp)
    if dataclasses.is_dataclass(tp):
        return f"a table of {tp.__name__} keys"
    if origin is Literal:
        return "one of " + ", ".join(_fmt(a) for a in args)
    if origin in (Union, types.UnionType):
        names = [_type_name(a) for a in args if a is not type(None)]
        if type(None) in args:
            names.append("none")
        return " or ".join(names)
    if origin in (list, tuple, Sequence):
        if origin is tuple and args and args[-1] is not Ellipsis:
            return f"a list of {len(args)} items ({', '.join(_type_name(a) for a in args)})"
        inner = _type_name(args[0]) if args else "values"
        return f"a list of {_plural(inner)}"
    if origin in (dict, Mapping):
        inner = _type_name(args[1]) if len(args) == 2 else "values"
        return f"a table of {_plural(inner)}"
    return getattr(tp, "__name__", str(tp))


def _plural(name: str) -> str:
    for article in ("an ", "a "):
        if name.startswith(article):
            return name[len(article) :] + "s"
    return name


def _type_hints(cls: type) -> dict[str, Any]:
    try:
        return typing.get_type_hints(cls)
    except Exception as exc:  # a forward reference the module cannot resolve
        raise TypeError(f"cannot resolve the field types of {cls.__name__}: {exc}") from exc


def _require_dataclass_type(cls: object) -> None:
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise TypeError(f"expected a dataclass type, got {describe(cls)}")


# --------------------------------------------------------------------------------------------
# where each value came from


class _Context:
    """Tracks, per dotted key, whether a value came from the file, ``--set`` or the defaults."""

    def __init__(self, path: str | None, n_overrides: int) -> None:
        self.path = path
        self.n_overrides = n_overrides
        self.sources: dict[str, str] = {}
        self.raw_text: dict[str, str] = {}

    def record_file(self, data: Mapping[str, Any], prefix: str = "") -> None:
        for name, value in data.items():
            key = prefix + str(name)
            self.sources[key] = str(self.path)
            if isinstance(value, Mapping):
                self.record_file(value, key + ".")
            elif isinstance(value, list):
                for i, item in enumerate(value):
                    if isinstance(item, Mapping):
                        self.record_file(item, f"{key}.{i}.")

    def record_override(self, key: str, text: str) -> None:
        for k in [k for k in self.sources if k.startswith(key + ".")]:
            del self.sources[k]
        for k in [k for k in self.raw_text if k.startswith(key + ".")]:
            del self.raw_text[k]
        self.sources[key] = _OVERRIDE_LABEL
        self.raw_text[key] = text

    def label(self, key: str) -> str:
        """Where the value at ``key`` came from: the longest recorded prefix wins."""
        parts = key.split(".")
        for i in range(len(parts), 0, -1):
            label = self.sources.get(".".join(parts[:i]))
            if label is not None:
                return label
        for k, label in self.sources.items():  # a section created by `--set a.b=...`
            if k.startswith(key + "."):
                return label
        return _DEFAULTS_LABEL

    def overall_label(self) -> str:
        """Label for checks that involve several keys (``validate()``)."""
        if self.path is not None and self.n_overrides:
            return f"{self.path} (with {_OVERRIDE_LABEL} overrides)"
        if self.path is not None:
            return str(self.path)
        return _OVERRIDE_LABEL if self.n_overrides else "config"

    def error(self, key: str, message: str) -> ConfigError:
        return ConfigError(f"{self.label(key)}: {message}")


# --------------------------------------------------------------------------------------------
# raw (TOML-shaped) data


def _to_raw(value: Any) -> Any:
    """Python config values -> plain dict/list/scalar data (None kept, tuples become lists)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _to_raw(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): _to_raw(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_raw(v) for v in value]
    if isinstance(value, PurePath):
        return str(value)
    if isinstance(value, enum.Enum):
        return value.value
    if hasattr(value, "item") and hasattr(value, "dtype"):  # numpy scalar
        return value.item()
    return value


def _field_default(f: dataclasses.Field) -> Any:
    """The field's default value, or ``dataclasses.MISSING`` when it has none."""
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def _defaults_raw(cls: type) -> dict[str, Any]:
    """Raw data of the defaults of ``cls``; a nested dataclass field without a default
    contributes its own defaults, so nested sections need not spell out ``default_factory``."""
    hints = _type_hints(cls)
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        default = _field_default(f)
        if default is not dataclasses.MISSING:
            out[f.name] = _to_raw(default)
        elif dataclasses.is_dataclass(hints.get(f.name)):
            out[f.name] = _defaults_raw(hints[f.name])
    return out


def _deep_merge(base: dict[str, Any], update: Mapping[str, Any]) -> None:
    """Merge ``update`` into ``base``: tables merge key by key, everything else is replaced."""
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(base.get(key), dict):
            _deep_merge(base[key], value)
        else:
            base[key] = _copy_raw(value)


def _copy_raw(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _copy_raw(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy_raw(v) for v in value]
    return value


def _read_toml(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config file '{path}' not found") from None
    except IsADirectoryError:
        raise ConfigError(f"config file '{path}' is a directory, not a TOML file") from None
    except PermissionError:
        raise ConfigError(f"config file '{path}' cannot be read (permission denied)") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not valid UTF-8 ({exc.reason})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    except ValueError:  # an integer literal beyond Python's int-from-text digit limit
        raise ConfigError(f"{path}: not valid TOML: it holds an integer with thousands of "
                          "digits (far beyond any option's range)") from None


def parse_override(item: str) -> tuple[str, Any, str]:
    """Split ``"key=value"`` into ``(key, parsed value, value text)``.

    The value is read as a TOML literal, so ``true``, ``0.5``, ``"text"`` and ``[1, 2]`` keep
    their types; anything that is not a TOML literal (a bare word) is taken as a string.
    """
    if not isinstance(item, str) or "=" not in item:
        raise ConfigError(
            f"{_OVERRIDE_LABEL}: override {_fmt(item)} is not of the form key=value "
            "(e.g. --set planner.beta=2.5)"
        )
    key, text = item.split("=", 1)
    key, text = key.strip(), text.strip()
    parts = key.split(".")
    if not key or any(not p.strip() for p in parts):
        raise ConfigError(
            f"{_OVERRIDE_LABEL}: override {_fmt(item)} has an empty key part "
            "(use dotted keys like planner.beta)"
        )
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    except ValueError:  # an integer literal beyond Python's int-from-text digit limit
        raise ConfigError(
            f"{_OVERRIDE_LABEL}: key '{key.strip()}' = {_fmt(text)}: an integer of "
            f"{len(text)} digits is far beyond any option's range") from None
    return ".".join(p.strip() for p in parts), value, text


def _set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``data[a][b]...`` for ``key = "a.b..."``; integer parts index into lists."""
    parts = key.split(".")
    node: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        here = ".".join(parts[: depth + 1])
        parent = ".".join(parts[:depth])
        if isinstance(node, dict):
            if last:
                node[part] = value
            else:
                if not isinstance(node.get(part), (dict, list)):
                    if part in node and node[part] is not None:
                        raise ConfigError(
                            f"{_OVERRIDE_LABEL}: key '{key}': '{here}' is a value "
                            f"({_fmt(node[part])}), not a section"
                        )
                    node[part] = {}
                node = node[part]
        elif isinstance(node, list):
            try:
                index = int(part)
            except ValueError:
                raise ConfigError(
                    f"{_OVERRIDE_LABEL}: key '{key}': '{parent}' is a list; index it with a "
                    f"number (e.g. {parent}.0), not '{part}'"
                ) from None
            if not 0 <= index < len(node):
                raise ConfigError(
                    f"{_OVERRIDE_LABEL}: key '{key}': index {index} is out of range "
                    f"('{parent}' has {len(node)} items)"
                )
            if last:
                node[index] = value
            else:
                node = node[index]
        else:  # pragma: no cover - guarded above
            raise ConfigError(f"{_OVERRIDE_LABEL}: key '{key}': '{parent}' is not a section")


# --------------------------------------------------------------------------------------------
# building and checking


def _valid_keys(cls: type, prefix: str = "") -> list[str]:
    """All dotted keys of ``cls`` (sections and leaves), for 'did you mean' suggestions."""
    hints = _type_hints(cls)
    keys: list[str] = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        key = prefix + f.name
        keys.append(key)
        sub = _dataclass_in(hints.get(f.name))
        if sub is not None:
            keys.extend(_valid_keys(sub, key + "."))
    return keys


def _dataclass_in(tp: Any) -> type | None:
    """The dataclass in ``tp`` itself or in ``tp | None``, if any."""
    if dataclasses.is_dataclass(tp):
        return tp  # type: ignore[return-value]
    if get_origin(tp) in (Union, types.UnionType):
        for a in get_args(tp):
            if dataclasses.is_dataclass(a):
                return a
    return None


def _first_leaf(key: str, value: Any) -> str:
    while isinstance(value, Mapping) and value:
        name, value = next(iter(value.items()))
        key = f"{key}.{name}"
    return key


def _unknown_key_error(
    cls: type, name: str, value: Any, prefix: str, root: type, ctx: _Context
) -> ConfigError:
    key = prefix + name
    shown = _first_leaf(key, value) if ctx.label(key) == _OVERRIDE_LABEL else key
    candidates = _valid_keys(root)
    match = difflib.get_close_matches(shown, candidates, n=1, cutoff=0.6)
    if not match and shown != key:
        match = difflib.get_close_matches(key, candidates, n=1, cutoff=0.6)
    if match:
        hint = f" (did you mean '{match[0]}'?)"
    else:
        names = [f.name for f in dataclasses.fields(cls) if f.init]
        where = f"in [{prefix[:-1]}]" if prefix else "at the top level"
        hint = f" (valid keys {where}: {', '.join(names)})"
    return ctx.error(key, f"unknown key '{shown}'{hint}")


def _build(cls: type, data: Any, prefix: str, ctx: _Context, root: type) -> Any:
    """Construct dataclass ``cls`` from raw ``data``, checking types, ranges and validate()."""
    section = prefix[:-1]
    if not isinstance(data, Mapping):
        raise ctx.error(
            section,
            f"key '{section}' = {_fmt(data)} should be a table of {cls.__name__} keys "
            f"(set them as {section}.KEY)",
        )
    hints = _type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for name in data:
        if name not in fields:
            raise _unknown_key_error(cls, str(name), data[name], prefix, root, ctx)
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        key = prefix + name
        if name not in data:
            if _field_default(f) is dataclasses.MISSING:
                label = ctx.path if ctx.path is not None else ctx.overall_label()
                raise ConfigError(f"{label}: missing required key '{key}'")
            continue
        raw = data[name]
        if _finite_numbers(raw):  # the field's bounds first: 1e300 for an int field is out
            _check_range(raw, raw, key, f.metadata, ctx)  # of its range, not a huge integer
        value = _coerce(raw, hints[name], key, ctx, root)
        _check_range(value, raw, key, f.metadata, ctx)
        kwargs[name] = value
    try:
        obj = cls(**kwargs)
    except (ValueError, TypeError) as exc:
        raise _validation_error(exc, section, ctx) from exc
    validate = getattr(obj, "validate", None)
    if callable(validate):
        try:
            validate()
        except ValueError as exc:
            raise _validation_error(exc, section, ctx) from exc
    return obj


def _validation_error(exc: Exception, section: str, ctx: _Context) -> ConfigError:
    where = f"[{section}] " if section else ""
    return ConfigError(f"{ctx.overall_label()}: {where}{exc}")


def _wrong_type(value: Any, tp: Any, key: str, ctx: _Context) -> ConfigError:
    return ctx.error(
        key, f"key '{key}' = {_fmt(value)} has the wrong type (expected {_type_name(tp)})"
    )


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _finite_numbers(value: Any) -> bool:
    """``value`` is a finite number or a non-empty list of them (ints are always finite)."""
    items = value if isinstance(value, (list, tuple)) else [value]
    return bool(items) and all(
        _is_number(v) and (isinstance(v, int) or math.isfinite(v)) for v in items)


def _shown(value: Any, key: str, ctx: _Context) -> str:
    """``value`` as the user wrote it: the ``--set`` text when it came from there."""
    text = ctx.raw_text.get(key)
    if text is not None and ctx.label(key) == _OVERRIDE_LABEL and len(text) <= 80:
        return text
    return _fmt(value)


def _coerce(value: Any, tp: Any, key: str, ctx: _Context, root: type) -> Any:
    """Check ``value`` against the annotation ``tp`` and convert it (int -> float, list ->
    tuple, str -> Path, table -> dataclass). Raises ConfigError naming ``key``."""
    origin, args = get_origin(tp), get_args(tp)
    if tp is Any or tp is object:
        return value
    if origin in (Union, types.UnionType):
        members = [a for a in args if a is not type(None)]
        allows_none = len(members) < len(args)
        if allows_none and value is None:
            return None
        if (
            allows_none
            and isinstance(value, str)
            and value.strip().lower() in NONE_WORDS
            and str not in members
        ):
            return None
        if len(members) == 1:
            return _coerce(value, members[0], key, ctx, root)
        for member in members:
            try:
                return _coerce(value, member, key, ctx, root)
            except ConfigError:
                continue
        raise _wrong_type(value, tp, key, ctx)
    if origin is Literal:
        for choice in args:
            if type(choice) is type(value) and choice == value:
                return choice
            if isinstance(choice, float) and _is_number(value) and choice == value:
                return choice
        return_text = ctx.raw_text.get(key)
        if return_text is not None and return_text in args:
            return return_text
        raise ctx.error(
            key,
            f"key '{key}' = {_fmt(value)} is not one of " + ", ".join(_fmt(a) for a in args),
        )
    if dataclasses.is_dataclass(tp):
        return _build(tp, value, key + ".", ctx, root)  # type: ignore[arg-type]
    if tp is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("true", "false"):
            return value.strip().lower() == "true"
        raise _wrong_type(value, tp, key, ctx)
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            number = value
        elif isinstance(value, float) and math.isfinite(value) and value.is_integer():
            number = int(value)
        else:
            raise _wrong_type(value, tp, key, ctx)
        if abs(number) > INT_LIMIT:
            raise ctx.error(key, f"key '{key}' = {_shown(value, key, ctx)} is too large for an "
                                 f"integer (at most {INT_LIMIT} in magnitude)")
        return number
    if tp is float:
        if _is_number(value):
            try:
                number = float(value)
            except OverflowError:  # an integer beyond the float range
                raise ctx.error(key, f"key '{key}' = {_shown(value, key, ctx)} is too large "
                                     "for a number (at most 1.8e308 in magnitude)") from None
            if not math.isfinite(number):
                raise ctx.error(key, f"key '{key}' = {_shown(value, key, ctx)} is not a finite "
                                     "number")
            return number
        raise _wrong_type(value, tp, key, ctx)
    if tp is str:
        if isinstance(value, str):
            return value
        if key in ctx.raw_text and ctx.label(key) == _OVERRIDE_LABEL:
            return ctx.raw_text[key]  # `--set name=123` means the text "123"
        raise _wrong_type(value, tp, key, ctx)
    if isinstance(tp, type) and issubclass(tp, PurePath):
        if isinstance(value, (str, PurePath)):
            return tp(value)
        raise _wrong_type(value, tp, key, ctx)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        for member in tp:
            if member.value == value or (isinstance(value, str) and member.name == value):
                return member
        raise ctx.error(key, f"key '{key}' = {_fmt(value)} is not {_type_name(tp)}")
    if origin in (list, tuple, Sequence):
        if not isinstance(value, (list, tuple)):
            raise _wrong_type(value, tp, key, ctx)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise ctx.error(
                    key,
                    f"key '{key}' = {_fmt(value)} has {len(value)} items "
                    f"(expected {_type_name(tp)})",
                )
            items = [
                _coerce(v, a, f"{key}.{i}", ctx, root)
                for i, (v, a) in enumerate(zip(value, args, strict=True))
            ]
        else:
            inner = args[0] if args else Any
            items = [_coerce(v, inner, f"{key}.{i}", ctx, root) for i, v in enumerate(value)]
        return list(items) if origin is list else tuple(items)
    if origin in (dict, Mapping):
        if not isinstance(value, Mapping):
            raise _wrong_type(value, tp, key, ctx)
        inner = args[1] if len(args) == 2 else Any
        return {str(k): _coerce(v, inner, f"{key}.{k}", ctx, root) for k, v in value.items()}
    if isinstance(tp, type):
        if isinstance(value, tp):
            return value
        raise _wrong_type(value, tp, key, ctx)
    raise TypeError(f"field '{key}' has an unsupported type annotation {tp!r}")


def _check_range(value: Any, shown: Any, key: str, meta: Mapping[str, Any], ctx: _Context) -> None:
    """Apply the ``min``/``max``/``gt``/``lt`` metadata bounds to a number or every item of a
    list of numbers (NaN is always out of range when a bound is set); ``shown`` is the value
    as it was written, for the message."""
    bounds = [(name, meta[name]) for name in ("min", "gt", "max", "lt") if name in meta]
    if not bounds or value is None:
        return
    if _is_number(value):
        numbers, every = [value], ""
    elif isinstance(value, (list, tuple)) and all(_is_number(v) for v in value):
        numbers, every = list(value), "every item "
    else:
        return
    tests = {
        "min": (lambda v, b: v >= b, ">="),
        "max": (lambda v, b: v <= b, "<="),
        "gt": (lambda v, b: v > b, ">"),
        "lt": (lambda v, b: v < b, "<"),
    }
    for v in numbers:
        if not all(tests[name][0](v, bound) for name, bound in bounds):
            expected = " and ".join(f"{tests[name][1]} {_fmt(bound)}" for name, bound in bounds)
            raise ctx.error(
                key,
                f"key '{key}' = {_shown(shown, key, ctx)} is out of range "
                f"(expected {every}{expected})",
            )


# --------------------------------------------------------------------------------------------
# public API


def load_config(cls: type[T], path: str | Path | None = None, overrides: Iterable[str] = ()) -> T:
    """Build a ``cls`` instance from defaults, then the TOML file ``path``, then ``overrides``.

    ``overrides`` are ``"key=value"`` strings with dotted keys for nested sections
    (``"planner.beta=2.5"``) and integer parts for lists of tables (``"objects.0.mass=0.3"``);
    values are TOML literals, bare words are strings. Raises :class:`ConfigError` with a
    one-line message naming the file (or ``--set``), the key and the value for: a missing or
    malformed file, an unknown key (with a 'did you mean' suggestion), a wrong type, a value
    out of its metadata range, or a failed ``validate()``.
    """
    _require_dataclass_type(cls)
    overrides = list(overrides)
    ctx = _Context(None if path is None else str(path), len(overrides))
    data = _defaults_raw(cls)
    if path is not None:
        file_data = _read_toml(path)
        ctx.record_file(file_data)
        _deep_merge(data, file_data)
    for item in overrides:
        key, value, text = parse_override(item)
        _set_dotted(data, key, value)
        ctx.record_override(key, text)
    return _build(cls, data, "", ctx, cls)


def _toml_ready(value: Any, default: Any) -> Any:
    """Raw data -> what TOML can hold: None becomes "none" unless the default is None too
    (then the key is left out, which loads back as the same None)."""
    if value is None:
        return dataclasses.MISSING if default is None else "none"
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            sub_default = default.get(k) if isinstance(default, Mapping) else dataclasses.MISSING
            ready = _toml_ready(v, sub_default)
            if ready is not dataclasses.MISSING:
                out[k] = ready
        return out
    if isinstance(value, list):
        return ["none" if v is None else _toml_ready(v, dataclasses.MISSING) for v in value]
    return value


def config_to_dict(cfg: Any) -> dict[str, Any]:
    """The dataclass instance ``cfg`` as TOML-ready plain data (tuples as lists, paths as
    strings, ``None`` as ``"none"`` or left out where the default is ``None``)."""
    if not (dataclasses.is_dataclass(cfg) and not isinstance(cfg, type)):
        raise TypeError(f"expected a dataclass instance, got {describe(cfg)}")
    return _dataclass_ready(cfg)


def _dataclass_ready(cfg: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            out[f.name] = _dataclass_ready(value)
            continue
        if isinstance(value, (list, tuple)) and any(
            dataclasses.is_dataclass(v) and not isinstance(v, type) for v in value
        ):
            out[f.name] = [_dataclass_ready(v) for v in value]
            continue
        default = _field_default(f)
        ready = _toml_ready(
            _to_raw(value),
            _to_raw(default) if default is not dataclasses.MISSING else dataclasses.MISSING,
        )
        if ready is not dataclasses.MISSING:
            out[f.name] = ready
    return out


def config_to_toml(cfg: Any, header: str | None = None) -> str:
    """The resolved config as TOML text, optionally preceded by ``# header`` comment lines."""
    import tomli_w

    text = _collapse_short_arrays(tomli_w.dumps(config_to_dict(cfg)))
    if header:
        comment = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines())
        text = comment + "\n" + text
    return text


def _collapse_short_arrays(text: str, width: int = 100) -> str:
    """Put ``key = [...]`` arrays of scalars on one line when short (tomli_w always writes
    one item per line); the result is checked to parse to the same data."""
    lines = text.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.endswith("= ["):
            j, items = i + 1, []
            while j < len(lines) and lines[j].startswith(" ") and lines[j].endswith(","):
                item = lines[j].strip()[:-1]
                if item.startswith(("[", "{")):
                    break
                items.append(item)
                j += 1
            joined = line + ", ".join(items) + "]"
            if j < len(lines) and lines[j] == "]" and len(joined) <= width:
                out.append(joined)
                i = j + 1
                continue
        out.append(line)
        i += 1
    collapsed = "\n".join(out) + "\n"
    try:
        same = tomllib.loads(collapsed) == tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        same = False
    return collapsed if same else text


def dump_config(cfg: Any, path: str | Path, header: str | None = None) -> Path:
    """Write ``cfg`` as TOML to ``path`` (atomically: a failure leaves any old file intact).

    ``load_config(type(cfg), path) == cfg`` holds for every config this module can load.
    """
    from ocgp.io.atomic import atomic_write_text

    return atomic_write_text(Path(path), config_to_toml(cfg, header=header))


def config_help(cls: type) -> list[tuple[str, Any, str, str]]:
    """Every option of ``cls`` as ``(dotted key, default, unit, help)``, nested sections
    flattened; ``default`` is ``dataclasses.MISSING`` for a required key. The help text
    gains the metadata bounds, e.g. ``"confidence scale (>= 0)"``."""
    _require_dataclass_type(cls)
    return _help_rows(cls, "")


def _help_rows(cls: type, prefix: str) -> list[tuple[str, Any, str, str]]:
    hints = _type_hints(cls)
    rows: list[tuple[str, Any, str, str]] = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        key = prefix + f.name
        tp = hints.get(f.name)
        default = _field_default(f)
        if dataclasses.is_dataclass(tp):
            if dataclasses.is_dataclass(default) and not isinstance(default, type):
                rows.extend(_instance_help_rows(default, key + "."))  # factory's own values
            else:
                rows.extend(_help_rows(tp, key + "."))  # type: ignore[arg-type]
            continue
        if (
            isinstance(default, (list, tuple))
            and default
            and all(dataclasses.is_dataclass(v) and not isinstance(v, type) for v in default)
        ):
            for i, item in enumerate(default):
                rows.extend(_instance_help_rows(item, f"{key}.{i}."))
            continue
        meta = f.metadata
        text = str(meta.get("help", "")) or _docstring_help(cls).get(f.name, "")
        symbols = {"min": ">=", "gt": ">", "max": "<=", "lt": "<"}
        bounds = [f"{symbols[n]} {_fmt(meta[n])}" for n in symbols if n in meta]
        if get_origin(tp) is Literal:
            bounds.append("one of " + ", ".join(_fmt(a) for a in get_args(tp)))
        if bounds:
            text = f"{text} ({', '.join(bounds)})".strip()
        if isinstance(default, tuple):
            default = list(default)
        rows.append((key, default, str(meta.get("unit", "")), text))
    return rows


def _docstring_help(cls: type) -> dict[str, str]:
    """Field descriptions from an ``Attributes:`` section of the class docstring (Google
    style), for dataclasses whose fields carry no ``help`` metadata; first sentence only."""
    doc = inspect.getdoc(cls) or ""
    out: dict[str, str] = {}
    in_section, name, parts = False, None, []
    for line in doc.splitlines():
        stripped = line.strip()
        if stripped == "Attributes:":
            in_section = True
            continue
        if not in_section:
            continue
        if stripped and not line.startswith(" "):
            break  # the next section
        head = re.match(r"^\s{2,8}(\w+(?:, \w+)*): (.*)$", line)
        if head and len(line) - len(line.lstrip()) <= 8:
            if name:
                for n in name.split(", "):
                    out[n] = " ".join(parts)
            name, parts = head.group(1), [head.group(2).strip()]
        elif name and stripped:
            parts.append(stripped)
    if name:
        for n in name.split(", "):
            out[n] = " ".join(parts)
    first = {k: re.split(r"(?<!i\.e\.)(?<!e\.g\.)(?<=[.;:])\s", v, maxsplit=1)[0]
             for k, v in out.items()}
    return {k: re.sub(r"``(.*?)``", r"\1", v).rstrip(".;:") for k, v in first.items()}


def _instance_help_rows(obj: Any, prefix: str) -> list[tuple[str, Any, str, str]]:
    """Help rows of one default item of a list of tables, its values as the defaults."""
    rows = []
    for key, _default, unit, text in _help_rows(type(obj), prefix):
        value: Any = obj
        for part in key[len(prefix) :].split("."):
            value = getattr(value, part)
        rows.append((key, list(value) if isinstance(value, tuple) else value, unit, text))
    return rows


def format_config_help(cls: type) -> str:
    """:func:`config_help` as aligned text lines ``key = default [unit]  help`` for a CLI."""
    rows = config_help(cls)
    cells = []
    for key, default, unit, text in rows:
        shown = "(required)" if default is dataclasses.MISSING else _fmt(_to_raw(default))
        left = f"{key} = {shown}" + (f" [{unit}]" if unit else "")
        cells.append((left, text))
    width = max((len(left) for left, _ in cells), default=0)
    return "\n".join(f"  {left.ljust(width)}  {text}".rstrip() for left, text in cells)


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the shared ``--config FILE.toml`` and repeatable ``--set KEY=VALUE`` options."""
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="FILE.toml",
        help="TOML config file (a run's config.toml reproduces that run)",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one option, e.g. --set planner.beta=2.5 (repeatable)",
    )


def config_from_args(cls: type[T], args: argparse.Namespace) -> T:
    """:func:`load_config` from the options added by :func:`add_config_arguments`."""
    return load_config(cls, getattr(args, "config", None), getattr(args, "overrides", None) or ())
