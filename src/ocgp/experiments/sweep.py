"""``plan-sweep``: every planner/model pair on every seed, in worker processes, resumable.

A sweep directory holds ``rows.jsonl`` (one line per finished episode, appended as each
ends, so a killed sweep keeps them), ``results.csv`` (the rows sorted by pair and seed),
``summary.md``, ``sweep.png``, ``metrics.json`` and ``report.html``; with figures, every
episode's run directory under ``episodes/``. ``resume=True`` keeps the episodes already
complete and recomputes the rest, giving the same ``results.csv`` as an uninterrupted sweep
(timing columns aside).

Workers end with their parent, whatever ends it: they ignore Ctrl-C (the parent stops
them), and each watches its parent's pid and exits when it is gone (SIGKILL included).
"""

from __future__ import annotations

import csv
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import replace
from io import StringIO
from pathlib import Path
from typing import Any, Literal, Self, cast

import numpy as np
from pydantic import model_validator
from tqdm import tqdm

from ocgp.errors import ConfigError, InvalidInputError
from ocgp.experiments.planning import PAIRS, PlanConfig, run_episode
from ocgp.experiments.runfiles import write_config, write_report
from ocgp.io.config import config_class, config_to_dict, load_config, setting
from ocgp.io.rundir import RunDir
from ocgp.io.status import read_status
from ocgp.io.steplog import StepLog, read_records

__all__ = [
    "COLUMNS",
    "SweepConfig",
    "parse_seeds",
    "run_sweep",
    "summarise",
    "summary_markdown",
]

COLUMNS = ("pair", "seed", "success", "reached_goal", "fallen", "max_tip_deg", "violations",
           "steps", "observations", "planner_ms_median", "wall_s", "end", "figures_error")
"""Columns of ``results.csv``; ``planner_ms_median`` and ``wall_s`` are the timing ones."""

TIMING_COLUMNS = ("planner_ms_median", "wall_s")


@config_class
class SweepConfig:
    """``ocgp experiment plan-sweep``: every planner/model pair on every seed."""

    seeds: str = setting(default="0-19", help="seeds, e.g. 0-19 or 0,3,5-7")
    pairs: list[str] = setting(default_factory=lambda: list(PAIRS),
                               help="planner/model pairs: safe/oc, safe/fs, straight")
    jobs: int = setting(default=0, ge=0, le=64, help="worker processes (0: all cores)")
    episode: PlanConfig = setting(default_factory=lambda: PlanConfig(figures=False))

    @model_validator(mode="after")
    def _check_pairs_and_seeds(self) -> Self:
        """Every pair known and named once; the seeds readable (:func:`parse_seeds`)."""
        if not self.pairs:
            raise ValueError(f"pairs is empty; expected some of {list(PAIRS)}")
        bad = [p for p in self.pairs if p not in PAIRS]
        if bad:
            raise ValueError(f"pairs has {bad[0]!r}; expected some of {list(PAIRS)}")
        twice = sorted({p for p in self.pairs if self.pairs.count(p) > 1})
        if twice:
            raise ValueError(f"pairs names {twice[0]!r} twice; name each pair once")
        parse_seeds(self.seeds)
        return self


def parse_seeds(text: str) -> list[int]:
    """``"0-19"`` or ``"0,3,5-7"`` -> list of ints; an error names the bad part, and a seed
    named twice is an error (it would run the same episode twice)."""
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(v) for v in part.split("-", 1))
                if hi < lo:
                    raise ValueError
                if hi - lo > 1_000_000:
                    raise InvalidInputError(f"seeds={text!r}: {part!r} spans more than a "
                                            "million seeds")
                seeds.extend(range(lo, hi + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise InvalidInputError(f"seeds={text!r}: cannot read {part!r}; use e.g. 0-19 "
                                    "or 0,3,5-7") from None
    if not seeds or min(seeds) < 0 or max(seeds) > 2**32 - 1:
        raise InvalidInputError(f"seeds={text!r} must name seeds from 0 to 2**32 - 1")
    if len(set(seeds)) != len(seeds):
        seen: set[int] = set()
        twice = next(s for s in seeds if s in seen or seen.add(s))  # type: ignore[func-returns-value]
        raise InvalidInputError(f"seeds={text!r} names seed {twice} twice; name each seed once")
    return seeds


def _pair_config(base: PlanConfig, pair: str, seed: int) -> PlanConfig:
    planner, _, model = pair.partition("/")
    return replace(base, seed=seed, planner=cast(Literal["safe", "straight"], planner),
                   model=cast(Literal["oc", "fs"], model or base.model))


def _episode_dir(rundir: RunDir, pair: str, seed: int) -> Path:
    return rundir.path / "episodes" / f"{pair.replace('/', '-')}-s{seed}"


# ---------------------------------------------------------------------------- workers
def _watch_parent(parent: int) -> None:
    """Exit this worker as soon as its parent is gone (re-parented: ``getppid`` changes)."""
    while True:
        time.sleep(0.2)
        if os.getppid() != parent:
            os._exit(1)


def _worker_init(parent: int) -> None:
    """Worker start-up: Ctrl-C is the parent's to handle (it stops the workers), and a
    watchdog ends the worker if the parent dies without doing so."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("MUJOCO_GL", "egl")
    # tqdm's default lock is a multiprocessing semaphore, registered with the parent's
    # resource tracker; a worker stopped mid-episode could not unregister it, and the tracker
    # would print a leak warning. A thread lock serves a worker that shows no bars.
    tqdm.set_lock(threading.RLock())
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="ocgp-parent-watch").start()


def _sweep_job(args: tuple[PlanConfig, str, str | None]) -> dict[str, Any]:
    """One sweep episode; a failure becomes a row saying so instead of ending the sweep."""
    cfg, pair, out = args
    try:
        result = run_episode(cfg, out, overwrite=True, progress=False)
    except Exception as exc:  # noqa: BLE001 - reported in the table, the sweep goes on
        return {"pair": pair, "seed": cfg.seed, "success": False, "reached_goal": False,
                "fallen": 0, "max_tip_deg": float("nan"), "violations": 0, "steps": 0,
                "observations": 0, "planner_ms_median": None, "wall_s": 0.0,
                "end": f"error: {type(exc).__name__}: {exc}", "error": True}
    return {"pair": pair, "seed": cfg.seed, **result.metrics}


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@contextmanager
def _one_blas_thread() -> Iterator[None]:
    """One BLAS thread per worker: the workers already use every core, and oversubscribed
    BLAS threads would inflate the planning times the sweep reports. Spawned workers read
    these variables when they import numpy."""
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    os.environ.update({k: "1" for k in _THREAD_VARS})
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def _run_pool(jobs: list[tuple[PlanConfig, str, str | None]], workers: int,
              on_row: Any, progress: bool, done: int, total: int) -> None:
    """Run ``jobs`` on ``workers`` spawned processes, calling ``on_row(row)`` as each ends.
    On any exception (Ctrl-C and termination signals included) the workers are killed
    before it propagates."""
    if not jobs:
        return
    pool = ProcessPoolExecutor(max_workers=workers,
                               mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_init, initargs=(os.getpid(),))
    clean = False
    try:
        with tqdm(total=total, initial=done, desc="plan-sweep", unit="episode",
                  disable=not progress) as bar:
            pending: set[Future[dict[str, Any]]] = {pool.submit(_sweep_job, j) for j in jobs}
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    on_row(future.result())
                    bar.update(1)
        clean = True
    finally:
        if not clean:
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()  # the executor has no public way to stop running jobs
        pool.shutdown(wait=True, cancel_futures=True)


# ---------------------------------------------------------------------------- the sweep
def run_sweep(cfg: SweepConfig, out: str | Path, overwrite: bool = False,
              progress: bool = True, resume: bool = False) -> tuple[list[dict[str, Any]], Path]:
    """Every pair on every seed, in parallel; writes results.csv, summary.md and sweep.png.

    With ``resume``, ``out`` must be an earlier sweep of the same config: its complete
    episodes are kept and only the others run.
    """
    seeds = parse_seeds(cfg.seeds)
    if resume:
        _check_same_config(cfg, Path(out))
    with RunDir(out, overwrite=overwrite, resume=resume) as rundir:
        write_config(rundir, cfg)
        rows = _completed_rows(rundir, cfg) if resume else []
        done = {(r["pair"], r["seed"]) for r in rows}
        wanted = [(pair, seed) for seed in seeds for pair in cfg.pairs]
        jobs = [(_pair_config(cfg.episode, pair, seed), pair,
                 str(_episode_dir(rundir, pair, seed)) if cfg.episode.figures else None)
                for pair, seed in wanted if (pair, seed) not in done]
        log = _open_rows_log(rundir, rows)
        try:
            def on_row(row: dict[str, Any]) -> None:
                rows.append(row)
                log.append(**row)
                _write_rows(rundir, rows)  # keep what is done if a later episode fails

            with _one_blas_thread():
                _run_pool(jobs, cfg.jobs or os.cpu_count() or 1, on_row, progress,
                          len(wanted) - len(jobs), len(wanted))
        finally:
            log.close()
        rows = [r for r in rows if (r["pair"], r["seed"]) in set(wanted)]
        rows.sort(key=lambda r: (cfg.pairs.index(r["pair"]), r["seed"]))
        _write_rows(rundir, rows)
        _write_summary(rundir, rows, cfg, seeds, resumed=len(wanted) - len(jobs))
        return rows, rundir.path


def _check_same_config(cfg: SweepConfig, out: Path) -> None:
    """A resumed sweep must have the config it started with; name the first key that
    differs."""
    stored = out / "config.toml"
    if not stored.is_file():
        raise InvalidInputError(f"cannot resume '{out}': it has no config.toml of a sweep")
    before = config_to_dict(load_config(SweepConfig, stored))
    now = config_to_dict(cfg)
    before.pop("jobs", None)
    now.pop("jobs", None)  # the number of workers does not change the results
    key = _first_difference(before, now)
    if key is not None:
        raise ConfigError(f"cannot resume '{out}': {key} is {_get(now, key)!r} here "
                          f"but {_get(before, key)!r} in its config.toml; resume with the "
                          "same settings (or no --config/--set at all)")


def _first_difference(a: Any, b: Any, prefix: str = "") -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            diff = _first_difference(a.get(key), b.get(key), f"{prefix}{key}.")
            if diff is not None:
                return diff
        return None
    return None if a == b else prefix.rstrip(".")


def _get(data: dict[str, Any], dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(data, dict):
            return None
        data = data.get(part)  # type: ignore[assignment]
    return data


def _completed_rows(rundir: RunDir, cfg: SweepConfig) -> list[dict[str, Any]]:
    """Rows of the earlier attempt that need not run again: finished without an error and,
    with figures, with a complete episode directory."""
    path = rundir.path / "rows.jsonl"
    if not path.is_file():
        return []
    rows: dict[tuple[str, int], dict[str, Any]] = {}
    for row in read_records(path):
        if row.get("error") or not {"pair", "seed"} <= set(row):
            continue
        if cfg.episode.figures:
            status = read_status(_episode_dir(rundir, row["pair"], int(row["seed"])))
            if status is None or status["state"] != "complete":
                continue
        rows[(row["pair"], int(row["seed"]))] = row
    return list(rows.values())


def _open_rows_log(rundir: RunDir, rows: list[dict[str, Any]]) -> StepLog:
    """``rows.jsonl`` rewritten with the rows kept, then appended to as episodes end."""
    log = rundir.stream("rows.jsonl")
    for row in rows:
        log.append(**row)
    return log


def _write_rows(rundir: RunDir, rows: list[dict[str, Any]]) -> None:
    buffer = StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(COLUMNS), extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow(row)
    rundir.write_text("results.csv", buffer.getvalue())


def _write_summary(rundir: RunDir, rows: list[dict[str, Any]], cfg: SweepConfig,
                   seeds: list[int], resumed: int) -> None:
    summary = summarise(rows, cfg.pairs)
    rundir.write_text("summary.md", summary_markdown(summary, cfg))
    rundir.write_metrics({"pairs": summary, "seeds": seeds, "resumed_episodes": resumed})
    from ocgp.viz.sweep import plot_sweep_summary

    rundir.save_figure(plot_sweep_summary(summary), "sweep.png")
    write_report(
        rundir,
        f"Planning sweep: {cfg.episode.scene}, seeds {cfg.seeds}", metrics={"pairs": summary},
        sections=[("Success, violations and steps per pair", "sweep.png",
                   "Bars: share of seeds with success (goal reached, no angle above the "
                   "threshold), mean steps with an angle above the threshold, mean steps; "
                   "whiskers span the seeds' range.")],
        summary=summary_markdown(summary, cfg))


def summarise(rows: list[dict[str, Any]], pairs: list[str]) -> dict[str, dict[str, Any]]:
    """Per pair: episodes, successes, violated episodes, fallen episodes, step statistics."""
    out: dict[str, dict[str, Any]] = {}
    for pair in pairs:
        mine = [r for r in rows if r["pair"] == pair]
        if not mine:
            continue
        steps = np.array([r["steps"] for r in mine], dtype=float)
        viol = np.array([r["violations"] for r in mine], dtype=float)
        ms = [r["planner_ms_median"] for r in mine if r["planner_ms_median"] is not None]
        tips = [r["max_tip_deg"] for r in mine if r["max_tip_deg"] is not None]
        out[pair] = {
            "episodes": len(mine),
            "errors": int(sum(bool(r.get("error")) for r in mine)),
            "figure_errors": int(sum(bool(r.get("figures_error")) for r in mine)),
            "success": int(sum(bool(r["success"]) for r in mine)),
            "reached_goal": int(sum(bool(r["reached_goal"]) for r in mine)),
            "violated": int(sum(r["violations"] > 0 for r in mine)),
            "any_fallen": int(sum(r["fallen"] > 0 for r in mine)),
            "violations_mean": round(float(viol.mean()), 2),
            "violations_max": int(viol.max()),
            "steps_mean": round(float(steps.mean()), 1),
            "steps_min": int(steps.min()),
            "steps_max": int(steps.max()),
            "max_tip_deg_max": round(float(np.nanmax(tips)), 2)
            if any(np.isfinite(t) for t in tips) else None,
            "planner_ms_median": round(float(np.median(ms)), 2) if ms else None,
            "wall_s_mean": round(float(np.mean([r["wall_s"] for r in mine])), 1),
        }
    return out


def summary_markdown(summary: dict[str, dict[str, Any]], cfg: SweepConfig) -> str:
    """The sweep's table in Markdown, with a line on episodes that failed."""
    lines = [f"Scene `{cfg.episode.scene}`, seeds {cfg.seeds}, threshold "
             f"{cfg.episode.safe.threshold_deg:g} deg.", "",
             "| pair | success | reached goal | threshold violated | any fallen | "
             "mean steps | planner ms (median) | mean wall s |",
             "|---|---|---|---|---|---|---|---|"]
    for pair, s in summary.items():
        n = s["episodes"]
        ms = "-" if s["planner_ms_median"] is None else f"{s['planner_ms_median']:.1f}"
        lines.append(f"| {pair} | {s['success']}/{n} | {s['reached_goal']}/{n} | "
                     f"{s['violated']}/{n} | {s['any_fallen']}/{n} | {s['steps_mean']:.0f} | "
                     f"{ms} | {s['wall_s_mean']:.1f} |")
    failed = {pair: s["errors"] for pair, s in summary.items() if s.get("errors")}
    if failed:
        lines += ["", "Episodes that failed with an error (see results.csv, column end): "
                  + ", ".join(f"{pair}: {k}" for pair, k in failed.items()) + "."]
    figs = {pair: s["figure_errors"] for pair, s in summary.items() if s.get("figure_errors")}
    if figs:
        lines += ["", "Episodes whose figures failed (their results stand; see results.csv, "
                  "column figures_error): "
                  + ", ".join(f"{pair}: {k}" for pair, k in figs.items()) + "."]
    return "\n".join(lines) + "\n"
