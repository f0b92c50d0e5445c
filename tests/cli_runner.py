"""Shared test helper: run the ``ocgp`` command in-process and capture what it printed."""

from __future__ import annotations

from typing import Any

from ocgp.cli import main


def run(args: Any, capsys: Any) -> tuple[Any, str, str]:
    """``main(args)`` -> ``(exit code, stdout, stderr)``; argparse-level errors exit through
    SystemExit, others return."""
    try:
        code = main([str(a) for a in args])
    except SystemExit as exc:
        code = exc.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err
