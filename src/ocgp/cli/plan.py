"""``ocgp experiment plan``: the parser and its run (``plan-sweep`` is in
:mod:`ocgp.cli.plan_sweep`).

The shared run options, config resolution, default run directory and help formatter come
from :mod:`ocgp.cli.common`.
"""

from __future__ import annotations

import textwrap
from typing import Any

from ocgp.cli.common import Formatter, add_run_options, config, default_out, options_epilog

__all__ = ["register"]


def register(kinds: Any) -> None:
    """Add ``plan`` to the ``ocgp experiment`` sub-parsers ``kinds``."""
    from ocgp.experiments.planning import PlanConfig

    plan = kinds.add_parser(
        "plan", help="paper Fig. 4: one planning episode through a row of bottles",
        description=textwrap.dedent("""\
            Paper Fig. 4. The end effector must reach the far side of the table through a
            row of bottles of unknown dynamics without tipping any past the threshold
            (safe.threshold_deg). metrics.json: success, reached_goal, fallen, max_tip_deg,
            violations, steps, observations, planner_ms_median, wall_s.

            example:
              ocgp experiment plan --scene paper --seed 3 --planner safe --model oc"""),
        epilog=options_epilog(PlanConfig), formatter_class=Formatter)
    plan.add_argument("--scene", choices=["paper", "random"], default=None,
                      help="planning scene (default from config: paper)")
    plan.add_argument("--planner", choices=["safe", "straight"], default=None,
                      help="planner (default from config: safe)")
    plan.add_argument("--model", choices=["oc", "fs"], default=None,
                      help="model of the safe planner (default from config: oc)")
    add_run_options(plan, set_example="safe.beta=2.5")

    def run_plan(args: Any) -> int:
        from ocgp.experiments.planning import print_episode, run_episode

        cfg = config(PlanConfig, args, {"scene": args.scene, "planner": args.planner,
                                        "model": args.model})
        name = f"plan-{cfg.scene}-{cfg.planner}" + (f"-{cfg.model}" if cfg.planner == "safe"
                                                     else "") + f"-s{cfg.seed}"
        result = run_episode(cfg, args.out or default_out(name), overwrite=args.overwrite,
                             progress=not args.quiet)
        print_episode(result)
        return 0

    plan.set_defaults(func=run_plan)
