"""How big a sweep may be, and what a big one will cost, said before it starts.

A sweep is planned lazily (:func:`ocgp.experiments.sweep.run.run_sweep` makes each episode's job
only when a worker is free for it), so its size costs no memory up front; its rows, one per
finished episode, are kept until the table is written. :data:`MAX_SWEEP_EPISODES` bounds
that: a larger sweep is refused in one line that says how to split it. From
:data:`LARGE_SWEEP` episodes on, :func:`cost_line` gives the one line printed before the
first episode: how many episodes, and the CPU time and wall time they will take at
:data:`EPISODE_CPU_S` per episode (or at the mean of the rows already done, when resuming).
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable
from typing import Any

from ocgp.errors import InvalidInputError

__all__ = ["EPISODE_CPU_S", "LARGE_SWEEP", "MAX_SWEEP_EPISODES", "check_size", "cost_line"]

MAX_SWEEP_EPISODES = 100_000
"""Most episodes one sweep runs (cells x seeds x pairs): some 55 CPU-hours of the floating
robot's episodes and 100 MB of rows kept for the table; split a larger study into sweeps over
seed ranges."""

LARGE_SWEEP = 1_000
"""From this many episodes to run on, the sweep says what it will cost before it starts."""

EPISODE_CPU_S = {"floating": 2.0, "panda": 1.5}
"""Seconds (one BLAS thread) of a planning episode, by robot. Floating: the mean ``cpu_s`` of
the five default pairs on ``paper`` seeds 0-3, 1.7 s (medians by pair 0.1 s ``straight`` to
5.6 s ``safe/oc_plain``; measured for issue 21), rounded up. Panda: the mean ``cpu_s`` of the
README's 80 arm episodes (four pairs on ``paper`` seeds 0-19, base 0.23 m behind the start),
1.14 s, rounded up. A rough figure: ``crowded`` and ``clutter``
episodes take longer."""


def check_size(cells: int, seeds: int, pairs: int) -> int:
    """The number of episodes, ``cells * seeds * pairs``; above :data:`MAX_SWEEP_EPISODES` an
    :class:`InvalidInputError` naming the product."""
    total = cells * seeds * pairs
    if total > MAX_SWEEP_EPISODES:
        per_seed = max(1, cells * pairs)
        most = MAX_SWEEP_EPISODES // per_seed
        what = (f"plan-sweep: {total:,} episodes ({cells:,} grid cells x {seeds:,} seeds x "
                f"{pairs} pairs) is more than {MAX_SWEEP_EPISODES:,} in one sweep")
        if most == 0:
            raise InvalidInputError(f"{what}, even for one seed; make the grid smaller")
        raise InvalidInputError(f"{what}; split the seeds into sweeps of at most {most:,} "
                                f"(e.g. --seeds 0-{most - 1}, then {most}-{2 * most - 1})")
    return total


def _per_episode(robots: Iterable[str], done_rows: list[dict[str, Any]]) -> tuple[float, str]:
    """CPU seconds per episode and where the figure comes from."""
    measured = [float(r["cpu_s"]) for r in done_rows
                if isinstance(r.get("cpu_s"), int | float) and not r.get("error")]
    if len(measured) >= 5:
        return statistics.fmean(measured), "the mean of the episodes done"
    costs = [EPISODE_CPU_S.get(robot, max(EPISODE_CPU_S.values())) for robot in robots]
    return max(costs, default=EPISODE_CPU_S["floating"]), "a typical episode"


def cost_line(to_run: int, total: int, workers: int, robots: Iterable[str],
              done_rows: list[dict[str, Any]]) -> str | None:
    """``"plan-sweep: 100,000 episodes to run, about 55.6 CPU-hours at ~2.0 s each (a typical
    episode); about 27.8 h on 2 workers"``, or None below :data:`LARGE_SWEEP` episodes."""
    if to_run < LARGE_SWEEP:
        return None
    per, source = _per_episode(robots, done_rows)
    cpu_h = to_run * per / 3600.0
    wall_h = cpu_h / max(1, workers)
    of = f" (of {total:,})" if total != to_run else ""
    return (f"plan-sweep: {to_run:,} episodes to run{of}, about {cpu_h:,.1f} CPU-hours at "
            f"~{per:.1f} s each ({source}); about {wall_h:,.1f} h on {workers} workers")
