"""``ocgp experiment push-sweep``: push episodes over seeds and model variants, one after the
other, each in its own run directory, and the table of the cell.

A variant is a model name (``oc``, ``fs``, ``analytic``, ``scripted``), ``analytic@F``, the
analytic model with its pusher friction and its pressure's mean radius both scaled by ``F``
(``analytic@0.5``, ``analytic@1.5``: wrong by -/+50 %), or ``oc+sym``, the object-centric model
with ``push.symmetry`` on. A finished run (its ``metrics.json``
with figures no longer pending) is read back instead of run again, so a stopped sweep resumes.
``summary.json`` holds every row and, per variant, the success rate with its Wilson 95 %
interval and the medians of the other metrics.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any, cast

import numpy as np

from ocgp.errors import InvalidInputError
from ocgp.experiments.push.config import PUSH_MODELS, PushConfig
from ocgp.experiments.push.external import run_world_push
from ocgp.experiments.stats import wilson_interval
from ocgp.io.atomic import atomic_write_text, to_jsonable

__all__ = ["parse_variant", "push_table", "run_push_sweep", "summarise", "world_table"]


def parse_variant(text: str) -> tuple[str, float]:
    """``(model, scale)`` of a variant (module docstring); one line for a bad one."""
    if text.strip() == "oc+sym":
        return "oc", 1.0
    name, _, scale = text.strip().partition("@")
    if name not in PUSH_MODELS or (scale and name != "analytic"):
        raise InvalidInputError(f"--models: {text!r} is not one of {', '.join(PUSH_MODELS)} "
                                "(or analytic@F with a factor F)")
    if not scale:
        return name, 1.0
    try:
        value = float(scale)
    except ValueError:
        value = -1.0
    if not 0.0 < value <= 10.0:
        raise InvalidInputError(f"--models: {text!r}: the factor after @ must be a number in "
                                "(0, 10]")
    return name, value


def _config(base: PushConfig, variant: str, seed: int) -> PushConfig:
    name, scale = parse_variant(variant)
    push = base.push
    if name == "analytic" and "@" in variant:
        push = replace(push, analytic_friction_scale=scale, analytic_pressure_scale=scale)
    if variant.strip() == "oc+sym":
        push = replace(push, symmetry=True)
    return replace(base, model=cast(Any, name), seed=seed, push=push)


def _finished(run: Path) -> dict[str, Any] | None:
    path = run / "metrics.json"
    if not path.is_file():
        return None
    data: dict[str, Any] = json.loads(path.read_text())
    return data if data.get("figures") not in (None, "pending") else None


def run_push_sweep(base: PushConfig, variants: list[str], seeds: list[int], out: Path,
                   progress: bool = True) -> dict[str, Any]:
    """Run (or read back) every variant on every seed under ``out`` and write
    ``summary.json``; returns it."""
    for v in variants:
        parse_variant(v)
    if base.scene == "file":  # a bad file fails here, before any run directory is made
        from ocgp.experiments.push.scene import read_push_file

        read_push_file(base)
    rows: list[dict[str, Any]] = []
    for variant in variants:
        for seed in seeds:
            run = out / f"{variant}-s{seed}"
            metrics = _finished(run)
            if metrics is None:
                metrics = run_world_push(_config(base, variant, seed), run,
                                         overwrite=run.exists(), progress=progress)
            rows.append({"variant": variant, **metrics})
    what = rows[0]["object"] if rows and base.scene == "file" else base.object
    summary = {"object": what, "scene": base.scene, "world": base.world, "seeds": seeds,
               **({"scene_file": str(base.scene_file)} if base.scene == "file" else {}),
               "variants": summarise(rows, variants), "rows": rows}
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "summary.json", json.dumps(to_jsonable(summary), indent=1))
    atomic_write_text(out / "table.md", push_table(summary) + "\n")
    return summary


def _median(rows: list[dict[str, Any]], key: str) -> float | None:
    values = [r[key] for r in rows if r.get(key) is not None]
    return float(np.median(values)) if values else None


def _calibration(rows: list[dict[str, Any]], output: str, key: str) -> float | None:
    values = [r["calibration"][output][key] for r in rows
              if r.get("calibration") and r["calibration"][output].get(key) is not None]
    return float(np.median(values)) if values else None


def summarise(rows: list[dict[str, Any]], variants: list[str]) -> dict[str, Any]:
    """Per variant: ``n``, ``successes``, ``success_rate`` with ``wilson95``, the medians of
    the pushes, learning pushes, final errors and decision time, ``violations`` and ``fallen``
    summed, and the median prequential NMSE and NLPD of each displacement output."""
    out: dict[str, Any] = {}
    for v in variants:
        mine = [r for r in rows if r["variant"] == v]
        if not mine:
            continue
        k = sum(bool(r["success"]) for r in mine)
        wins = [r for r in mine if r["success"]]
        out[v] = {
            "n": len(mine), "successes": k, "success_rate": k / len(mine),
            "wilson95": list(wilson_interval(k, len(mine))),
            "pushes_median": _median(mine, "pushes"),
            "pushes_median_successes": _median(wins, "pushes"),
            "learning_pushes_median": _median(mine, "learning_pushes"),
            "final_pos_err_m_median": _median(mine, "final_pos_err_m"),
            "final_yaw_err_deg_median": _median(mine, "final_yaw_err_deg"),
            "planner_ms_median": _median(mine, "planner_ms_median"),
            "violations": int(sum(r["violations"] for r in mine)),
            "fallen": int(sum(r["fallen"] for r in mine)),
            **{f"{o}_{key}_median": _calibration(mine, o, key)
               for o in ("dx", "dy", "dyaw") for key in ("nmse", "nlpd")},
        }
        if all("env_steps" in r for r in mine):  # another package's world
            out[v].update(
                env_successes=int(sum(bool(r["env_success"]) for r in mine)),
                env_steps_median=_median(mine, "env_steps"),
                env_steps_median_successes=_median(wins, "env_steps"),
                final_distance_m_median=_median(mine, "final_distance_m"),
                max_tip_deg_median=_median(mine, "max_tip_deg"),
                cpu_s_total=round(float(sum(r.get("cpu_s") or 0.0 for r in mine)), 1))
    return out


def world_table(summary: dict[str, Any]) -> str:
    """The table of a sweep in another package's world: success (the environment's signal,
    with the tip judged on the tall box) with its Wilson interval, the environment's own
    successes, environment steps, final distance, pushes, violations, CPU time of the cell."""
    lines = ["| model | success | Wilson 95 % | env success | env steps (median; of successes) "
             "| final distance (cm) | pushes | learning pushes | max tip (deg) | violations "
             "| fallen | CPU (min) |", "|" + " --- |" * 12]

    def f(v: float | None, spec: str, scale: float = 1.0) -> str:
        return "-" if v is None else format(scale * v, spec)

    for name, s in summary["variants"].items():
        lo, hi = s["wilson95"]
        lines.append(
            f"| {name} | {s['successes']}/{s['n']} | {lo:.2f}-{hi:.2f} | "
            f"{s['env_successes']}/{s['n']} | {f(s['env_steps_median'], '.0f')}; "
            f"{f(s['env_steps_median_successes'], '.0f')} | "
            f"{f(s['final_distance_m_median'], '.1f', 100.0)} | "
            f"{f(s['pushes_median'], '.1f')} | {f(s['learning_pushes_median'], '.1f')} | "
            f"{f(s['max_tip_deg_median'], '.1f')} | {s['violations']} | {s['fallen']} | "
            f"{s['cpu_s_total'] / 60.0:.2f} |")
    return "\n".join(lines)


def push_table(summary: dict[str, Any]) -> str:
    """The sweep's table as Markdown, one row per variant (:func:`world_table` for a sweep
    in another package's world)."""
    if summary.get("world", "table") != "table":
        return world_table(summary)
    head = ("| model | success | Wilson 95 % | pushes | learning pushes | pos err (cm) | "
            "yaw err (deg) | NMSE dx/dy/dyaw | NLPD dx/dy/dyaw | decision (ms) | "
            "violations |")
    lines = [head, "|" + " --- |" * 11]

    def f(v: float | None, spec: str) -> str:
        return "-" if v is None else format(v, spec)

    for name, s in summary["variants"].items():
        lo, hi = s["wilson95"]
        nmse = "/".join(f(s[f"{o}_nmse_median"], ".2f") for o in ("dx", "dy", "dyaw"))
        nlpd = "/".join(f(s[f"{o}_nlpd_median"], ".2f") for o in ("dx", "dy", "dyaw"))
        pos = s["final_pos_err_m_median"]
        lines.append(
            f"| {name} | {s['successes']}/{s['n']} | {lo:.2f}-{hi:.2f} | "
            f"{f(s['pushes_median'], '.1f')} | {f(s['learning_pushes_median'], '.1f')} | "
            f"{f(None if pos is None else 100 * pos, '.2f')} | "
            f"{f(s['final_yaw_err_deg_median'], '.2f')} | {nmse} | {nlpd} | "
            f"{f(s['planner_ms_median'], '.1f')} | {s['violations']} |")
    return "\n".join(lines)
