"""Records say only what is true: status.json lists only files on disk and names what was not
written (a full disk) and why; sweep rows are JSON (null, not NaN); the mean steps of a sweep
leaves errored episodes out and says how many; what the CLI prints from files is escaped."""

from __future__ import annotations

import errno
import json

import numpy as np

from cli_runner import run
from ocgp.errors import printable
from ocgp.experiments.sweep import run as sweep
from ocgp.experiments.sweep.report import _stats
from ocgp.io import rundir as rundir_module
from ocgp.io.rundir import RunDir


def full_disk(monkeypatch, *names):
    real = rundir_module.atomic_write_bytes

    def write(target, data):
        if target.name in names:
            raise OSError(errno.ENOSPC, "No space left on device", str(target))
        return real(target, data)

    monkeypatch.setattr(rundir_module, "atomic_write_bytes", write)


def test_a_file_the_full_disk_refused_is_not_listed_and_is_named(tmp_path, monkeypatch):
    full_disk(monkeypatch, "frames.png", "episode.gif")
    with RunDir(tmp_path / "run") as run:
        run.write_text("config.toml", "seed = 0\n")
        for name in ("frames.png", "episode.gif", "ok.png"):
            try:  # as the experiments do: a figure that fails does not end the run
                run.write_bytes(name, b"png")
            except OSError:
                pass
        run.claim("report.html")  # begun by a library that then failed
    status = json.loads((tmp_path / "run" / "status.json").read_text())
    assert status["state"] == "complete"
    assert status["files"] == ["config.toml", "ok.png"]
    assert status["not_written"] == {
        "frames.png": "OSError: [Errno 28] No space left on device: "
                      f"'{tmp_path / 'run' / 'frames.png'}'",
        "episode.gif": "OSError: [Errno 28] No space left on device: "
                       f"'{tmp_path / 'run' / 'episode.gif'}'",
        "report.html": "not written"}
    assert all((tmp_path / "run" / f).is_file() for f in status["files"])


def test_a_complete_run_without_failures_has_no_not_written(tmp_path):
    with RunDir(tmp_path / "run") as run:
        run.write_text("a.txt", "x")
    status = json.loads((tmp_path / "run" / "status.json").read_text())
    assert status["files"] == ["a.txt"] and "not_written" not in status


def test_an_errored_rows_line_is_json_with_null(tmp_path):
    with RunDir(tmp_path / "sweep") as run:
        log = sweep._open_rows_log(run, [{"pair": "a", "seed": 0, "max_tip_deg": float("nan"),
                                          "wall_s": np.float64(np.inf), "error": "boom"}])
        log.close()
    line = (tmp_path / "sweep" / "rows.jsonl").read_text().splitlines()[0]

    def refuse(name):
        raise AssertionError(f"{name} in {line}")

    row = json.loads(line, parse_constant=refuse)
    assert row["max_tip_deg"] is None and row["wall_s"] is None


def row(steps, error=""):
    return {"pair": "p", "seed": 0, "success": False, "reached_goal": False, "violations": 0,
            "fallen": 0, "steps": steps, "wall_s": 1.0, "end": "error" if error else "goal",
            "error": error, "max_tip_deg": None if error else 3.0, "planner_ms_median": 1.0}


def test_mean_steps_leaves_errored_episodes_out_and_says_how_many():
    stats = _stats([row(100), row(50), row(0, "boom")])
    assert stats["steps_mean"] == 75.0 and stats["steps_min"] == 50
    assert stats["steps_errors_left_out"] == 1 and stats["errors"] == 1
    only_errors = _stats([row(0, "boom")])
    assert only_errors["steps_mean"] is None and only_errors["steps_errors_left_out"] == 1


def test_printable_escapes_terminal_control_sequences():
    assert printable("a\x1b]0;owned\x07b\tc\nd\u202e") == "a\\x1b]0;owned\\x07b\tc\nd\\u202e"
    assert printable("plain text, 3 deg") == "plain text, 3 deg"


def test_the_cli_prints_a_recorded_error_escaped(tmp_path, capsys):
    with RunDir(tmp_path / "run") as rd:
        rd.write_text("config.toml", "seed = 0\n")
    status_path = tmp_path / "run" / "status.json"
    status = json.loads(status_path.read_text())
    status.update(state="failed", error="ValueError: \x1b[2J\x1b]0;pwned\x07")
    status_path.write_text(json.dumps(status))
    code, out, err = run(["report", tmp_path / "run"], capsys)
    assert code == 0, err
    assert "\x1b" not in out and "\\x1b[2J" in out
