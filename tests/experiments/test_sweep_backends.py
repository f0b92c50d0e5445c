"""The sweep's backends give the same table: the local pool, Ray on a cluster this module
starts (``ray start --head`` on loopback, joined with ``--address``), and Ray starting its own
local cluster; a sweep begun on one backend resumes on the other.

One module-scoped cluster (a few seconds to start) serves every test. Ray's token
authentication gets a token file of its own in the cluster's temporary directory, so nothing
is written to the home directory. Each episode is 4 steps (about a second).
"""

from __future__ import annotations

import csv
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from ocgp.cli import main

pytestmark = pytest.mark.slow

TINY = ["--seeds", "0", "--set", 'pairs=["safe/oc", "straight"]', "--grid",
        "safe.threshold_deg=7,10", "--set", "episode.safe.max_steps=4", "--jobs", "2", "--quiet"]
TIMING = ("planner_ms_median", "wall_s")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _results(path: Path) -> list[dict[str, str]]:
    with open(path / "results.csv") as fh:
        return [{k: v for k, v in row.items() if k not in TIMING} for row in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def ray_cluster() -> Iterator[str]:
    """A two-CPU Ray cluster on loopback, started here and stopped at the end (by its own
    process group: no other Ray on the machine is touched); yields its address."""
    pytest.importorskip("ray")
    root = Path(tempfile.mkdtemp(prefix="ocgpray", dir="/tmp"))  # short: Ray's sockets
    token = root / "token"
    token.write_text(secrets.token_hex(32))
    saved = {k: os.environ.get(k) for k in ("RAY_AUTH_TOKEN_PATH", "RAY_USAGE_STATS_ENABLED")}
    os.environ.update(RAY_AUTH_TOKEN_PATH=str(token), RAY_USAGE_STATS_ENABLED="0")
    port = _free_port()
    log = root / "ray-start.log"
    ports = [f"--{name}={_free_port()}" for name in (
        "dashboard-agent-listen-port", "dashboard-agent-grpc-port",
        "runtime-env-agent-port", "metrics-export-port", "node-manager-port",
        "object-manager-port")]
    with open(log, "w") as out:
        proc = subprocess.Popen(
            [str(Path(sys.executable).parent / "ray"), "start", "--head", "--block",
             f"--port={port}", "--node-ip-address=127.0.0.1", "--num-cpus=2",
             "--include-dashboard=false", "--disable-usage-stats", f"--temp-dir={root}",
             *ports],
            stdout=out, stderr=subprocess.STDOUT, start_new_session=True, env=os.environ.copy())
    try:
        deadline = time.monotonic() + 90
        while "block forever" not in log.read_text():
            assert proc.poll() is None, log.read_text()[-2000:]
            assert time.monotonic() < deadline, "ray start took over 90 s"
            time.sleep(0.2)
        yield f"127.0.0.1:{port}"
    finally:
        proc.send_signal(signal.SIGTERM)  # ray start --block stops its processes on SIGTERM
        try:
            proc.wait(timeout=45)
        except subprocess.TimeoutExpired:
            pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # anything of that group still alive
        except ProcessLookupError:
            pass
        proc.wait()
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("local") / "sweep"
    assert main(["experiment", "plan-sweep", *TINY, "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def ray_sweep(ray_cluster: str, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("ray") / "sweep"
    assert main(["experiment", "plan-sweep", *TINY, "--backend", "ray", "--address",
                 ray_cluster, "--out", str(out)]) == 0
    return out


def test_ray_on_a_cluster_gives_the_local_table(ray_sweep: Path, local_sweep: Path) -> None:
    rows = _results(ray_sweep)
    assert rows == _results(local_sweep)
    assert [(r["safe.threshold_deg"], r["pair"]) for r in rows] == [
        ("7.0", "safe/oc"), ("7.0", "straight"), ("10.0", "safe/oc"), ("10.0", "straight")]
    metrics = json.loads((ray_sweep / "metrics.json").read_text())
    assert metrics["backend"] == "ray" and metrics["resumed_episodes"] == 0
    # the rows arrived one by one in rows.jsonl, as with the local pool
    assert len((ray_sweep / "rows.jsonl").read_text().splitlines()) == 4
    for sweep in (ray_sweep, local_sweep):  # each says the CPU time its episode took
        logged = [json.loads(line) for line in (sweep / "rows.jsonl").read_text().splitlines()]
        assert all(row["cpu_s"] > 0 for row in logged)
    summary = (ray_sweep / "summary.md").read_text()
    assert "| safe/oc | 7 | 0/1 | 0-79% |" in summary
    assert (ray_sweep / "success_threshold.png").is_file()


def test_ray_starting_its_own_cluster_gives_the_local_table(ray_cluster: str,
                                                            local_sweep: Path,
                                                            tmp_path: Path) -> None:
    out = tmp_path / "ray-local"
    assert main(["experiment", "plan-sweep", *TINY, "--backend", "ray",
                 "--out", str(out)]) == 0
    assert _results(out) == _results(local_sweep)


def _cut_copy(sweep: Path, out: Path, keep: int) -> None:
    """``out``: a copy of ``sweep`` that looks killed after ``keep`` episodes."""
    shutil.copytree(sweep, out)
    lines = (out / "rows.jsonl").read_text().splitlines()
    (out / "rows.jsonl").write_text("\n".join(lines[:keep]) + "\n" + lines[keep][:15])
    (out / "results.csv").unlink()
    status = json.loads((out / "status.json").read_text())
    status.update(state="running", ended=None, pid=2**22 + 12345)
    (out / "status.json").write_text(json.dumps(status))


@pytest.mark.parametrize("then", ["local", "ray"])
def test_a_sweep_resumes_on_the_other_backend(ray_cluster: str, local_sweep: Path,
                                              ray_sweep: Path, tmp_path: Path,
                                              then: str) -> None:
    out = tmp_path / "cut"
    _cut_copy(ray_sweep if then == "local" else local_sweep, out, keep=2)
    address = ["--address", ray_cluster] if then == "ray" else []
    assert main(["experiment", "plan-sweep", "--resume", "--out", str(out), "--quiet",
                 "--backend", then, *address]) == 0
    assert _results(out) == _results(local_sweep)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["resumed_episodes"] == 2 and metrics["backend"] == then


def _niceness() -> int:
    return os.nice(0)


def test_a_local_ray_cluster_runs_its_episodes_at_the_drivers_priority() -> None:
    """Ray's default worker niceness (15) starved a sweep's episodes on a busy machine; the
    local cluster the sweep starts runs them at nice 0."""
    ray = pytest.importorskip("ray")
    from ocgp.experiments.sweep import backends as sweep_backends

    saved = os.environ.pop("RAY_worker_niceness", None)
    try:
        sweep_backends._ray_init(ray, 1, None)
        try:
            assert ray.get(ray.remote(num_cpus=1)(_niceness).remote()) == os.nice(0)
        finally:
            ray.shutdown()
    finally:
        os.environ.pop("RAY_worker_niceness", None)
        if saved is not None:
            os.environ["RAY_worker_niceness"] = saved
