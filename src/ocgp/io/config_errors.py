"""One-line config errors: where a value came from, how it is shown, what was expected.

Every message is ``<source>: <what>``, the source being the TOML file, ``--set``, or (for a
check of several keys) the file "with --set overrides"; ``<what>`` names the dotted key and
the value as the user wrote it.
"""

from __future__ import annotations

import difflib
import enum
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import PurePath
from typing import Any, Literal, get_args, get_origin

from ocgp.errors import ConfigError, describe
from ocgp.io.config_schema import (
    INT_LIMIT,
    config_fields,
    fixed_length,
    is_config_class,
    is_union,
    sequence_item_types,
    strip_annotated,
    strip_optional,
)

__all__ = [
    "OVERRIDE_LABEL",
    "Sources",
    "fmt",
    "invalid_section",
    "missing_key",
    "near_match",
    "not_a_choice",
    "not_a_table",
    "out_of_range",
    "too_large",
    "type_name",
    "unknown_key",
    "valid_keys",
    "wrong_length",
    "wrong_type",
]

OVERRIDE_LABEL = "--set"
DEFAULTS_LABEL = "defaults"


# ------------------------------------------------------------------------------ showing


def near_match(name: str, candidates: Iterable[str]) -> str | None:
    """The candidate closest to the misspelt ``name`` (difflib, ratio at least 0.6), or None:
    the "did you mean" of every unknown name, config keys and log columns alike."""
    match = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return match[0] if match else None


def fmt(value: object) -> str:
    """A value as it would be written in TOML (``-1``, ``0.5``, ``"text"``, ``[1, 2]``),
    short enough for a one-line message."""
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
        return fmt(str(value))
    if isinstance(value, enum.Enum):
        return fmt(value.value)
    if isinstance(value, (list, tuple)):
        text = "[" + ", ".join(fmt(v) for v in value) + "]"
        return text if len(text) <= 80 else text[:77] + "..."
    if isinstance(value, Mapping):
        text = "{ " + ", ".join(f"{k} = {fmt(v)}" for k, v in value.items()) + " }"
        return text if len(text) <= 80 else text[:77] + "..."
    return describe(value)


def _digits(value: int) -> str:
    """The number of decimal digits of ``value`` (approximate beyond ~4300 digits, where
    Python refuses ``str(int)``)."""
    try:
        return str(len(str(abs(value))))
    except ValueError:
        return f"about {int(abs(value).bit_length() * math.log10(2)) + 1}"


def type_name(tp: Any) -> str:
    """A reader's name for a field type, used in 'expected ...' messages."""
    tp, _ = strip_annotated(tp)
    inner, allows_none = strip_optional(tp)
    if allows_none:
        return f"{type_name(inner)} or none"
    origin, args = get_origin(tp), get_args(tp)
    names = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
    if tp in names:
        return names[tp]
    if isinstance(tp, type) and issubclass(tp, PurePath):
        return "a path string"
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return "one of " + ", ".join(fmt(m.value) for m in tp)
    if is_config_class(tp):
        return f"a table of {tp.__name__} keys"
    if origin is Literal:
        return "one of " + ", ".join(fmt(a) for a in args)
    if is_union(tp):
        return " or ".join(type_name(a) for a in args)
    length = fixed_length(tp)
    if length is not None:
        return f"a list of {length} items ({', '.join(type_name(a) for a in args)})"
    items = sequence_item_types(tp)
    if items:
        return f"a list of {_plural(type_name(items[0]))}"
    if origin in (dict, Mapping) and len(args) == 2:
        return f"a table of {_plural(type_name(args[1]))}"
    return getattr(tp, "__name__", str(tp))


def _plural(name: str) -> str:
    for article in ("an ", "a "):
        if name.startswith(article):
            name = name[len(article):]
            head, sep, rest = name.partition(" of ")
            return f"{head}s{sep}{rest}" if sep and not head.endswith("s") else name + "s"
    return name


# ----------------------------------------------------------------- where values came from


class Sources:
    """Per dotted key, whether a value came from the file, ``--set`` or the defaults, and
    the ``--set`` text as typed (so messages show ``1e30``, not ``1e+30``)."""

    def __init__(self, path: str | None, n_overrides: int,
                 default_label: str = DEFAULTS_LABEL) -> None:
        self.path = path
        self.n_overrides = n_overrides
        self.default_label = default_label
        self.labels: dict[str, str] = {}
        self.raw_text: dict[str, str] = {}

    def record_file(self, data: Mapping[str, Any], prefix: str = "") -> None:
        """Every key of the file's ``data`` came from :attr:`path`."""
        for name, value in data.items():
            key = prefix + str(name)
            self.labels[key] = str(self.path)
            if isinstance(value, Mapping):
                self.record_file(value, key + ".")
            elif isinstance(value, list):
                for i, item in enumerate(value):
                    if isinstance(item, Mapping):
                        self.record_file(item, f"{key}.{i}.")

    def record_override(self, key: str, text: str) -> None:
        """``key`` (and everything below it) now comes from ``--set key=text``."""
        for table in (self.labels, self.raw_text):
            for k in [k for k in table if k.startswith(key + ".")]:
                del table[k]
        self.labels[key] = OVERRIDE_LABEL
        self.raw_text[key] = text

    def label(self, key: str) -> str:
        """Where the value at ``key`` came from: the longest recorded prefix wins."""
        parts = key.split(".")
        for i in range(len(parts), 0, -1):
            label = self.labels.get(".".join(parts[:i]))
            if label is not None:
                return label
        for k, label in self.labels.items():  # a section created by `--set a.b=...`
            if k.startswith(key + "."):
                return label
        return self.default_label

    def overall_label(self) -> str:
        """Label for checks that involve several keys (a class's own validation)."""
        if self.path is not None and self.n_overrides:
            return f"{self.path} (with {OVERRIDE_LABEL} overrides)"
        if self.path is not None:
            return str(self.path)
        if self.n_overrides:
            return OVERRIDE_LABEL
        return "config" if self.default_label == DEFAULTS_LABEL else self.default_label

    def override_text(self, key: str) -> str | None:
        """The ``--set`` text of ``key`` when its value came from there."""
        text = self.raw_text.get(key)
        return text if text is not None and self.label(key) == OVERRIDE_LABEL else None

    def shown(self, value: Any, key: str) -> str:
        """``value`` as the user wrote it: the ``--set`` text when it came from there."""
        text = self.override_text(key)
        return text if text is not None and len(text) <= 80 else fmt(value)

    def error(self, key: str, message: str) -> ConfigError:
        return ConfigError(f"{self.label(key)}: {message}")


# ------------------------------------------------------------------------------ messages


def wrong_type(sources: Sources, key: str, value: Any, tp: Any) -> ConfigError:
    return sources.error(
        key, f"key '{key}' = {fmt(value)} has the wrong type (expected {type_name(tp)})")


def out_of_range(sources: Sources, key: str, value: Any, bounds: Sequence[tuple[str, Any]],
                 every_item: bool = False) -> ConfigError:
    expected = " and ".join(f"{symbol} {fmt(bound)}" for symbol, bound in bounds)
    every = "every item " if every_item else ""
    return sources.error(key, f"key '{key}' = {sources.shown(value, key)} is out of range "
                              f"(expected {every}{expected})")


def too_large(sources: Sources, key: str, value: Any, integer: bool) -> ConfigError:
    what = (f"an integer (at most {INT_LIMIT} in magnitude)" if integer
            else "a number (at most 1.8e308 in magnitude)")
    return sources.error(key, f"key '{key}' = {sources.shown(value, key)} is too large for {what}")


def wrong_length(sources: Sources, key: str, value: Any, tp: Any) -> ConfigError:
    return sources.error(key, f"key '{key}' = {fmt(value)} has {len(value)} items "
                              f"(expected {type_name(tp)})")


def not_a_choice(sources: Sources, key: str, value: Any, tp: Any) -> ConfigError:
    return sources.error(key, f"key '{key}' = {fmt(value)} is not {type_name(tp)}")


def not_a_table(sources: Sources, key: str, value: Any, cls: type) -> ConfigError:
    return sources.error(key, f"key '{key}' = {fmt(value)} should be a table of "
                              f"{cls.__name__} keys (set them as {key}.KEY)")


def missing_key(sources: Sources, key: str) -> ConfigError:
    label = sources.path if sources.path is not None else sources.overall_label()
    return ConfigError(f"{label}: missing required key '{key}'")


def invalid_section(sources: Sources, section: str, message: str) -> ConfigError:
    where = f"[{section}] " if section else ""
    return ConfigError(f"{sources.overall_label()}: {where}{message}")


def unknown_key(sources: Sources, root: type, section: type, prefix: str, name: str,
                value: Any) -> ConfigError:
    """``prefix + name`` is no key of ``section``: suggest the nearest key of ``root`` (for a
    ``--set a.b.c=`` that created a section, the nearest to its first leaf), else list the
    section's keys."""
    key = prefix + name
    shown = key
    if sources.label(key) == OVERRIDE_LABEL:
        while isinstance(value, Mapping) and value:
            leaf, value = next(iter(value.items()))
            shown = f"{shown}.{leaf}"
    candidates = valid_keys(root)
    match = near_match(shown, candidates)
    if match is None and shown != key:
        match = near_match(key, candidates)
    if match is not None:
        hint = f" (did you mean '{match}'?)"
    else:
        where = f"in [{prefix[:-1]}]" if prefix else "at the top level"
        hint = f" (valid keys {where}: {', '.join(config_fields(section))})"
    return sources.error(key, f"unknown key '{shown}'{hint}")


def valid_keys(cls: type, prefix: str = "") -> list[str]:
    """All dotted keys of ``cls`` (sections and leaves), for 'did you mean' suggestions."""
    keys: list[str] = []
    for name, info in config_fields(cls).items():
        keys.append(prefix + name)
        sub, _ = strip_optional(info.annotation)
        if is_config_class(sub):
            keys.extend(valid_keys(sub, f"{prefix}{name}."))
    return keys
