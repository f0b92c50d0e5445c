"""What every ``ocgp`` sub-command shares: the help formatter, the run options (``--config``,
``--set``, ``--seed``, ``--out``, ``--overwrite``, ``--quiet``), config resolution and the
default run directory."""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import textwrap
from pathlib import Path
from typing import Any

__all__ = ["Formatter", "add_run_options", "config", "default_out", "options_epilog"]


class Formatter(argparse.RawDescriptionHelpFormatter):
    """Keep the description's line breaks; defaults are written into each option's help."""


def default_out(name: str) -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{name}-{stamp}"


def add_run_options(parser: argparse.ArgumentParser) -> None:
    from ocgp.experiments.config import add_config_arguments

    add_config_arguments(parser)
    parser.add_argument("--seed", type=int, default=None,
                        help="seed of every random draw (= --set seed=S; default from config: 0)")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="run directory to write (default: runs/<experiment>-<time>)")
    parser.add_argument("--overwrite", action="store_true",
                        help="allow writing into a non-empty run directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def config(cls: type, args: argparse.Namespace, flags: dict[str, Any]) -> Any:
    """Defaults < --config file < --set overrides < explicit flags."""
    from ocgp.experiments.config import load_config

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
    from ocgp.experiments.config import format_config_help

    return "config keys (for --set key=value or a TOML file):\n" + textwrap.indent(
        format_config_help(cls), "  ")
