"""Optional dependencies: a missing extra's module gives one line naming the extra, before a
run writes anything; other missing modules are not disguised."""

from __future__ import annotations

import importlib.util
import re
import tomllib
from pathlib import Path

import pytest

from ocgp.errors import MissingExtraError, OcgpError
from ocgp.extras import EXTRA_OF_MODULE, EXTRAS, missing_extra, needs_extra, require_extras

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def test_the_extras_are_the_contract_and_match_pyproject() -> None:
    declared = tomllib.loads(PYPROJECT.read_text())["project"]["optional-dependencies"]
    assert EXTRAS == ("sim", "arm", "viz", "sklearn", "ray", "rerun", "ros", "all")
    assert set(EXTRAS) | {"dev", "docs"} == set(declared)  # dev, docs: tools, not modules
    assert set(EXTRA_OF_MODULE.values()) <= set(EXTRAS)
    text = {extra: " ".join(deps) for extra, deps in declared.items()}
    for module, extra in EXTRA_OF_MODULE.items():  # the extra really installs the module
        name = {"sklearn": "scikit-learn", "PIL": "matplotlib", "rerun": "rerun-sdk",
                "gymnasium_robotics": "gymnasium-robotics", "qpsolvers": "mink"}.get(module,
                                                                                    module)
        assert name in text[extra], (module, extra)


def test_the_core_has_no_simulator_stack() -> None:
    core = " ".join(tomllib.loads(PYPROJECT.read_text())["project"]["dependencies"])
    for name in ("mujoco", "gymnasium", "matplotlib", "mink", "daqp", "scikit-learn", "ray"):
        assert not re.search(rf"\b{name}\b", core), name


def test_a_missing_module_of_an_extra_names_the_extra() -> None:
    with pytest.raises(MissingExtraError) as caught, needs_extra("ocgp.sklearn"):
        raise ModuleNotFoundError("No module named 'sklearn.base'", name="sklearn.base")
    assert str(caught.value) == ("ocgp.sklearn needs the 'sklearn' extra (scikit-learn is not "
                                 "installed): pip install 'ocgp[sklearn]'")
    assert isinstance(caught.value, ModuleNotFoundError) and isinstance(caught.value, OcgpError)
    assert caught.value.name == "sklearn.base"


def test_another_missing_module_is_raised_as_it_is() -> None:
    with pytest.raises(ModuleNotFoundError) as caught, needs_extra("x"):
        raise ModuleNotFoundError("No module named 'nonsense'", name="nonsense")
    assert not isinstance(caught.value, MissingExtraError)
    assert missing_extra(ModuleNotFoundError("gone", name="nonsense")) is None


def test_require_extras_checks_without_importing(monkeypatch: pytest.MonkeyPatch) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "mink" else real(name, *a))
    require_extras("sim", "viz", what="a run")  # installed here
    with pytest.raises(MissingExtraError, match=r"^a run needs the 'arm' extra \(mink is not "
                                                r"installed\): pip install 'ocgp\[arm\]'$"):
        require_extras("sim", "arm", what="a run")


def test_the_cli_says_which_extra_in_one_line(monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    import ocgp.cli.app as app

    def run(args: object) -> int:
        raise ModuleNotFoundError("No module named 'rosbags'", name="rosbags")

    parser = app.build_parser()
    monkeypatch.setattr(app, "build_parser", lambda: parser)
    args = parser.parse_args(["demo"])
    monkeypatch.setattr(parser, "parse_args", lambda argv: args)
    monkeypatch.setattr(args, "func", run)
    assert app.main(["demo"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["ocgp: error: this needs the 'ros' extra (rosbags is not installed): "
                   "pip install 'ocgp[ros]'"]


def test_a_panda_sweep_without_the_arm_extra_writes_nothing(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from ocgp.experiments.sweep.config import SweepConfig
    from ocgp.experiments.sweep.run import run_sweep
    from ocgp.io.config import load_config

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "mink" else real(name, *a))
    cfg = load_config(SweepConfig, overrides=["seeds=0", "episode.robot=panda"])
    with pytest.raises(MissingExtraError, match=r"plan-sweep --robot panda needs the 'arm'"):
        run_sweep(cfg, tmp_path / "sw")
    assert not (tmp_path / "sw").exists()
