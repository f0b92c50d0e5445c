"""The report page names the command that really reruns the run (issue 14: it said ``run
again with --config config.toml``, which no command took as written)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ocgp.viz.report import reproduce_command, write_report


def run_dir(tmp_path: Path, config_class: str | None, command: str | None) -> Path:
    run = tmp_path / "runs" / "x"
    run.mkdir(parents=True)
    if config_class is not None:
        (run / "config.toml").write_text(f"# resolved config of {config_class}, written now\n"
                                         "seed = 0\n", encoding="utf-8")
    if command is not None:
        (run / "status.json").write_text(json.dumps({"state": "complete", "command": command,
                                                     "files": []}), encoding="utf-8")
    return run


@pytest.mark.parametrize("config_class,command,expected", [
    ("PlanConfig", "ocgp experiment plan --seed 3", "ocgp experiment plan"),
    ("PlanConfig", "ocgp demo --seed 1", "ocgp experiment plan"),
    # a sweep's episode records the sweep's command line but holds a PlanConfig
    ("PlanConfig", "ocgp experiment plan-sweep --seeds 0-3", "ocgp experiment plan"),
    ("SweepConfig", "ocgp experiment plan-sweep --seeds 0-3", "ocgp experiment plan-sweep"),
    ("SingleObjectConfig", "pytest -q", "ocgp experiment single"),
    ("MultiObjectConfig", None, "ocgp experiment multi"),
    (None, "ocgp experiment multi --objects 3", "ocgp experiment multi"),
    (None, "/tmp/script.py --x", "ocgp experiment plan"),
    (None, None, "ocgp experiment plan"),
])
def test_reproduce_command_names_the_experiment(tmp_path, config_class, command,
                                                expected) -> None:
    run = run_dir(tmp_path, config_class, command)
    assert reproduce_command(run) == f"{expected} --config {run}/config.toml --out NEW_DIR"


def test_the_page_shows_the_command_not_the_old_advice(tmp_path) -> None:
    run = run_dir(tmp_path, "PlanConfig", "ocgp experiment plan --seed 3")
    page = write_report(run, "t", config_text="seed = 0", metrics={}, sections=[])
    text = page.read_text(encoding="utf-8")
    assert "run again with <code>--config config.toml</code>" not in text
    assert f"<pre>ocgp experiment plan --config {run}/config.toml --out NEW_DIR</pre>" in text
    given = write_report(run, "t", config_text="", metrics={}, sections=[],
                         reproduce="ocgp demo --config x.toml")
    assert "<pre>ocgp demo --config x.toml</pre>" in given.read_text(encoding="utf-8")


def test_a_path_with_spaces_is_quoted(tmp_path) -> None:
    run = tmp_path / "my runs" / "a"
    run.mkdir(parents=True)
    assert f"--config '{run}/config.toml'" in reproduce_command(run, "ocgp experiment plan")
