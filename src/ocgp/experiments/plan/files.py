"""What a finished planning episode writes beside its data: ``maps.npz`` (the final
worst-case maps, for the figures and the recording) and ``episode.rrd`` (``--rerun``). Each
failure is a warning line, never an exception: the episode is already on disk."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

import numpy as np

from ocgp.io.rundir import RunDir

__all__ = ["Maps", "save_maps", "write_rerun"]


Maps = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""``X, Y, mean, std`` of the final worst-case maps."""


def save_maps(final_maps: Callable[[], Maps] | None, rundir: RunDir) -> Maps | None:
    """The final worst-case maps, saved as ``maps.npz`` (``X``, ``Y``, ``mean``, ``std``) for
    the figures and the recording; None for the straight line (no model) or when the maps
    cannot be computed (a warning line: the episode is already on disk)."""
    if final_maps is None:
        return None
    try:
        maps = final_maps()
        rundir.save_arrays("maps.npz", **dict(zip(("X", "Y", "mean", "std"), maps, strict=True)))
    except Exception as exc:  # noqa: BLE001 - the maps never lose the episode
        print(f"ocgp: warning: {rundir.path}: maps.npz: {type(exc).__name__}: {exc}",
              file=sys.stderr)
        return None
    return maps


def write_rerun(rundir: RunDir, metrics: dict[str, Any]) -> None:
    """``episode.rrd`` from the finished run directory; a failure is a warning line and
    ``rerun_error`` in the metrics, never an exception (the episode is already on disk)."""
    try:
        from ocgp.experiments.plan.rerun_export import write_episode_rrd

        write_episode_rrd(rundir)  # the live RunDir: status.json names the recording
        metrics["rerun"] = "written"
    except Exception as exc:  # noqa: BLE001 - the recording never loses the episode
        metrics["rerun"] = "failed"
        metrics["rerun_error"] = f"episode.rrd: {type(exc).__name__}: {exc}"
        print(f"ocgp: warning: {rundir.path}: {metrics['rerun_error']}", file=sys.stderr)
