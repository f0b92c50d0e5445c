"""One exception hierarchy for ocgp; each error is also a built-in so callers can catch either."""

from __future__ import annotations

import re


class OcgpError(Exception):
    """Base class of every error raised by ocgp."""


class InvalidInputError(OcgpError, ValueError):
    """An argument has the wrong shape, type or value; the message names it and shows what came."""


class InvalidPoseError(InvalidInputError):
    """A pose or quaternion is malformed: wrong shape, zero norm, NaN or inf."""


class NumericalError(OcgpError, ArithmeticError):
    """A numerical routine failed; the message says what to change."""


class ConfigError(InvalidInputError):
    """A configuration file or override is wrong; the message names the file, key and value."""


class LogFormatError(InvalidInputError):
    """A robot log is malformed; the message names the row and column."""


class SimulationError(OcgpError, RuntimeError):
    """The simulator reached a state it cannot continue from (e.g. the physics diverged)."""


class RenderUnavailableError(OcgpError, RuntimeError):
    """No OpenGL context could be made for offscreen rendering."""


class MissingExtraError(OcgpError, ModuleNotFoundError):
    """A part of ocgp needs an optional dependency that is not installed; the message names
    the extra to install (``pip install 'ocgp[sim]'``). Also a ``ModuleNotFoundError``, so
    ``except ImportError`` still catches it."""


def describe(value: object, limit: int = 80) -> str:
    """A short repr of ``value`` for error messages, with arrays shown by shape and content."""
    try:
        import numpy as np

        if isinstance(value, np.ndarray):
            text = " ".join(np.array2string(value, threshold=8, precision=4).split())
            return f"array of shape {value.shape}: {text}"[: limit * 2]  # one line
    except ImportError:  # pragma: no cover - numpy is a hard dependency
        pass
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


_UNPRINTABLE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


def printable(text: object) -> str:
    """``text`` safe to print on a terminal: control characters (an escape sequence from a
    file's metadata or a recorded error, a carriage return, bidirectional overrides) shown
    as ``\\x1b``-style escapes instead of acted on; tabs and newlines kept."""
    return _UNPRINTABLE.sub(lambda m: f"\\x{ord(m.group()):02x}" if ord(m.group()) < 256
                            else f"\\u{ord(m.group()):04x}", str(text))


class RunInterrupted(KeyboardInterrupt):
    """A termination signal (SIGTERM, SIGHUP) turned into an exception, so that every exit
    path, Ctrl-C's included, unwinds through the same handlers: run directories record
    ``interrupted`` and the CLI prints one line. ``signum`` is the signal's number."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"terminated by signal {signum}")
        self.signum = signum
