"""The ``ocgp`` command line: experiments, the demo, own-robot data, benchmarks.

Every experiment takes ``--config FILE.toml`` and ``--set key=value`` overrides; its resolved
config is written as ``config.toml`` in the run directory, and ``--config`` of that file
reproduces the run. Bad input prints one line naming what is wrong and exits with status 2
(argparse's own errors too: every parser is a :class:`~ocgp.cli.parser.OneLineParser`).
Ctrl-C prints one line and exits with 130; SIGTERM and SIGHUP do the same with 128 + the
signal's number (143 for SIGTERM), at any moment, start-up included: ``import ocgp.cli`` loads
only the standard library, and everything else is imported inside :func:`main`'s handlers.
"""

from __future__ import annotations

import argparse
import os
import sys
import textwrap
from collections.abc import Callable, Sequence
from typing import Any

from ocgp.cli.common import Formatter
from ocgp.cli.parser import EXIT_USAGE, OneLineParser
from ocgp.cli.signals import ignore_signals, install_handlers, interrupted, restore_handlers, say
from ocgp.errors import OcgpError

__all__ = ["build_parser", "main"]

EXIT_BAD_INPUT = EXIT_USAGE


def build_parser() -> argparse.ArgumentParser:
    """The ``ocgp`` parser with every sub-command (their modules are imported here, inside
    :func:`main`'s handlers, not when ``ocgp.cli`` is)."""
    from ocgp.cli import bench as _bench
    from ocgp.cli import data as _data
    from ocgp.cli import demo as _demo
    from ocgp.cli import experiments as _experiments
    from ocgp.cli import view as _view

    parser = OneLineParser(
        prog="ocgp",
        description=textwrap.dedent("""\
            Interactive online learning of robot-object interactions with object-centric
            Gaussian processes: a MuJoCo robot pushes bottles, learns online how far each
            tips, and plans through them without tipping any past a threshold.

            examples:
              ocgp demo
              ocgp experiment single --object tipping
              ocgp experiment plan --scene paper --seed 0
              ocgp fit episode.csv --out model.npz"""),
        formatter_class=Formatter)
    from ocgp import __version__

    parser.add_argument("--version", action="version", version=f"ocgp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    _demo.register(sub)
    _experiments.register(sub)
    _data.register(sub, Formatter)
    _bench.register(sub)
    _view.add_parser(sub, Formatter)

    return parser


def _run(argv: Sequence[str] | None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except BrokenPipeError:  # output piped into head and the like: not an error
        sys.stderr.close()
        return 0
    except ModuleNotFoundError as exc:  # an extra's module that no guard named: say which
        from ocgp.extras import missing_extra

        missing = missing_extra(exc)
        if missing is None:
            raise
        say(f"ocgp: error: {missing}")
        return EXIT_BAD_INPUT
    except (OcgpError, OSError) as exc:
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        say(f"ocgp: error: {message}")
        return EXIT_BAD_INPUT


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``ocgp`` command; returns the exit status (a command-line error exits through
    ``SystemExit(2)``, as argparse does).

    Everything, the parsers and the imports of the experiments included, runs inside the
    handlers: Ctrl-C at any moment is one line and status 130, SIGTERM / SIGHUP one line and
    128 + the signal's number; the SIGTERM / SIGHUP handlers in place before are restored on
    return."""
    saved: dict[int, Any] = {}
    try:
        try:
            install_handlers(saved)
            return _run(argv)
        except KeyboardInterrupt as exc:  # RunInterrupted too; also one raised while _run
            ignore_signals(saved)  # reports an error; a second one cannot cut this line short
            return interrupted(exc)
    finally:
        restore_handlers(saved)


if __name__ == "__main__":  # pragma: no cover - python -m ocgp.cli.app
    sys.exit(main())
