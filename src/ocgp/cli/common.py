"""What every ``ocgp`` sub-command shares: the help formatter, the run options (``--config``,
``--set``, ``--seed``, ``--out``, ``--overwrite``, ``--quiet``), config resolution and the
default run directory.

Config resolution is :func:`ocgp.io.config.load_config`: the class's defaults, then the
``--config`` file, then every ``--set`` in order, then the command's own flags.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import textwrap
from pathlib import Path
from typing import Any, TypeVar

__all__ = [
    "Formatter",
    "add_config_arguments",
    "add_run_options",
    "config",
    "default_out",
    "options_epilog",
    "toml_literal",
]

T = TypeVar("T")


class Formatter(argparse.RawDescriptionHelpFormatter):
    """Keep the description's line breaks; defaults are written into each option's help."""


def default_out(name: str) -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{name}-{stamp}"


def add_config_arguments(parser: argparse.ArgumentParser, example: str) -> None:
    """Add ``--config FILE.toml`` and the repeatable ``--set KEY=VALUE``; ``example`` is a
    valid ``KEY=VALUE`` of the command's config class, shown in the help of ``--set``."""
    parser.add_argument("--config", type=Path, default=None, metavar="FILE.toml",
                        help="TOML config file (a run's config.toml reproduces that run)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help=f"override one config key (listed below), e.g. --set {example} "
                             "(repeatable)")


def add_run_options(parser: argparse.ArgumentParser, set_example: str) -> None:
    """The options every experiment takes: :func:`add_config_arguments` (``set_example`` as
    its example), ``--seed``, ``--out``, ``--overwrite`` and ``--quiet``."""
    add_config_arguments(parser, set_example)
    parser.add_argument("--seed", type=int, default=None,
                        help="seed of every random draw (= --set seed=S; default from config: 0)")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="run directory to write (default: runs/<experiment>-<time>)")
    parser.add_argument("--overwrite", action="store_true",
                        help="allow writing into a non-empty run directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def config(cls: type[T], args: argparse.Namespace, flags: dict[str, Any]) -> T:
    """The ``cls`` instance of the command line: defaults < ``--config`` file < ``--set``
    overrides < ``--seed`` < explicit ``flags`` (dotted key -> value; None: not given)."""
    from ocgp.io.config import load_config

    overrides = list(args.overrides or [])
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    for key, value in flags.items():
        if value is not None:
            overrides.append(f"{key}={toml_literal(value)}")
    return load_config(cls, args.config, overrides)


def toml_literal(value: Any) -> str:
    """A flag's value as the TOML literal ``--set`` expects."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def options_epilog(cls: type) -> str:
    """The help's list of every config key of ``cls``, its default, unit, bounds and help."""
    from ocgp.io.config import config_aliases, format_config_help

    aliases = "".join(f"\n  ({alias}.* is another name of {field}.*)"
                      for alias, field in config_aliases(cls).items())
    return "config keys (for --set key=value or a TOML file):" + aliases + "\n" + \
        textwrap.indent(format_config_help(cls), "  ")
