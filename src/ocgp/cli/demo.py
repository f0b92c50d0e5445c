"""``ocgp demo``: the paper's planning scene with the object-centric safe planner."""

from __future__ import annotations

import argparse
import json
import textwrap
from typing import TYPE_CHECKING, Any

from ocgp.cli.common import Formatter, add_run_options, config, default_out, options_epilog
from ocgp.cli.plan import add_rerun_option, add_robot_option
from ocgp.errors import ConfigError

if TYPE_CHECKING:  # the experiments are imported when a command runs, not at start-up
    from ocgp.experiments.plan.episode import PlanConfig

__all__ = ["DEMO_FIXED", "register"]


#: Keys the demo fixes: the paper's scene (no scene file), the safe planner, the
#: object-centric model.
DEMO_FIXED = {"scene": "paper", "scene_file": None, "planner": "safe", "model": "oc"}


def _demo_config(args: argparse.Namespace) -> PlanConfig:
    """The demo's PlanConfig: ``--config`` and every ``--set`` apply, except that a value of a
    key the demo fixes (:data:`DEMO_FIXED`) other than the demo's own is rejected by name,
    pointing to ``ocgp experiment plan``, which takes it."""
    from ocgp.experiments.plan.episode import PlanConfig
    from ocgp.io.config import parse_override

    given = config(PlanConfig, args, {})  # checks every key and value the user gave
    for key, fixed in DEMO_FIXED.items():
        value = getattr(given, key)
        if value == fixed:
            continue
        shown, flag = json.dumps(None if value is None else str(value)), key.replace("_", "-")
        for item in reversed(args.overrides or []):
            if parse_override(item)[0] == key:
                raise ConfigError(
                    f"--set {item.strip()}: the demo fixes {key} = {json.dumps(fixed)}; to "
                    f"run {key} = {shown}, use: ocgp experiment plan --{flag} {value}")
        if args.config is not None:
            raise ConfigError(
                f"--config {args.config} sets {key} = {shown}, but the demo fixes "
                f"{key} = {json.dumps(fixed)}; to run that config, use: ocgp experiment plan "
                f"--config {args.config}")
    return config(PlanConfig, args, {**DEMO_FIXED, "robot": args.robot, "rerun": args.rerun})


def _run_demo(args: argparse.Namespace) -> int:
    from ocgp.experiments.plan.episode import print_episode, run_episode

    cfg = _demo_config(args)
    arm = cfg.robot != "floating"
    out = args.out or default_out(f"demo-paper{'-' + cfg.robot if arm else ''}-s{cfg.seed}")
    print(f"ocgp demo: the object-centric safe planner crosses the paper's row of five "
          f"bottles{' with the Panda arm' if arm else ''} (seed {cfg.seed}); writing {out}",
          flush=True)
    print_episode(run_episode(cfg, out, overwrite=args.overwrite, progress=not args.quiet))
    return 0


def register(sub: Any) -> None:
    """Add ``demo`` to the ``ocgp`` sub-parsers ``sub``."""
    from ocgp.experiments.plan.episode import PlanConfig

    demo = sub.add_parser(
        "demo", help="the paper's planning scene with the object-centric safe planner",
        description=textwrap.dedent("""\
            Run the paper's planning scene (five bottles of unknown dynamics in a row) with
            the object-centric safe planner, show progress, and print the run directory and
            a three-line summary (success, max tip angle, steps). Open the run's report.html
            in a browser to see the figures and the animation.

            Every config key below can be set with --set or --config, except scene, planner
            and model, which the demo fixes (paper, safe, oc): for other values use the
            --scene, --planner and --model options of ocgp experiment plan.

            examples:
              ocgp demo --seed 3
              ocgp demo --robot panda
              ocgp demo --set safe.threshold_deg=15 --set figures=false"""),
        epilog=options_epilog(PlanConfig), formatter_class=Formatter)
    add_robot_option(demo, PlanConfig)
    add_rerun_option(demo)
    add_run_options(demo, set_example="safe.beta=2.5")
    demo.set_defaults(func=_run_demo)
