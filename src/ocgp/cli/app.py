"""The ``ocgp`` command line: experiments, the demo, own-robot data, benchmarks.

Every experiment takes ``--config FILE.toml`` and ``--set key=value`` overrides; its resolved
config is written as ``config.toml`` in the run directory, and ``--config`` of that file
reproduces the run. Bad input prints one line naming what is wrong and exits with status 2
(argparse's own errors too: every parser is a :class:`~ocgp.cli.parser.OneLineParser`).
Ctrl-C prints one line and exits with 130; SIGTERM and SIGHUP do the same with 128 + the
signal's number (143 for SIGTERM), at any moment, start-up included: ``import ocgp.cli`` loads
only the standard library, and everything else is imported inside :func:`main`'s handlers.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import re
import signal
import sys
import textwrap
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import Any

from ocgp.cli.parser import EXIT_USAGE, OneLineParser
from ocgp.errors import ConfigError, OcgpError, RunInterrupted

__all__ = ["build_parser", "main"]

EXIT_BAD_INPUT = EXIT_USAGE
EXIT_INTERRUPTED = 128 + signal.SIGINT  # 130, the shell's status for Ctrl-C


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
    from ocgp.cli.plan import register

    register(kinds, _add_run_options, _config, _default_out, _Formatter, _options_epilog)


# ---------------------------------------------------------------------------- demo
#: Keys the demo fixes: the paper's scene, the safe planner, the object-centric model.
_DEMO_FIXED = {"scene": "paper", "planner": "safe", "model": "oc"}


def _demo_config(args: argparse.Namespace) -> Any:
    """The demo's PlanConfig: ``--config`` and every ``--set`` apply, except that a value of a
    key the demo fixes (:data:`_DEMO_FIXED`) other than the demo's own is rejected by name,
    pointing to ``ocgp experiment plan``, which takes it."""
    from ocgp.experiments.config import parse_override
    from ocgp.experiments.planning import PlanConfig

    given = _config(PlanConfig, args, {})  # checks every key and value the user gave
    for key, fixed in _DEMO_FIXED.items():
        value = getattr(given, key)
        if value == fixed:
            continue
        for item in reversed(args.overrides or []):
            if parse_override(item)[0] == key:
                raise ConfigError(
                    f"--set {item.strip()}: the demo fixes {key} = {json.dumps(fixed)}; to "
                    f"run {key} = {json.dumps(value)}, use: ocgp experiment plan --{key} {value}")
        if args.config is not None:
            raise ConfigError(
                f"--config {args.config} sets {key} = {json.dumps(value)}, but the demo fixes "
                f"{key} = {json.dumps(fixed)}; to run that config, use: ocgp experiment plan "
                f"--config {args.config}")
    return _config(PlanConfig, args, dict(_DEMO_FIXED))


def _run_demo(args: argparse.Namespace) -> int:
    from ocgp.experiments.planning import print_episode, run_episode

    cfg = _demo_config(args)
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

            Every config key below can be set with --set or --config, except scene, planner
            and model, which the demo fixes (paper, safe, oc): for other values use
            ocgp experiment plan --scene ... --planner ... --model ...

            example:
              ocgp demo --seed 3"""),
        epilog=_options_epilog(PlanConfig), formatter_class=_Formatter)
    _add_run_options(demo)
    demo.set_defaults(func=_run_demo)


# ---------------------------------------------------------------------------- bench
_BENCH_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


def _benchmarks_dir() -> Path:
    return Path(__file__).resolve().parents[3] / "benchmarks"


def _benchmarks() -> dict[str, Path]:
    """The project's benchmarks: name -> script, for every ``benchmarks/NAME.py`` whose NAME
    is a plain identifier and that is a regular file in that directory (no links out)."""
    root = _benchmarks_dir()
    try:
        scripts = sorted(root.glob("*.py"))
        real_root = root.resolve()
        return {p.stem: p for p in scripts if _BENCH_NAME.fullmatch(p.stem) and p.is_file()
                and p.resolve().parent == real_root}
    except OSError:
        return {}


def _bench_names_text(names: Sequence[str]) -> str:
    if names:
        return ", ".join(names)
    return ("none found (benchmarks/ ships with the source checkout, not the installed "
            "package)")


def _bench_name(text: str) -> str:
    """argparse type of ``ocgp bench NAME``: one of :func:`_benchmarks`' names, nothing else
    (no paths, no ``.py``)."""
    names = _benchmarks()
    if _BENCH_NAME.fullmatch(text) and text in names:
        return text
    raise argparse.ArgumentTypeError(
        f"unknown benchmark {text!r}; valid names: {_bench_names_text(sorted(names))}")


def _run_bench(args: argparse.Namespace) -> int:
    import runpy

    found = _benchmarks()
    names = args.which or sorted(found)
    if not names:
        raise OcgpError(f"no benchmarks to run: {_bench_names_text([])}")
    for name in names:
        script = found.get(name)
        if script is None:  # removed since the arguments were parsed
            raise OcgpError(f"unknown benchmark {name!r}; valid names: "
                            f"{_bench_names_text(sorted(found))}")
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
    parser = OneLineParser(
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
    bench.add_argument("which", nargs="*", type=_bench_name, metavar="NAME",
                       help="benchmarks to run, by name (default: all): "
                            f"{_bench_names_text(sorted(_benchmarks()))}")
    bench.set_defaults(func=_run_bench)
    return parser


def _extra_parsers(sub: Any) -> None:
    """``fit``, ``predict`` and ``report`` (own-robot data) live in :mod:`ocgp.cli.data`."""
    from ocgp.cli import data as cli_data

    cli_data.register(sub, _Formatter)


def _raise_interrupted(signum: int, frame: FrameType | None) -> None:
    raise RunInterrupted(signum)


#: Signals that end a run like Ctrl-C does (SIGHUP: the terminal went away).
_TERMINATING = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP")
                     if hasattr(signal, name))


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _install_handlers(saved: dict[int, Any]) -> None:
    """Make SIGTERM and SIGHUP raise :class:`~ocgp.errors.RunInterrupted`; ``saved`` gets
    each signal's previous handler (SIGINT's too, unchanged) before it is replaced, so that
    :func:`_restore_handlers` undoes exactly what was done even if this is interrupted.
    Signals can only be handled in the main thread: elsewhere this does nothing."""
    if not _in_main_thread():
        return
    saved[signal.SIGINT] = signal.getsignal(signal.SIGINT)
    for signum in _TERMINATING:
        saved[signum] = signal.getsignal(signum)
        signal.signal(signum, _raise_interrupted)


def _restore_handlers(saved: dict[int, Any]) -> None:
    for signum in sorted(saved, key=lambda s: s == signal.SIGINT):  # SIGINT last
        handler = saved[signum]
        signal.signal(signum, handler if handler is not None else signal.SIG_DFL)


def _ignore_signals(saved: dict[int, Any]) -> None:
    """While the last line is printed, a second Ctrl-C or SIGTERM must not interrupt it;
    :func:`_restore_handlers` puts the handlers back right after."""
    if _in_main_thread():
        for signum in (signal.SIGINT, *_TERMINATING):
            saved.setdefault(signum, signal.getsignal(signum))
            signal.signal(signum, signal.SIG_IGN)


def _say(line: str) -> None:
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):  # stderr closed: the exit status still says it
        pass


def _interrupted(exc: KeyboardInterrupt) -> int:
    if isinstance(exc, RunInterrupted):
        try:
            name = signal.Signals(exc.signum).name
        except ValueError:
            name = f"signal {exc.signum}"
        _say(f"ocgp: terminated by {name}; files already written are kept")
        return 128 + exc.signum
    _say("ocgp: interrupted; files already written are kept")
    return EXIT_INTERRUPTED


def _run(argv: Sequence[str] | None) -> int:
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
        _say(f"ocgp: error: {message}")
        return EXIT_BAD_INPUT


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``ocgp`` command; returns the exit status (a command-line error exits through
    ``SystemExit(2)``, as argparse does).

    Everything, the parsers and the imports of the experiments included, runs inside the
    handlers: Ctrl-C at any moment is one line and status 130, SIGTERM / SIGHUP one line and
    128 + the signal's number; the SIGTERM / SIGHUP handlers in place before are restored on
    return."""
    saved: dict[int, Any] = {}
    try:
        try:
            _install_handlers(saved)
            return _run(argv)
        except KeyboardInterrupt as exc:  # RunInterrupted too; also one raised while _run
            _ignore_signals(saved)  # reports an error; a second one cannot cut this line short
            return _interrupted(exc)
    finally:
        _restore_handlers(saved)


if __name__ == "__main__":  # pragma: no cover - python -m ocgp.cli.app
    sys.exit(main())
