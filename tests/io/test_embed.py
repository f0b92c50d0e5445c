"""A report or a recording reads only a run directory's own files (issue 21, item 2): a
figure replaced by a symbolic link to another file, a FIFO, a file outside the directory or
one past the size cap is refused in one line, never read."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ocgp.io.embed import EmbedRefused, check_own_file, is_own_file, read_run_file, read_run_text


@pytest.fixture
def run(tmp_path: Path) -> Path:
    run = tmp_path / "run"
    run.mkdir()
    (run / "paths.png").write_bytes(b"\x89PNG own")
    (tmp_path / "secret.txt").write_text("private key", encoding="utf-8")
    return run


def test_the_runs_own_file_is_read(run) -> None:
    assert read_run_file(run, "paths.png", 100) == b"\x89PNG own"
    assert is_own_file(run, "paths.png")
    assert check_own_file(run, "paths.png") == run / "paths.png"


@pytest.mark.parametrize("target", ["../secret.txt", "ABSOLUTE", "paths.png"])
def test_a_symbolic_link_is_refused_wherever_it_points(run, target) -> None:
    if target == "ABSOLUTE":
        target = str(run.parent / "secret.txt")
    os.symlink(target, run / "link.png")  # even a link to the run's own file
    with pytest.raises(EmbedRefused, match="link.png is a symbolic link") as caught:
        read_run_file(run, "link.png", 1000)
    assert "\n" not in str(caught.value)
    assert not is_own_file(run, "link.png")


def test_a_linked_directory_on_the_way_is_refused(run) -> None:
    (run.parent / "elsewhere").mkdir()
    (run.parent / "elsewhere" / "f.png").write_bytes(b"x")
    os.symlink(run.parent / "elsewhere", run / "sub")
    with pytest.raises(EmbedRefused, match="sub is a symbolic link"):
        read_run_file(run, "sub/f.png", 1000)


@pytest.mark.parametrize("rel", ["../secret.txt", "/etc/hostname", ""])
def test_a_path_out_of_the_directory_is_refused(run, rel) -> None:
    with pytest.raises(EmbedRefused, match="not a file of the run directory"):
        read_run_file(run, rel, 1000)


def test_a_fifo_is_refused_without_waiting_for_a_writer(run) -> None:
    os.mkfifo(run / "frames.png")
    with pytest.raises(EmbedRefused, match="not a regular file"):
        read_run_file(run, "frames.png", 1000)
    with pytest.raises(EmbedRefused, match="not a regular file"):
        check_own_file(run, "frames.png")


def test_a_directory_is_refused(run) -> None:
    (run / "maps.png").mkdir()
    with pytest.raises(EmbedRefused, match="not a regular file"):
        read_run_file(run, "maps.png", 1000)


def test_a_file_past_the_cap_is_refused(run) -> None:
    (run / "big.png").write_bytes(b"x" * 2048)
    assert read_run_file(run, "big.png", 2048) == b"x" * 2048
    with pytest.raises(EmbedRefused, match=r"big.png is 2,048 bytes, more than the 2,047"):
        read_run_file(run, "big.png", 2047)


def test_a_missing_file_says_so(run) -> None:
    with pytest.raises(EmbedRefused, match="gone.png cannot be read"):
        read_run_file(run, "gone.png", 10)


def test_text_that_is_not_utf8_is_refused(run) -> None:
    (run / "config.toml").write_bytes(b"seed = 0\n\xff\xfe")
    with pytest.raises(EmbedRefused, match="not UTF-8 text"):
        read_run_text(run, "config.toml")
