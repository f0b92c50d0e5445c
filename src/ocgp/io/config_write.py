"""A config instance as TOML-ready data and text, so that ``--config`` of it reproduces it.

TOML has no null: ``None`` is written ``"none"``, or left out where the default is ``None``
too (it loads back as the same ``None``). Tuples become arrays, paths strings, enums their
values; short arrays of scalars stay on one line.
"""

from __future__ import annotations

import dataclasses
import tomllib
from typing import TYPE_CHECKING, Any

import tomli_w

from ocgp.io.config_schema import MISSING, config_fields, field_default, is_config_class
from ocgp.io.config_source import to_raw

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

__all__ = ["config_to_dict", "config_to_toml"]


def config_to_dict(cfg: DataclassInstance) -> dict[str, Any]:
    """The config instance ``cfg`` as TOML-ready plain data (tuples as lists, paths as
    strings, ``None`` as ``"none"`` or left out where the default is ``None``)."""
    if not is_config_class(type(cfg)):
        raise TypeError(f"expected a config instance (of a @config_class), got {cfg!r:.80}")
    return _ready_section(cfg)


def _is_instance(value: Any) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _ready_section(cfg: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, info in config_fields(type(cfg)).items():
        value = getattr(cfg, name)
        if _is_instance(value):
            out[name] = _ready_section(value)
            continue
        if isinstance(value, (list, tuple)) and any(_is_instance(v) for v in value):
            out[name] = [_ready_section(v) for v in value]
            continue
        default = field_default(info)
        ready = _ready(to_raw(value), to_raw(default) if default is not MISSING else MISSING)
        if ready is not MISSING:
            out[name] = ready
    return out


def _ready(value: Any, default: Any) -> Any:
    """Raw data -> what TOML can hold: None becomes "none" unless the default is None too
    (then MISSING: the key is left out)."""
    if value is None:
        return MISSING if default is None else "none"
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            ready = _ready(v, default.get(k, MISSING) if isinstance(default, dict) else MISSING)
            if ready is not MISSING:
                out[k] = ready
        return out
    if isinstance(value, list):
        return ["none" if v is None else _ready(v, MISSING) for v in value]
    return value


def config_to_toml(cfg: DataclassInstance, header: str | None = None) -> str:
    """The config instance as TOML text, optionally preceded by ``# header`` comment lines."""
    text = _collapse_short_arrays(tomli_w.dumps(config_to_dict(cfg)))
    if header:
        comment = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines())
        text = comment + "\n" + text
    return text


def _collapse_short_arrays(text: str, width: int = 100) -> str:
    """Put ``key = [...]`` arrays of scalars on one line when short (tomli_w writes one item
    per line); the result is checked to parse to the same data."""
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
