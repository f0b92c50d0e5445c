"""status.json records the versions a run ran with (a contract: ``versions`` with at least
ocgp, python, numpy, scipy, and mujoco once the run imported it); reports show them."""

from __future__ import annotations

import json
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import scipy

from ocgp.io.rundir import RunDir
from ocgp.io.versions import describe_versions, runtime_versions


def test_the_core_versions_are_always_there() -> None:
    found = runtime_versions()
    assert found["python"] == platform.python_version()
    assert found["numpy"] == np.__version__ and found["scipy"] == scipy.__version__
    assert found["ocgp"] == "0.1.0"


def test_a_library_appears_once_imported() -> None:
    code = ("import json, sys\n"
            "from ocgp.io.versions import runtime_versions\n"
            "before = runtime_versions()\n"
            "import mujoco\n"
            "print(json.dumps([before, runtime_versions(), mujoco.__version__]))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)
    before, after, mujoco_version = json.loads(done.stdout)
    assert "mujoco" not in before and after["mujoco"] == mujoco_version
    assert set(before) <= set(after)


def test_status_json_records_versions_at_start_and_end(tmp_path: Path) -> None:
    with RunDir(tmp_path / "run") as run:
        started = json.loads((tmp_path / "run" / "status.json").read_text())["versions"]
        import mujoco

    status = json.loads((tmp_path / "run" / "status.json").read_text())
    assert run.state == "complete"
    assert {"ocgp", "python", "numpy", "scipy"} <= set(started)
    assert status["versions"]["mujoco"] == mujoco.__version__


def test_describe_versions_is_one_line() -> None:
    assert describe_versions({"ocgp": "0.1.0", "numpy": "2.4.6"}) == "ocgp 0.1.0, numpy 2.4.6"
    assert describe_versions(None) == "-" and describe_versions({}) == "-"
    assert describe_versions({"x": 3, "numpy": "2"}) == "numpy 2"


def test_ocgp_report_shows_the_recorded_versions(tmp_path: Path) -> None:
    from ocgp.experiments.plan.report import report_run

    with RunDir(tmp_path / "run"):
        pass
    recorded = json.loads((tmp_path / "run" / "status.json").read_text())["versions"]
    html = Path(report_run(tmp_path / "run")["report"]).read_text()
    assert "versions" in html
    assert f"numpy {recorded['numpy']}" in html and f"python {recorded['python']}" in html


def test_a_sweep_records_the_simulator_its_workers_run(tmp_path: Path) -> None:
    """A sweep's episodes import MuJoCo in worker processes; its status.json still names it."""
    done = subprocess.run([sys.executable, "-m", "ocgp.cli", "experiment", "plan-sweep",
                           "--seeds", "0", "--jobs", "1", "--set", 'pairs=["straight"]',
                           "--set", "episode.safe.max_steps=3", "--out", str(tmp_path / "sw"),
                           "--quiet"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    from importlib.metadata import version

    versions = json.loads((tmp_path / "sw" / "status.json").read_text())["versions"]
    assert versions["mujoco"] == version("mujoco")
    assert {"ocgp", "python", "numpy", "scipy", "gymnasium"} <= set(versions)


def test_blas_names_each_library_and_its_package() -> None:
    import scipy.linalg  # noqa: F401 - scipy loads its own BLAS
    import threadpoolctl  # noqa: F401

    blas = runtime_versions()["blas"]
    assert "(numpy)" in blas and "(scipy)" in blas and "\n" not in blas
