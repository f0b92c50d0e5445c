"""Runs that survive faults: status.json on every exit path, steps on disk as they happen,
--overwrite that removes only what the previous run wrote, resumable sweeps, no orphans.

The signal tests run the real ``ocgp`` command in a subprocess and signal it mid-episode.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ocgp.cli import main
from ocgp.errors import InvalidInputError, RunInterrupted
from ocgp.io.rundir import RunDir
from ocgp.io.status import read_status
from ocgp.io.steplog import StepLog, read_records, read_steps

ENV = {**os.environ, "MUJOCO_GL": "egl", "OPENBLAS_NUM_THREADS": "1"}


def _status(path: Path) -> dict:
    return json.loads((path / "status.json").read_text())


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


# ---------------------------------------------------------------------------- status.json
def test_status_complete_with_times_command_version_files(tmp_path):
    with RunDir(tmp_path / "run") as run:
        assert _status(run.path)["state"] == "running"
        run.write_metrics({"a": 1})
    status = _status(run.path)
    assert status["state"] == "complete"
    assert status["started"] and status["ended"] and status["version"]
    assert isinstance(status["command"], str) and status["pid"] == os.getpid()
    assert status["files"] == ["metrics.json"]


@pytest.mark.parametrize(("exc", "state"), [(ZeroDivisionError("x"), "failed"),
                                            (KeyboardInterrupt(), "interrupted"),
                                            (RunInterrupted(signal.SIGTERM), "interrupted")])
def test_status_on_every_exit_path(tmp_path, exc, state):
    with pytest.raises(type(exc)), RunDir(tmp_path / "run") as run:
        run.write_text("a.txt", "a")
        raise exc
    status = _status(run.path)
    assert status["state"] == state and status["ended"]
    assert (run.path / "error.txt").is_file() == (state == "failed")


def test_a_killed_run_reads_as_interrupted(tmp_path):
    run = RunDir(tmp_path / "run")
    status = _status(run.path)
    status["pid"] = _dead_pid()
    (run.path / "status.json").write_text(json.dumps(status))
    read = read_status(run.path)
    assert read["state"] == "interrupted" and read["stale"]


def test_damaged_status_is_one_clear_error(tmp_path):
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "status.json").write_text("{not json")
    with pytest.raises(InvalidInputError, match="status.json is not readable JSON"):
        read_status(tmp_path / "run")


# ---------------------------------------------------------------------------- step log
def test_step_log_round_trip_is_exact_and_survives_a_cut_line(tmp_path):
    rng = np.random.default_rng(0)
    rows = [{"ee": rng.normal(size=2), "poses": rng.normal(size=(3, 7)), "mode": m}
            for m in ("start", "explore", "exploit")]
    with StepLog(tmp_path / "steps.jsonl") as log:
        for row in rows:
            log.append(**row)
    data = read_steps(tmp_path / "steps.jsonl")
    np.testing.assert_array_equal(data["poses"], np.stack([r["poses"] for r in rows]))
    assert data["poses"].dtype == np.float64 and list(data["mode"]) == ["start", "explore",
                                                                         "exploit"]
    path = tmp_path / "steps.jsonl"
    text = path.read_text()
    path.write_text(text[: len(text) - 25])  # a kill in the middle of the last line
    assert len(read_steps(path)["ee"]) == 2
    lines = text.splitlines()
    path.write_text("\n".join([lines[0], "{garbage", lines[2]]) + "\n")
    with pytest.raises(InvalidInputError, match="line 2"):
        read_steps(path)


# ---------------------------------------------------------------------------- --overwrite
def _plan(out: Path, *extra: str) -> int:
    return main(["experiment", "plan", "--planner", "straight", "--seed", "0", "--out",
                 str(out), "--quiet", *extra])


def test_overwrite_removes_the_previous_runs_files(tmp_path, capsys):
    out = tmp_path / "run"
    assert _plan(out) == 0
    assert (out / "report.html").is_file() and (out / "paths.png").is_file()
    assert _plan(out, "--set", "figures=false", "--overwrite") == 0
    left = sorted(p.name for p in out.iterdir())
    assert left == ["config.toml", "data.npz", "metrics.json", "status.json", "steps.jsonl"]


def test_overwrite_refuses_foreign_files_and_deletes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    assert _plan(out, "--set", "figures=false") == 0
    (out / "notes.txt").write_text("mine")
    before = sorted(p.name for p in out.iterdir())
    assert _plan(out, "--overwrite") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "notes.txt" in err[0] and "nothing was deleted" in err[0]
    assert sorted(p.name for p in out.iterdir()) == before


def test_overwrite_refuses_a_directory_not_written_by_ocgp(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "thesis.tex").write_text("x")
    with pytest.raises(InvalidInputError, match="no status.json"):
        RunDir(tmp_path / "data", overwrite=True)
    assert (tmp_path / "data" / "thesis.tex").is_file()


def test_overwrite_refuses_a_run_still_going(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        run = RunDir(tmp_path / "run")
        status = _status(run.path)
        status["pid"] = proc.pid
        (run.path / "status.json").write_text(json.dumps(status))
        with pytest.raises(InvalidInputError, match="still going"):
            RunDir(run.path, overwrite=True)
    finally:
        proc.kill()
        proc.wait()


def test_overwrite_cleans_nested_runs_and_temp_files(tmp_path):
    with RunDir(tmp_path / "sweep") as sweep:
        sweep.write_text("results.csv", "x")
        with RunDir(sweep.path / "episodes" / "a") as episode:
            episode.write_text("metrics.json", "{}")
    (sweep.path / ".results.csv.abc.tmp").write_text("half")  # an atomic write cut short
    RunDir(sweep.path, overwrite=True)
    assert sorted(p.name for p in sweep.path.rglob("*")) == ["status.json"]


# ---------------------------------------------------------------------------- signals
def _start_plan(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "ocgp.cli", "experiment", "plan", "--seed", "2", "--out",
         str(out), "--quiet", *extra], env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)


def _wait_for_steps(path: Path, k: int, proc: subprocess.Popen, timeout: float = 60) -> int:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if path.is_file():
            n = path.read_text().count("\n")
            if n >= k:
                return n
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError(f"fewer than {k} steps in {timeout} s")


def test_sigkill_keeps_the_steps_and_report_says_interrupted(tmp_path, capsys):
    out = tmp_path / "run"
    proc = _start_plan(out)
    seen = _wait_for_steps(out / "steps.jsonl", 30, proc)
    proc.kill()
    proc.communicate()
    steps = read_steps(out / "steps.jsonl")
    assert len(steps["ee"]) >= seen >= 30  # every step recorded before the kill is there
    assert read_status(out)["state"] == "interrupted"
    assert main(["report", str(out)]) == 0
    text = capsys.readouterr().out
    assert "interrupted" in text.splitlines()[0]
    html = (out / "report.html").read_text()
    assert "INTERRUPTED" in html and "data:image/png;base64" in html


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signals_mark_the_run_interrupted_with_one_line(tmp_path, sig, code):
    out = tmp_path / "run"
    proc = _start_plan(out, "--set", "figures=false")
    _wait_for_steps(out / "steps.jsonl", 10, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    status = _status(out)
    assert status["state"] == "interrupted" and status["ended"]
    assert not (out / "metrics.json").exists()  # no metrics of an episode that did not end


def test_a_figure_failure_keeps_the_episode(tmp_path, capsys, monkeypatch):
    import ocgp.experiments.plan.figures as pf

    def broken(trace):
        raise ValueError("The truth value of an array with more than one element is ambiguous")

    monkeypatch.setattr(pf, "plot_tip_timeline", broken)
    out = tmp_path / "run"
    assert main(["experiment", "plan", "--seed", "1", "--out", str(out), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("success: True")
    warnings = [line for line in captured.err.splitlines() if line.startswith("ocgp: warning:")]
    assert len(warnings) == 1 and "tips.png" in warnings[0]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["success"] and metrics["figures"] == "failed"
    assert "tips.png: ValueError" in metrics["figures_error"]
    assert "could not be drawn" in (out / "report.html").read_text()
    assert _status(out)["state"] == "complete"


# ---------------------------------------------------------------------------- sweeps
SWEEP = ["experiment", "plan-sweep", "--seeds", "0-2", "--set", 'pairs=["safe/oc", "straight"]',
         "--set", "episode.safe.max_steps=40", "--jobs", "2", "--quiet"]
TIMING = ("planner_ms_median", "wall_s")


def _results(path: Path) -> list[dict]:
    with open(path / "results.csv") as fh:
        return [{k: v for k, v in row.items() if k not in TIMING} for row in csv.DictReader(fh)]


def _children(pid: int) -> list[int]:
    kids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                kids.append(int(entry.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.fixture(scope="module")
def full_sweep(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweeps") / "full"
    assert main([*SWEEP, "--out", str(out)]) == 0
    return out


def test_resume_equals_an_uninterrupted_sweep(full_sweep, tmp_path, capsys):
    out = tmp_path / "cut"
    assert main([*SWEEP, "--out", str(out)]) == 0
    # Make it look killed after three episodes: rows.jsonl cut, status left running.
    lines = (out / "rows.jsonl").read_text().splitlines()
    (out / "rows.jsonl").write_text("\n".join(lines[:3]) + "\n" + lines[3][:20])
    (out / "results.csv").unlink()
    status = _status(out)
    status.update(state="running", pid=_dead_pid(), ended=None)
    (out / "status.json").write_text(json.dumps(status))
    assert main(["experiment", "plan-sweep", "--resume", "--out", str(out), "--quiet"]) == 0
    assert _results(out) == _results(full_sweep)
    assert json.loads((out / "metrics.json").read_text())["resumed_episodes"] == 3
    assert _status(out)["state"] == "complete" and _status(out)["resumed"] == 1


def test_resume_refuses_another_config(full_sweep, tmp_path, capsys):
    out = tmp_path / "other"
    assert main([*SWEEP, "--out", str(out)]) == 0
    capsys.readouterr()
    code = main(["experiment", "plan-sweep", "--resume", "--out", str(out), "--config",
                 str(out / "config.toml"), "--set", "episode.safe.threshold_deg=7", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "episode.safe.threshold_deg" in err[0]


def test_killing_the_sweep_leaves_no_workers_and_resume_finishes_it(full_sweep, tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "ocgp.cli", *SWEEP, "--out", str(out)],
                            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    rows = out / "rows.jsonl"
    end = time.monotonic() + 120
    while not (rows.is_file() and rows.read_text().count("\n") >= 1):
        assert proc.poll() is None and time.monotonic() < end
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert workers, "the sweep runs its episodes in worker processes"
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 10
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(w) for w in workers), "workers outlived their parent"
    done = len(read_records(rows))
    assert main(["experiment", "plan-sweep", "--resume", "--out", str(out), "--quiet"]) == 0
    assert _results(out) == _results(full_sweep)
    assert json.loads((out / "metrics.json").read_text())["resumed_episodes"] >= done >= 1


@pytest.mark.parametrize(("args", "fragment"), [
    (["experiment", "plan", "--set", "safe.threshold_deg=1e9"], "safe.threshold_deg"),
    (["experiment", "plan", "--set", "safe.threshold_deg=45"], "below fall_angle_deg=30"),
    (["experiment", "plan-sweep", "--set", "pairs=[]"], "pairs is empty"),
    (["experiment", "plan-sweep", "--set", 'pairs=["straight", "straight"]'], "twice"),
    (["experiment", "plan-sweep", "--seeds", "0-3,2"], "seed 2 twice"),
    (["experiment", "plan-sweep", "--resume"], "--resume needs --out"),
])
def test_wrong_values_are_refused_by_name(tmp_path, capsys, args, fragment):
    code = main([*args, "--out", str(tmp_path / "x"), "--quiet"]
                if "--resume" not in args else [*args, "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and fragment in err[0], err


def test_ctrl_c_stops_a_sweep_and_its_workers_with_one_line(tmp_path):
    out = tmp_path / "sweep"
    proc = subprocess.Popen([sys.executable, "-m", "ocgp.cli", *SWEEP, "--out", str(out)],
                            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, preexec_fn=lambda: signal.signal(signal.SIGINT,
                                                                        signal.SIG_DFL))
    end = time.monotonic() + 60
    while not (workers := [w for w in _children(proc.pid) if _alive(w)])[1:]:
        assert proc.poll() is None and time.monotonic() < end
        time.sleep(0.05)
    time.sleep(1.0)  # the workers are inside their first episodes
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert len(err.strip().splitlines()) == 1, err  # no traceback, no leak warnings
    assert _status(out)["state"] == "interrupted"
    deadline = time.monotonic() + 10
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(w) for w in workers)
