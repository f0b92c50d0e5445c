"""The sweep's table: groups per scene family, pair and grid value, Wilson intervals, stop
reasons, the Markdown and the files it writes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from ocgp.experiments.plan.episode import PlanConfig
from ocgp.experiments.stats import wilson_interval
from ocgp.experiments.sweep.config import SweepConfig
from ocgp.experiments.sweep.grid import expand_grid
from ocgp.experiments.sweep.report import (
    stop_kind,
    summarise,
    summarise_groups,
    summary_markdown,
    write_summary,
)
from ocgp.io.rundir import RunDir

GRID = ["scene=paper,random", "safe.threshold_deg=7,10"]


def _row(cell: Any, pair: str, seed: int, success: bool, end: str, **extra: Any
         ) -> dict[str, Any]:
    return {"cell": cell.ident, "grid": dict(cell.values), "pair": pair, "seed": seed,
            "success": success, "reached_goal": success or end.startswith("reached"),
            "fallen": extra.get("fallen", 0), "max_tip_deg": extra.get("tip", 3.0),
            "violations": extra.get("violations", 0), "steps": extra.get("steps", 50),
            "observations": 50, "planner_ms_median": extra.get("ms", 5.0), "wall_s": 1.0,
            "end": end, "scene": f"{cell.config.scene}/{seed}",
            **({} if pair == "straight" else {"calibration": {
                "n": 10 + seed, "coverage_1sigma": 0.5, "coverage_2sigma": 0.9 + 0.01 * seed,
                **({"contact": {"n": seed, "coverage_2sigma": 0.8}} if seed
                   else {})}})}


@pytest.fixture
def sweep() -> tuple[SweepConfig, list[Any], list[dict[str, Any]]]:
    cfg = SweepConfig(seeds="0-3", pairs=["safe/oc", "straight"], grid=GRID,
                      episode=PlanConfig(figures=False))
    cells = expand_grid(cfg.episode, cfg.grid)
    rows = []
    for i, cell in enumerate(cells):
        for seed in range(4):
            ok = seed < i + 1  # cell i: i + 1 successes of 4
            rows.append(_row(cell, "safe/oc", seed, ok,
                             "reached the goal region" if ok else "planner stopped: cut off",
                             ms=float(seed)))
            rows.append(_row(cell, "straight", seed, False, "reached the goal region",
                             violations=3, fallen=1, steps=24))
    return cfg, cells, rows


def test_stop_kinds() -> None:
    assert [stop_kind(e) for e in ("reached the goal region", "planner: in the goal",
                                   "planner stopped: no route", "step budget of 5 decisions "
                                   "used up", "error: ValueError: x", "odd")] == [
        "goal", "goal", "stuck", "budget", "error", "odd"]


def test_groups_by_scene_pair_and_grid_value(sweep: Any) -> None:
    cfg, cells, rows = sweep
    groups = summarise_groups(rows, cells, cfg.pairs)
    assert [(g["scene"], g["pair"], g["grid"]) for g in groups] == [
        (scene, pair, {"safe.threshold_deg": t}) for scene in ("paper", "random")
        for pair in ("safe/oc", "straight") for t in (7.0, 10.0)]
    oc = [g for g in groups if g["pair"] == "safe/oc"]
    assert [g["success"] for g in oc] == [1, 2, 3, 4]
    for g in oc:
        assert g["episodes"] == 4
        assert g["success_ci95"] == pytest.approx(wilson_interval(g["success"], 4), abs=1e-4)
        assert g["stops"] == {k: v for k, v in (("goal", g["success"]),
                                                ("stuck", 4 - g["success"])) if v}
        assert g["planner_ms_median"] == 1.5
    straight = [g for g in groups if g["pair"] == "straight"]
    assert all(g["violated"] == 4 and g["any_fallen"] == 4 and g["steps_mean"] == 24
               and g["success_ci95"][0] == 0.0 for g in straight)
    # the pairs' totals over every cell
    assert summarise(rows, cfg.pairs)["safe/oc"]["success"] == 10


def test_markdown_has_a_section_per_scene_and_the_grid_column(sweep: Any) -> None:
    cfg, cells, rows = sweep
    text = summary_markdown(summarise_groups(rows, cells, cfg.pairs), cfg)
    assert text.count("Scene `") == 2 and "threshold 10 deg" not in text
    assert "| pair | safe.threshold_deg | success | 95% CI |" in text
    lo, hi = wilson_interval(4, 4)
    # pooled 2-sigma coverage over the episodes' observations: sum(0.9 + 0.01 s)(10 + s) / 46
    pooled = sum((0.9 + 0.01 * s) * (10 + s) for s in range(4)) / 46
    # and the episodes with observations in contact theirs beside it (seeds 1-3: n = 6)
    assert (f"| safe/oc | 10 | 4/4 | {100 * lo:.0f}-100% | 0/4 | 0/4 | 50 | 1.5 | "
            f"{pooled:.3f} (n = 46); in contact 0.800 (n = 6) | goal 4 |") in text
    assert "| straight | 7 | 0/4 | 0-49% | 4/4 | 4/4 | 24 | 5.0 | - | goal 4 |" in text


def test_write_summary_writes_table_metrics_figures_and_report(sweep: Any,
                                                                tmp_path: Path) -> None:
    cfg, cells, rows = sweep
    with RunDir(tmp_path / "s") as rundir:
        write_summary(rundir, rows, cfg, cells, [0, 1, 2, 3], resumed=0)
    out = tmp_path / "s"
    for name in ("summary.md", "metrics.json", "sweep.png", "success_threshold.png",
                 "report.html"):
        assert (out / name).is_file(), name
    metrics = json.loads((out / "metrics.json").read_text())
    assert len(metrics["groups"]) == 8 and metrics["backend"] == "local"
    assert "95% CI" in (out / "report.html").read_text()


def test_no_threshold_plot_without_a_threshold_grid(tmp_path: Path) -> None:
    cfg = SweepConfig(seeds="0", pairs=["straight"], grid=["safe.beta=2,3"],
                      episode=PlanConfig(figures=False))
    cells = expand_grid(cfg.episode, cfg.grid)
    rows = [_row(c, "straight", 0, False, "reached the goal region") for c in cells]
    with RunDir(tmp_path / "s") as rundir:
        write_summary(rundir, rows, cfg, cells, [0], resumed=0)
    assert (tmp_path / "s" / "sweep.png").is_file()
    assert not (tmp_path / "s" / "success_threshold.png").exists()
    assert "threshold 10 deg" in (tmp_path / "s" / "summary.md").read_text()
