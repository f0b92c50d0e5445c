"""A sweep's size (issue 21, item 6): planned lazily, a hard cap, and one line on the cost of a
large one before it starts; Ray addresses checked in one line before any connection."""

from __future__ import annotations

import collections.abc
from pathlib import Path
from typing import Any

import pytest

from ocgp.errors import InvalidInputError
from ocgp.experiments.plan.episode import PlanConfig
from ocgp.experiments.sweep import run as sweep
from ocgp.experiments.sweep.backends import QUEUED_PER_WORKER, SweepJob, _run_pool, parse_address
from ocgp.experiments.sweep.size import LARGE_SWEEP, cost_line


def test_the_jobs_are_made_as_they_are_taken_and_the_cost_is_said(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    seen: dict[str, Any] = {}

    def run_jobs(jobs: Any, backend: str, workers: int, address: str | None, on_row: Any,
                 progress: bool, done: int, total: int) -> None:
        seen.update(lazy=isinstance(jobs, collections.abc.Iterator), done=done, total=total,
                    first=[next(jobs) for _ in range(3)])

    monkeypatch.setattr(sweep, "run_jobs", run_jobs)
    monkeypatch.setattr(sweep, "write_summary", lambda *a, **k: None)  # no rows: no table
    cfg = sweep.SweepConfig(seeds="0-2999", jobs=2)  # 5 pairs: 15,000 episodes
    sweep.run_sweep(cfg, tmp_path / "s", progress=True)
    assert seen["lazy"] and (seen["done"], seen["total"]) == (0, 15_000)
    assert [(j.cfg.seed, j.fields["pair"]) for j in seen["first"]] == [
        (0, cfg.pairs[0]), (0, cfg.pairs[1]), (0, cfg.pairs[2])]
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if x.startswith("plan-sweep:"))
    assert "15,000 episodes to run" in line and "CPU-hours" in line and "on 2 workers" in line


def test_the_cost_line_is_for_large_sweeps_and_uses_the_rows_done() -> None:
    assert cost_line(LARGE_SWEEP - 1, LARGE_SWEEP, 2, {"floating"}, []) is None
    rows = [{"cpu_s": 36.0}] * 5
    line = cost_line(1000, 1005, 4, {"floating"}, rows)
    assert line is not None
    assert "1,000 episodes to run (of 1,005)" in line and "10.0 CPU-hours at ~36.0 s" in line
    assert "2.5 h on 4 workers" in line and "episodes done" in line


def test_the_local_pool_takes_jobs_only_as_workers_free_up() -> None:
    drawn: list[int] = []
    cfg = PlanConfig(planner="straight", figures=False)
    cfg = sweep.replace(cfg, safe=sweep.replace(cfg.safe, max_steps=1))

    def jobs() -> collections.abc.Iterator[SweepJob]:
        for seed in range(8):
            drawn.append(seed)
            yield SweepJob(sweep.replace(cfg, seed=seed), {"pair": "straight"})

    at_row: list[int] = []
    _run_pool(jobs(), 1, lambda row: at_row.append(len(drawn)))
    assert len(at_row) == 8
    # Not all 8 drawn up front: at most two rounds of the queue, whatever the timing (the
    # pool may finish both queued one-step jobs before this thread looks).
    assert at_row[0] <= 2 * QUEUED_PER_WORKER + 1 < 8


@pytest.mark.parametrize(("address", "parsed"), [
    ("127.0.0.1:6379", ("127.0.0.1", 6379)), ("head.example.org:1", ("head.example.org", 1)),
    ("[::1]:65535", ("::1", 65535)), ("ray://10.0.0.2:10001", ("10.0.0.2", 10001)),
    ("auto", None),
])
def test_ray_addresses_that_parse(address: str, parsed: tuple[str, int] | None) -> None:
    assert parse_address(address) == parsed


@pytest.mark.parametrize("address", ["host/x:1", "127.0.0.1:65536", "h:0", "h:", ":80", "h",
                                     "h:8x", "a b:1", "http://h:1", "h:-1", "-h:1"])
def test_ray_addresses_that_do_not(address: str) -> None:
    with pytest.raises(InvalidInputError, match="is not a Ray address") as info:
        parse_address(address)
    assert len(str(info.value).splitlines()) == 1 and repr(address) in str(info.value)


def test_the_refusal_suggests_seed_ranges_that_fit() -> None:
    from ocgp.errors import InvalidInputError
    from ocgp.experiments.sweep.size import check_size

    with pytest.raises(InvalidInputError, match=r"at most 2,000 \(e\.g\. --seeds 0-1999, then "
                                                r"2000-3999\)"):
        check_size(10, 5000, 5)
    with pytest.raises(InvalidInputError, match="even for one seed; make the grid smaller"):
        check_size(50_000, 1, 5)
    assert check_size(4, 50, 5) == 1000
