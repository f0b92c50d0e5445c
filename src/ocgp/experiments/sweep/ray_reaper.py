"""Stop what a local Ray cluster leaves behind when its driver is killed (``SIGKILL``).

The sweep's driver starts a local cluster (:func:`ocgp.experiments.sweep.backends._ray_init`):
GCS, raylet, dashboard, log monitor, and under the raylet the dashboard and runtime-env agents.
Killed with ``SIGKILL``, the driver cannot shut it down; the head processes go with it, but the
two agents, on finding the raylet dead without a ``SIGTERM`` in its log, try to report that to
the GCS, which is gone, and wait out Ray's fixed 60 s timeout for that call
(``publish_error_to_driver``): measured 62-64 s for both agents after the driver's ``SIGKILL``
(Ray 2.61). No setting of Ray's shortens it, and ``include_dashboard=False`` still starts the
dashboard agent.

So the driver starts this module as a small watcher process of its own (:func:`start`, run as a
script: it imports nothing of ocgp, and reads ``/proc``; on other systems it does nothing).
Every :data:`POLL_S` it notes the driver's descendant processes (pid and start time); once the
driver is gone it sends ``SIGTERM`` to those still alive (the same pid *and* start time, so a
reused pid is never touched), ``SIGKILL`` after :data:`GRACE_S` to any left, and exits. A sweep that
ends normally has shut its cluster down by then and the watcher finds nothing to stop.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

__all__ = ["GRACE_S", "POLL_S", "start"]

POLL_S = 0.5
"""Seconds between two looks at the driver and its descendants."""

GRACE_S = 2.0
"""Seconds between ``SIGTERM`` and ``SIGKILL`` of the processes left behind."""


def start(driver_pid: int) -> subprocess.Popen[bytes]:
    """Start the watcher of ``driver_pid`` (before the cluster, so it is none of its
    processes); it outlives the driver by the few seconds it needs. Its stdout gets one line,
    ``watching``, once it has seen the driver's processes a first time."""
    return subprocess.Popen([sys.executable, os.path.abspath(__file__), str(driver_pid)],
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def _processes() -> dict[int, tuple[int, str, str]]:
    """``pid -> (parent pid, start time, state)`` of every process, from ``/proc``."""
    out: dict[int, tuple[int, str, str]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as fh:
                stat = fh.read()
        except OSError:
            continue
        # "pid (comm) state ppid ... starttime (field 22) ...": comm may hold spaces.
        fields = stat[stat.rfind(")") + 2:].split()
        if len(fields) > 19:
            out[int(entry)] = (int(fields[1]), fields[19], fields[0])
    return out


def _descendants(table: dict[int, tuple[int, str, str]], root: int) -> dict[int, str]:
    children: dict[int, list[int]] = {}
    for pid, (parent, _, _) in table.items():
        children.setdefault(parent, []).append(pid)
    found: dict[int, str] = {}
    todo = list(children.get(root, []))
    while todo:
        pid = todo.pop()
        found[pid] = table[pid][1]
        todo.extend(children.get(pid, []))
    return found


def _signal_left(seen: dict[int, str], signum: int) -> int:
    """Send ``signum`` to the processes of ``seen`` still running with the same start time;
    how many there were."""
    table = _processes()
    count = 0
    for pid, started in seen.items():
        now = table.get(pid)
        if now is not None and now[1] == started and now[2] != "Z":
            try:
                os.kill(pid, signum)
                count += 1
            except OSError:
                continue
    return count


def _watch(driver_pid: int) -> None:
    if not os.path.isdir("/proc"):  # Linux only; elsewhere Ray's own clean-up applies
        return
    me = os.getpid()
    seen: dict[int, str] = {}
    driver_start: str | None = None
    while True:
        table = _processes()
        driver = table.get(driver_pid)
        if driver is None or driver[2] == "Z" or driver_start not in (None, driver[1]):
            break  # gone, a zombie, or its pid reused by another process
        seen.update(_descendants(table, driver_pid))
        seen.pop(me, None)
        if driver_start is None:
            driver_start = driver[1]
            try:
                print("watching", flush=True)
            except OSError:  # nobody reads it
                pass
        time.sleep(POLL_S)
    if _signal_left(seen, signal.SIGTERM):
        time.sleep(GRACE_S)
        _signal_left(seen, signal.SIGKILL)


if __name__ == "__main__":
    _watch(int(sys.argv[1]))
