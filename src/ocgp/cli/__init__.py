"""The ``ocgp`` command line: every argparse call of the project lives in this package.

:func:`main` (:mod:`ocgp.cli.app`) is the entry point; :mod:`~ocgp.cli.parser` holds the
one-line-error parser, :mod:`~ocgp.cli.plan` the planning experiments' sub-commands and
:mod:`~ocgp.cli.data` ``fit | predict | report``. Importing this package loads only the
standard library, so that Ctrl-C during start-up is handled too.
"""

from __future__ import annotations

from ocgp.cli.app import build_parser, main

__all__ = ["build_parser", "main"]
