"""One table row per arm of planning episodes, pooled as a lifelong sweep's table is
(docs/priors.md: the guard and the transfer measurements, whose arms are plain sweeps and
single episodes that each read a copy of one library).

An arm is a name and directories, each a plain ``plan-sweep`` (its ``rows.jsonl``: every
episode's metrics) or one episode's run directory (its ``metrics.json``). Per arm: episodes,
success with its 95% Wilson interval, steps, probing steps, violations, the largest tip angle,
the pooled 2-sigma coverage and the one in contact, and how many episodes dropped a prior
(the guard) with the library objects they were given.

Run: ``.venv/bin/python scripts/episodes_table.py --arm fresh runs/odd-fresh --arm library
runs/odd-lib/s*``.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ocgp.experiments.sweep.lifelong import episode_row, summary_block


def arm_metrics(dirs: Sequence[Path]) -> list[dict[str, Any]]:
    """The episodes' metrics of ``dirs`` (sweeps' rows, or run directories), in order."""
    out: list[dict[str, Any]] = []
    for d in dirs:
        rows, single = Path(d) / "rows.jsonl", Path(d) / "metrics.json"
        if rows.is_file():
            with open(rows, encoding="utf-8") as fh:
                out += [json.loads(line) for line in fh if line.strip()]
        elif single.is_file():
            out.append(json.loads(single.read_text(encoding="utf-8")))
        else:
            raise SystemExit(f"{d}: neither a sweep (rows.jsonl) nor a run (metrics.json)")
    return out


def _fmt(v: Any, digits: int = 2) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.{digits}f}"


def arm_line(name: str, metrics: list[dict[str, Any]]) -> str:
    """The markdown row of one arm."""
    rows = [episode_row(name, 0, i, int(m.get("seed", i)), m) for i, m in enumerate(metrics)]
    b = summary_block(rows)
    lo, hi = b["success_ci95"]
    tips = [float(m["max_tip_deg"]) for m in metrics if m.get("max_tip_deg") is not None]
    dropped = sum(bool((m.get("prior") or {}).get("dropped")) for m in metrics)
    used = sorted({int((m.get("prior") or {}).get("objects", 0)) for m in metrics})
    return (f"| {name} | {b['episodes']} | {_fmt(b['success'])} ({_fmt(lo)}-{_fmt(hi)}) | "
            f"{_fmt(b['steps_mean'], 1)} | {_fmt(b['probing_mean'], 1)} | {b['violations']} "
            f"({b['episodes_with_violations']}) | {_fmt(max(tips) if tips else None)} | "
            f"{_fmt(b['coverage_2sigma'], 3)} | {_fmt(b['contact_coverage_2sigma'], 3)} | "
            f"{dropped} | {'/'.join(map(str, used))} |")


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--arm", nargs="+", action="append", required=True,
                        metavar=("NAME", "DIR"), help="an arm's name and its directories")
    args = parser.parse_args(argv)
    print("| arm | episodes | success (95% CI) | steps | probing | violations (episodes) | "
          "largest angle (deg) | 2-sigma coverage | in contact | episodes with a prior "
          "dropped | library objects used |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, *dirs in args.arm:
        if not dirs:
            raise SystemExit(f"--arm {name}: name its directories")
        print(arm_line(name, arm_metrics([Path(d) for d in dirs])))


if __name__ == "__main__":
    main()
