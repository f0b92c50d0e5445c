"""The library arm of lifelong sweeps against fresh models on some of their scenes only
(docs/priors.md, "Measured": scenes 26-50 of 50-scene chains).

A lifelong sweep's built-in baseline (``baseline = true``) runs every scene of every chain with
fresh models. A fresh episode depends on nothing before it (no library, its own seed), so
the fresh arm of scenes 26-50 alone is a plain ``plan-sweep`` of those seeds with the same
episode settings and ``pairs = ["safe/oc"]`` (the lifelong sweep's planner and model): the
same episodes (docs/priors.md says how that was checked). This script pools the library
rows of one or more lifelong sweeps (``rows.jsonl``; run with ``--set baseline=false``) and
the fresh rows of one or more plain sweeps (their ``rows.jsonl``: every episode's metrics),
matches them by seed, and prints per arm, for the chosen scene indices, the lifelong
sweep's table (success with its 95% Wilson interval, steps, probing steps, violations, the
pooled 2-sigma coverage and the one in contact), the probing steps on the scenes both arms
succeeded in, and the share of probing steps the library saved. ``--png`` draws the
learning curve: the library over every scene, fresh models where they ran.

Run: ``.venv/bin/python scripts/lifelong_compare.py --lifelong runs/A [runs/B ...]
--fresh runs/A-fresh [...] --scenes 26-50 [--png lifelong.png --dpi 120]``.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ocgp.experiments.sweep.config import parse_seeds
from ocgp.experiments.sweep.lifelong import (
    episode_row,
    learning_curves,
    summary_block,
    summary_row,
)

FRESH_PAIR = "safe/oc"
"""The plain sweep's pair that is the lifelong sweep's fresh arm (its planner and model)."""


def _jsonl(path: Path) -> list[dict[str, Any]]:
    with open(path, encoding="utf-8") as fh:
        return [json.loads(line) for line in fh if line.strip()]


def library_rows(sweeps: Sequence[Path]) -> list[dict[str, Any]]:
    """Every row of the lifelong ``sweeps`` (their ``rows.jsonl``), chains numbered on
    across sweeps so that two sweeps' chain 0 stay two chains."""
    out: list[dict[str, Any]] = []
    offset = 0
    for sweep in sweeps:
        rows = _jsonl(Path(sweep) / "rows.jsonl")
        for r in rows:
            out.append({**r, "chain": int(r["chain"]) + offset})
        offset += 1 + max((int(r["chain"]) for r in rows), default=-1)
    return out


def fresh_rows(sweeps: Sequence[Path], place: dict[int, tuple[int, int]]) -> list[dict[str, Any]]:
    """The plain ``sweeps``' episodes of :data:`FRESH_PAIR` as lifelong rows of the arm
    ``fresh``, each at the chain and index ``place[seed]`` of its seed in the library arm
    (seeds without a place are left out); a seed run twice is an error."""
    out: dict[int, dict[str, Any]] = {}
    for sweep in sweeps:
        for r in _jsonl(Path(sweep) / "rows.jsonl"):
            seed = int(r["seed"])
            if r.get("pair") != FRESH_PAIR or seed not in place:
                continue
            if seed in out:
                raise SystemExit(f"seed {seed} is in the fresh sweeps twice ({sweep})")
            chain, index = place[seed]
            row = episode_row("fresh", chain, index, seed, r)
            if r.get("error"):
                row["error"] = True
            out[seed] = row
    return [out[s] for s in sorted(out)]


def _fmt(v: Any, digits: int = 2) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.{digits}f}"


def table(rows: list[dict[str, Any]], indices: set[int], label: str) -> str:
    """The comparison of the arms on the scenes of ``indices`` (from 0), as markdown."""
    lines = ["| arm | scenes | episodes | success (95% CI) | steps | probing | violations "
             "(episodes) | 2-sigma coverage | in contact |",
             "|---|---|---|---|---|---|---|---|---|"]
    chosen = [r for r in rows if r["index"] in indices]
    arms = list(dict.fromkeys(r["arm"] for r in chosen))
    blocks = {}
    for arm in arms:
        b = blocks[arm] = summary_block([r for r in chosen if r["arm"] == arm])
        lines.append(summary_row(arm, label, b))
    if {"library", "fresh"} <= set(arms):
        lib = {r["seed"]: r for r in chosen if r["arm"] == "library"}
        fresh = {r["seed"]: r for r in chosen if r["arm"] == "fresh"}
        missing = sorted(set(lib) ^ set(fresh))
        both = [s for s in sorted(set(lib) & set(fresh))
                if lib[s].get("success") and fresh[s].get("success")]
        saved = 1.0 - blocks["library"]["probing_mean"] / blocks["fresh"]["probing_mean"]
        lines += ["", f"probing steps saved by the library: {100 * saved:.0f}% "
                      f"({_fmt(blocks['library']['probing_mean'], 1)} against "
                      f"{_fmt(blocks['fresh']['probing_mean'], 1)})"]
        if both:
            pl = sum(lib[s]["probing"] for s in both) / len(both)
            pf = sum(fresh[s]["probing"] for s in both) / len(both)
            lines.append(f"on the {len(both)} scenes both arms succeeded in: {pl:.1f} against "
                         f"{pf:.1f} probing steps ({100 * (1 - pl / pf):.0f}% fewer)")
        if missing:
            lines.append(f"seeds in one arm only (left in their arm): {missing}")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--lifelong", nargs="+", type=Path, required=True,
                        help="lifelong sweep directories (their library arm)")
    parser.add_argument("--fresh", nargs="*", type=Path, default=[],
                        help="plain plan-sweep directories holding the fresh arm")
    parser.add_argument("--scenes", default="26-50",
                        help="scene indices in each chain to compare (from 1), e.g. 26-50")
    parser.add_argument("--png", type=Path, help="write the learning curve here")
    parser.add_argument("--title", default="", help="the figure's title")
    parser.add_argument("--dpi", type=int, default=120, help="the figure's resolution")
    args = parser.parse_args(argv)
    rows = library_rows(args.lifelong)
    place = {int(r["seed"]): (int(r["chain"]), int(r["index"])) for r in rows
             if r["arm"] == "library"}
    rows += fresh_rows(args.fresh, place)
    indices = {i - 1 for i in parse_seeds(args.scenes)}
    print(table(rows, indices, args.scenes), end="")
    if args.png is not None:
        from ocgp.viz.common import save_figure
        from ocgp.viz.lifelong import plot_learning_curve

        length = max(int(r["index"]) + 1 for r in rows)
        save_figure(plot_learning_curve(learning_curves(rows, length), args.title), args.png,
                    dpi=args.dpi)


if __name__ == "__main__":
    main()
