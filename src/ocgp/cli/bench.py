"""``ocgp bench [NAME ...]``: run the project's own benchmark scripts (``benchmarks/*.py``),
by plain name only, and print their tables."""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ocgp.cli.common import Formatter
from ocgp.errors import OcgpError

__all__ = ["benchmarks", "register"]


_BENCH_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


def _benchmarks_dir() -> Path:
    return Path(__file__).resolve().parents[3] / "benchmarks"


def benchmarks() -> dict[str, Path]:
    """The project's benchmarks: name -> script, for every ``benchmarks/NAME.py`` whose NAME
    is a plain identifier and that is a regular file in that directory (no links out)."""
    root = _benchmarks_dir()
    try:
        scripts = sorted(root.glob("*.py"))
        real_root = root.resolve()
        return {p.stem: p for p in scripts if _BENCH_NAME.fullmatch(p.stem) and p.is_file()
                and p.resolve().parent == real_root}
    except OSError:
        return {}


def _bench_names_text(names: Sequence[str]) -> str:
    if names:
        return ", ".join(names)
    return ("none found (benchmarks/ ships with the source checkout, not the installed "
            "package)")


def _bench_name(text: str) -> str:
    """argparse type of ``ocgp bench NAME``: one of :func:`_benchmarks`' names, nothing else
    (no paths, no ``.py``)."""
    names = benchmarks()
    if _BENCH_NAME.fullmatch(text) and text in names:
        return text
    raise argparse.ArgumentTypeError(
        f"unknown benchmark {text!r}; valid names: {_bench_names_text(sorted(names))}")


def _run_bench(args: argparse.Namespace) -> int:
    import runpy

    found = benchmarks()
    names = args.which or sorted(found)
    if not names:
        raise OcgpError(f"no benchmarks to run: {_bench_names_text([])}")
    for name in names:
        script = found.get(name)
        if script is None:  # removed since the arguments were parsed
            raise OcgpError(f"unknown benchmark {name!r}; valid names: "
                            f"{_bench_names_text(sorted(found))}")
        print(f"== {name} ==", flush=True)
        saved = sys.argv
        sys.argv = [str(script)]
        try:
            runpy.run_path(str(script), run_name="__main__")
        finally:
            sys.argv = saved
    return 0


def register(sub: Any) -> None:
    """Add ``bench`` to the ``ocgp`` sub-parsers ``sub``."""
    bench = sub.add_parser(
        "bench", help="run the benchmarks and print their figures",
        description="Run the benchmark scripts of benchmarks/ and print their tables.\n\n"
                    "example:\n  ocgp bench gp_online", formatter_class=Formatter)
    bench.add_argument("which", nargs="*", type=_bench_name, metavar="NAME",
                       help="benchmarks to run, by name (default: all): "
                            f"{_bench_names_text(sorted(benchmarks()))}")
    bench.set_defaults(func=_run_bench)
