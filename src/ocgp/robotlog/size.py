"""How big a log is, and whether its GPs would fit: both before the log is parsed.

Each object's GP holds at most :data:`ocgp.gp.online.MAX_POINTS` points (fewer when fitting
hyperparameters). :func:`peek_rows` finds a log's row count without parsing it, and
:func:`check_fit_size` refuses, from that count alone and before anything is allocated, a log
that would give a GP more, saying which stride would fit.
"""

from __future__ import annotations

import math
import os
import struct
import zipfile
import zlib
from pathlib import Path

from ocgp.errors import InvalidInputError
from ocgp.gp import fit as gp_fit
from ocgp.gp import online as gp_online
from ocgp.io.limits import LOG_BYTES, open_regular
from ocgp.io.npz import npz_shapes
from ocgp.models import boundary_count
from ocgp.robotlog.schema import check_stride

__all__ = ["check_fit_size", "peek_rows"]

_COUNT_BYTES = 256 * 2**20
"""CSV logs up to this size have their lines counted; larger ones are estimated."""
_PEEK_BYTES = 2**20


def peek_rows(path: str | Path) -> tuple[int, bool] | None:
    """How many data rows the log at ``path`` has, found without parsing it, and whether
    that is a count (True) or an estimate (False). Fast for any size (a fraction of a second).

    A CSV log of up to 256 MiB has its lines counted (an upper bound: comment and blank
    lines count too); a larger one is estimated from the length of its first lines. An NPZ
    log's rows are read from the header of its ``t`` array. None when the file cannot be
    peeked at; reading it then says what is wrong.
    """
    path = Path(path)
    try:
        if path.suffix.lower() == ".npz":
            shape = npz_shapes(path).get("t")
            return (int(shape[0]), True) if shape is not None and len(shape) == 1 else None
        with open_regular(path, "robot log", LOG_BYTES) as fh:
            size = os.fstat(fh.fileno()).st_size
            if size <= _COUNT_BYTES:
                lines, last = 0, b"\n"
                for chunk in iter(lambda: fh.read(2**23), b""):
                    lines, last = lines + chunk.count(b"\n"), chunk[-1:]
                return max(0, lines + (last != b"\n") - 1), True  # minus the header
            head = fh.read(_PEEK_BYTES)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error, struct.error):
        return None
    complete = head[: head.rfind(b"\n") + 1]
    if complete.count(b"\n") < 2:
        return None
    return max(0, int(size * complete.count(b"\n") / len(complete)) - 1), False


def check_fit_size(source: str, n_rows: int, *, same_row: bool = False, stride: int = 1,
                   interaction_radius: float | None = None,
                   boundary_spacing: float | None = None, fit_hyperparameters: bool = False,
                   estimated: bool = False, cli: bool = False) -> None:
    """Raise, before anything is allocated, if a log of ``n_rows`` rows would give one
    object's GP more points than it may hold.

    Each object's GP gets at most every training pair (:meth:`RobotLog.pairs` after
    ``stride``; which pairs fall within the interaction radius is known only after reading)
    plus the boundary samples on its interaction circle. The limit is
    :data:`ocgp.gp.online.MAX_POINTS`, or :data:`ocgp.gp.fit.MAX_FIT_POINTS` when fitting
    hyperparameters. The message says which stride would fit, as the CLI option if ``cli``;
    ``estimated`` marks ``n_rows`` as an estimate (:func:`peek_rows`).
    """
    check_stride(stride)
    limit = gp_fit.MAX_FIT_POINTS if fit_hyperparameters else gp_online.MAX_POINTS
    boundary = (boundary_count(interaction_radius, boundary_spacing)
                if interaction_radius is not None and boundary_spacing is not None else 0)
    pairs = max(0, n_rows - (0 if same_row else 1))
    points = -(-pairs // stride) + boundary
    if points <= limit:
        return
    flag = {"stride": "--stride ", "spacing": "--boundary-spacing ",
            "fit": "--fit-hyperparameters"} if cli else {
            "stride": "stride=", "spacing": "boundary_spacing=", "fit": "fit_hyperparameters"}
    over = (f"over the limit of {limit:,} points per GP"
            + (f" for {flag['fit']}" if fit_hyperparameters else ""))
    if boundary >= limit:  # no stride helps: thin the circle (to half the limit)
        spacing = 2 * math.pi * float(interaction_radius or 0.0) / (limit // 2)
        raise InvalidInputError(
            f"{boundary:,} boundary samples on each interaction circle alone are {over}; use "
            f"{flag['spacing']}{spacing:.2g} or more")
    need = -(-pairs // (limit - boundary))
    instead = (f" or leave out {flag['fit']}" if fit_hyperparameters
               and points <= gp_online.MAX_POINTS else "")
    what = f"{'about ' if estimated else ''}{n_rows:,} rows"
    parts = f"{-(-pairs // stride):,} training pairs" + (
        f" (one in {stride})" if stride > 1 else "") + (
        f" + {boundary:,} boundary samples" if boundary else "")
    raise InvalidInputError(
        f"{source} has {what}: each object's GP would get up to {points:,} points ({parts}), "
        f"{over}; use {flag['stride']}{need}{instead}")
