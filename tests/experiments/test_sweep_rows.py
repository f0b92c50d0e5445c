"""results.csv while a sweep runs: rewritten at most every ``_RESULTS_EVERY_S`` seconds (it
cost O(rows^2) when rewritten after every episode), and written with every finished row when
the sweep stops early. The episodes are stand-ins (no simulation): only the bookkeeping is
under test."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import pytest

from ocgp.experiments.sweep import run as sweep
from ocgp.experiments.sweep.backends import SweepJob, error_row


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path / "results.csv") as fh:
        return list(csv.DictReader(fh))


def _fake_jobs(stop_after: int | None, seen: list[int]) -> Any:
    """A ``run_jobs`` that finishes each job at once (an error row), records how many rows
    results.csv had after each, and raises KeyboardInterrupt after ``stop_after`` jobs."""
    def run_jobs(jobs: list[SweepJob], backend: str, workers: int, address: str | None,
                 on_row: Any, progress: bool, done: int, total: int) -> None:
        for i, job in enumerate(jobs):
            if stop_after is not None and i == stop_after:
                raise KeyboardInterrupt
            on_row(error_row(job, "stand-in"))
            out = Path(job.out).parent.parent if job.out else None
            seen.append(len(_rows(out)) if out and (out / "results.csv").is_file() else -1)
    return run_jobs


def _config(seeds: str) -> sweep.SweepConfig:
    return sweep.SweepConfig(seeds=seeds, pairs=["straight"], jobs=1)


def _one_job_with_figures(seeds: str) -> sweep.SweepConfig:
    """The test sweep on one worker with figures on (the configuration both tests need)."""
    cfg = _config(seeds)
    return sweep.SweepConfig(seeds=cfg.seeds, pairs=cfg.pairs, jobs=1,
                             episode=sweep.replace(cfg.episode, figures=True))


def test_the_finished_table_has_every_row_in_order(monkeypatch: pytest.MonkeyPatch,
                                                         tmp_path: Path) -> None:
    seen: list[int] = []
    monkeypatch.setattr(sweep, "run_jobs", _fake_jobs(None, seen))
    rows, out = sweep.run_sweep(_config("0-5"), tmp_path / "s", progress=False)
    assert len(rows) == 6 and [int(r["seed"]) for r in _rows(out)] == list(range(6))


def test_rows_are_written_every_time_with_no_interval(monkeypatch: pytest.MonkeyPatch,
                                                       tmp_path: Path) -> None:
    monkeypatch.setattr(sweep, "_RESULTS_EVERY_S", 0.0)
    seen: list[int] = []
    cfg = _one_job_with_figures("0-3")
    monkeypatch.setattr(sweep, "run_jobs", _fake_jobs(None, seen))
    sweep.run_sweep(cfg, tmp_path / "s", progress=False)
    assert seen == [1, 2, 3, 4]


def test_a_sweep_stopped_early_keeps_its_finished_rows(monkeypatch: pytest.MonkeyPatch,
                                                       tmp_path: Path) -> None:
    monkeypatch.setattr(sweep, "_RESULTS_EVERY_S", 3600.0)
    seen: list[int] = []
    cfg = _one_job_with_figures("0-5")
    monkeypatch.setattr(sweep, "run_jobs", _fake_jobs(3, seen))
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(cfg, tmp_path / "s", progress=False)
    assert seen == [-1, -1, -1]  # not rewritten while it ran (the interval is an hour)
    assert [int(r["seed"]) for r in _rows(tmp_path / "s")] == [0, 1, 2]
