"""The ``ocgp`` command line: experiments, the demo, own-robot data, benchmarks.

Every experiment takes ``--config FILE.toml`` and ``--set key=value`` overrides; its resolved
config is written as ``config.toml`` in the run directory, and ``--config`` of that file
reproduces the run. Bad input prints one line naming what is wrong and exits with status 2.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import sys
import textwrap
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ocgp.errors import OcgpError

__all__ = ["main"]

EXIT_BAD_INPUT = 2


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Keep the description's line breaks; defaults are written into each option's help."""


def _default_out(name: str) -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{name}-{stamp}"


def _add_run_options(parser: argparse.ArgumentParser) -> None:
    from ocgp.experiments.config import add_config_arguments

    add_config_arguments(parser)
    parser.add_argument("--seed", type=int, default=None,
                        help="seed of every random draw (= --set seed=S; default from config: 0)")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="run directory to write (default: runs/<experiment>-<time>)")
    parser.add_argument("--overwrite", action="store_true",
                        help="allow writing into a non-empty run directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def _config(cls: type, args: argparse.Namespace, flags: dict[str, Any]) -> Any:
    """Defaults < --config file < --set overrides < explicit flags."""
    from ocgp.experiments.config import load_config

    overrides = list(args.overrides or [])
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    for key, value in flags.items():
        if value is not None:
            overrides.append(f"{key}={_toml_literal(value)}")
    return load_config(cls, args.config, overrides)


def _toml_literal(value: Any) -> str:
    """A flag's value as the TOML literal ``--set`` expects."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def _options_epilog(cls: type) -> str:
    from ocgp.experiments.config import format_config_help

    return "config keys (for --set key=value or a TOML file):\n" + textwrap.indent(
        format_config_help(cls), "  ")


# ---------------------------------------------------------------------------- experiments
def _print_open_loop(result: Any) -> None:
    m = result.metrics
    print(f"run directory: {result.run_dir}")
    print(f"{'subset':<16} {'model':<15} {'rmse_deg':>9} {'nlpd':>8} {'cover2s':>8} "
          f"{'sigma_deg':>9} {'n':>5}")
    for subset in ("reprobe", "reprobe_contact", "prequential"):
        for model in ("object_centric", "full_state"):
            s = m[model][subset]
            cells = [_cell(s[k]) for k in ("rmse_deg", "nlpd", "coverage_2sigma",
                                           "mean_sigma_deg")]
            print(f"{subset:<16} {model:<15} {cells[0]:>9} {cells[1]:>8} {cells[2]:>8} "
                  f"{cells[3]:>9} {s['n']:>5}")
    print(f"report: {Path(result.run_dir) / 'report.html'}")


def _cell(value: float | None) -> str:
    return "-" if value is None else f"{value:.3f}"


def _run_single(args: argparse.Namespace) -> int:
    from ocgp.experiments.single_object import SingleObjectConfig, run_single

    cfg = _config(SingleObjectConfig, args, {"object": args.object, "relocate": args.relocate})
    out = args.out or _default_out(f"single-{cfg.object}-s{cfg.seed}")
    _print_open_loop(run_single(cfg, out, overwrite=args.overwrite, progress=not args.quiet))
    return 0


def _run_multi(args: argparse.Namespace) -> int:
    from ocgp.experiments.multi_object import MultiObjectConfig, run_multi

    cfg = _config(MultiObjectConfig, args, {"objects": args.objects, "relocate": args.relocate})
    out = args.out or _default_out(f"multi-{cfg.objects}-s{cfg.seed}")
    _print_open_loop(run_multi(cfg, out, overwrite=args.overwrite, progress=not args.quiet))
    return 0


def _add_relocate(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--relocate", dest="relocate", action="store_true", default=None,
                        help="move the objects by a random rigid motion before the re-probe "
                             "(default from config: true)")
    parser.add_argument("--no-relocate", dest="relocate", action="store_false",
                        help="re-probe the objects where the probe left them")


def _experiment_parsers(sub: Any) -> None:
    from ocgp.experiments.multi_object import MultiObjectConfig
    from ocgp.experiments.single_object import SingleObjectConfig

    exp = sub.add_parser(
        "experiment", help="run one of the paper's experiments",
        description=textwrap.dedent("""\
            Run one of the paper's experiments; each writes a run directory with config.toml,
            data.npz, metrics.json, figures and report.html, and takes --config FILE.toml and
            --set key=value (see each experiment's --help for its keys, defaults and units).

            examples:
              ocgp experiment single --object tipping
              ocgp experiment multi --objects 3 --no-relocate
              ocgp experiment plan --scene paper --seed 0 --planner safe --model oc
              ocgp experiment plan-sweep --scene paper --seeds 0-19"""),
        formatter_class=_Formatter)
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
        epilog=_options_epilog(SingleObjectConfig), formatter_class=_Formatter)
    single.add_argument("--object", choices=["tipping", "pushing"], default=None,
                        help="which preset bottle (default from config: tipping)")
    _add_relocate(single)
    _add_run_options(single)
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
        epilog=_options_epilog(MultiObjectConfig), formatter_class=_Formatter)
    multi.add_argument("--objects", type=int, default=None,
                       help="number of bottles (default from config: 3)")
    _add_relocate(multi)
    _add_run_options(multi)
    multi.set_defaults(func=_run_multi)

    _planning_parsers(kinds)


def _planning_parsers(kinds: Any) -> None:
    """``experiment plan`` and ``plan-sweep`` (paper Fig. 4)."""
    from ocgp.experiments.planning import register_cli

    register_cli(kinds, _add_run_options, _config, _default_out, _Formatter, _options_epilog)


# ---------------------------------------------------------------------------- demo
def _run_demo(args: argparse.Namespace) -> int:
    from ocgp.experiments.planning import PlanConfig, print_episode, run_episode

    cfg = _config(PlanConfig, args, {"scene": "paper", "planner": "safe", "model": "oc"})
    out = args.out or _default_out(f"demo-paper-s{cfg.seed}")
    print(f"ocgp demo: the object-centric safe planner crosses the paper's row of five "
          f"bottles (seed {cfg.seed}); writing {out}", flush=True)
    print_episode(run_episode(cfg, out, overwrite=args.overwrite, progress=not args.quiet))
    return 0


def _demo_parser(sub: Any) -> None:
    from ocgp.experiments.planning import PlanConfig

    demo = sub.add_parser(
        "demo", help="the paper's planning scene with the object-centric safe planner",
        description=textwrap.dedent("""\
            Run the paper's planning scene (five bottles of unknown dynamics in a row) with
            the object-centric safe planner, show progress, and print the run directory and
            a three-line summary (success, max tip angle, steps). Open the run's report.html
            in a browser to see the figures and the animation.

            example:
              ocgp demo --seed 3"""),
        epilog=_options_epilog(PlanConfig), formatter_class=_Formatter)
    _add_run_options(demo)
    demo.set_defaults(func=_run_demo)


# ---------------------------------------------------------------------------- bench
def _run_bench(args: argparse.Namespace) -> int:
    import runpy

    root = Path(__file__).resolve().parents[2] / "benchmarks"
    names = args.which or ["gp_online", "sim_step", "planner_decision"]
    for name in names:
        script = root / f"{name}.py"
        if not script.is_file():
            raise OcgpError(f"benchmark '{name}' not found at {script} (benchmarks ship with "
                            "the source checkout, not the installed package)")
        print(f"== {name} ==", flush=True)
        saved = sys.argv
        sys.argv = [str(script)]
        try:
            runpy.run_path(str(script), run_name="__main__")
        finally:
            sys.argv = saved
    return 0


# ---------------------------------------------------------------------------- entry point
def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ocgp",
        description=textwrap.dedent("""\
            Interactive online learning of robot-object interactions with object-centric
            Gaussian processes: a MuJoCo robot pushes bottles, learns online how far each
            tips, and plans through them without tipping any past a threshold.

            examples:
              ocgp demo
              ocgp experiment single --object tipping
              ocgp experiment plan --scene paper --seed 0
              ocgp fit episode.csv --out model.npz"""),
        formatter_class=_Formatter)
    from ocgp import __version__

    parser.add_argument("--version", action="version", version=f"ocgp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    _demo_parser(sub)
    _experiment_parsers(sub)
    _extra_parsers(sub)

    bench = sub.add_parser(
        "bench", help="run the benchmarks and print their figures",
        description="Run the benchmark scripts of benchmarks/ and print their tables.\n\n"
                    "example:\n  ocgp bench gp_online", formatter_class=_Formatter)
    bench.add_argument("which", nargs="*", help="benchmarks to run (default: all): "
                       "gp_online, sim_step, planner_decision")
    bench.set_defaults(func=_run_bench)
    return parser


def _extra_parsers(sub: Any) -> None:
    """``fit``, ``predict`` and ``report`` (own-robot data) live in :mod:`ocgp.cli_data`."""
    from ocgp import cli_data

    cli_data.register(sub, _Formatter)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``ocgp`` command; returns the exit status."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except BrokenPipeError:  # output piped into head and the like: not an error
        sys.stderr.close()
        return 0
    except (OcgpError, OSError) as exc:
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"ocgp: error: {message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("ocgp: interrupted; files already written are kept", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
