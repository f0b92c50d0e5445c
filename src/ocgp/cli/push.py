"""``ocgp experiment push`` and ``push-sweep``: push an unknown object to a goal pose
(:mod:`ocgp.experiments.push.episode`), one episode or a cell of seeds and models
(:mod:`ocgp.experiments.push.sweep`)."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

from ocgp.cli.common import Formatter, add_run_options, config, default_out, options_epilog

__all__ = ["register"]


def _add_choices(parser: Any) -> None:
    from ocgp.experiments.push.config import PUSH_MODELS, PUSH_OBJECTS, PUSH_WORLDS

    parser.add_argument("--object", choices=list(PUSH_OBJECTS), default=None,
                        help="the object to move (default from config: box)")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--scene", choices=["none", "bottles"], default=None,
                       help="none, or tipping bottles around it (push.bottles; default from "
                            "config: none)")
    group.add_argument("--scene-file", default=None, metavar="PATH",
                       help="a scene file instead (TOML, docs/scenes.md): its [push] table "
                            "names the object to move and its goal pose, its other objects "
                            "stand around it; the run records it as scene.toml")
    parser.add_argument("--world", choices=list(PUSH_WORLDS), default=None,
                        help="table (ocgp's own), or another package's environment with its "
                             "own object, goal and success signal: metaworld-push, "
                             "fetch-push, fetch-tallbox (run from .venv-external; "
                             "docs/external.md; default from config: table)")
    if parser.prog.endswith("push"):
        parser.add_argument("--model", choices=list(PUSH_MODELS), default=None,
                            help="the dynamics the planner uses, or the scripted pusher "
                                 "(default from config: oc)")


def _push_config(args: Any, flags: dict[str, Any]) -> Any:
    """The run's PushConfig; with ``--world`` other than the table, that world's defaults
    (``ocgp.experiments.push.external.WORLD_DEFAULTS``) come before ``--set``, and
    ``--object`` / ``--scene`` are refused (the world brings its own)."""
    from dataclasses import replace

    from ocgp.cli.plan import scene_file_base
    from ocgp.errors import InvalidInputError
    from ocgp.experiments.push.config import PushConfig
    from ocgp.experiments.push.external import world_overrides

    if args.scene_file is not None and args.object is not None:
        raise InvalidInputError(f"--object {args.object}: --scene-file {args.scene_file} "
                                "names the object to move (its [push] table)")
    if args.world not in (None, "table"):
        for flag in ("object", "scene"):
            if getattr(args, flag) is not None:
                raise InvalidInputError(f"--{flag} {getattr(args, flag)}: --world {args.world} "
                                        "brings its own object and scene")
        args.overrides = world_overrides(args.world) + list(args.overrides or [])
    # --scene drops a scene file the config may name (and --scene-file its scene)
    scene_file = "none" if args.scene is not None else args.scene_file
    cfg = config(PushConfig, args, {**flags, "world": args.world, "scene_file": scene_file})
    base = scene_file_base(args)
    if base is not None and cfg.scene_file is not None and not cfg.scene_file.is_absolute():
        cfg = replace(cfg, scene_file=base / cfg.scene_file)
    return cfg


def _what(cfg: Any) -> str:
    """What a run is named by: the object, the scene file's stem or the world."""
    if cfg.world != "table":
        return str(cfg.world)
    return Path(cfg.scene_file).stem if cfg.scene == "file" else str(cfg.object)


def register(kinds: Any) -> None:
    """Add ``push`` and ``push-sweep`` to the ``ocgp experiment`` sub-parsers ``kinds``."""
    from ocgp.experiments.push.config import PushConfig

    push = kinds.add_parser(
        "push", help="push an unknown object to a goal pose, learning how it moves",
        description=textwrap.dedent("""\
            Push one object (a box, an L shape or a sliding bottle) to a goal pose (x, y,
            yaw) within push.max_pushes, learning its dynamics from the episode's own pushes,
            without any object's tip angle passing push.threshold_deg. The planner is a
            cross-entropy MPC over short push sequences (mpc.*) on the object-centric
            displacement GP (oc), the full-state GP (fs) or an analytic pusher-slider
            (analytic); scripted pushes through the centre towards the goal. metrics.json:
            success, pushes, learning_pushes, final_pos_err_m, final_yaw_err_deg,
            violations, fallen, planner_ms_median, calibration (docs/push.md).

            examples:
              ocgp experiment push --object box --model oc --seed 0
              ocgp experiment push --object lshape --model fs --seed 3
              ocgp experiment push --model analytic --set push.analytic_friction_scale=1.5
              ocgp experiment push --scene bottles --seed 2
              ocgp experiment push --scene-file push_box_bottles --model oc --seed 0
              .venv-external/bin/ocgp experiment push --world fetch-push --model oc --seed 0"""),
        epilog=options_epilog(PushConfig), formatter_class=Formatter)
    _add_choices(push)
    add_run_options(push, set_example="push.goal_tol_m=0.03")

    def run_one(args: Any) -> int:
        from ocgp.experiments.push.external import run_world_push

        cfg = _push_config(args, {"object": args.object, "model": args.model,
                                  "scene": args.scene})
        what = _what(cfg)
        name = f"push-{what}-{cfg.model}" + (
            f"-{cfg.scene}" if cfg.scene != "none" else "") + f"-s{cfg.seed}"
        out = args.out or default_out(name)
        metrics = run_world_push(cfg, out, overwrite=args.overwrite, progress=True)
        print(f"run directory: {out}")
        if metrics.get("figures") == "written":
            print(f"report: {Path(out) / 'report.html'}")
        return 0

    push.set_defaults(func=run_one)

    sweep = kinds.add_parser(
        "push-sweep", help="push episodes over seeds and models, with the cell's table",
        description=textwrap.dedent("""\
            Run push episodes for every model variant on every seed, one after the other,
            each in DIR/<variant>-s<seed> (figures off unless --figures), then write
            DIR/summary.json and DIR/table.md: success with its Wilson 95 % interval,
            pushes, learning pushes, final errors, the displacement model's prequential
            NMSE and NLPD, decision time, violations. A variant is oc, fs, analytic,
            scripted, analytic@F (pusher friction and pressure radius scaled by F) or
            oc+sym (the object-centric model with push.symmetry = true).
            Finished runs are read back, so a stopped sweep resumes.

            example:
              ocgp experiment push-sweep --object box --seeds 0-9 \\
                  --models oc,fs,analytic,analytic@0.5,analytic@1.5,scripted"""),
        epilog=options_epilog(PushConfig), formatter_class=Formatter)
    _add_choices(sweep)
    sweep.add_argument("--seeds", default="0-9", help="seeds, e.g. 0-9 (default: 0-9)")
    sweep.add_argument("--models", default="oc,fs,analytic,analytic@0.5,analytic@1.5,scripted",
                       help="comma-separated variants (default: all six)")
    sweep.add_argument("--figures", action="store_true", help="also draw each run's figures")
    add_run_options(sweep, set_example="mpc.samples=64")

    def run_sweep(args: Any) -> int:
        from ocgp.errors import InvalidInputError
        from ocgp.experiments.push.sweep import push_table, run_push_sweep
        from ocgp.experiments.sweep.config import parse_seeds

        if args.seed is not None:
            raise InvalidInputError("push-sweep takes --seeds (e.g. --seeds 0-9), not --seed")
        cfg = _push_config(args, {"object": args.object, "scene": args.scene,
                                  "figures": bool(args.figures)})
        seeds = parse_seeds(args.seeds)
        out = args.out or default_out(f"push-sweep-{_what(cfg)}")
        variants = [v.strip() for v in args.models.split(",") if v.strip()]
        summary = run_push_sweep(cfg, variants, seeds, Path(out), progress=not args.quiet)
        print(push_table(summary))
        print(f"summary: {Path(out) / 'summary.json'}")
        return 0

    sweep.set_defaults(func=run_sweep)
