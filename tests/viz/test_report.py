"""The report page names the command that really reruns the run (issue 14: it said ``run
again with --config config.toml``, which no command took as written)."""

from __future__ import annotations

import base64
import json
import os
import re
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


# ------------------------------------------------ only the run's own files (issue 21, item 2)
def _linked_run(tmp_path: Path) -> Path:
    run = tmp_path / "run"
    run.mkdir()
    (tmp_path / "secret.txt").write_bytes(b"PRIVATE-KEY-MATERIAL")
    (run / "maps.png").write_bytes(b"\x89PNG-own-figure")
    os.symlink(tmp_path / "secret.txt", run / "paths.png")
    return run


def test_a_figure_replaced_by_a_symbolic_link_is_a_note_not_an_image(tmp_path) -> None:
    run = _linked_run(tmp_path)
    page = write_report(run, "t", "", {}, [("Paths", "paths.png", "c"),
                                           ("Maps", "maps.png", "c")]).read_text("utf-8")
    secret = base64.b64encode(b"PRIVATE-KEY-MATERIAL").decode()
    assert secret not in page and "PRIVATE-KEY" not in page
    assert base64.b64encode(b"\x89PNG-own-figure").decode() in page
    note = re.search(r'<p class="missing">(not embedded: [^<]*)</p>', page)
    assert note and "paths.png is a symbolic link" in note.group(1)
    files = re.search(r'<p class="files">(.*?)</p>', page, re.S)
    assert files and "maps.png" in files.group(1) and "paths.png" not in files.group(1)


def test_an_absolute_path_outside_the_run_is_not_embedded(tmp_path) -> None:
    run = _linked_run(tmp_path)
    outside = tmp_path / "elsewhere.png"
    outside.write_bytes(b"NOT-THE-RUNS")
    page = write_report(run, "t", "", {}, [("X", outside, "c")]).read_text("utf-8")
    assert base64.b64encode(b"NOT-THE-RUNS").decode() not in page
    assert "not embedded" in page


def test_the_report_embeds_at_most_its_byte_budget(tmp_path, monkeypatch) -> None:
    import ocgp.viz.report as report

    run = tmp_path / "run"
    run.mkdir()
    for name in ("a.png", "b.png"):
        (run / name).write_bytes(b"x" * 600)
    monkeypatch.setattr(report, "MAX_REPORT_IMAGE_BYTES", 1000)
    page = write_report(run, "t", "", {}, [("A", "a.png", "c"), ("B", "b.png", "c")]
                        ).read_text("utf-8")
    assert page.count("<img ") == 1
    assert "b.png is 600 bytes, more than the 400 bytes a report embeds" in page
