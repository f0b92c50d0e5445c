"""Every example that ``ocgp ... --help`` prints is a valid command.

The examples are read from the help texts themselves: every line that starts with ``ocgp ``
(with its ``\\`` continuation lines) and every ``--set KEY=VALUE`` shown in the help of an
option (as that command with that ``--set``). Each runs in a fresh directory holding the
files it names (a robot log, a fitted model, a run directory, a sweep):

* planning episodes and sweeps run for real at a tiny budget (``safe.max_steps=3``, one seed,
  one worker, no figures); push episodes and sweeps at two pushes of one seed;
* ``fit``, ``predict`` and ``report`` run as written;
* the open-loop experiments (``single``, ``multi``; ten seconds each) and ``bench`` (minutes)
  parse and resolve their config; only the run itself is replaced.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import shutil
import types
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ocgp.cli import build_parser, main

PLACEHOLDERS = {"KEY=VALUE", "key=value"}
TINY_EPISODE = ["--set", "safe.max_steps=3", "--set", "figures=false", "--quiet"]
TINY_PUSH = ["--set", "push.max_pushes=2", "--set", "mpc.samples=16", "--set",
             "mpc.iterations=1", "--set", "figures=false", "--quiet"]
TINY_SWEEP = ["--seeds", "0", "--jobs", "1", "--set", "episode.safe.max_steps=3",
              "--set", 'pairs=["straight"]', "--quiet"]


def _parsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    """``parser`` and every sub-parser below it."""
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                yield from _parsers(sub)


def _help_text(parser: argparse.ArgumentParser) -> str:
    """``parser``'s ``--help`` on a terminal wide enough that no line is wrapped."""
    saved = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "1000"
    try:
        return parser.format_help()
    finally:
        if saved is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = saved


def examples_of(prog: str, text: str) -> list[list[str]]:
    """The example command lines (arguments after ``ocgp``) of one help text."""
    found: list[list[str]] = []
    lines = [line.strip() for line in text.splitlines()]
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("ocgp "):
            while line.endswith("\\") and i + 1 < len(lines):
                i += 1
                line = line[:-1].rstrip() + " " + lines[i]
            found.append(shlex.split(line)[1:])
        elif line.startswith("--set"):
            for value in re.findall(r"--set\s+(\S+=\S+)", line):
                if value not in PLACEHOLDERS:
                    found.append([*prog.split()[1:], "--set", value])
        i += 1
    return found


def _all_examples() -> list[list[str]]:
    seen: dict[tuple[str, ...], list[str]] = {}
    for parser in _parsers(build_parser()):
        for argv in examples_of(parser.prog, _help_text(parser)):
            seen.setdefault(tuple(argv), argv)
    return list(seen.values())


EXAMPLES = _all_examples()


def test_the_help_texts_show_examples_of_every_command() -> None:
    commands = {tuple(argv[:2]) if argv[0] == "experiment" else (argv[0],) for argv in EXAMPLES}
    assert commands == {("demo",), ("experiment", "single"), ("experiment", "multi"),
                        ("experiment", "plan"), ("experiment", "plan-sweep"), ("fit",),
                        ("predict",), ("report",), ("bench",), ("export-log",),
                        ("import-bag",), ("experiment", "long"), ("experiment", "push"),
                        ("experiment", "push-sweep")}
    assert len(EXAMPLES) >= 20
    sets = [argv for argv in EXAMPLES if "--set" in argv]
    assert {argv[0] if argv[0] != "experiment" else argv[1] for argv in sets} >= {
        "demo", "single", "multi", "plan", "plan-sweep"}


def test_placeholders_are_not_taken_for_examples() -> None:
    text = ("  --set KEY=VALUE  override one option, e.g. --set safe.beta=2.5 (repeatable)\n"
            "  ocgp fit a.csv --out m.npz \\\n      --overwrite\n"
            "  the demo: ocgp demo (not at the start of a line)\n")
    assert examples_of("ocgp experiment plan", text) == [
        ["experiment", "plan", "--set", "safe.beta=2.5"],
        ["fit", "a.csv", "--out", "m.npz", "--overwrite"]]


# ---------------------------------------------------------------------------- inputs
def _write_logs(root: Path) -> None:
    """``episode.csv`` and ``episode.npz``: 30 rows, the end effector passing the middle one
    of five bottles standing as in the README's model (the paper scene's row, 9.2 cm apart),
    so that every help example that names object poses must name five."""
    from ocgp.geometry import pose_from_xy_yaw
    from ocgp.robotlog import RobotLog, write_log

    rng = np.random.default_rng(0)
    rows = 30
    x = np.linspace(-0.1, 0.02, rows)
    ee = pose_from_xy_yaw(x, 0.01 * np.sin(x * 30), 0.12)
    row_y = 0.092 * np.arange(-2, 3)
    yaw = rng.uniform(-np.pi, np.pi, 5)
    objects = np.stack([pose_from_xy_yaw(np.zeros(5) + 0.001 * k * (row_y == 0), row_y, 0.0,
                                         yaw) for k in range(rows)])
    log = RobotLog(np.arange(rows) * 0.1, ee, objects, np.abs(rng.normal(0.0, 0.1, (rows, 5))),
                   ["tipping0", "tipping1", "tipping2", "pushing3", "tipping4"])
    write_log(log, root / "episode.csv")
    write_log(log, root / "episode.npz")


def _ocgp(argv: list[str], cwd: Path) -> None:
    saved = Path.cwd()
    os.chdir(cwd)
    try:
        assert main(argv) == 0, argv
    finally:
        os.chdir(saved)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str], Path]:
    """``inputs(name)``: a directory holding the input files of kind ``name`` (made once, on
    first use): ``logs`` (the robot logs), ``model`` (the logs and ``model.npz`` fitted from
    them), ``run`` (``runs/plan-paper-safe-oc-s0``), ``sweep`` (``runs/sweep-paper``)."""
    made: dict[str, Path] = {}

    def get(name: str) -> Path:
        if name not in made:
            root = tmp_path_factory.mktemp(name)
            if name in ("logs", "model"):
                _write_logs(root)
            if name == "model":
                _ocgp(["fit", "episode.csv", "--out", "model.npz"], root)
            if name == "run":
                _ocgp(["experiment", "plan", "--scene", "paper", "--seed", "0", *TINY_EPISODE,
                       "--out", "runs/plan-paper-safe-oc-s0"], root)
            if name == "bags":
                from robotlog.bags import write_help_example_bags

                write_help_example_bags(root)
            if name == "sweep":
                _ocgp(["experiment", "plan-sweep", *TINY_SWEEP, "--out", "runs/sweep-paper"],
                      root)
            made[name] = root
        return made[name]

    return get


def _needs(argv: list[str]) -> str | None:
    """Which input files an example reads."""
    if argv[0] == "fit":
        return "logs"
    if argv[0] == "export-log":
        return "run"
    if argv[0] == "import-bag":
        return "bags"
    if argv[0] == "predict" or (argv[0] == "report" and argv[1].endswith(".npz")):
        return "model"
    if argv[0] == "report":
        return "run"
    if argv[:2] == ["experiment", "plan-sweep"] and "--resume" in argv:
        return "sweep"
    return None


def _with_out(argv: list[str]) -> list[str]:
    return argv if "--out" in argv else [*argv, "--out", "out"]


# ---------------------------------------------------------------------------- the examples
@pytest.mark.parametrize("argv", EXAMPLES, ids=" ".join)
def test_every_help_example_runs(argv: list[str], inputs: Callable[[str], Path],
                                 tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    need = _needs(argv)
    if need is not None:
        shutil.copytree(inputs(need), tmp_path, dirs_exist_ok=True)
    monkeypatch.chdir(tmp_path)
    command = argv[1] if argv[0] == "experiment" else argv[0]
    resolved: list[Any] = []
    if command in ("single", "multi"):
        import ocgp.cli.experiments as cli_experiments
        from ocgp.experiments.open_loop import multi as multi_object
        from ocgp.experiments.open_loop import single as single_object

        def fake_run(cfg: Any, out: Any, overwrite: bool = False, progress: bool = True) -> Any:
            resolved.append(cfg)
            return types.SimpleNamespace(metrics={}, run_dir=out)

        monkeypatch.setattr(single_object, "run_single", fake_run)
        monkeypatch.setattr(multi_object, "run_multi", fake_run)
        monkeypatch.setattr(cli_experiments, "_print_open_loop", lambda result: None)
        run = [*argv, "--quiet"]
    elif command == "bench":
        import runpy

        monkeypatch.setattr(runpy, "run_path", lambda path, run_name: resolved.append(path))
        run = argv
    elif command in ("demo", "plan"):
        run = _with_out([*argv, *TINY_EPISODE])
    elif command == "plan-sweep":
        run = _with_out([*argv, *TINY_SWEEP, *(["--chains", "1"] if "--lifelong" in argv
                                               else [])])
    elif command == "push":
        run = _with_out([*argv, *TINY_PUSH])
    elif command == "push-sweep":
        run = _with_out([*argv, "--seeds", "0", "--models", "scripted", *TINY_PUSH])
    elif command == "long":
        run = _with_out([*argv, "--set", "steps=5", "--set", "figures=false", "--quiet"])
    elif command in ("fit", "predict", "report", "export-log", "import-bag"):
        run = argv
    else:
        raise AssertionError(f"no way to run the help example 'ocgp {' '.join(argv)}'; add one")
    code = main(run)
    out, err = capsys.readouterr()
    assert code == 0, (run, err)
    if command in ("single", "multi", "bench"):
        assert len(resolved) == 1  # parsed, config resolved, and the run (or script) reached
    if command in ("demo", "plan", "plan-sweep", "push"):
        out_dir = Path(run[run.index("--out") + 1])
        assert (out_dir / "metrics.json").is_file(), out
