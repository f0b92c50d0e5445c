"""Raw (TOML-shaped) config data: the defaults of a class, a TOML file, ``--set`` items.

:func:`ocgp.io.config.load_config` merges them in that order into one plain dict, which
pydantic then validates; nothing here knows field types beyond "section or not".
"""

from __future__ import annotations

import dataclasses
import enum
import tomllib
from collections.abc import Mapping
from pathlib import Path, PurePath
from typing import Any

from ocgp.errors import ConfigError
from ocgp.io.config_errors import OVERRIDE_LABEL, fmt
from ocgp.io.config_schema import (
    MISSING,
    config_fields,
    field_default,
    is_config_class,
    strip_optional,
)
from ocgp.io.limits import CONFIG_BYTES, check_depth, depth_error, read_text

__all__ = ["deep_merge", "defaults_raw", "parse_override", "read_toml", "set_dotted", "to_raw"]


def to_raw(value: Any) -> Any:
    """Config values -> plain dict/list/scalar data (None kept, tuples become lists, paths
    strings, enums their values)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_raw(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): to_raw(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_raw(v) for v in value]
    if isinstance(value, PurePath):
        return str(value)
    if isinstance(value, enum.Enum):
        return value.value
    if hasattr(value, "item") and hasattr(value, "dtype"):  # numpy scalar
        return value.item()
    return value


def defaults_raw(cls: type) -> dict[str, Any]:
    """Raw data of the defaults of config class ``cls`` (a section's factory values
    included); a section field without a default contributes its class's defaults."""
    out: dict[str, Any] = {}
    for name, info in config_fields(cls).items():
        default = field_default(info)
        if default is not MISSING:
            out[name] = to_raw(default)
        else:
            sub, _ = strip_optional(info.annotation)
            if is_config_class(sub):
                out[name] = defaults_raw(sub)
    return out


def deep_merge(base: dict[str, Any], update: Mapping[str, Any]) -> None:
    """Merge ``update`` into ``base``: tables merge key by key, everything else (lists of
    tables too) is replaced."""
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(base.get(key), dict):
            deep_merge(base[key], value)
        else:
            base[key] = _copy(value)


def _copy(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy(v) for v in value]
    return value


def read_toml(path: str | Path) -> dict[str, Any]:
    """The TOML file ``path`` as data; every failure is one line naming the file.

    The file must be a regular file of at most :data:`~ocgp.io.limits.CONFIG_BYTES` (not a
    device, FIFO or directory) nesting at most :data:`~ocgp.io.limits.MAX_DEPTH` levels; a
    UTF-8 byte-order mark at its start (some Windows editors write one) is skipped.
    """
    if not Path(path).exists():
        raise ConfigError(f"config file '{path}' not found")
    if Path(path).is_dir():
        raise ConfigError(f"config file '{path}' is a directory, not a TOML file")
    text = read_text(path, "config file", CONFIG_BYTES, ConfigError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise depth_error(text, str(path), ConfigError) from None
    except ValueError:  # an integer literal beyond Python's int-from-text digit limit
        raise ConfigError(f"{path}: not valid TOML: it holds an integer with thousands of "
                          "digits (far beyond any option's range)") from None
    check_depth(data, str(path), ConfigError)
    return data


def parse_override(item: str) -> tuple[str, Any, str]:
    """Split ``"key=value"`` into ``(key, parsed value, value text)``.

    The value is read as a TOML literal, so ``true``, ``0.5``, ``"text"`` and ``[1, 2]`` keep
    their types; anything that is not a TOML literal (a bare word) is taken as a string.
    """
    if not isinstance(item, str) or "=" not in item:
        raise ConfigError(f"{OVERRIDE_LABEL}: override {fmt(item)} is not of the form "
                          "key=value (e.g. --set safe.beta=2.5)")
    key, text = item.split("=", 1)
    key, text = key.strip(), text.strip()
    parts = key.split(".")
    if not key or any(not p.strip() for p in parts):
        raise ConfigError(f"{OVERRIDE_LABEL}: override {fmt(item)} has an empty key part "
                          "(use dotted keys like safe.beta)")
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    except RecursionError:
        raise depth_error(text, f"{OVERRIDE_LABEL}: key '{key}'", ConfigError) from None
    except ValueError:  # an integer literal beyond Python's int-from-text digit limit
        raise ConfigError(
            f"{OVERRIDE_LABEL}: key '{key}' = {fmt(text)}: an integer of {len(text)} digits "
            "is far beyond any option's range") from None
    check_depth(value, f"{OVERRIDE_LABEL}: key '{key}'", ConfigError)
    return ".".join(p.strip() for p in parts), value, text


def set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``data[a][b]...`` for ``key = "a.b..."``, creating sections; integer parts index
    into lists (of tables)."""
    parts = key.split(".")
    node: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        here, parent = ".".join(parts[: depth + 1]), ".".join(parts[:depth])
        if isinstance(node, dict):
            if last:
                node[part] = value
                return
            if not isinstance(node.get(part), (dict, list)):
                if node.get(part) is not None:
                    raise ConfigError(f"{OVERRIDE_LABEL}: key '{key}': '{here}' is a value "
                                      f"({fmt(node[part])}), not a section")
                node[part] = {}
            node = node[part]
            continue
        if not isinstance(node, list):  # an item of a list of numbers, say
            raise ConfigError(f"{OVERRIDE_LABEL}: key '{key}': '{parent}' is a value "
                              f"({fmt(node)}), not a section")
        try:
            index = int(part)
        except ValueError:
            raise ConfigError(f"{OVERRIDE_LABEL}: key '{key}': '{parent}' is a list; index it "
                              f"with a number (e.g. {parent}.0), not '{part}'") from None
        if not 0 <= index < len(node):
            raise ConfigError(f"{OVERRIDE_LABEL}: key '{key}': index {index} is out of range "
                              f"('{parent}' has {len(node)} items)")
        if last:
            node[index] = value
            return
        node = node[index]
