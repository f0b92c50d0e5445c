"""``ocgp experiment plan-sweep``: the parser and its run.

The shared run options, config resolution, default run directory and help formatter come
from :mod:`ocgp.cli.common`.
"""

from __future__ import annotations

import json
import textwrap
from dataclasses import replace
from pathlib import Path
from typing import Any

from ocgp.cli.common import Formatter, add_run_options, config, default_out, options_epilog
from ocgp.errors import InvalidInputError

__all__ = ["register"]


def register(kinds: Any) -> None:
    """Add ``plan-sweep`` to the ``ocgp experiment`` sub-parsers ``kinds``."""
    from ocgp.cli.plan import add_scene_options, choices_epilog, scene_file_base
    from ocgp.experiments.sweep.config import grid_items, sweep_override
    from ocgp.experiments.sweep.run import SweepConfig

    sweep = kinds.add_parser(
        "plan-sweep", help="every planner/model pair on many seeds, in parallel",
        description=textwrap.dedent("""\
            Run every planner/model pair on every seed (and every grid cell) over the
            machine's cores, or on a Ray cluster; writes results.csv, summary.md (the table,
            with 95% Wilson intervals of the success rates), sweep.png and report.html.
            --grid key=v1,v2 sweeps any episode key (repeatable: their product is run).
            An episode key may be written either way in --set and in --grid:
            episode.safe.beta=2.5 (as the config file has it) or safe.beta=2.5.
            Finished episodes are appended to rows.jsonl as they end: a sweep that was
            stopped continues with --resume --out DIR (either backend), which keeps the
            complete episodes, runs the rest, and uses DIR/config.toml unless --config is
            given.

            On Ray (--backend ray): without --address a local cluster of --jobs CPUs is
            started and stopped; with --address HOST:PORT the sweep joins a cluster started
            by 'ray start --head --port=PORT' on one machine and 'ray start
            --address=HOST:PORT' on the others (each with ocgp installed). Rows come back to
            this machine; with --figures the episode directories are written where each
            episode ran.

            examples:
              ocgp experiment plan-sweep --scene paper --seeds 0-19
              ocgp experiment plan-sweep --seeds 0-9 --grid scene=paper,crowded \\
                  --grid safe.threshold_deg=7,10
              ocgp experiment plan-sweep --scene-file two_rows --seeds 0-9
              ocgp experiment plan-sweep --resume --out runs/sweep-paper
              ocgp experiment plan-sweep --lifelong --scene crowded --seeds 0-19 \\
                  --chains 2 --set safe.threshold_deg=7 --set prior.library=true \\
                  --set prior.mean=true"""),
        epilog=choices_epilog() + options_epilog(SweepConfig), formatter_class=Formatter)
    add_scene_options(sweep)
    sweep.add_argument("--seeds", default=None, help="seeds, e.g. 0-19 (default: 0-19)")
    sweep.add_argument("--robot", choices=["floating", "panda"], default=None,
                       help="the robot that pushes: the floating sphere or the Franka Panda "
                            "arm (default from config: floating); see episode.robot")
    sweep.add_argument("--jobs", type=int, default=None,
                       help="worker processes (default: all cores); ray: CPUs of the local "
                            "cluster it starts")
    sweep.add_argument("--backend", choices=["local", "ray"], default=None,
                       help="local worker processes or Ray tasks (default from config: local)")
    sweep.add_argument("--address", default=None, metavar="HOST:PORT",
                       help="with --backend ray: join the Ray cluster there (started with "
                            "'ray start --head'); without it a local cluster is started")
    sweep.add_argument("--grid", action="append", default=None, metavar="KEY=V1,V2",
                       help="sweep an episode key over values, e.g. --grid "
                            "safe.threshold_deg=7,10 (repeatable; replaces the config's grid)")
    sweep.add_argument("--figures", action="store_true",
                       help="also write every episode's figures (slower)")
    sweep.add_argument("--resume", action="store_true",
                       help="continue the sweep in --out DIR: skip its complete episodes")
    sweep.add_argument("--lifelong", action="store_true",
                       help="lifelong sequences: the seeds in --chains contiguous blocks, "
                            "each run in seed order with a model library of its own, beside "
                            "fresh models on the same scenes (docs/priors.md)")
    sweep.add_argument("--chains", type=int, default=None,
                       help="with --lifelong: independent chains, run in parallel "
                            "(default from config: 1)")
    sweep.add_argument("--library", default=None, metavar="DIR",
                       help="the model library every episode reads (with "
                            "episode.prior.library) and extends; with --lifelong the folder "
                            "of the chains' libraries (DIR/chain-<c>; default: "
                            "OUT/libraries)")
    add_run_options(sweep, set_example="episode.safe.beta=2.5")

    def run_plan_sweep(args: Any) -> int:
        from ocgp.experiments.sweep.run import run_sweep

        if args.lifelong and args.resume:
            raise InvalidInputError("--lifelong does not resume (a chain's scenes depend on "
                                    "the ones before); run it again with --overwrite")
        if args.chains is not None and not args.lifelong:
            raise InvalidInputError("--chains is for --lifelong sweeps")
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
        # Either spelling of an episode key in either option: --set safe.beta=2.5 is
        # episode.safe.beta=2.5, --grid episode.safe.beta=2,3 is safe.beta=2,3.
        args.overrides = [sweep_override(item) for item in args.overrides or []]
        if args.grid is not None:
            args.grid = grid_items(args.grid)  # a bad item: one '--grid:' line
        if args.backend == "local" and args.address is None:  # a cluster of the config unused
            args.overrides = [*(args.overrides or []), 'address=""']
        if args.grid is not None:  # a list: as a TOML array (JSON's is one), after --set
            args.overrides = [*(args.overrides or []), f"grid={json.dumps(args.grid)}"]
        base = scene_file_base(args, ("scene_file", "episode.scene_file"))
        scene_file = "none" if args.scene is not None else args.scene_file
        cfg = config(SweepConfig, args, {"episode.scene": args.scene,
                                         "episode.scene_file": scene_file, "seeds": args.seeds,
                                         "episode.robot": args.robot,
                                         "jobs": args.jobs, "backend": args.backend,
                                         "address": args.address,
                                         "episode.figures": True if args.figures else None,
                                         "lifelong": True if args.lifelong else None,
                                         "chains": args.chains})
        episode = cfg.episode
        if base is not None and episode.scene_file is not None \
                and not Path(episode.scene_file).is_absolute():
            cfg = replace(cfg, episode=replace(episode, scene_file=base / episode.scene_file))
        scene = (Path(cfg.episode.scene_file).stem if cfg.episode.scene_file is not None
                 else cfg.episode.scene)
        if cfg.lifelong:
            from ocgp.experiments.sweep.lifelong import run_lifelong

            out = args.out or default_out(f"lifelong-{scene}")
            _, path = run_lifelong(cfg, out, overwrite=args.overwrite, progress=not args.quiet,
                                   library=args.library)
            print((path / "lifelong.md").read_text(encoding="utf-8"), end="")
            print(f"run directory: {path}")
            return 0
        out = args.out or default_out("sweep-grid" if cfg.grid else f"sweep-{scene}")
        _, path = run_sweep(cfg, out, overwrite=args.overwrite, progress=not args.quiet,
                            resume=args.resume, library=args.library)
        print((path / "summary.md").read_text(encoding="utf-8"), end="")
        print(f"run directory: {path}")
        return 0

    sweep.set_defaults(func=run_plan_sweep)
