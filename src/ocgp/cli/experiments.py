"""``ocgp experiment single | multi | plan | plan-sweep | long | push | push-sweep``: the
paper's experiments and the push task."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path
from typing import Any

from ocgp.cli.common import Formatter, add_run_options, config, default_out, options_epilog
from ocgp.cli.plan import add_robot_option

__all__ = ["register"]


def _print_open_loop(result: Any) -> None:
    m = result.metrics
    print(f"run directory: {result.run_dir}")
    subsets = ("reprobe", "reprobe_contact", "prequential")
    models = ("object_centric", "full_state")
    if "object_centric" in m:  # the tip angle's scores
        print(f"{'subset':<16} {'model':<15} {'rmse_deg':>9} {'nlpd':>8} {'cover2s':>8} "
              f"{'sigma_deg':>9} {'n':>5}")
        for subset in subsets:
            for model in models:
                s = m[model][subset]
                cells = [_cell(s[k]) for k in ("rmse_deg", "nlpd", "coverage_2sigma",
                                               "mean_sigma_deg")]
                print(f"{subset:<16} {model:<15} {cells[0]:>9} {cells[1]:>8} {cells[2]:>8} "
                      f"{cells[3]:>9} {s['n']:>5}")
    per_output = m.get("per_output", {})
    moved = [name for name in per_output.get("units", {}) if name != "tip"]
    if moved:  # each displacement output's scores, in its own unit
        print(f"{'subset':<16} {'model':<15} {'output':<7} {'rmse':>9} {'nmse':>7} "
              f"{'nlpd':>8} {'n':>5}")
        for subset in subsets:
            for model in models:
                for name in moved:
                    s = per_output[model][subset][name]
                    unit = per_output["units"][name]
                    print(f"{subset:<16} {model:<15} {name:<7} "
                          f"{_cell(s['rmse'], 5) + ' ' + unit:>9} {_cell(s['nmse']):>7} "
                          f"{_cell(s['nlpd']):>8} {s['n']:>5}")
    print(f"report: {Path(result.run_dir) / 'report.html'}")


def _cell(value: float | None, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _run_single(args: argparse.Namespace) -> int:
    from ocgp.experiments.open_loop.single import SingleObjectConfig, run_single

    cfg = config(SingleObjectConfig, args, {"object": args.object, "relocate": args.relocate,
                                            "robot": args.robot})
    out = args.out or default_out(f"single-{cfg.object}{_robot_tag(cfg.robot)}-s{cfg.seed}")
    _print_open_loop(run_single(cfg, out, overwrite=args.overwrite, progress=not args.quiet))
    return 0


def _run_multi(args: argparse.Namespace) -> int:
    from ocgp.experiments.open_loop.multi import MultiObjectConfig, run_multi

    cfg = config(MultiObjectConfig, args, {"objects": args.objects, "relocate": args.relocate,
                                           "robot": args.robot})
    out = args.out or default_out(f"multi-{cfg.objects}{_robot_tag(cfg.robot)}-s{cfg.seed}")
    _print_open_loop(run_multi(cfg, out, overwrite=args.overwrite, progress=not args.quiet))
    return 0


def _robot_tag(robot: str) -> str:
    return "" if robot == "floating" else f"-{robot}"


def _add_relocate(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--relocate", dest="relocate", action="store_true", default=None,
                        help="move the objects by a random rigid motion before the re-probe "
                             "(default from config: true)")
    parser.add_argument("--no-relocate", dest="relocate", action="store_false",
                        help="re-probe the objects where the probe left them")


def register(sub: Any) -> None:
    """Add ``experiment`` and its kinds to the ``ocgp`` sub-parsers ``sub``."""
    from ocgp.experiments.open_loop.multi import MultiObjectConfig
    from ocgp.experiments.open_loop.single import SingleObjectConfig

    exp = sub.add_parser(
        "experiment", help="run one of the paper's experiments",
        description=textwrap.dedent("""\
            Run one of the paper's experiments. Each writes a run directory (config.toml,
            data.npz, metrics.json, figures, report.html) and takes a TOML file (--config
            FILE.toml) and overrides (--set KEY=VALUE, repeatable); each experiment's --help
            lists its keys, defaults and units.

            examples:
              ocgp experiment single --object tipping
              ocgp experiment multi --objects 3 --no-relocate
              ocgp experiment plan --scene paper --seed 0 --planner safe --model oc
              ocgp experiment plan-sweep --scene paper --seeds 0-19"""),
        formatter_class=Formatter)
    kinds = exp.add_subparsers(dest="experiment", metavar="EXPERIMENT", required=True)

    single = kinds.add_parser(
        "single", help="paper Fig. 2: probe one bottle, relocate it, re-probe it",
        description=textwrap.dedent("""\
            Paper Fig. 2. The robot probes one bottle along a documented open-loop path,
            the bottle is relocated, and the probe is replayed in its new frame. The
            object-centric and the full-state GP predict every observation before learning
            it; metrics.json scores both (RMSE in deg, NLPD, 2-sigma coverage, mean sigma).

            example:
              ocgp experiment single --object pushing --seed 1 --out runs/push1"""),
        epilog=options_epilog(SingleObjectConfig), formatter_class=Formatter)
    single.add_argument("--object", choices=["tipping", "pushing", "box", "lshape"],
                        default=None,
                        help="which preset bottle, or a box or an L shape that slides "
                             "(default from config: tipping)")
    _add_relocate(single)
    add_robot_option(single, SingleObjectConfig)
    add_run_options(single, set_example="model.lengthscale=0.03")
    single.set_defaults(func=_run_single)

    multi = kinds.add_parser(
        "multi", help="paper Fig. 3: an open-loop path through several bottles",
        description=textwrap.dedent("""\
            Paper Fig. 3. A row of bottles (tipping and pushing alternately) is probed along
            one open-loop path, moved by one random rigid motion, and re-probed. One
            object-centric GP per bottle, composed by the largest upper bound, against the
            full-state GP on all objects' world positions.

            example:
              ocgp experiment multi --objects 4 --seed 2"""),
        epilog=options_epilog(MultiObjectConfig), formatter_class=Formatter)
    multi.add_argument("--objects", type=int, default=None,
                       help="number of bottles (default from config: 3)")
    _add_relocate(multi)
    add_robot_option(multi, MultiObjectConfig)
    add_run_options(multi, set_example="model.lengthscale=0.03")
    multi.set_defaults(func=_run_multi)

    _planning_parsers(kinds)


def _planning_parsers(kinds: Any) -> None:
    """``experiment plan`` and ``plan-sweep`` (paper Fig. 4)."""
    from ocgp.cli.long import register as register_long
    from ocgp.cli.plan import register as register_plan
    from ocgp.cli.plan_sweep import register as register_plan_sweep
    from ocgp.cli.push import register as register_push

    register_plan(kinds)
    register_plan_sweep(kinds)
    register_long(kinds)
    register_push(kinds)
