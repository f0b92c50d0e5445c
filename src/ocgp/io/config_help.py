"""Help text of a config class: every dotted key with its default, unit, range and meaning.

A field's meaning is the ``help`` given to ``setting``, else the first sentence of its entry
in an ``Attributes:`` section of the class docstring (Google style), so a class documented
there need not say it twice.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
from typing import Any, Literal, get_args, get_origin

from ocgp.io.config_errors import fmt
from ocgp.io.config_schema import (
    MISSING,
    config_fields,
    field_bounds,
    field_default,
    field_help,
    field_unit,
    is_config_class,
    strip_optional,
)
from ocgp.io.config_source import to_raw

__all__ = ["config_help", "format_config_help"]

HelpRow = tuple[str, Any, str, str]


def config_help(cls: type) -> list[HelpRow]:
    """Every option of config class ``cls`` as ``(dotted key, default, unit, help)``, sections
    flattened; ``default`` is ``dataclasses.MISSING`` for a required key. The help text gains
    the bounds and choices, e.g. ``"confidence scale (>= 0)"``."""
    return _rows(cls, "")


def _rows(cls: type, prefix: str) -> list[HelpRow]:
    rows: list[HelpRow] = []
    for name, info in config_fields(cls).items():
        key = prefix + name
        default = field_default(info)
        tp, _ = strip_optional(info.annotation)
        if is_config_class(tp):
            if _is_instance(default):
                rows.extend(_instance_rows(default, key + "."))  # the factory's own values
            else:
                rows.extend(_rows(tp, key + "."))
            continue
        if isinstance(default, (list, tuple)) and default and all(map(_is_instance, default)):
            for i, item in enumerate(default):
                rows.extend(_instance_rows(item, f"{key}.{i}."))
            continue
        text = field_help(info) or _docstring_help(cls).get(name, "")
        bounds, _ = field_bounds(info)
        notes = [f"{symbol} {fmt(bound)}" for symbol, bound in bounds]
        if get_origin(tp) is Literal:
            notes.append("one of " + ", ".join(fmt(a) for a in get_args(tp)))
        if notes:
            text = f"{text} ({', '.join(notes)})".strip()
        rows.append((key, list(default) if isinstance(default, tuple) else default,
                     field_unit(info), text))
    return rows


def _is_instance(value: Any) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _instance_rows(obj: Any, prefix: str) -> list[HelpRow]:
    """Help rows of a section whose default is an instance: its values are the defaults."""
    rows: list[HelpRow] = []
    for key, _default, unit, text in _rows(type(obj), prefix):
        value: Any = obj
        for part in key[len(prefix):].split("."):
            value = value[int(part)] if isinstance(value, (list, tuple)) else getattr(value, part)
        rows.append((key, list(value) if isinstance(value, tuple) else value, unit, text))
    return rows


def _docstring_help(cls: type) -> dict[str, str]:
    """Field descriptions from an ``Attributes:`` section of the class docstring (Google
    style), first sentence only, ``code`` marks dropped."""
    doc = inspect.getdoc(cls) or ""
    out: dict[str, str] = {}
    in_section, name, parts = False, "", list[str]()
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
            for n in name.split(", ") if name else []:
                out[n] = " ".join(parts)
            name, parts = head.group(1), [head.group(2).strip()]
        elif name and stripped:
            parts.append(stripped)
    for n in name.split(", ") if name else []:
        out[n] = " ".join(parts)
    first = {k: re.split(r"(?<!i\.e\.)(?<!e\.g\.)(?<=[.;:])\s", v, maxsplit=1)[0]
             for k, v in out.items()}
    return {k: re.sub(r"``(.*?)``", r"\1", v).rstrip(".;:") for k, v in first.items()}


def format_config_help(cls: type) -> str:
    """:func:`config_help` as aligned lines ``key = default [unit]  help`` for a CLI."""
    cells = []
    for key, default, unit, text in config_help(cls):
        shown = "(required)" if default is MISSING else fmt(to_raw(default))
        cells.append((f"{key} = {shown}" + (f" [{unit}]" if unit else ""), text))
    width = max((len(left) for left, _ in cells), default=0)
    return "\n".join(f"  {left.ljust(width)}  {text}".rstrip() for left, text in cells)
