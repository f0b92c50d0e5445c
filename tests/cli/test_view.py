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


def test_an_open_loop_run_is_named_without_config_internals(tmp_path, no_display,
                                                            capsys) -> None:
    """Issue 21, item 11: the error named the config engine's unknown keys."""
    from ocgp.experiments.open_loop.single import SingleObjectConfig
    from ocgp.experiments.runfiles import write_config
    from ocgp.io.rundir import RunDir

    with RunDir(tmp_path / "single") as run:
        write_config(run, SingleObjectConfig())
    assert main(["view", str(run.path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "is not a planning run: it is a run of ocgp experiment single" in err
    assert "unknown key" not in err and "valid keys" not in err


def test_a_linked_recording_is_replaced_not_opened(run_dir, tmp_path, no_display,
                                                   capsys) -> None:
    """Issue 21, item 2: ``episode.rrd`` as a link to another file is written anew."""
    other = tmp_path / "other.rrd"
    other.write_bytes(b"someone else's file")
    recording = run_dir / "episode.rrd"
    recording.unlink(missing_ok=True)
    recording.symlink_to(other)
    assert main(["view", str(run_dir)]) == 0
    assert "already there" not in capsys.readouterr().out
    assert not recording.is_symlink() and recording.stat().st_size > 0
    assert other.read_bytes() == b"someone else's file"


def test_linked_episode_data_is_refused_in_one_line(tmp_path, no_display, capsys) -> None:
    import shutil

    from ocgp.experiments.plan.episode import PlanConfig
    from ocgp.experiments.runfiles import write_config
    from ocgp.io.rundir import RunDir

    with RunDir(tmp_path / "plan") as run:
        write_config(run, PlanConfig())
    shutil.copy(Path(__file__), tmp_path / "elsewhere.npz")
    (run.path / "data.npz").symlink_to(tmp_path / "elsewhere.npz")
    assert main(["view", str(run.path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "data.npz is a symbolic link" in err
