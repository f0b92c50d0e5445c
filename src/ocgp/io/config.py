"""Declarative configs: one class per experiment, TOML in and out, ``--set`` overrides.

An experiment declares its options once, as a config class; that declaration is the one
source of every default, bound, unit and help text. :func:`load_config` builds an instance
from the defaults, then a TOML file, then ``--set key=value`` items, and pydantic checks every
value; :func:`dump_config` writes the resolved instance back so that ``--config`` of the file
reproduces it::

    from typing import Literal, Self

    from pydantic import model_validator

    from ocgp.io.config import config_class, load_config, setting

    @config_class(frozen=True)
    class PlannerConfig:
        \"\"\"The planner.\"\"\"

        beta: float = setting(default=2.0, ge=0, le=10, help="confidence scale")
        threshold_deg: float = setting(default=20.0, gt=0, lt=90, unit="deg",
                                       help="tip angle the upper bound stays below")
        kind: Literal["safe", "straight"] = setting(default="safe", help="which planner")
        goal: tuple[float, float] = setting(default=(0.5, 0.2), ge=-1, le=1, unit="m")
        horizon: int | None = None          # "none" in TOML and --set

        @model_validator(mode="after")
        def _check(self) -> Self:           # a check of several fields: one ValueError
            if self.kind == "straight" and self.horizon is not None:
                raise ValueError("horizon must be none for the straight planner")
            return self

    @config_class
    class PlanningConfig:
        seed: int = setting(default=0, ge=0, le=2**32 - 1, help="random seed")
        planner: PlannerConfig = setting(default_factory=PlannerConfig)

    cfg = load_config(PlanningConfig, "exp.toml", ["planner.beta=2.5", "seed=3"])

Field types: ``int`` (an integral float such as ``1e3`` is taken; at most :data:`INT_LIMIT`
in magnitude), ``float`` (an int is taken; inf and nan never are), ``bool``, ``str``,
``pathlib.Path``, ``Literal[...]``, enums, ``X | None`` (``"none"`` in TOML, which has no
null), ``list[X]``, ``tuple[X, ...]``, ``tuple[X, Y]``, ``dict[str, X]``, config classes
(TOML tables) and lists of them (arrays of tables, indexed ``--set objects.0.mass=0.3``).

Every error is one :class:`~ocgp.errors.ConfigError` line naming where the value came from
(the file, or ``--set``), the dotted key and the value as written, e.g. ``--set: key
'model.noise_std_deg' = 1e300 is out of range (expected > 0 and < 90)``; an unknown key gets
the nearest valid one (``did you mean 'planner.beta'?``). The argparse options
(``--config``, ``--set``) are the CLI's (:mod:`ocgp.cli`).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from pydantic import TypeAdapter, ValidationError

from ocgp.errors import ConfigError
from ocgp.io.atomic import atomic_write_text
from ocgp.io.config_declare import config_aliases, config_class, setting
from ocgp.io.config_errors import Sources
from ocgp.io.config_help import config_help, format_config_help
from ocgp.io.config_prepare import prepare
from ocgp.io.config_schema import INT_LIMIT, NONE_WORDS, is_config_class
from ocgp.io.config_source import (
    deep_merge,
    defaults_raw,
    parse_override,
    read_toml,
    set_dotted,
)
from ocgp.io.config_validation import from_validation_error
from ocgp.io.config_write import config_to_dict, config_to_toml

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

__all__ = [
    "INT_LIMIT",
    "NONE_WORDS",
    "config_aliases",
    "config_class",
    "config_help",
    "config_to_dict",
    "config_to_toml",
    "dump_config",
    "format_config_help",
    "is_config_class",
    "load_config",
    "parse_override",
    "setting",
]

T = TypeVar("T")

_ADAPTERS: dict[type, TypeAdapter[object]] = {}


def load_config(cls: type[T], path: str | Path | None = None, overrides: Iterable[str] = ()) -> T:
    """Build a ``cls`` instance from its defaults, then the TOML file ``path``, then
    ``overrides``.

    ``overrides`` are ``"key=value"`` strings with dotted keys for sections
    (``"planner.beta=2.5"``) and integer parts for lists of tables (``"objects.0.mass=0.3"``);
    values are TOML literals, bare words are strings. Raises :class:`ConfigError` with one
    line naming the file (or ``--set``), the key and the value for a missing or malformed
    file, an unknown key (with a 'did you mean'), a wrong type, a value out of its bounds,
    a missing required key, or a failed check of the class.
    """
    if not is_config_class(cls):
        raise TypeError(f"expected a config class (declared with @config_class), got {cls!r}")
    items = list(overrides)
    sources = Sources(None if path is None else str(path), len(items))
    aliases = config_aliases(cls)
    used: set[str] = set()  # the aliases given, named in any error (which names the field)
    data = defaults_raw(cls)
    if path is not None:
        file_data = read_toml(path)
        used.update(a for a in aliases if a in file_data)
        file_data = _resolve_aliases(file_data, aliases, str(path))
        sources.record_file(file_data)
        deep_merge(data, file_data)
    for item in items:
        key, value, text = parse_override(item)
        head, dot, rest = key.partition(".")
        if head in aliases:
            used.add(head)
            key = aliases[head] + dot + rest
        set_dotted(data, key, value)
        sources.record_override(key, text)
    try:
        prepared = prepare(cls, data, sources)
        adapter = _ADAPTERS.get(cls)
        if adapter is None:
            adapter = _ADAPTERS[cls] = TypeAdapter(cls)
        try:
            result: T = adapter.validate_python(prepared)  # type: ignore[assignment]
        except ValidationError as exc:
            raise from_validation_error(exc, cls, data, sources) from None
    except ConfigError as exc:
        if not used:
            raise
        names = "; ".join(f"{a!r} is another name of {aliases[a]!r}" for a in sorted(used))
        raise ConfigError(f"{exc} ({names})") from None
    return result


def _resolve_aliases(data: dict[str, Any], aliases: dict[str, str],
                     label: str) -> dict[str, Any]:
    """A file's top-level keys with every alias replaced by the field it names; both in one
    file is one :class:`ConfigError` line."""
    for alias, field in aliases.items():
        if alias in data:
            if field in data:
                raise ConfigError(f"{label}: [{alias}] and [{field}] are the same section "
                                  f"({alias!r} is another name of {field!r}); give one")
            data[field] = data.pop(alias)
    return data


def dump_config(cfg: DataclassInstance, path: str | Path, header: str | None = None) -> Path:
    """Write ``cfg`` as TOML to ``path`` atomically (a failure leaves any old file intact);
    ``load_config(type(cfg), path) == cfg``."""
    return atomic_write_text(Path(path), config_to_toml(cfg, header=header))
