"""The one argparse parser class of the ``ocgp`` command and all its sub-commands.

:class:`OneLineParser` differs from :class:`argparse.ArgumentParser` in two ways:

* every error (a missing or unknown argument, a bad choice, a value of the wrong type) is one
  line on stderr, ``PROG: error: MESSAGE (see PROG --help)``, and exit status 2, instead of the
  usage block followed by the error;
* the value of an option that takes one value may start with ``-`` followed by a digit or a
  dot (a negative coordinate list such as ``--robot -0.1,0,0.12``): it is joined to the option
  (``--robot=-0.1,0,0.12``) before parsing, so that argparse does not take it for an option.

``add_subparsers`` makes its sub-parsers of the parser's own class, so a top-level
:class:`OneLineParser` gives every sub-command, however deep, the same behaviour.
This module imports only the standard library: building the parser costs nothing at start-up.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import NoReturn

__all__ = ["EXIT_USAGE", "OneLineParser"]

#: Exit status of a command-line error (argparse's own).
EXIT_USAGE = 2


def _looks_negative(text: str) -> bool:
    """``-0.1``, ``-.5``, ``-0.1,0,0.12``: a value, not an option."""
    return len(text) >= 2 and text[0] == "-" and text[1] in "0123456789."


class OneLineParser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors are one line and whose single-value
    options take values that start with ``-`` and a digit (see the module docstring)."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(str(message).split("\n")).strip()
        self.exit(EXIT_USAGE, f"{self.prog}: error: {text} (see {self.prog} --help)\n")

    def _takes_one_value(self, option: str) -> bool:
        action = self._option_string_actions.get(option)
        return action is not None and action.nargs is None

    def parse_known_args(self, args: Sequence[str] | None = None,  # type: ignore[override]
                         namespace: argparse.Namespace | None = None
                         ) -> tuple[argparse.Namespace, list[str]]:
        items = [str(a) for a in (sys.argv[1:] if args is None else args)]
        joined: list[str] = []
        i = 0
        while i < len(items):
            item = items[i]
            if (item.startswith("--") and "=" not in item and i + 1 < len(items)
                    and _looks_negative(items[i + 1]) and self._takes_one_value(item)):
                joined.append(f"{item}={items[i + 1]}")
                i += 2
                continue
            if item == "--":  # everything after it is positional: leave it as it is
                joined.extend(items[i:])
                break
            joined.append(item)
            i += 1
        ns, extras = super().parse_known_args(joined, namespace)
        if extras:
            self.error(f"unrecognized argument(s): {' '.join(extras)}")
        return ns, extras

    def exit(self, status: int = 0, message: str | None = None) -> NoReturn:
        if message:
            try:
                sys.stderr.write(message)
                sys.stderr.flush()
            except (OSError, ValueError):  # stderr closed: the status still says it
                pass
        sys.exit(status)
