"""``ocgp experiment plan``: the parser and its run (``plan-sweep`` is in
:mod:`ocgp.cli.plan_sweep`).

The shared run options, config resolution, default run directory and help formatter come
from :mod:`ocgp.cli.common`.
"""

from __future__ import annotations

import textwrap
from dataclasses import replace
from pathlib import Path
from typing import Any, get_args, get_type_hints

from ocgp.cli.common import Formatter, add_run_options, config, default_out, options_epilog

__all__ = ["add_library_option", "add_rerun_option", "add_robot_option", "add_scene_options",
           "choices_epilog", "register", "scene_file_base"]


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


def add_library_option(parser: Any) -> None:
    """``--library DIR``: the model library an episode reads (with ``prior.library``) and
    extends (docs/priors.md)."""
    parser.add_argument("--library", default=None, metavar="DIR",
                        help="the model library: each finished episode adds its objects' "
                             "observations and models there (created when missing); with "
                             "the config's prior.library = true (and prior.hyperparameters "
                             "and/or prior.mean) new objects of a kind it knows start from "
                             "its priors (docs/priors.md)")


def add_scene_options(parser: Any) -> None:
    """``--scene NAME`` (a registered family, config key ``scene``) or ``--scene-file PATH``
    (key ``scene_file``), one of them; the choices are the registry's."""
    from ocgp.experiments.scene.catalog import SCENE_FAMILIES

    group = parser.add_mutually_exclusive_group()
    group.add_argument("--scene", choices=list(SCENE_FAMILIES), default=None,
                       help="a registered scene family, listed below (default from config: "
                            "paper)")
    group.add_argument("--scene-file", default=None, metavar="PATH",
                       help="a scene file instead (TOML: the objects, goal and workspace; "
                            "docs/scenes.md), or the name of one shipped with ocgp (listed "
                            "below); the run records it as scene.toml")


def choices_epilog() -> str:
    """The registered scene families, planners and models with their one-line help."""
    from ocgp.experiments.plan.models import MODELS, PLANNERS
    from ocgp.experiments.scene.catalog import SCENE_FAMILIES, bundled_scene_names

    return (f"scene families (--scene):\n{SCENE_FAMILIES.help_lines()}\n"
            f"scene files shipped with ocgp (--scene-file NAME):\n"
            f"  {', '.join(bundled_scene_names())}\n"
            f"planners (--planner):\n{PLANNERS.help_lines()}\n"
            f"models (--model):\n{MODELS.help_lines()}\n\n")


def scene_file_base(args: Any, keys: tuple[str, ...] = ("scene_file",)) -> Path | None:
    """The folder a relative ``scene_file`` is taken from: the ``--config`` file's when the
    path came from that file (not from ``--scene-file`` or ``--set``), so that a run's own
    ``config.toml`` (``scene_file = "scene.toml"``) names the file beside it; else None (the
    current directory)."""
    if args.config is None or getattr(args, "scene_file", None) is not None:
        return None
    if any(str(item).split("=", 1)[0].strip() in keys for item in args.overrides or []):
        return None
    return Path(args.config).parent


def _from_base(cfg: Any, base: Path | None) -> Any:
    """``cfg`` (a PlanConfig) with a relative ``scene_file`` taken from ``base``."""
    if base is None or cfg.scene_file is None or Path(cfg.scene_file).is_absolute():
        return cfg
    return replace(cfg, scene_file=base / cfg.scene_file)


def register(kinds: Any) -> None:
    """Add ``plan`` to the ``ocgp experiment`` sub-parsers ``kinds``."""
    from ocgp.experiments.plan.episode import PlanConfig
    from ocgp.experiments.plan.models import MODELS, PLANNERS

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
              ocgp experiment plan --scene clutter --seed 2 --rerun
              ocgp experiment plan --scene-file mixed_row --seed 4"""),
        epilog=choices_epilog() + options_epilog(PlanConfig), formatter_class=Formatter)
    add_scene_options(plan)
    plan.add_argument("--planner", choices=list(PLANNERS), default=None,
                      help="planner, listed below (default from config: safe)")
    plan.add_argument("--model", choices=list(MODELS), default=None,
                      help="model of a planner that uses one, listed below (default from "
                           "config: oc; fs_gated and oc_plain are the fair baselines)")
    add_robot_option(plan, PlanConfig)
    add_rerun_option(plan)
    add_library_option(plan)
    add_run_options(plan, set_example="safe.beta=2.5")

    def run_plan(args: Any) -> int:
        from ocgp.experiments.plan.episode import print_episode, run_episode
        from ocgp.experiments.scene.catalog import FILE_SCENE

        # --scene NAME drops a scene file the config may name (and --scene-file a scene)
        scene_file = "none" if args.scene is not None else args.scene_file
        cfg = config(PlanConfig, args, {"scene": args.scene, "scene_file": scene_file,
                                        "planner": args.planner, "model": args.model,
                                        "robot": args.robot, "rerun": args.rerun})
        cfg = _from_base(cfg, scene_file_base(args))
        scene = Path(cfg.scene_file).stem if cfg.scene == FILE_SCENE else cfg.scene
        name = (f"plan-{scene}-{cfg.planner}"
                + (f"-{cfg.model}" if PLANNERS[cfg.planner].uses_model else "")
                + (f"-{cfg.robot}" if cfg.robot != "floating" else "") + f"-s{cfg.seed}")
        result = run_episode(cfg, args.out or default_out(name), overwrite=args.overwrite,
                             progress=not args.quiet, library=args.library)
        print_episode(result)
        return 0

    plan.set_defaults(func=run_plan)
