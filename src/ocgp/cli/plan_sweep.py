"""``ocgp experiment plan-sweep``: the parser and its run.

The shared run options, config resolution, default run directory and help formatter come
from :mod:`ocgp.cli.common`.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

from ocgp.cli.common import Formatter, add_run_options, config, default_out, options_epilog
from ocgp.errors import InvalidInputError

__all__ = ["register"]


def register(kinds: Any) -> None:
    """Add ``plan-sweep`` to the ``ocgp experiment`` sub-parsers ``kinds``."""
    from ocgp.experiments.sweep import SweepConfig

    sweep = kinds.add_parser(
        "plan-sweep", help="every planner/model pair on many seeds, in parallel",
        description=textwrap.dedent("""\
            Run safe/oc, safe/fs and straight on every seed of a scene over the machine's
            cores; writes results.csv, summary.md (the table), sweep.png and report.html.
            Finished episodes are appended to rows.jsonl as they end: a sweep that was
            stopped continues with --resume --out DIR, which keeps the complete episodes,
            runs the rest, and uses DIR/config.toml unless --config is given.

            examples:
              ocgp experiment plan-sweep --scene paper --seeds 0-19
              ocgp experiment plan-sweep --resume --out runs/sweep-paper"""),
        epilog=options_epilog(SweepConfig), formatter_class=Formatter)
    sweep.add_argument("--scene", choices=["paper", "random"], default=None,
                       help="planning scene (default from config: paper)")
    sweep.add_argument("--seeds", default=None, help="seeds, e.g. 0-19 (default: 0-19)")
    sweep.add_argument("--jobs", type=int, default=None,
                       help="worker processes (default: all cores)")
    sweep.add_argument("--figures", action="store_true",
                       help="also write every episode's figures (slower)")
    sweep.add_argument("--resume", action="store_true",
                       help="continue the sweep in --out DIR: skip its complete episodes")
    add_run_options(sweep, set_example="episode.safe.beta=2.5")

    def run_plan_sweep(args: Any) -> int:
        from ocgp.experiments.sweep import run_sweep, summarise, summary_markdown

        if args.seed is not None:
            raise InvalidInputError("plan-sweep takes --seeds (e.g. --seeds 0-19), not --seed")
        if args.resume:
            if args.out is None:
                raise InvalidInputError("--resume needs --out DIR, the sweep to continue")
            if args.overwrite:
                raise InvalidInputError("give --resume or --overwrite, not both")
            stored = Path(args.out) / "config.toml"
            if args.config is None:
                if not stored.is_file():
                    raise InvalidInputError(f"cannot resume '{args.out}': it has no "
                                            "config.toml of a sweep")
                args.config = stored
        cfg = config(SweepConfig, args, {"episode.scene": args.scene, "seeds": args.seeds,
                                         "jobs": args.jobs,
                                         "episode.figures": True if args.figures else None})
        out = args.out or default_out(f"sweep-{cfg.episode.scene}")
        rows, path = run_sweep(cfg, out, overwrite=args.overwrite, progress=not args.quiet,
                               resume=args.resume)
        print(summary_markdown(summarise(rows, cfg.pairs), cfg))
        print(f"run directory: {path}")
        return 0

    sweep.set_defaults(func=run_plan_sweep)
