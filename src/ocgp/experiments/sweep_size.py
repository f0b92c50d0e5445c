"""How big a sweep may be, and what a big one will cost, said before it starts.

A sweep is planned lazily (:func:`ocgp.experiments.sweep.run_sweep` makes each episode's job
only when a worker is free for it), so its size costs no memory up front; its rows, one per
finished episode, are kept until the table is written. :data:`MAX_SWEEP_EPISODES` bounds
that: a larger sweep is refused in one line that says how to split it. From
:data:`LARGE_SWEEP` episodes on, :func:`cost_line` gives the one line printed before the
first episode: how many episodes, and the CPU time and wall time they will take at
:data:`EPISODE_CPU_S` per episode (or at the median of the rows already done, when resuming).
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable
from typing import Any

from ocgp.errors import InvalidInputError

__all__ = ["EPISODE_CPU_S", "LARGE_SWEEP", "MAX_SWEEP_EPISODES", "check_size", "cost_line"]

MAX_SWEEP_EPISODES = 100_000
"""Most episodes one sweep runs (cells x seeds x pairs): about 140 CPU-hours of the floating
robot's episodes and some 100 MB of rows; split a larger study into sweeps over seed ranges."""

LARGE_SWEEP = 1_000
"""From this many episodes to run on, the sweep says what it will cost before it starts."""

EPISODE_CPU_S = {"floating": 5.0, "panda": 7.0}
"""CPU seconds (one BLAS thread) of a planning episode, by robot: the median ``cpu_s`` of the
default pairs over seeds 0-19 of ``paper`` (floating, measured for issue 21: 3.5-6.5 s by
pair) and the arm's 80 episodes in 4 min 35 s on two workers (README). A rough figure: the
``crowded`` and ``clutter`` episodes take longer, the ``straight`` ones far less."""


def check_size(cells: int, seeds: int, pairs: int) -> int:
    """The number of episodes, ``cells * seeds * pairs``; above :data:`MAX_SWEEP_EPISODES` an
    :class:`InvalidInputError` naming the product."""
    total = cells * seeds * pairs
    if total > MAX_SWEEP_EPISODES:
        raise InvalidInputError(
            f"plan-sweep: {total:,} episodes ({cells:,} grid cells x {seeds:,} seeds x "
            f"{pairs} pairs) is more than {MAX_SWEEP_EPISODES:,} in one sweep; split the "
            f"seeds into sweeps of at most {MAX_SWEEP_EPISODES // max(1, cells * pairs):,} "
            "(e.g. --seeds 0-9999, then 10000-19999)")
    return total


def _per_episode(robots: Iterable[str], done_rows: list[dict[str, Any]]) -> tuple[float, str]:
    """CPU seconds per episode and where the figure comes from."""
    measured = [float(r["cpu_s"]) for r in done_rows
                if isinstance(r.get("cpu_s"), int | float) and not r.get("error")]
    if len(measured) >= 5:
        return statistics.median(measured), "the median of the episodes done"
    costs = [EPISODE_CPU_S.get(robot, max(EPISODE_CPU_S.values())) for robot in robots]
    return max(costs, default=EPISODE_CPU_S["floating"]), "a typical episode"


def cost_line(to_run: int, total: int, workers: int, robots: Iterable[str],
              done_rows: list[dict[str, Any]]) -> str | None:
    """``"plan-sweep: 500,005 episodes to run, about 694 CPU-hours at ~5 s each (a typical
    episode); about 347 h on 2 workers"``, or None below :data:`LARGE_SWEEP` episodes."""
    if to_run < LARGE_SWEEP:
        return None
    per, source = _per_episode(robots, done_rows)
    cpu_h = to_run * per / 3600.0
    wall_h = cpu_h / max(1, workers)
    of = f" (of {total:,})" if total != to_run else ""
    return (f"plan-sweep: {to_run:,} episodes to run{of}, about {cpu_h:,.1f} CPU-hours at "
            f"~{per:.1f} s each ({source}); about {wall_h:,.1f} h on {workers} workers")
