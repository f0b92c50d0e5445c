"""``ocgp view RUN`` on a real (tiny) planning run: writes RUN/episode.rrd, prints the
command that opens it when there is no display, starts the viewer when there is one."""

from __future__ import annotations

import shlex
import subprocess
from pathlib import Path

import pytest

pytest.importorskip("rerun")

from ocgp.cli import main  # noqa: E402
from ocgp.cli.view import viewer_command  # noqa: E402


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("view") / "plan run"
    assert main(["experiment", "plan", "--scene", "paper", "--seed", "0", "--set",
                 "safe.max_steps=3", "--set", "figures=false", "--quiet",
                 "--out", str(out)]) == 0
    return out


@pytest.fixture
def no_display(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)


def test_without_a_display_the_command_is_printed(run_dir, no_display, capsys) -> None:
    assert main(["view", str(run_dir)]) == 0
    out = capsys.readouterr().out
    recording = run_dir / "episode.rrd"
    assert recording.is_file() and recording.stat().st_size > 0
    assert f"  rerun {shlex.quote(str(recording))}\n" in out
    assert shlex.split(out.splitlines()[-1]) == ["rerun", str(recording)]
    before = recording.stat().st_mtime_ns
    assert main(["view", str(run_dir)]) == 0
    assert "already there" in capsys.readouterr().out
    assert recording.stat().st_mtime_ns == before
    assert main(["view", str(run_dir), "--rewrite"]) == 0
    assert "already there" not in capsys.readouterr().out


def test_with_a_display_the_viewer_is_started(run_dir, monkeypatch, capsys) -> None:
    started: list[list[str]] = []

    class FakePopen:
        def __init__(self, argv, **kwargs):
            started.append(list(argv))
            assert kwargs.get("start_new_session") is True

    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(subprocess, "Popen", FakePopen)
    assert main(["view", str(run_dir)]) == 0
    recording = run_dir / "episode.rrd"
    assert started == [viewer_command(recording)]
    assert started[0][-1] == str(recording) and "rerun" in " ".join(started[0])
    assert "opened in the rerun viewer" in capsys.readouterr().out


def test_a_directory_that_is_no_planning_run_is_one_line(tmp_path, no_display,
                                                         capsys) -> None:
    assert main(["view", str(tmp_path / "missing")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ocgp: error: ") and "config.toml" in err
