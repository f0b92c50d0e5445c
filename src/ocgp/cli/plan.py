"""``ocgp experiment plan``: the parser and its run (``plan-sweep`` is in
:mod:`ocgp.cli.plan_sweep`).

The shared run options, config resolution, default run directory and help formatter come
from :mod:`ocgp.cli.common`.
"""

from __future__ import annotations

import textwrap
from typing import Any, get_args, get_type_hints

from ocgp.cli.common import Formatter, add_run_options, config, default_out, options_epilog

__all__ = ["add_rerun_option", "add_robot_option", "register"]


def add_robot_option(parser: Any, cls: type) -> None:
    """``--robot floating|panda`` (config key ``robot``), its choices those of ``cls.robot``'s
    Literal, so the flag and the config stay in sync."""
    choices = get_args(get_type_hints(cls)["robot"])
    parser.add_argument("--robot", choices=list(choices), default=None,
                        help="the robot that pushes: floating (a floating end effector) or "
                             "panda (a Franka arm, its end effector driven by inverse "
                             "kinematics) (default from config: floating)")


def add_rerun_option(parser: Any) -> None:
    """``--rerun`` (config key ``rerun``): also write ``episode.rrd``."""
    parser.add_argument("--rerun", action="store_true", default=None,
                        help="also write episode.rrd (open with: rerun episode.rrd) "
                             "(default from config: false)")


def register(kinds: Any) -> None:
    """Add ``plan`` to the ``ocgp experiment`` sub-parsers ``kinds``."""
    from ocgp.experiments.planning import ModelName, PlanConfig, SceneName

    plan = kinds.add_parser(
        "plan", help="paper Fig. 4: one planning episode through a row of bottles",
        description=textwrap.dedent("""\
            Paper Fig. 4. The end effector must reach the far side of the table through a
            row of bottles of unknown dynamics without tipping any past the threshold
            (safe.threshold_deg). metrics.json: success, reached_goal, fallen, max_tip_deg
            and violations (judged on the peak angle inside each step), steps, observations,
            planner_ms_median, wall_s, and the robot's arm_contacts, ik_error_m_median and
            unreachable_steps.

            examples:
              ocgp experiment plan --scene paper --seed 3 --planner safe --model oc
              ocgp experiment plan --scene crowded --seed 1 --model fs_gated
              ocgp experiment plan --scene clutter --seed 2 --rerun"""),
        epilog=options_epilog(PlanConfig), formatter_class=Formatter)
    plan.add_argument("--scene", choices=list(get_args(SceneName)), default=None,
                      help="planning scene (default from config: paper)")
    plan.add_argument("--planner", choices=["safe", "straight"], default=None,
                      help="planner (default from config: safe)")
    plan.add_argument("--model", choices=list(get_args(ModelName)), default=None,
                      help="model of the safe planner (default from config: oc; fs_gated "
                           "and oc_plain are the fair baselines)")
    add_robot_option(plan, PlanConfig)
    add_rerun_option(plan)
    add_run_options(plan, set_example="safe.beta=2.5")

    def run_plan(args: Any) -> int:
        from ocgp.experiments.planning import print_episode, run_episode

        cfg = config(PlanConfig, args, {"scene": args.scene, "planner": args.planner,
                                        "model": args.model, "robot": args.robot,
                                        "rerun": args.rerun})
        name = (f"plan-{cfg.scene}-{cfg.planner}"
                + (f"-{cfg.model}" if cfg.planner == "safe" else "")
                + (f"-{cfg.robot}" if cfg.robot != "floating" else "") + f"-s{cfg.seed}")
        result = run_episode(cfg, args.out or default_out(name), overwrite=args.overwrite,
                             progress=not args.quiet)
        print_episode(result)
        return 0

    plan.set_defaults(func=run_plan)
