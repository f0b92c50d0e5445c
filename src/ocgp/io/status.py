"""``status.json``: what state a run directory is in, and which files its run wrote.

Every run directory holds ``status.json``, written when the run starts and again on every
exit path (:class:`ocgp.io.rundir.RunDir` does this)::

    {"state": "running" | "complete" | "failed" | "interrupted",
     "started": "2026-12-14T23:50:01+00:00", "ended": null,
     "command": "ocgp experiment plan --seed 3", "version": "0.1.0",
     "pid": 4242, "host": "lab-pc", "files": ["config.toml", "steps.jsonl", ...],
     "error": null, "versions": {"ocgp": "0.1.0", "python": "3.11.7", "numpy": "2.4.6",
     "scipy": "1.17.1", "mujoco": "4.0.1", ...}}

``versions`` (:func:`ocgp.io.versions.runtime_versions`) is taken when the run starts and
again when it ends, by which time every library the run used has been imported.

A file begun but not on disk when the run ends (a full disk, a figure that failed) is not
in ``files``; ``not_written`` then names it with why (``{"frames.png": "OSError: ..."}``).

A SIGKILL leaves no chance to write: such a run still says ``running``. :func:`read_status`
therefore checks whether the process that wrote it is alive (same host, same pid) and, if
not, reports the run as ``interrupted`` with ``stale: true``. Readers (``ocgp report``, sweep
resume, ``--overwrite``) use :func:`read_status`, never the raw file.
"""

from __future__ import annotations

import datetime as _dt
import os
import shlex
import socket
import sys
from pathlib import Path
from typing import Any

from ocgp.errors import InvalidInputError
from ocgp.io.limits import STATUS_BYTES, read_json
from ocgp.io.versions import package_version, runtime_versions

__all__ = [
    "STATES",
    "STATUS_FILE",
    "new_status",
    "package_version",
    "read_status",
]

STATUS_FILE = "status.json"
STATES = ("running", "complete", "failed", "interrupted")


def now_iso() -> str:
    """The current local time, ISO 8601 with its UTC offset, to the second."""
    return _dt.datetime.now().astimezone().isoformat(timespec="seconds")


def command_line() -> str:
    """This process's command line, shell-quoted (``ocgp ...`` for the console script)."""
    argv = list(sys.argv)
    if argv and Path(argv[0]).name in ("ocgp", "cli.py", "__main__.py"):
        argv[0] = "ocgp"
    return shlex.join(argv)


def new_status() -> dict[str, Any]:
    """The status of a run that starts now in this process."""
    return {
        "state": "running",
        "started": now_iso(),
        "ended": None,
        "command": command_line(),
        "version": package_version(),
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "files": [],
        "error": None,
        "versions": runtime_versions(),
    }


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def read_status(run_dir: str | Path) -> dict[str, Any] | None:
    """The status of ``run_dir``, or ``None`` if it has no ``status.json``.

    A run that says ``running`` but whose process is gone (killed without a chance to write)
    is returned as ``interrupted`` with ``stale: True``. A ``status.json`` that is not valid
    JSON with a known ``state`` is an error naming the file.
    """
    path = Path(run_dir) / STATUS_FILE
    if not path.is_file():
        return None
    status = read_json(path, "status file", STATUS_BYTES,
                       hint="; it was not written by ocgp or is damaged")
    if not isinstance(status, dict) or status.get("state") not in STATES:
        raise InvalidInputError(f"{path} has no valid 'state' (expected one of "
                                f"{', '.join(STATES)}); it was not written by ocgp")
    files = status.get("files", [])
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise InvalidInputError(f"{path}: 'files' must be a list of file names")
    status["stale"] = False
    if status["state"] == "running" and not is_live(status):
        status["state"] = "interrupted"
        status["stale"] = True
    return status


def is_live(status: dict[str, Any]) -> bool:
    """Whether the process that wrote ``status`` may still be running (on another host we
    cannot tell, so a run there is taken as live)."""
    if status.get("host") != socket.gethostname():
        return True
    pid = status.get("pid")
    return isinstance(pid, int) and pid > 0 and _alive(pid)
