"""Lifelong sequences (``plan-sweep --lifelong``): scenes in seed order, each chain learning
into a model library of its own, several chains in parallel on the local pool.

The seeds are split into ``chains`` contiguous blocks (``--seeds 0-19 --chains 2``: seeds 0-9
and 10-19). Each chain runs its seeds one after another in one worker with the episode's
planner and model, reading and extending its library (``LIB/chain-<c>``; ``LIB`` is
``--library DIR``, or ``libraries/`` in the sweep's directory), so that scene ``k`` of a chain
starts from the ``k - 1`` before it. With ``baseline`` (the default) every scene also runs
with fresh models (``episode.prior`` off, no library): the comparison on the same scenes.

The sweep's directory holds ``rows.jsonl`` and ``results.csv`` (one row per episode: arm,
chain, index, seed, success, violations, steps, probing steps, calibration, what the library
gave), ``lifelong.md`` (the table per arm and scene index, and the first half of each chain
against its second), ``lifelong.png`` (the learning curve: success and probing steps against
the scene index), ``metrics.json``, and every episode's run directory under
``chains/<arm>-<c>/``.
"""

from __future__ import annotations

import csv
import math
import os
import time
from dataclasses import dataclass, replace
from io import StringIO
from pathlib import Path
from typing import Any

import numpy as np

from ocgp.errors import InvalidInputError
from ocgp.experiments.plan.episode import PlanConfig, run_episode
from ocgp.experiments.plan.prior_config import PriorConfig
from ocgp.experiments.runfiles import write_config
from ocgp.experiments.scene.catalog import FILE_SCENE, episode_scene
from ocgp.experiments.stats import wilson_interval
from ocgp.experiments.sweep.backends import run_jobs
from ocgp.experiments.sweep.config import SweepConfig, parse_seeds
from ocgp.extras import require_extras
from ocgp.io.atomic import to_jsonable
from ocgp.io.rundir import RunDir

__all__ = ["COLUMNS", "ChainJob", "chain_job", "episode_row", "learning_curves", "run_lifelong",
           "split_chains", "summary_block", "summary_row"]

COLUMNS = ("arm", "chain", "index", "seed", "success", "reached_goal", "violations", "steps",
           "probing", "max_tip_deg", "coverage_2sigma", "calibration_n",
           "contact_coverage_2sigma", "contact_n", "prior_objects", "prior_dropped",
           "prior_fit_s", "wall_s", "end")
"""Columns of a lifelong sweep's ``results.csv``."""


@dataclass(frozen=True)
class ChainJob:
    """One chain of one arm: its seeds in order, the episode config, its library (None for
    fresh models) and the folder of its episodes."""

    cfg: PlanConfig
    arm: str
    chain: int
    seeds: tuple[int, ...]
    library: str | None
    out: str
    scene_text: str | None = None


def split_chains(seeds: list[int], chains: int) -> list[tuple[int, ...]]:
    """``seeds`` in ``chains`` contiguous blocks of (nearly) equal length, in order; an error
    when there are fewer seeds than chains."""
    if chains > len(seeds):
        raise InvalidInputError(f"chains = {chains} needs at least as many seeds; got "
                                f"{len(seeds)}")
    return [tuple(int(s) for s in block) for block in np.array_split(np.array(seeds), chains)]


def episode_row(arm: str, chain: int, index: int, seed: int,
                metrics: dict[str, Any]) -> dict[str, Any]:
    """The ``results.csv`` row (:data:`COLUMNS`) of one episode of ``arm`` (``"library"``,
    ``"fresh"``), scene ``index`` (from 0) of ``chain``, from its ``metrics.json``."""
    calib = metrics.get("calibration") or {}
    contact = calib.get("contact") or {}
    prior = metrics.get("prior") or {}
    return {
        "arm": arm, "chain": chain, "index": index, "seed": seed,
        "success": bool(metrics.get("success")), "reached_goal": bool(metrics.get("reached_goal")),
        "violations": int(metrics.get("violations", 0)), "steps": int(metrics.get("steps", 0)),
        "probing": int((metrics.get("modes") or {}).get("explore", 0)),
        "max_tip_deg": metrics.get("max_tip_deg"),
        "coverage_2sigma": calib.get("coverage_2sigma"), "calibration_n": calib.get("n", 0),
        "contact_coverage_2sigma": contact.get("coverage_2sigma"),
        "contact_n": contact.get("n", 0),
        "prior_objects": prior.get("objects", 0), "prior_dropped": len(prior.get("dropped", [])),
        "prior_fit_s": prior.get("fit_s", 0.0), "wall_s": metrics.get("wall_s"),
        "end": metrics.get("end", ""),
    }


def chain_job(job: ChainJob) -> list[dict[str, Any]]:
    """Run one chain's episodes in order with one BLAS thread; an episode that fails is a row
    saying so (``error``), and the chain goes on (its library without that episode)."""
    from threadpoolctl import threadpool_limits

    rows = []
    with threadpool_limits(limits=1):
        for index, seed in enumerate(job.seeds):
            out = Path(job.out) / f"{index:03d}-s{seed}"
            try:
                result = run_episode(replace(job.cfg, seed=seed), out, overwrite=True,
                                     progress=False, scene_text=job.scene_text,
                                     library=job.library)
            except Exception as exc:  # noqa: BLE001 - reported in the table, the chain goes on
                rows.append({"arm": job.arm, "chain": job.chain, "index": index, "seed": seed,
                             "success": False, "end": f"error: {type(exc).__name__}: {exc}",
                             "error": True})
                continue
            rows.append(episode_row(job.arm, job.chain, index, seed, result.metrics))
    return rows


def _jobs(cfg: SweepConfig, rundir: RunDir, library_root: Path,
          scene_text: str | None) -> list[ChainJob]:
    blocks = split_chains(parse_seeds(cfg.seeds), cfg.chains)
    jobs = []
    arms = [("library", cfg.episode)]
    if cfg.baseline:
        arms.append(("fresh", replace(cfg.episode, prior=PriorConfig())))
    for c, seeds in enumerate(blocks):
        for arm, episode in arms:
            library = str(library_root / f"chain-{c}") if arm == "library" else None
            jobs.append(ChainJob(episode, arm, c, seeds, library,
                                 str(rundir.path / "chains" / f"{arm}-{c}"), scene_text))
    return jobs


def run_lifelong(cfg: SweepConfig, out: str | Path, overwrite: bool = False,
                 progress: bool = True, library: str | Path | None = None
                 ) -> tuple[list[dict[str, Any]], Path]:
    """The lifelong sweep of ``cfg`` (module docstring) into ``out``; ``library``: the folder
    of the chains' libraries (``chain-<c>`` each), ``out/libraries`` when None. Returns the
    rows and the sweep's directory."""
    if cfg.grid:
        raise InvalidInputError("plan-sweep --lifelong takes no --grid (run one lifelong sweep "
                                "per setting)")
    if cfg.backend != "local":
        raise InvalidInputError(f"plan-sweep --lifelong runs on the local pool; got backend = "
                                f"{cfg.backend!r}")
    episode = cfg.episode
    if episode.model not in ("oc", "oc_plain"):
        raise InvalidInputError(f"plan-sweep --lifelong keeps object-centric models (model "
                                f"oc or oc_plain); got episode.model = {episode.model!r}")
    scene_text = episode_scene(episode)[1] if episode.scene == FILE_SCENE else None
    require_extras("sim", "viz", what="ocgp experiment plan-sweep --lifelong")
    split_chains(parse_seeds(cfg.seeds), cfg.chains)  # refused before anything is written
    with RunDir(out, overwrite=overwrite) as rundir:
        write_config(rundir, replace(cfg, lifelong=True))
        root = Path(library) if library is not None else rundir.path / "libraries"
        jobs = _jobs(cfg, rundir, root, scene_text)
        rows: list[dict[str, Any]] = []
        log = rundir.stream("rows.jsonl")
        started = time.perf_counter()
        try:
            def on_rows(chain_rows: list[dict[str, Any]]) -> None:
                for row in chain_rows:
                    rows.append(row)
                    log.append(**to_jsonable(row))

            run_jobs(jobs, "local", cfg.jobs or os.cpu_count() or 1, None, on_rows, progress,
                     0, len(jobs), run=chain_job, unit="chain")
        finally:
            log.close()
            rows.sort(key=lambda r: (r["arm"] != "library", r["chain"], r["index"]))
            _write_rows(rundir, rows)
        _write_summary(rundir, rows, cfg, time.perf_counter() - started)
        return rows, rundir.path


def _write_rows(rundir: RunDir, rows: list[dict[str, Any]]) -> None:
    buffer = StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(COLUMNS), extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow(row)
    rundir.write_text("results.csv", buffer.getvalue())


def _pooled(rows: list[dict[str, Any]], key: str, count: str) -> float | None:
    """A coverage pooled over episodes, weighted by their counts (None without any)."""
    n = sum(int(r.get(count) or 0) for r in rows if r.get(key) is not None)
    if n == 0:
        return None
    return sum(float(r[key]) * int(r[count]) for r in rows if r.get(key) is not None) / n


def summary_block(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Success (with its 95% Wilson interval), steps, probing, violations and pooled 2-sigma
    coverage of some episodes."""
    ok = [r for r in rows if not r.get("error")]
    n, wins = len(rows), sum(bool(r.get("success")) for r in rows)
    lo, hi = wilson_interval(wins, n) if n else (math.nan, math.nan)

    def mean(key: str) -> float | None:
        vals = [float(r[key]) for r in ok if r.get(key) is not None]
        return float(np.mean(vals)) if vals else None

    return {"episodes": n, "errors": n - len(ok), "success": wins / n if n else None,
            "success_ci95": [lo, hi], "steps_mean": mean("steps"),
            "probing_mean": mean("probing"),
            "violations": sum(int(r.get("violations") or 0) for r in ok),
            "episodes_with_violations": sum(int(r.get("violations") or 0) > 0 for r in ok),
            "coverage_2sigma": _pooled(ok, "coverage_2sigma", "calibration_n"),
            "contact_coverage_2sigma": _pooled(ok, "contact_coverage_2sigma", "contact_n")}


def learning_curves(rows: list[dict[str, Any]],
                    length: int) -> dict[str, dict[str, list[float]]]:
    """Per arm and scene index ``0..length-1``: the share of successes, the mean probing
    steps and their range over chains (NaN where an arm has no episode of that index); what
    :func:`ocgp.viz.lifelong.plot_learning_curve` draws."""
    out: dict[str, dict[str, list[float]]] = {}
    for arm in dict.fromkeys(r["arm"] for r in rows):
        c: dict[str, list[float]] = {k: [] for k in ("index", "success", "probing",
                                                     "probing_min", "probing_max")}
        for i in range(length):
            at = [r for r in rows if r["arm"] == arm and r["index"] == i]
            probes = [float(r["probing"]) for r in at if "probing" in r]
            c["index"].append(i + 1)
            c["success"].append(float(np.mean([bool(r["success"]) for r in at]))
                                if at else math.nan)
            c["probing"].append(float(np.mean(probes)) if probes else math.nan)
            c["probing_min"].append(min(probes) if probes else math.nan)
            c["probing_max"].append(max(probes) if probes else math.nan)
        out[arm] = c
    return out


def _fmt(v: Any, digits: int = 2) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.{digits}f}" if isinstance(v, float) else str(v)


def summary_row(arm: str, label: str, block: dict[str, Any]) -> str:
    """One Markdown row of the lifelong table: an arm's :func:`summary_block` over the scenes
    ``label`` names (success with its Wilson interval, steps, probing steps, violations,
    2-sigma coverage pooled and in contact)."""
    lo, hi = block["success_ci95"]
    return (f"| {arm} | {label} | {block['episodes']} | {_fmt(block['success'])} "
            f"({_fmt(lo)}-{_fmt(hi)}) | {_fmt(block['steps_mean'], 1)} | "
            f"{_fmt(block['probing_mean'], 1)} | {block['violations']} "
            f"({block['episodes_with_violations']}) | {_fmt(block['coverage_2sigma'], 3)} | "
            f"{_fmt(block['contact_coverage_2sigma'], 3)} |")


def _write_summary(rundir: RunDir, rows: list[dict[str, Any]], cfg: SweepConfig,
                   wall_s: float) -> None:
    length = max((r["index"] + 1 for r in rows), default=0)
    half = (length + 1) // 2
    arms = list(dict.fromkeys(r["arm"] for r in rows))
    blocks = {arm: {"all": summary_block([r for r in rows if r["arm"] == arm]),
                    "first_half": summary_block([r for r in rows if r["arm"] == arm
                                          and r["index"] < half]),
                    "second_half": summary_block([r for r in rows if r["arm"] == arm
                                           and r["index"] >= half])} for arm in arms}
    p = cfg.episode.prior
    lines = [f"# Lifelong sweep: seeds {cfg.seeds} in {cfg.chains} chain(s) of {length}",
             "",
             f"scene {cfg.episode.scene}, threshold {cfg.episode.safe.threshold_deg:g} deg, "
             f"model {cfg.episode.model}; library arm: prior.library={p.library}, "
             f"hyperparameters={p.hyperparameters}, mean={p.mean}", "",
             "| arm | scenes | episodes | success (95% CI) | steps | probing | violations "
             "(episodes) | 2-sigma coverage | in contact |",
             "|---|---|---|---|---|---|---|---|---|"]
    for arm in arms:
        for part, label in (("all", f"1-{length}"), ("first_half", f"1-{half}"),
                            ("second_half", f"{half + 1}-{length}")):
            b = blocks[arm][part]
            if not b["episodes"]:
                continue
            lines.append(summary_row(arm, label, b))
    curves = learning_curves(rows, length)
    lines += ["", "Per scene index (mean over chains):", "",
              "| index | " + " | ".join(f"{a} success | {a} probing" for a in arms) + " |",
              "|---|" + "---|---|" * len(arms)]
    for i in range(length):
        cells = " | ".join(f"{_fmt(curves[a]['success'][i])} | {_fmt(curves[a]['probing'][i], 1)}"
                           for a in arms)
        lines.append(f"| {i + 1} | {cells} |")
    text = "\n".join(lines) + "\n"
    rundir.write_text("lifelong.md", text)
    rundir.write_metrics({"arms": blocks, "curves": curves, "chains": cfg.chains,
                          "length": length, "seeds": cfg.seeds, "wall_s": round(wall_s, 2)})
    from ocgp.viz.lifelong import plot_learning_curve

    rundir.save_figure(plot_learning_curve(
        curves, f"{cfg.episode.scene} at {cfg.episode.safe.threshold_deg:g} deg, "
                f"{cfg.chains} chain(s)"), "lifelong.png")
