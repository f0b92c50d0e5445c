"""A sweep's grid: ``--grid key=v1,v2,...`` over any key of an episode's config.

Each grid item names one :class:`~ocgp.experiments.plan.episode.PlanConfig` key (dotted, as for
``--set``: ``safe.threshold_deg=7,10``, ``scene=paper,crowded``) and its values; the sweep
runs the cartesian product of the items' values (a :class:`GridCell` each) times the pairs
times the seeds. Every cell's episode config is built by the config engine
(:func:`ocgp.io.config.load_config`) on top of the sweep's own episode config, so a bad key or
value is the engine's one-line error (unknown key with a 'did you mean', wrong type, out of
range, a failed check), said of ``--grid``.

A key may also be written as the sweep config spells it, ``episode.safe.threshold_deg=7,10``
(as ``--set`` takes it): the ``episode.`` prefix is dropped (:func:`episode_key`), and
:func:`canonical_grid` writes the items without it, so a run's ``config.toml`` and its table
name each key one way. Keys the sweep sets itself are refused: ``seed`` (``--seeds``),
``planner`` and ``model`` (``pairs``).
"""

from __future__ import annotations

import itertools
import json
import re
import tempfile
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from ocgp.errors import ConfigError
from ocgp.experiments.plan.episode import PlanConfig
from ocgp.io.config import config_to_dict, config_to_toml, load_config

__all__ = [
    "EPISODE_KEYS",
    "EPISODE_PREFIX",
    "SET_BY_SWEEP",
    "GridAxis",
    "GridCell",
    "canonical_grid",
    "episode_key",
    "expand_grid",
    "parse_grid",
    "parse_grid_item",
]

SET_BY_SWEEP = {"seed": "seeds (--seeds 0-19)", "planner": "pairs", "model": "pairs"}
"""Episode keys a grid may not name, and the sweep setting that chooses them instead."""

EPISODE_PREFIX = "episode."
"""How the sweep config names its episode section: ``episode.safe.beta`` in ``--set``."""

EPISODE_KEYS = frozenset(f.name for f in fields(PlanConfig))
"""The top-level keys of an episode's config (``scene``, ``safe``, ``gp``, ...)."""

GRID_EXAMPLE = "safe.threshold_deg=7,10"


def episode_key(key: str) -> str:
    """A grid key as the episode config spells it: ``"episode.safe.beta"`` ->
    ``"safe.beta"``; any other key unchanged. (The episode has no key ``episode`` of its
    own, so the prefix always means the sweep's section; a test keeps it so.)"""
    key = key.strip()
    return key.removeprefix(EPISODE_PREFIX)


def canonical_grid(items: list[str]) -> list[str]:
    """The grid's items with every key as the episode spells it (:func:`episode_key`), the
    values as written: ``["episode.safe.beta=2,3"]`` -> ``["safe.beta=2,3"]``. Items that are
    not of the form key=values are kept as they are (:func:`parse_grid_item` refuses them)."""
    out: list[str] = []
    for item in items:
        key, eq, text = str(item).partition("=")
        out.append(f"{episode_key(key)}={text}" if eq and key.strip() else str(item))
    return out


@dataclass(frozen=True)
class GridAxis:
    """One grid item: the episode key and its values as written (TOML literals or words)."""

    key: str
    texts: tuple[str, ...]


@dataclass(frozen=True)
class GridCell:
    """One point of the grid: the value of every grid key and the episode config there.

    Attributes:
        values: grid key -> the validated value, as plain (JSON-ready) data, in grid order.
        config: the sweep's episode config with those values set (seed, planner and model
            are still the sweep's; each pair and seed sets them).
    """

    values: dict[str, Any]
    config: PlanConfig

    @property
    def ident(self) -> str:
        """A text naming the cell in ``rows.jsonl`` (the values as JSON, in grid order)."""
        return json.dumps(list(self.values.values()))

    @property
    def label(self) -> str:
        """``"scene=crowded, safe.threshold_deg=7"`` (empty without a grid)."""
        return ", ".join(f"{k}={format_value(v)}" for k, v in self.values.items())

    @property
    def slug(self) -> str:
        """The cell in a directory name: ``"scene=crowded_threshold_deg=7"``."""
        parts = [f"{k.rsplit('.', 1)[-1]}={format_value(v)}" for k, v in self.values.items()]
        return re.sub(r"[^A-Za-z0-9._=-]+", "_", "_".join(parts))


def format_value(value: Any) -> str:
    """A grid value for tables and labels: ``7`` for 7.0, ``0.5``, ``crowded``."""
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, str):
        return value
    return json.dumps(value)


def _split_values(text: str) -> list[str]:
    """Split ``"7,10"`` at commas outside brackets and quotes (``[0.04, 0.1],[0.05, 0.1]``
    is two values)."""
    parts: list[str] = []
    depth, quote, start = 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(text[start:i].strip())
            start = i + 1
    parts.append(text[start:].strip())
    return parts


def parse_grid_item(item: str) -> GridAxis:
    """``"safe.threshold_deg=7,10"`` (or ``"episode.safe.threshold_deg=7,10"``) ->
    ``GridAxis("safe.threshold_deg", ("7", "10"))``; a malformed item, a key the sweep sets
    itself, an empty or repeated value is a :class:`ConfigError` naming it (a ``ValueError``,
    so config checks can raise it)."""
    key, eq, text = str(item).partition("=")
    key = key.strip()
    if not eq or not key or not text.strip():
        raise ConfigError(f"--grid: {item!r} is not of the form key=v1,v2,... "
                          f"(e.g. --grid {GRID_EXAMPLE})")
    key = episode_key(key)
    if key in SET_BY_SWEEP:
        raise ConfigError(f"--grid: key {key!r} cannot be a grid key: the sweep sets it from "
                          f"{SET_BY_SWEEP[key]}")
    texts = _split_values(text)
    if any(not t for t in texts):
        raise ConfigError(f"--grid: {key}={text} has an empty value; separate values with "
                          "single commas")
    twice = sorted({t for t in texts if texts.count(t) > 1})
    if twice:
        raise ConfigError(f"--grid: {key}={text} names {twice[0]!r} twice; name each value "
                          "once")
    return GridAxis(key, tuple(texts))


def parse_grid(items: list[str]) -> list[GridAxis]:
    """Every grid item parsed (:func:`parse_grid_item`); a key named twice is an error."""
    axes = [parse_grid_item(item) for item in items]
    keys = [a.key for a in axes]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise ConfigError(f"--grid: key {twice[0]!r} is given twice; give all its values in "
                          f"one item (e.g. --grid {twice[0]}=a,b)")
    return axes


def _value_at(data: dict[str, Any], dotted: str) -> Any:
    node: Any = data
    for part in dotted.split("."):
        node = node[int(part)] if isinstance(node, list) else node.get(part)
    return node


def expand_grid(base: PlanConfig, items: list[str]) -> list[GridCell]:
    """The grid's cells in order (the first item's values vary slowest), each with its
    episode config: ``base`` with the cell's values, validated by the config engine. No
    items: one cell, ``base`` itself. A bad key or value raises a one-line
    :class:`ConfigError` naming the key and the value."""
    axes = parse_grid(items)
    if not axes:
        return [GridCell({}, base)]
    cells: list[GridCell] = []
    with tempfile.TemporaryDirectory(prefix="ocgp-grid-") as tmp:
        path = Path(tmp) / "episode.toml"
        path.write_text(config_to_toml(base), encoding="utf-8")
        for combo in itertools.product(*(a.texts for a in axes)):
            overrides = [f"{a.key}={t}" for a, t in zip(axes, combo, strict=True)]
            try:
                cfg = load_config(PlanConfig, path, overrides)
            except ConfigError as exc:
                message = str(exc).removeprefix("--set: ")
                where = "" if len(axes) == 1 else f" (in the cell {', '.join(overrides)})"
                raise ConfigError(f"--grid: {message}{where}") from None
            data = config_to_dict(cfg)
            cell = GridCell({a.key: _value_at(data, a.key) for a in axes}, cfg)
            same = next((c for c in cells if c.ident == cell.ident), None)
            if same is not None:
                raise ConfigError(f"--grid: {', '.join(overrides)} is the same cell as "
                                  f"{same.label} (values equal once read); name each once")
            cells.append(cell)
    return cells
