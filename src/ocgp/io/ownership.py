"""Which files in a run directory its runs wrote: what ``--overwrite`` may remove.

Every run names the files it wrote in its ``status.json``; a folder below it with a
``status.json`` of its own (a sweep's episode) is a nested run and answers for itself. A file
named by no run is not ours to delete, and its presence makes ``--overwrite`` refuse.
"""

from __future__ import annotations

import os
from pathlib import Path

from ocgp.errors import InvalidInputError
from ocgp.io.status import STATUS_FILE, is_live, read_status

__all__ = ["owned_files"]


def owned_files(root: Path) -> set[str]:
    """Relative names of every file under ``root`` that ocgp runs wrote (per their
    ``status.json``; nested run directories count with their own), with the temporary files
    of interrupted atomic writes. Anything else makes it an error naming the file."""
    owned: set[str] = set()

    def visit(run: Path) -> None:
        status = read_status(run)
        rel_run = run.relative_to(root)
        if status is None:
            raise InvalidInputError(
                f"--overwrite refused: '{run}' holds files but no status.json, so they were "
                "not written by an ocgp run; nothing was deleted")
        if status["state"] == "running" and status.get("pid") != os.getpid() \
                and is_live(status):
            raise InvalidInputError(
                f"--overwrite refused: the run in '{run}' is still going (pid "
                f"{status.get('pid')}); nothing was deleted")
        names = set(status.get("files", [])) | {STATUS_FILE}
        for path in sorted(run.rglob("*")):
            if not path.is_file():
                continue
            rel = path.relative_to(run).as_posix()
            if rel in names or _is_temp_of(path.name, names):
                owned.add((rel_run / rel).as_posix())
                continue
            nested = _nested_run(run, path)
            if nested is not None:
                continue  # visited on its own
            raise InvalidInputError(
                f"--overwrite refused: '{path}' was not written by the run in '{run}' (its "
                "status.json does not name it); move it away first; nothing was deleted")
        for sub in sorted(p for p in run.rglob(STATUS_FILE) if p.parent != run):
            if _nested_run(run, sub) == sub.parent:
                visit(sub.parent)

    visit(root)
    return owned


def _nested_run(run: Path, path: Path) -> Path | None:
    """The innermost run directory below ``run`` (a folder with a status.json) holding
    ``path``, if any."""
    for parent in path.parents:
        if parent == run:
            return None
        if (parent / STATUS_FILE).is_file():
            return parent
    return None


def _is_temp_of(name: str, names: set[str]) -> bool:
    """Whether ``name`` is the temporary file of an atomic write of one of ``names``."""
    return name.startswith(".") and name.endswith(".tmp") and any(
        name.startswith(f".{Path(n).name}.") for n in names)
