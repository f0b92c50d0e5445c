"""A sweep's report: per scene family, pair and grid value, success with its 95% Wilson
interval, violations, falls, steps, decision time and why the episodes stopped.

Written into the sweep directory: ``summary.md`` (the Markdown table, for the README),
``metrics.json`` (``groups``: one record per table row; ``pairs``: every pair over all its
rows), ``sweep.png`` (the table's bars), ``success_threshold.png`` when the grid sweeps
``safe.threshold_deg`` (success against the threshold per model, Wilson intervals as error
bars) and ``report.html`` showing them.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from ocgp.experiments.runfiles import write_report
from ocgp.experiments.stats import wilson_interval
from ocgp.experiments.sweep.config import SweepConfig
from ocgp.experiments.sweep.grid import GridCell, format_value, parse_grid
from ocgp.io.rundir import RunDir

__all__ = ["THRESHOLD_KEY", "stop_kind", "summarise", "summarise_groups", "summary_markdown",
           "write_summary"]

THRESHOLD_KEY = "safe.threshold_deg"

_STOPS = (("reached the goal region", "goal"), ("planner: in the goal", "goal"),
          ("planner stopped", "stuck"), ("step budget", "budget"), ("error", "error"))


def stop_kind(end: str) -> str:
    """An episode's ``end`` in one word: goal, stuck (the planner saw no safe progress),
    budget (step budget used up), error, or the text itself if it is none of those."""
    for prefix, kind in _STOPS:
        if str(end).startswith(prefix):
            return kind
    return str(end)


def _stats(mine: list[dict[str, Any]]) -> dict[str, Any]:
    """The numbers of one group of rows (one table row)."""
    n = len(mine)
    success = int(sum(bool(r["success"]) for r in mine))
    low, high = wilson_interval(success, n)
    # An errored episode stopped early, for want of a result: its steps are no measure.
    ran = [r for r in mine if not r.get("error")]
    steps = np.array([r["steps"] for r in ran], dtype=float)
    viol = np.array([r["violations"] for r in mine], dtype=float)
    ms = [r["planner_ms_median"] for r in mine if r.get("planner_ms_median") is not None]
    tips = [float(r["max_tip_deg"]) for r in mine if r.get("max_tip_deg") is not None]
    finite = [t for t in tips if np.isfinite(t)]
    return {
        "episodes": n,
        "errors": int(sum(bool(r.get("error")) for r in mine)),
        "figure_errors": int(sum(bool(r.get("figures_error")) for r in mine)),
        "success": success,
        "success_rate": round(success / n, 4),
        "success_ci95": [round(low, 4), round(high, 4)],
        "reached_goal": int(sum(bool(r["reached_goal"]) for r in mine)),
        "violated": int(sum(r["violations"] > 0 for r in mine)),
        "any_fallen": int(sum(r["fallen"] > 0 for r in mine)),
        "fallen_mean": round(float(np.mean([r["fallen"] for r in mine])), 2),
        "violations_mean": round(float(viol.mean()), 2),
        "violations_min": int(viol.min()),
        "violations_max": int(viol.max()),
        "steps_mean": round(float(steps.mean()), 1) if ran else None,
        "steps_min": int(steps.min()) if ran else None,
        "steps_max": int(steps.max()) if ran else None,
        "steps_errors_left_out": n - len(ran),
        "max_tip_deg_max": round(max(finite), 2) if finite else None,
        "planner_ms_median": round(float(np.median(ms)), 2) if ms else None,
        **_pooled_calibration(mine),
        "wall_s_mean": round(float(np.mean([r["wall_s"] for r in mine])), 2),
        "stops": dict(Counter(stop_kind(r["end"]) for r in mine)),
        "ends": dict(Counter(str(r["end"]) for r in mine)),
    }


def _pooled_calibration(mine: list[dict[str, Any]]) -> dict[str, Any]:
    """The group's calibration over every scored observation of its episodes (each
    episode's ``calibration`` weighted by its ``n``): ``calibration_n``,
    ``coverage_1sigma``, ``coverage_2sigma`` (None without observations), and the same
    over the observations in contact: ``contact_n``, ``contact_coverage_2sigma``."""
    cals = [r["calibration"] for r in mine
            if isinstance(r.get("calibration"), dict) and r["calibration"].get("n")]
    n = sum(int(c["n"]) for c in cals)
    out: dict[str, Any] = {"calibration_n": n}
    for key in ("coverage_1sigma", "coverage_2sigma"):
        out[key] = round(sum(float(c[key]) * int(c["n"]) for c in cals) / n, 4) if n else None
    touched = [c["contact"] for c in cals
               if isinstance(c.get("contact"), dict) and c["contact"].get("n")]
    out["contact_n"] = m = sum(int(c["n"]) for c in touched)
    out["contact_coverage_2sigma"] = (
        round(sum(float(c["coverage_2sigma"]) * int(c["n"]) for c in touched) / m, 4)
        if m else None)
    return out


def summarise(rows: list[dict[str, Any]], pairs: list[str]) -> dict[str, dict[str, Any]]:
    """Per pair over all its rows (every grid cell): the numbers of :func:`summarise_groups`."""
    out: dict[str, dict[str, Any]] = {}
    for pair in pairs:
        mine = [r for r in rows if r["pair"] == pair]
        if mine:
            out[pair] = _stats(mine)
    return out


def summarise_groups(rows: list[dict[str, Any]], cells: list[GridCell],
                     pairs: list[str]) -> list[dict[str, Any]]:
    """One record per (grid cell, pair) with rows, by scene family, pair, then grid cell:
    ``scene`` (the
    cell's scene family), ``grid`` (the cell's values other than the scene), ``pair``, and
    the numbers (episodes, success and its ``success_ci95``, violations, falls, steps,
    decision ms median, ``stops`` counted by kind and ``ends`` by text)."""
    out: list[dict[str, Any]] = []
    scenes = list(dict.fromkeys(cell.config.scene for cell in cells))
    for scene in scenes:
        for pair in pairs:
            for cell in (c for c in cells if c.config.scene == scene):
                mine = [r for r in rows
                        if r.get("cell", "[]") == cell.ident and r["pair"] == pair]
                if mine:
                    grid = {k: v for k, v in cell.values.items() if k != "scene"}
                    out.append({"scene": scene, "grid": grid, "pair": pair, **_stats(mine)})
    return out


def _coverage(group: dict[str, Any]) -> str:
    """``0.951 (n = 812); in contact 0.934 (n = 97)``, the pooled 2-sigma coverage and the
    one of the observations in contact, or ``-`` without a model."""
    if group.get("coverage_2sigma") is None:
        return "-"
    pooled = f"{group['coverage_2sigma']:.3f} (n = {group['calibration_n']})"
    if group.get("contact_coverage_2sigma") is None:
        return pooled
    return (f"{pooled}; in contact {group['contact_coverage_2sigma']:.3f} "
            f"(n = {group['contact_n']})")


def _percent(low: float, high: float) -> str:
    return f"{100 * low:.0f}-{100 * high:.0f}%"


def summary_markdown(groups: list[dict[str, Any]], cfg: SweepConfig) -> str:
    """The sweep's table in Markdown: a section per scene family, a row per pair and grid
    value, and a line on episodes that failed."""
    keys = [a.key for a in parse_grid(cfg.grid) if a.key != "scene"]
    lines: list[str] = []
    for scene in dict.fromkeys(g["scene"] for g in groups):
        threshold = ("" if THRESHOLD_KEY in keys
                     else f", threshold {cfg.episode.safe.threshold_deg:g} deg")
        lines += [f"Scene `{scene}`, seeds {cfg.seeds}{threshold}.", "",
                  "| pair | " + "".join(f"{k} | " for k in keys)
                  + "success | 95% CI | threshold violated | any fallen | mean steps | "
                  "decision ms (median) | 2-sigma coverage | stops |",
                  "|---|" + "---|" * (len(keys) + 8)]
        for g in (g for g in groups if g["scene"] == scene):
            n = g["episodes"]
            ms = "-" if g["planner_ms_median"] is None else f"{g['planner_ms_median']:.1f}"
            stops = ", ".join(f"{k} {v}" for k, v in sorted(g["stops"].items()))
            steps = "-" if g["steps_mean"] is None else f"{g['steps_mean']:.0f}"
            if g.get("steps_errors_left_out"):
                steps += f" ({g['steps_errors_left_out']} errored left out)"
            lines.append(
                f"| {g['pair']} | " + "".join(f"{format_value(g['grid'][k])} | " for k in keys)
                + f"{g['success']}/{n} | {_percent(*g['success_ci95'])} | {g['violated']}/{n} "
                f"| {g['any_fallen']}/{n} | {steps} | {ms} | {_coverage(g)} | {stops} |")
        lines.append("")
    failed = sum(g["errors"] for g in groups)
    if failed:
        lines += [f"{failed} episodes failed with an error (see results.csv, column end); "
                  "mean steps leaves them out.", ""]
    figs = sum(g["figure_errors"] for g in groups)
    if figs:
        lines += [f"{figs} episodes' figures failed (their results stand; see results.csv, "
                  "column figures_error).", ""]
    return "\n".join(lines)


def _label(group: dict[str, Any], scenes: int) -> str:
    parts = ([group["scene"]] if scenes > 1 else []) + [
        f"{k.rsplit('.', 1)[-1]}={format_value(v)}" for k, v in group["grid"].items()]
    return group["pair"] + ("\n" + " ".join(parts) if parts else "")


def write_summary(rundir: RunDir, rows: list[dict[str, Any]], cfg: SweepConfig,
                  cells: list[GridCell], seeds: list[int], resumed: int) -> None:
    """``summary.md``, ``metrics.json``, the figures and ``report.html`` of a finished sweep."""
    groups = summarise_groups(rows, cells, cfg.pairs)
    text = summary_markdown(groups, cfg)
    rundir.write_text("summary.md", text)
    rundir.write_metrics({"groups": groups, "pairs": summarise(rows, cfg.pairs),
                          "seeds": seeds, "resumed_episodes": resumed,
                          "backend": cfg.backend})
    from ocgp.viz.sweep import plot_sweep_summary
    from ocgp.viz.sweep_threshold import plot_success_vs_threshold

    scenes = len({g["scene"] for g in groups})
    # A group whose episodes all errored has no steps (None): no bar for it (NaN).
    bars = {_label(g, scenes): {k: math.nan if v is None and k.startswith("steps_") else v
                                for k, v in g.items()} for g in groups}
    rundir.save_figure(plot_sweep_summary(bars), "sweep.png")
    sections = [("Success, violations and steps per pair and grid value", "sweep.png",
                 "Bars: share of seeds with success (goal reached, no angle above the "
                 "threshold) with its 95% Wilson interval, mean steps with an angle above the "
                 "threshold, mean steps; whiskers of the last two span the seeds' range.")]
    if any(THRESHOLD_KEY in g["grid"] for g in groups):
        rundir.save_figure(plot_success_vs_threshold(groups, THRESHOLD_KEY),
                           "success_threshold.png")
        sections.append(("Success against the threshold", "success_threshold.png",
                         "Share of seeds with success per model at each threshold, one panel "
                         "per scene family; error bars: 95% Wilson intervals."))
    write_report(rundir, f"Planning sweep: seeds {cfg.seeds}, {len(cells)} grid cells, "
                 f"{cfg.backend} backend", metrics={"groups": groups}, sections=sections,
                 summary=text)
