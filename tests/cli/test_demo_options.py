"""``ocgp demo --robot panda --rerun``: the flags reach the episode's config."""

from __future__ import annotations

import types
from typing import Any

import pytest

from ocgp.cli import main
from ocgp.experiments.plan import episode as planning


@pytest.fixture
def demo_runs(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    runs: list[Any] = []

    def fake_run(cfg: Any, out: Any, overwrite: bool = False, progress: bool = True) -> Any:
        runs.append((cfg, out))
        return types.SimpleNamespace(metrics={}, run_dir=out)

    monkeypatch.setattr(planning, "run_episode", fake_run)
    monkeypatch.setattr(planning, "print_episode", lambda result: None)
    return runs


def test_demo_robot_and_rerun_flags(demo_runs, capsys, tmp_path):
    assert main(["demo", "--quiet", "--robot", "panda", "--rerun"]) == 0
    cfg, out = demo_runs[0]
    assert (cfg.robot, cfg.rerun, cfg.scene, cfg.model) == ("panda", True, "paper", "oc")
    assert "demo-paper-panda-s0" in str(out) and "Panda arm" in capsys.readouterr().out
    assert main(["demo", "--quiet", "--out", str(tmp_path / "d")]) == 0
    assert (demo_runs[1][0].robot, demo_runs[1][0].rerun) == ("floating", False)


def test_unknown_robot_is_one_line(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["demo", "--robot", "ur5"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "ur5" in err and len(err.strip().splitlines()) == 1
