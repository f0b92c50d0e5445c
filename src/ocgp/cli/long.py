"""``ocgp experiment long``: push bottles for a long time, learning online, and record the cost
(ms per update and prediction, RSS) and the prequential scores over time."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path
from typing import Any

from ocgp.cli.common import Formatter, add_run_options, config, default_out, options_epilog

__all__ = ["register"]


def _run_long(args: argparse.Namespace) -> int:
    from ocgp.experiments.long.run import LongRunConfig, run_long

    cfg = config(LongRunConfig, args, {"objects": args.objects})
    out = args.out or default_out(f"long-{cfg.objects}-{cfg.gp.kind}-s{cfg.seed}")
    result = run_long(cfg, out, overwrite=args.overwrite, progress=not args.quiet)
    m = result.metrics
    pre = m["prequential"]

    def cell(value: Any) -> str:
        return "-" if value is None else f"{value:.3g}"

    print(f"run directory: {result.run_dir}")
    print(f"observations {m['observations']}, resets {m['resets']}, gp.kind={m['gp_kind']}")
    note = f" ({m['windows_note']})" if m.get("windows_note") else ""
    print(f"update ms (median) first 1000 {cell(m['update_ms_first_1000'])}, last 1000 "
          f"{cell(m['update_ms_last_1000'])}{note}; RSS max {cell(m['rss_mb_max'])} MB")
    print(f"prequential: RMSE {cell(pre['rmse_deg'])} deg, NLPD {cell(pre['nlpd'])}, "
          f"2-sigma coverage {cell(pre['coverage_2sigma'])}")
    print(f"report: {Path(result.run_dir) / 'report.html'}")
    return 0


def register(kinds: Any) -> None:
    """Add ``long`` to the ``experiment`` sub-parsers ``kinds``."""
    from ocgp.experiments.long.run import LongRunConfig

    long = kinds.add_parser(
        "long", help="push bottles for a long time, learning online: cost and calibration",
        description=textwrap.dedent("""\
            In MuJoCo, a scripted pusher keeps pushing random bottles, which are put back at
            new poses whenever they fall or leave the table; one object-centric GP per
            bottle predicts each observation, then learns it. Records ms per update and per
            prediction, the process RSS, and the prequential RMSE, NLPD and 2-sigma coverage
            over time (metrics.json, data.npz, cost.png, prequential.png, report.html).
            gp.kind=sparse bounds the cost per update and the memory (gp.budget points).

            example:
              ocgp experiment long --objects 2 --set steps=30 --set gp.kind=sparse --quiet"""),
        epilog=options_epilog(LongRunConfig), formatter_class=Formatter)
    long.add_argument("--objects", type=int, default=None,
                      help="number of bottles (default from config: 5)")
    add_run_options(long, set_example="gp.kind=sparse")
    long.set_defaults(func=_run_long)
