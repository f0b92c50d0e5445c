"""The ``ocgp`` command never answers bad input or an interruption with a traceback.

* every parser's error is one line ``PROG: error: MESSAGE (see PROG --help)``, exit 2;
* Ctrl-C, SIGTERM and SIGHUP are one line and 130 / 143 / 129, start-up included (real
  signals to a real process);
* ``ocgp demo`` takes every ``--set`` / ``--config`` key or rejects it by name;
* ``ocgp bench NAME`` runs only the scripts of ``benchmarks/``, by plain name;
* config numbers are finite and bounded where they enter, one ConfigError line each.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
import types
import typing
from pathlib import Path
from typing import Any, Literal, Union, get_args, get_origin

import pytest

import ocgp.cli.bench as cli_bench
import ocgp.cli.demo as cli_demo
from cli_runner import run
from ocgp.cli import build_parser
from ocgp.cli.parser import OneLineParser
from ocgp.errors import ConfigError
from ocgp.experiments.open_loop.config import ModelConfig, OpenLoopConfig
from ocgp.experiments.open_loop.multi import MultiObjectConfig
from ocgp.experiments.open_loop.single import SingleObjectConfig
from ocgp.experiments.plan import episode as planning
from ocgp.experiments.plan.episode import PlanConfig
from ocgp.io.config import INT_LIMIT, config_class, load_config
from ocgp.io.config_schema import config_fields, field_bounds
from ocgp.planning.safe import SafePlannerConfig

BENCHMARKS = sorted(p.stem for p in (Path(cli_bench.__file__).resolve().parents[3] / "benchmarks")
                    .glob("*.py"))


def one_line(stderr: str) -> str:
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    return lines[0]


# ---------------------------------------------------------------------------- parsers
def _parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """``parser`` and every sub-parser below it."""
    found = [parser]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                found.extend(_parsers(sub))
    return found


def test_every_parser_is_a_one_line_parser() -> None:
    parsers = _parsers(build_parser())
    progs = {p.prog for p in parsers}
    assert progs == {"ocgp", "ocgp demo", "ocgp experiment", "ocgp experiment single",
                     "ocgp experiment multi", "ocgp experiment plan",
                     "ocgp experiment plan-sweep", "ocgp experiment long", "ocgp bench",
                     "ocgp fit", "ocgp predict", "ocgp report", "ocgp export-log",
                     "ocgp import-bag", "ocgp view", "ocgp experiment push",
                     "ocgp experiment push-sweep"}
    assert all(isinstance(p, OneLineParser) for p in parsers), [
        p.prog for p in parsers if not isinstance(p, OneLineParser)]


@pytest.mark.parametrize(
    ("argv", "prog", "fragment"),
    [
        ([], "ocgp", "the following arguments are required: COMMAND"),
        (["bogus"], "ocgp", "invalid choice: 'bogus'"),
        (["--bogus", "demo"], "ocgp", "unrecognized argument(s): --bogus"),
        (["demo", "--bogus"], "ocgp demo", "unrecognized argument(s): --bogus"),
        (["demo", "--seed", "x"], "ocgp demo", "argument --seed: invalid int value: 'x'"),
        (["demo", "--set"], "ocgp demo", "argument --set: expected one argument"),
        (["experiment"], "ocgp experiment", "required: EXPERIMENT"),
        (["experiment", "bogus"], "ocgp experiment", "invalid choice: 'bogus'"),
        (["experiment", "single", "--bogus"], "ocgp experiment single", "--bogus"),
        (["experiment", "single", "--object", "cube"], "ocgp experiment single",
         "argument --object: invalid choice: 'cube'"),
        (["experiment", "multi", "--objects", "many"], "ocgp experiment multi",
         "argument --objects: invalid int value: 'many'"),
        (["experiment", "plan", "--planner", "zigzag"], "ocgp experiment plan",
         "argument --planner: invalid choice: 'zigzag'"),
        (["experiment", "plan", "extra"], "ocgp experiment plan", "unrecognized"),
        (["experiment", "push", "--object", "cube"], "ocgp experiment push",
         "argument --object: invalid choice: 'cube'"),
        (["experiment", "plan-sweep", "--jobs", "x"], "ocgp experiment plan-sweep",
         "argument --jobs: invalid int value: 'x'"),
        (["bench", "nosuch"], "ocgp bench", "unknown benchmark 'nosuch'"),
        (["fit"], "ocgp fit", "required: LOG, --out"),
        (["predict", "m.npz"], "ocgp predict", "required: --robot"),
        (["report"], "ocgp report", "required"),
    ],
)
def test_parse_errors_are_one_line_and_exit_2(argv, prog, fragment, capsys) -> None:
    code, stdout, stderr = run(argv, capsys)
    line = one_line(stderr)
    assert code == 2
    assert stdout == ""
    assert line.startswith(f"{prog}: error: "), line
    assert line.endswith(f" (see {prog} --help)"), line
    assert fragment in line, line


def test_help_and_version_still_print_and_exit_0(capsys) -> None:
    code, stdout, _ = run(["--version"], capsys)
    assert code == 0 and stdout.startswith("ocgp ")
    code, stdout, _ = run(["experiment", "plan", "--help"], capsys)
    assert code == 0 and "usage: ocgp experiment plan" in stdout and "safe.max_steps" in stdout


def test_negative_values_of_single_value_options_are_joined() -> None:
    parser = OneLineParser(prog="t")
    parser.add_argument("--robot")
    parser.add_argument("--x", type=float)
    parser.add_argument("--flag", action="store_true")
    parser.add_argument("rest", nargs="*")
    ns = parser.parse_args(["--robot", "-0.1,0,0.12", "--x", "-.5", "--flag", "-3"])
    assert (ns.robot, ns.x, ns.flag, ns.rest) == ("-0.1,0,0.12", -0.5, True, ["-3"])
    ns = parser.parse_args(["--", "--robot", "-1,2"])  # after "--" nothing is an option
    assert (ns.robot, ns.rest) == (None, ["--robot", "-1,2"])


def test_parser_error_of_a_multi_line_message_is_one_line(capsys) -> None:
    parser = OneLineParser(prog="t")
    with pytest.raises(SystemExit) as info:
        parser.error("first\nsecond")
    assert info.value.code == 2
    assert one_line(capsys.readouterr().err) == "t: error: first second (see t --help)"


# ---------------------------------------------------------------------------- start-up
def test_importing_the_cli_loads_no_numpy() -> None:
    code = ("import sys, ocgp.cli, ocgp\n"
            "assert 'numpy' not in sys.modules, 'numpy'\n"
            "assert ocgp.__version__\n"
            "print(len([getattr(ocgp, n) for n in ocgp.__all__]), ocgp.geometry.__name__)\n"
            "assert 'numpy' in sys.modules\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    import ocgp

    assert done.stdout.split() == [str(len(ocgp.__all__)), "ocgp.geometry"]
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        ocgp.nope  # noqa: B018


# ---------------------------------------------------------------------------- signals
def _bench_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, scripts: dict[str, str]
               ) -> Path:
    root = tmp_path / "benchmarks"
    root.mkdir()
    for name, text in scripts.items():
        (root / name).write_text(text)
    monkeypatch.setattr(cli_bench, "_benchmarks_dir", lambda: root)
    return root


def test_handlers_are_installed_during_main_and_restored_after(tmp_path, monkeypatch,
                                                               capsys) -> None:
    seen = tmp_path / "seen.txt"
    _bench_dir(tmp_path, monkeypatch, {"probe.py": (
        "import signal\n"
        f"open({str(seen)!r}, 'w').write(signal.getsignal(signal.SIGTERM).__name__)\n")})

    def mine(signum, frame):  # pragma: no cover - never called
        pass

    before = signal.signal(signal.SIGTERM, mine)
    try:
        code, stdout, _ = run(["bench", "probe"], capsys)
        assert code == 0 and "== probe ==" in stdout
        assert seen.read_text() == "_raise_interrupted"
        assert signal.getsignal(signal.SIGTERM) is mine
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        run(["bench", "nosuch"], capsys)  # a parse error restores them too
        assert signal.getsignal(signal.SIGTERM) is mine
    finally:
        signal.signal(signal.SIGTERM, before)


@pytest.mark.parametrize(
    ("body", "status", "message"),
    [
        ("raise KeyboardInterrupt", 130, "ocgp: interrupted; files already written are kept"),
        ("import os, signal\nos.kill(os.getpid(), signal.SIGTERM)\nimport time\ntime.sleep(5)",
         143, "ocgp: terminated by SIGTERM; files already written are kept"),
        ("import os, signal\nos.kill(os.getpid(), signal.SIGHUP)\nimport time\ntime.sleep(5)",
         129, "ocgp: terminated by SIGHUP; files already written are kept"),
    ],
)
def test_interruptions_inside_a_command_are_one_line(body, status, message, tmp_path,
                                                     monkeypatch, capsys) -> None:
    _bench_dir(tmp_path, monkeypatch, {"stop.py": body + "\n"})

    def unhandled(signum, frame):  # what the test process does if main installed nothing
        raise AssertionError(f"main did not handle signal {signum}")

    before = {s: signal.signal(s, unhandled) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        code, _, stderr = run(["bench", "stop"], capsys)
        assert all(signal.getsignal(s) is unhandled for s in before)  # restored
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)
    assert code == status
    assert one_line(stderr) == message


def _mapped(pid: int, fragment: str) -> bool:
    try:
        return fragment in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def _default_sigint() -> None:
    """In the child before exec: a test run in the background (SIGINT ignored, which the
    child would inherit and Python then respects) still gets a child that Ctrl-C stops."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


SIGNAL_CASES = {  # name: (signal, when, exit status, the one line)
    "SIGINT-start-up": (signal.SIGINT, "start-up", 130,
                        "ocgp: interrupted; files already written are kept"),
    "SIGTERM-start-up": (signal.SIGTERM, "start-up", 143,
                         "ocgp: terminated by SIGTERM; files already written are kept"),
    "SIGINT-running": (signal.SIGINT, "running", 130,
                       "ocgp: interrupted; files already written are kept"),
    "SIGTERM-running": (signal.SIGTERM, "running", 143,
                        "ocgp: terminated by SIGTERM; files already written are kept"),
    "SIGHUP-running": (signal.SIGHUP, "running", 129,
                       "ocgp: terminated by SIGHUP; files already written are kept"),
}


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory: pytest.TempPathFactory
                ) -> dict[str, tuple[int, str, float, bool]]:
    """Every case of SIGNAL_CASES, run at the same time: ``ocgp experiment single`` gets its
    signal once its run directory exists (``running``) or while it still imports numpy and
    the experiments (``start-up``: numpy's library is mapped, there is no run directory yet).
    Returns per case the exit status, stderr, the seconds from the signal to the exit, and
    whether the run directory's config.toml is there (kept) afterwards."""
    if not Path("/proc/self/maps").exists():
        pytest.skip("needs /proc (Linux) to see the start-up")
    root = tmp_path_factory.mktemp("signals")
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    procs = {name: subprocess.Popen(
        [sys.executable, "-m", "ocgp.cli", "experiment", "single", "--quiet", "--out",
         str(root / name)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=env, preexec_fn=_default_sigint) for name in SIGNAL_CASES}
    sent: dict[str, float] = {}
    try:
        deadline = time.monotonic() + 120
        while len(sent) < len(procs):
            assert time.monotonic() < deadline, f"no signal sent to {set(procs) - set(sent)}"
            for name, proc in procs.items():
                if name in sent:
                    continue
                sig, when = SIGNAL_CASES[name][:2]
                assert proc.poll() is None, (name, proc.communicate())  # not ended by itself
                ready = (_mapped(proc.pid, "numpy") if when == "start-up"
                         else (root / name / "config.toml").exists())
                if ready:
                    if when == "start-up":
                        assert not (root / name).exists(), "the start-up signal came late"
                    proc.send_signal(sig)
                    sent[name] = time.monotonic()
            time.sleep(0.0005)
        results = {}
        for name, proc in procs.items():
            _, stderr = proc.communicate(timeout=120)
            results[name] = (proc.returncode, stderr, time.monotonic() - sent[name],
                             (root / name / "config.toml").is_file())
        return results
    finally:
        for proc in procs.values():
            if proc.poll() is None:  # pragma: no cover - only when an assertion failed
                proc.kill()
                proc.communicate()


@pytest.mark.parametrize("name", list(SIGNAL_CASES))
def test_real_signals_give_one_line_and_128_plus_signal(name, interrupted) -> None:
    code, stderr, took, kept = interrupted[name]
    _, when, status, message = SIGNAL_CASES[name]
    assert (code, one_line(stderr)) == (status, message), stderr
    assert took < 30  # it stopped because of the signal, not because the run ended
    assert kept == (when == "running")  # what was written stays; a start-up wrote nothing


# ---------------------------------------------------------------------------- demo
@pytest.fixture
def demo_runs(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """The configs the demo would run (the episode itself is not run)."""
    runs: list[Any] = []

    def fake_run(cfg: Any, out: Any, overwrite: bool = False, progress: bool = True) -> Any:
        runs.append(cfg)
        return types.SimpleNamespace(metrics={}, run_dir=out)

    monkeypatch.setattr(planning, "run_episode", fake_run)
    monkeypatch.setattr(planning, "print_episode", lambda result: None)
    return runs


def _demo(capsys, tmp_path, *extra: str) -> tuple[Any, str, str]:
    return run(["demo", "--quiet", "--out", str(tmp_path / "demo"), *extra], capsys)


def test_demo_defaults_are_the_paper_safe_oc_run(demo_runs, capsys, tmp_path) -> None:
    code, stdout, stderr = _demo(capsys, tmp_path)
    assert (code, stderr) == (0, "")
    assert "ocgp demo:" in stdout
    assert demo_runs == [load_config(PlanConfig, None,
                                     ['scene="paper"', 'planner="safe"', 'model="oc"'])]


@pytest.mark.parametrize(
    ("item", "suggestion"),
    [
        ("planner=straight", "ocgp experiment plan --planner straight"),
        ("scene=random", "ocgp experiment plan --scene random"),
        ("model=fs", "ocgp experiment plan --model fs"),
        ('planner="straight"', "ocgp experiment plan --planner straight"),
        ('scene_file="mixed_row"', "ocgp experiment plan --scene-file mixed_row"),
    ],
)
def test_demo_rejects_a_fixed_key_by_name(item, suggestion, demo_runs, capsys,
                                          tmp_path) -> None:
    code, stdout, stderr = _demo(capsys, tmp_path, "--set", item)
    line = one_line(stderr)
    key = item.split("=")[0]
    assert code == 2 and demo_runs == [] and stdout == ""
    assert line.startswith(f"ocgp: error: --set {item}: the demo fixes {key} = "), line
    assert line.endswith(suggestion), line


def test_demo_takes_its_own_values_of_the_fixed_keys(demo_runs, capsys, tmp_path) -> None:
    code, _, stderr = _demo(capsys, tmp_path, "--set", "planner=safe", "--set", "scene=paper",
                            "--set", 'model="oc"')
    assert (code, stderr) == (0, "") and len(demo_runs) == 1


def test_demo_config_file_is_taken_or_rejected_by_name(demo_runs, capsys, tmp_path) -> None:
    good = tmp_path / "good.toml"
    good.write_text('planner = "safe"\nseed = 5\n[safe]\nbeta = 2.5\n')
    code, _, stderr = _demo(capsys, tmp_path, "--config", good)
    assert (code, stderr) == (0, "")
    assert (demo_runs[0].seed, demo_runs[0].safe.beta) == (5, 2.5)
    bad = tmp_path / "plan.toml"
    bad.write_text('planner = "straight"\n')
    code, _, stderr = _demo(capsys, tmp_path, "--config", bad)
    assert code == 2 and len(demo_runs) == 1
    assert one_line(stderr) == (
        f'ocgp: error: --config {bad} sets planner = "straight", but the demo fixes planner = '
        f'"safe"; to run that config, use: ocgp experiment plan --config {bad}')


def _bounds(cls: type, name: str) -> dict[str, Any]:
    """The declared bounds of field ``name`` of config class ``cls`` (of every item, for a
    list or tuple), by symbol: ``{">=": 0, "<": 90}``."""
    return dict(field_bounds(config_fields(cls)[name])[0])


def _leaves(cls: type, obj: Any, prefix: str = "") -> list[tuple[str, Any, Any, Any]]:
    """(dotted key, type, default, bounds) of every leaf of a config class."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        tp, value = hints[f.name], getattr(obj, f.name)
        if dataclasses.is_dataclass(tp):
            out.extend(_leaves(tp, value, f"{prefix}{f.name}."))
        else:
            out.append((prefix + f.name, tp, value, _bounds(cls, f.name)))
    return out


def _in_bounds(value: float, bounds: dict[str, Any]) -> bool:
    return (value >= bounds.get(">=", -math.inf) and value > bounds.get(">", -math.inf)
            and value <= bounds.get("<=", math.inf) and value < bounds.get("<", math.inf))


def _other(tp: Any, default: Any, meta: Any) -> Any:
    """A valid value of a field other than its default."""
    if get_origin(tp) in (Union, types.UnionType):
        tp = next(a for a in get_args(tp) if a is not type(None))
    if tp is bool:
        return not default
    if get_origin(tp) is Literal:
        return next(a for a in get_args(tp) if a != default)
    if get_origin(tp) in (tuple, list):
        return type(default)(_other(get_args(tp)[0], v, meta) for v in default)
    if tp is int:
        return default + 1 if _in_bounds(default + 1, meta) else default - 1
    if tp is float:
        if default is None:
            return 0.05
        value = default * 1.25 if default else 0.05
        return value if _in_bounds(value, meta) else default * 0.8
    if tp is str:
        return f"{default}x"
    raise AssertionError(f"no test value for {tp}")


def _toml(value: Any) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return json.dumps(value)


def test_every_other_demo_key_takes_effect_or_is_rejected_by_name(demo_runs, capsys,
                                                                   tmp_path) -> None:
    taken, rejected = [], []
    for key, tp, default, meta in _leaves(PlanConfig, PlanConfig()):
        if key in cli_demo.DEMO_FIXED:
            continue
        value = _other(tp, default, meta)
        assert value != default, key
        demo_runs.clear()
        code, _, stderr = _demo(capsys, tmp_path, "--set", f"{key}={_toml(value)}")
        if code == 0:
            got: Any = demo_runs[0]
            for part in key.split("."):
                got = getattr(got, part)
            assert got == (list(value) if isinstance(got, list) else value), key
            taken.append(key)
        else:
            assert code == 2 and key in one_line(stderr) and demo_runs == [], (key, stderr)
            rejected.append(key)
    # PlanConfig.validate: no refit in planning; a displacement bound alone (it needs
    # gp.outcome = "tip+displacement" too, which the demo does not set); each prior switch
    # alone (the library needs a part, a part needs the library)
    assert sorted(rejected) == ["displacement_bound", "gp.action_inputs",
                                "gp.fit_hyperparameters", "prior.hyperparameters",
                                "prior.library", "prior.mean"]
    assert len(taken) >= 30 and {"seed", "figures", "gp.lengthscale", "safe.beta",
                                 "safe.max_steps", "safe.retreat_distance"} <= set(taken)


# ---------------------------------------------------------------------------- bench
@pytest.mark.parametrize("name", ["nosuch", "gp_online.py", "../benchmarks/gp_online",
                                  "benchmarks/gp_online", "/etc/passwd", "..", ".", "",
                                  "gp_online/", "gp_online.py/..", "__init__"])
def test_bench_takes_only_benchmark_names(name, capsys) -> None:
    code, stdout, stderr = run(["bench", name], capsys)
    line = one_line(stderr)
    assert code == 2 and stdout == ""
    assert line.startswith("ocgp bench: error: argument NAME: unknown benchmark "), line
    assert f"valid names: {', '.join(BENCHMARKS)} (see ocgp bench --help)" in line, line


def test_bench_discovers_the_scripts_it_finds(tmp_path, monkeypatch, capsys) -> None:
    outside = tmp_path / "outside.py"
    outside.write_text("print('outside ran')\n")
    root = _bench_dir(tmp_path, monkeypatch, {
        "alpha.py": "print('alpha ran')\n", "beta_2.py": "print('beta ran')\n",
        "_helper.py": "print('helper ran')\n", "bad-name.py": "print('bad ran')\n",
        "notes.txt": "print('txt ran')\n"})
    (root / "link.py").symlink_to(outside)
    (root / "sub.py").mkdir()
    assert sorted(cli_bench.benchmarks()) == ["alpha", "beta_2"]
    code, stdout, _ = run(["bench"], capsys)
    assert code == 0
    assert stdout.splitlines() == ["== alpha ==", "alpha ran", "== beta_2 ==", "beta ran"]
    for name in ("link", "_helper", "bad-name", "notes", "sub", "outside"):
        code, stdout, stderr = run(["bench", name], capsys)
        assert code == 2 and "valid names: alpha, beta_2 " in one_line(stderr), name
    assert "ran" not in capsys.readouterr().out


def test_bench_without_benchmarks_says_so(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.setattr(cli_bench, "_benchmarks_dir", lambda: tmp_path / "none")
    code, _, stderr = run(["bench"], capsys)
    assert code == 2
    assert "no benchmarks to run: none found" in one_line(stderr)


# ---------------------------------------------------------------------------- config numbers
MY_CONFIGS = (ModelConfig, OpenLoopConfig, SingleObjectConfig, MultiObjectConfig,
              SafePlannerConfig)


def _numeric(tp: Any) -> bool:
    if get_origin(tp) in (Union, types.UnionType, tuple, list):
        return any(_numeric(a) for a in get_args(tp) if a is not Ellipsis)
    return tp in (int, float)


@pytest.mark.parametrize("cls", MY_CONFIGS, ids=lambda c: c.__name__)
def test_every_numeric_field_has_an_upper_bound(cls) -> None:
    hints = typing.get_type_hints(cls)
    numeric = [f for f in dataclasses.fields(cls) if _numeric(hints[f.name])]
    assert numeric or cls is SingleObjectConfig
    for f in numeric:
        bounds = _bounds(cls, f.name)
        assert "<=" in bounds or "<" in bounds, f"{cls.__name__}.{f.name}"
        bound = bounds.get("<=", bounds.get("<"))
        default = getattr(cls(), f.name)
        for value in default if isinstance(default, tuple) else [default]:
            assert value is None or value <= bound, f.name  # the defaults are inside


def _numeric_keys(cls: type) -> list[tuple[str, bool]]:
    """(dotted key, whether it is a list or tuple) of every numeric leaf of ``cls``."""
    return [(key, get_origin(tp) in (tuple, list)) for key, tp, _, _ in _leaves(cls, cls())
            if _numeric(tp)]


@pytest.mark.parametrize("text", ["1e300", "1e30", str(10**30), "-1e300"])
@pytest.mark.parametrize("cls", [SingleObjectConfig, MultiObjectConfig, PlanConfig],
                         ids=lambda c: c.__name__)
def test_absurd_numbers_are_one_config_error_naming_the_key(cls, text) -> None:
    keys = _numeric_keys(cls)
    if cls is PlanConfig:  # PlanConfig's own numbers are checked in the planning tests
        keys = [k for k in keys if k[0].startswith(("gp.", "safe."))]
    assert len(keys) >= 10
    for key, sequence in keys:
        with pytest.raises(ConfigError) as info:
            load_config(cls, None, [f"{key}={text}"])
        message = str(info.value)
        # a number given to a list is the wrong type; one given to a number is out of range
        expected = "has the wrong type" if sequence else f"{text} is out of range"
        assert "\n" not in message and f"key '{key}' = " in message, message
        assert expected in message, message


def test_numbers_never_overflow_in_the_engine(tmp_path) -> None:
    cases = {
        "model.beta=1" + "0" * 400: "is out of range",  # an int beyond the float range
        "model.noise_std_deg=inf": "'model.noise_std_deg' = inf is not a finite number",
        "model.lengthscale=1e400": "'model.lengthscale' = 1e400 is not a finite number",
        "model.beta=nan": "'model.beta' = nan is not a finite number",
        "seed=" + "9" * 5000: "integer of 5000 digits is far beyond any option's range",
        "moments=" + "9" * 400: "'moments' = an integer of 400 digits is out of range",
    }
    for item, fragment in cases.items():
        with pytest.raises(ConfigError) as info:
            load_config(SingleObjectConfig, None, [item])
        assert fragment in str(info.value) and len(str(info.value)) < 300, item
    big = tmp_path / "big.toml"
    big.write_text("seed = " + "9" * 5000 + "\n")
    with pytest.raises(ConfigError, match="big.toml: not valid TOML: .* thousands of digits"):
        load_config(SingleObjectConfig, big)


def test_int_fields_without_a_max_still_fit_64_bits() -> None:
    @config_class
    class Free:
        n: int = 0
        x: float = 0.0

    assert load_config(Free, None, [f"n={INT_LIMIT}"]).n == INT_LIMIT
    for text in (str(INT_LIMIT + 1), "1e300", f"-{INT_LIMIT + 2}"):
        with pytest.raises(ConfigError, match=rf"'n' = {text} is too large for an integer"):
            load_config(Free, None, [f"n={text}"])
    with pytest.raises(ConfigError, match="'x' = an integer of 401 digits is too large for a "
                                          "number"):
        load_config(Free, None, ["x=1" + "0" * 400])
    assert load_config(Free, None, ["x=1e300"]).x == 1e300  # finite: no bound, no error


def test_safe_planner_config_checks_its_bounds_in_python_too() -> None:
    for name, value, expected in (("beta", 1e300, "1e+300 is out of range (expected > 0 and "
                                                  "<= 10)"),
                                  ("max_steps", 10**9, "1000000000 is out of range (expected "
                                                       ">= 1 and <= 100000)"),
                                  ("threshold_deg", 90.0, "90.0 is out of range (expected > 0 "
                                                          "and < 90)"),
                                  ("segment_spacing", 1e-9, "1e-09 is out of range (expected "
                                                            ">= 0.0001 and <= 0.5)")):
        with pytest.raises(ConfigError) as info:  # a ConfigError is a ValueError
            SafePlannerConfig(**{name: value})
        assert str(info.value) == f"SafePlannerConfig: key '{name}' = {expected}"


@pytest.mark.parametrize(
    ("command", "item", "suggestion"),
    [("single", "model.lenghtscale=0.1", "model.lengthscale"),
     ("single", "lengthscale=0.1", "model.lengthscale"), ("single", "seeds=3", "seed"),
     ("single", "modle.beta=1", "model.beta"), ("multi", "object=4", "objects"),
     ("plan", "safe.bta=2.5", "safe.beta"), ("plan", "sfe.max_steps=3", "safe.max_steps"),
     ("plan", "gp.interaction_radious=none", "gp.interaction_radius"),
     ("plan-sweep", "episode.safe.max_step=3", "episode.safe.max_steps"),
     ("plan-sweep", "pair=[]", "pairs")],
)
def test_unknown_key_suggests_the_nearest(command, item, suggestion, capsys) -> None:
    code, _, stderr = run(["experiment", command, "--set", item], capsys)
    assert code == 2
    line = one_line(stderr)
    assert line.startswith(f"ocgp: error: --set: unknown key '{item.split('=')[0]}'"), line
    assert line.endswith(f"(did you mean '{suggestion}'?)"), line


def test_config_errors_through_the_cli_are_one_line(capsys, tmp_path) -> None:
    code, stdout, stderr = run(["experiment", "single", "--out", tmp_path / "r",
                                "--set", "model.noise_std_deg=1e300"], capsys)
    assert code == 2 and stdout == "" and not (tmp_path / "r").exists()
    assert one_line(stderr) == ("ocgp: error: --set: key 'model.noise_std_deg' = 1e300 is out "
                                "of range (expected > 0 and < 90)")
