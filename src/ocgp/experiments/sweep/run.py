"""``plan-sweep``: every planner/model pair on every seed and grid cell, resumable, on a local
pool of worker processes or on Ray.

A sweep directory holds ``rows.jsonl`` (one line per finished episode, appended as each ends,
so a killed sweep keeps them), ``results.csv`` (the rows sorted by grid cell, pair and seed:
the grid's columns first), ``summary.md``, ``sweep.png``, ``metrics.json`` and
``report.html`` (:mod:`ocgp.experiments.sweep.report`); with figures, every episode's run
directory under ``episodes/``. ``resume=True`` keeps the episodes already complete and
recomputes the rest, giving the same ``results.csv`` as an uninterrupted sweep (timing
columns aside), whichever backend ran either attempt (:mod:`ocgp.experiments.sweep.backends`).

The pieces: :mod:`~ocgp.experiments.sweep.config` (the config, the seeds),
:mod:`~ocgp.experiments.sweep.grid` (``--grid``), :mod:`~ocgp.experiments.sweep.backends`
(where episodes run), :mod:`~ocgp.experiments.sweep.report` (the table and figures) and
:mod:`~ocgp.experiments.stats` (Wilson intervals).
"""

from __future__ import annotations

import csv
import os
import sys
import time
from dataclasses import replace
from io import StringIO
from pathlib import Path
from typing import Any

from ocgp.errors import ConfigError, InvalidInputError
from ocgp.experiments.plan.config import LIBRARY_MODELS
from ocgp.experiments.plan.episode import PlanConfig
from ocgp.experiments.plan.models import MODELS, PLANNERS
from ocgp.experiments.runfiles import write_config
from ocgp.experiments.scene.catalog import (
    FILE_SCENE,
    RUN_SCENE_FILE,
    SCENE_FAMILIES,
    episode_scene,
    scene_file_path,
)
from ocgp.experiments.sweep.backends import SweepJob, require_backend, run_jobs
from ocgp.experiments.sweep.config import SweepConfig, parse_seeds
from ocgp.experiments.sweep.grid import GridCell, expand_grid
from ocgp.experiments.sweep.report import summarise, summary_markdown, write_summary
from ocgp.experiments.sweep.size import check_size, cost_line
from ocgp.extras import require_extras
from ocgp.io.atomic import to_jsonable
from ocgp.io.config import config_to_dict, load_config
from ocgp.io.rundir import RunDir
from ocgp.io.status import read_status
from ocgp.io.steplog import StepLog, read_records
from ocgp.io.versions import runtime_versions

__all__ = [
    "ARM_COLUMNS",
    "COLUMNS",
    "DISPLACEMENT_COLUMNS",
    "TIMING_COLUMNS",
    "SweepConfig",
    "parse_seeds",
    "run_sweep",
    "summarise",
    "summary_markdown",
]

COLUMNS = ("pair", "seed", "success", "reached_goal", "fallen", "max_tip_deg", "violations",
           "steps", "observations", "planner_ms_median", "wall_s", "end", "figures_error")
"""Columns of ``results.csv`` after the grid's (one per grid key, named by it);
``planner_ms_median`` and ``wall_s`` are the timing ones."""

TIMING_COLUMNS = ("planner_ms_median", "wall_s")

DISPLACEMENT_COLUMNS = ("max_displacement_mm", "displacement_violations",
                        "success_displacement")
"""Columns added when the episodes keep a ``displacement_bound``: the farthest any object
moved in one step (mm), the steps above the bound, and the goal reached with none."""

ARM_COLUMNS = ("arm_contacts", "ik_error_m_median", "unreachable_steps")
"""Columns added when a cell's robot is an arm: steps in which a link other than the tool
touched a bottle, the median tool-tip tracking error (m) and the steps with an unreachable
target."""

_RESULTS_EVERY_S = 10.0
"""Seconds between rewrites of results.csv while a sweep runs (rows.jsonl gets every row at
once): rewriting it after every episode cost O(rows^2), 80 ms per row at 2,000 rows, in a
driver that shares the cores with the workers."""

# Settings that do not change the results: a sweep may resume with others.
_RESUME_FREE = ("jobs", "backend", "address")


def _pair_config(base: PlanConfig, pair: str, seed: int) -> PlanConfig:
    planner, _, model = pair.partition("/")
    changes: dict[str, Any] = {"seed": seed, "planner": planner, "model": model or base.model}
    return replace(base, **changes)


def _episode_dir(rundir: RunDir, cell: GridCell, pair: str, seed: int) -> Path:
    middle = f"-{cell.slug}" if cell.values else ""
    return rundir.path / "episodes" / f"{pair.replace('/', '-')}{middle}-s{seed}"


def _row_key(row: dict[str, Any]) -> tuple[str, str, int]:
    return str(row.get("cell", "[]")), str(row["pair"]), int(row["seed"])


# ---------------------------------------------------------------------------- the sweep
def run_sweep(cfg: SweepConfig, out: str | Path, overwrite: bool = False,
              progress: bool = True, resume: bool = False,
              library: str | Path | None = None) -> tuple[list[dict[str, Any]], Path]:
    """Every pair on every seed and grid cell, on ``cfg.backend``; writes results.csv,
    summary.md, the figures and report.html.

    With ``resume``, ``out`` must be an earlier sweep of the same config (the number of jobs,
    the backend and the address may differ): its complete episodes are kept and only the
    others run. Bad grid values and a backend that cannot run here are refused before
    anything is written. ``library``: one model library every episode reads (with
    ``episode.prior.library``) and extends, shared by the workers (``--library DIR``; for
    lifelong chains, each with a library of its own, see :mod:`ocgp.experiments.sweep.lifelong`).
    """
    if cfg.lifelong:
        raise InvalidInputError("a lifelong sweep runs with ocgp.experiments.sweep.lifelong."
                                "run_lifelong (plan-sweep --lifelong)")
    if cfg.episode.prior.library and library is None:
        raise InvalidInputError("episode.prior.library = true needs a library: --library DIR")
    if library is not None:
        _check_library_pairs(cfg.pairs, cfg.episode.model)
    seeds = parse_seeds(cfg.seeds)
    cells = expand_grid(cfg.episode, cfg.grid)
    total = check_size(len(cells), len(seeds), len(cfg.pairs))
    texts = _scene_texts(cfg, cells)  # every scene file read and checked once, here
    require_backend(cfg.backend, cfg.address)
    arm_cells = any(c.config.robot != "floating" for c in cells)
    require_extras("sim", "viz", *(("arm",) if arm_cells else ()),
                   what="ocgp experiment plan-sweep" + (" --robot panda" if arm_cells else ""))
    if resume:
        _check_same_config(cfg, Path(out))
    with RunDir(out, overwrite=overwrite, resume=resume) as rundir:
        # The episodes import the simulator in their workers, not here: name its versions.
        rundir.note_versions(runtime_versions(include=("mujoco", "gymnasium", *(
            ("mink", "gymnasium_robotics") if arm_cells else ()))))
        base_text = texts.get(cfg.episode.scene_file) if cfg.episode.scene == FILE_SCENE \
            else None
        if base_text is not None:  # the sweep reproduces (and resumes) from its own folder
            rundir.write_text(RUN_SCENE_FILE, base_text)
            write_config(rundir, replace(cfg, episode=replace(
                cfg.episode, scene_file=Path(RUN_SCENE_FILE))))
        else:
            write_config(rundir, cfg)
        rows = _completed_rows(rundir, cfg, cells) if resume else []
        wanted = set(seeds)
        done = {_row_key(r) for r in rows if r["pair"] in cfg.pairs and r["seed"] in wanted}
        # Made one at a time as workers take them: a large sweep costs no memory up front.
        jobs = (_job(rundir, cfg, cell, pair, seed, texts, library)
                for cell in cells for seed in seeds for pair in cfg.pairs
                if (cell.ident, pair, seed) not in done)
        workers = cfg.jobs or os.cpu_count() or 1
        line = cost_line(total - len(done), total, workers,
                         {c.config.robot for c in cells}, rows)
        if line is not None:  # said even with --quiet: it is about the cost
            print(line, file=sys.stderr, flush=True)
        arm = any(c.config.robot != "floating" for c in cells)
        moved = any(c.config.displacement_bound is not None for c in cells)
        columns = [*cells[0].values, *COLUMNS, *(ARM_COLUMNS if arm else ()),
                   *(DISPLACEMENT_COLUMNS if moved else ())]
        log = _open_rows_log(rundir, rows)
        written = [time.monotonic()]
        try:
            def on_row(row: dict[str, Any]) -> None:
                rows.append(row)
                log.append(**to_jsonable(row))  # what --resume reads, at once; NaN as null
                if time.monotonic() - written[0] >= _RESULTS_EVERY_S:
                    _write_rows(rundir, rows, columns)
                    written[0] = time.monotonic()

            run_jobs(jobs, cfg.backend, workers, cfg.address or None, on_row, progress,
                     len(done), total)
        finally:
            log.close()
            _write_rows(rundir, rows, columns)  # keep what is done if a later one fails
        order = {c.ident: i for i, c in enumerate(cells)}
        rows = [r for r in rows
                if r.get("cell", "[]") in order and r["pair"] in cfg.pairs and r["seed"] in wanted]
        rows.sort(key=lambda r: (order[r.get("cell", "[]")], cfg.pairs.index(r["pair"]),
                                 r["seed"]))
        _write_rows(rundir, rows, columns)
        write_summary(rundir, rows, cfg, cells, seeds, resumed=len(done))
        return rows, rundir.path


def _check_library_pairs(pairs: list[str], default_model: str) -> None:
    """With a library, every pair must plan on an object-centric model (one line naming the
    first that does not)."""
    for pair in pairs:
        planner, _, model = pair.partition("/")
        if not PLANNERS[planner].uses_model or (model or default_model) not in LIBRARY_MODELS:
            raise InvalidInputError(
                f"--library: pair {pair!r} keeps no object-centric models for the library; "
                f"choose pairs of {', '.join(LIBRARY_MODELS)} (e.g. --set "
                "'pairs=[\"safe/oc\"]')")


def _job(rundir: RunDir, cfg: SweepConfig, cell: GridCell, pair: str, seed: int,
         texts: dict[Path | None, str], library: str | Path | None = None) -> SweepJob:
    fields: dict[str, Any] = {"pair": pair}
    if cell.values:
        fields.update(cell=cell.ident, grid=dict(cell.values))
    out = str(_episode_dir(rundir, cell, pair, seed)) if cfg.episode.figures else None
    text = texts.get(cell.config.scene_file) if cell.config.scene == FILE_SCENE else None
    plugins = tuple(dict.fromkeys((*SCENE_FAMILIES.modules(), *MODELS.modules(),
                                   *PLANNERS.modules())))
    return SweepJob(_pair_config(cell.config, pair, seed), fields, out, text, plugins,
                    None if library is None else str(library))


def _scene_texts(cfg: SweepConfig, cells: list[GridCell]) -> dict[Path | None, str]:
    """The text of every scene file the cells name, each read and checked once (a bad one
    fails the sweep before anything is written)."""
    texts: dict[Path | None, str] = {}
    for cell in cells:
        episode = cell.config
        if episode.scene == FILE_SCENE and episode.scene_file not in texts:
            text = episode_scene(episode)[1]
            if text is not None:
                texts[episode.scene_file] = text
    return texts


def _same_scene(data: dict[str, Any], base: Path) -> None:
    """``data`` (a sweep config as a dict) with its episode's scene file replaced by the
    file's text, so that a resumed sweep compares scenes, not the paths naming them."""
    episode = data.get("episode", {})
    name = episode.get("scene_file")
    if isinstance(name, str):
        path = scene_file_path(name, base)
        try:
            episode["scene_file"] = path.read_text(encoding="utf-8")
        except OSError:
            pass  # compared as the path


def _check_same_config(cfg: SweepConfig, out: Path) -> None:
    """A resumed sweep must have the config it started with (its grid included); name the
    first key that differs."""
    stored = out / "config.toml"
    if not stored.is_file():
        raise InvalidInputError(f"cannot resume '{out}': it has no config.toml of a sweep")
    before = config_to_dict(load_config(SweepConfig, stored))
    now = config_to_dict(cfg)
    _same_scene(before, out)
    _same_scene(now, Path.cwd())
    for free in _RESUME_FREE:
        before.pop(free, None)
        now.pop(free, None)
    key = _first_difference(before, now)
    if key is not None:
        raise ConfigError(f"cannot resume '{out}': {key} is {_get(now, key)!r} here "
                          f"but {_get(before, key)!r} in its config.toml; resume with the "
                          "same settings (or no --config/--set/--grid at all)")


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


def _completed_rows(rundir: RunDir, cfg: SweepConfig,
                    cells: list[GridCell]) -> list[dict[str, Any]]:
    """Rows of the earlier attempt that need not run again: finished without an error and,
    with figures, with a complete episode directory."""
    path = rundir.path / "rows.jsonl"
    if not path.is_file():
        return []
    by_ident = {c.ident: c for c in cells}
    rows: dict[tuple[str, str, int], dict[str, Any]] = {}
    for row in read_records(path):
        if row.get("error") or not {"pair", "seed"} <= set(row):
            continue
        cell = by_ident.get(str(row.get("cell", "[]")))
        if cell is None:
            continue
        if cfg.episode.figures:
            status = read_status(_episode_dir(rundir, cell, row["pair"], int(row["seed"])))
            if status is None or status["state"] != "complete":
                continue
        rows[_row_key(row)] = row
    return list(rows.values())


def _open_rows_log(rundir: RunDir, rows: list[dict[str, Any]]) -> StepLog:
    """``rows.jsonl`` rewritten with the rows kept, then appended to as episodes end."""
    log = rundir.stream("rows.jsonl")
    for row in rows:
        log.append(**to_jsonable(row))
    return log


def _write_rows(rundir: RunDir, rows: list[dict[str, Any]], columns: list[str]) -> None:
    buffer = StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({**row, **row.get("grid", {})})
    rundir.write_text("results.csv", buffer.getvalue())
