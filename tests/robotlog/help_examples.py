"""The example command lines an ``ocgp`` sub-command's ``--help`` prints, read as
tests/cli/test_help_examples.py reads them, for the tests of ``export-log`` and
``import-bag`` that run their own examples."""

from __future__ import annotations

import os
import shlex

from ocgp.cli import build_parser


def help_examples(command: str) -> list[list[str]]:
    """The example command lines of ``ocgp COMMAND --help`` (as tests/cli/test_help_examples
    reads them: every line that starts with ``ocgp``, with its continuation lines)."""
    parser = build_parser()
    sub = next(a for a in parser._actions if hasattr(a, "choices") and a.choices
               and command in a.choices).choices[command]
    saved = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "1000"
    try:
        lines = [ln.strip() for ln in sub.format_help().splitlines()]
    finally:
        if saved is None:
            os.environ.pop("COLUMNS")
        else:
            os.environ["COLUMNS"] = saved
    found, i = [], 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("ocgp "):
            while line.endswith("\\") and i + 1 < len(lines):
                i += 1
                line = line[:-1].rstrip() + " " + lines[i]
            found.append(shlex.split(line)[1:])
        i += 1
    return found
