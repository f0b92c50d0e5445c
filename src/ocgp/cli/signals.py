"""Signals as exceptions: SIGTERM and SIGHUP raise :class:`~ocgp.errors.RunInterrupted`
(a ``KeyboardInterrupt``), so every exit path, Ctrl-C's included, unwinds through the same
handlers, and the command prints one line for it."""

from __future__ import annotations

import signal
import sys
import threading
from types import FrameType
from typing import Any

from ocgp.errors import RunInterrupted, printable

__all__ = ["EXIT_INTERRUPTED", "ignore_signals", "install_handlers", "interrupted",
           "restore_handlers", "say"]

EXIT_INTERRUPTED = 128 + signal.SIGINT  # 130, the shell's status for Ctrl-C


def _raise_interrupted(signum: int, frame: FrameType | None) -> None:
    raise RunInterrupted(signum)


#: Signals that end a run like Ctrl-C does (SIGHUP: the terminal went away).
_TERMINATING = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP")
                     if hasattr(signal, name))


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def install_handlers(saved: dict[int, Any]) -> None:
    """Make SIGTERM and SIGHUP raise :class:`~ocgp.errors.RunInterrupted`; ``saved`` gets
    each signal's previous handler (SIGINT's too, unchanged) before it is replaced, so that
    :func:`restore_handlers` undoes exactly what was done even if this is interrupted.
    Signals can only be handled in the main thread: elsewhere this does nothing."""
    if not _in_main_thread():
        return
    saved[signal.SIGINT] = signal.getsignal(signal.SIGINT)
    for signum in _TERMINATING:
        saved[signum] = signal.getsignal(signum)
        signal.signal(signum, _raise_interrupted)


def restore_handlers(saved: dict[int, Any]) -> None:
    for signum in sorted(saved, key=lambda s: s == signal.SIGINT):  # SIGINT last
        handler = saved[signum]
        signal.signal(signum, handler if handler is not None else signal.SIG_DFL)


def ignore_signals(saved: dict[int, Any]) -> None:
    """While the last line is printed, a second Ctrl-C or SIGTERM must not interrupt it;
    :func:`restore_handlers` puts the handlers back right after."""
    if _in_main_thread():
        for signum in (signal.SIGINT, *_TERMINATING):
            saved.setdefault(signum, signal.getsignal(signum))
            signal.signal(signum, signal.SIG_IGN)


def say(line: str) -> None:
    """Print ``line`` on stderr, its control characters escaped (it may quote a file)."""
    try:
        print(printable(line), file=sys.stderr, flush=True)
    except (OSError, ValueError):  # stderr closed: the exit status still says it
        pass


def interrupted(exc: KeyboardInterrupt) -> int:
    if isinstance(exc, RunInterrupted):
        try:
            name = signal.Signals(exc.signum).name
        except ValueError:
            name = f"signal {exc.signum}"
        say(f"ocgp: terminated by {name}; files already written are kept")
        return 128 + exc.signum
    say("ocgp: interrupted; files already written are kept")
    return EXIT_INTERRUPTED
