"""``--scene-file`` end to end: ``experiment plan`` on a shipped example at a tiny size records
the scene in its run directory and runs again from that folder alone, byte for byte; ``ocgp
report`` redraws its figures from it; ``plan-sweep`` takes it too (and resumes from its own
folder); a bad file is one line, before any run directory exists."""

from __future__ import annotations

import json
import shutil
import tomllib

import pytest

from cli_runner import run
from ocgp.experiments.scene.catalog import BUNDLED_SCENES

TINY = ["--set", "safe.max_steps=3", "--set", "figures=false", "--quiet"]
EXAMPLE = BUNDLED_SCENES / "mixed_row.toml"


def test_a_file_scene_runs_is_recorded_and_reruns_from_its_own_folder(
        tmp_path, monkeypatch, capsys):
    first = tmp_path / "first"
    code, _, err = run(["experiment", "plan", "--scene-file", EXAMPLE, "--seed", "1",
                        *TINY, "--out", first], capsys)
    assert code == 0, err
    assert (first / "scene.toml").read_text(encoding="utf-8") == EXAMPLE.read_text(
        encoding="utf-8")
    config = tomllib.loads((first / "config.toml").read_text(encoding="utf-8"))
    assert (config["scene"], config["scene_file"]) == ("file", "scene.toml")
    metrics = json.loads((first / "metrics.json").read_text())
    assert metrics["scene"] == "mixed_row/1"
    assert metrics["kinds"] == ["tipping", "pushing", "tipping", "tipping"]
    # the folder alone reproduces it, moved and run from elsewhere
    moved = tmp_path / "moved" / "run"
    moved.parent.mkdir()
    shutil.move(first, moved)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    code, _, err = run(["experiment", "plan", "--config", moved / "config.toml", "--out",
                        "again", "--quiet"], capsys)
    assert code == 0, err
    assert (elsewhere / "again" / "data.npz").read_bytes() == (moved / "data.npz").read_bytes()
    # a reader of the finished run finds the scene in it (the figures need its shapes)
    code, _, err = run(["report", moved], capsys)
    assert code == 0, err
    assert (moved / "paths.png").is_file()


def test_a_shipped_scene_is_named_by_its_name_alone(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(["experiment", "plan", "--scene-file", "two_rows", "--planner",
                        "straight", *TINY, "--out", "run"], capsys)
    assert code == 0, err
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["scene"] == "two_rows/0"


@pytest.mark.parametrize(("make", "fragment"), [
    (lambda t: t.replace("mass = 0.3\n", "mass = -0.3\n", 1),
     "objects[1] ('slider').mass = -0.3 must be > 0 (kg)"),
    (lambda t: t.replace("y = 0.105\n", "y = 0.05\n", 1),
     "objects[1] ('slider') at x = 0, y = 0.05 overlaps objects[0] ('bottle')"),
    (lambda t: t.replace("friction = 0.9\n", "friction = 0.9\nfriciton = 1\n", 1),
     "objects[0] ('bottle').friciton is not a key (did you mean 'friction'?)"),
])
def test_a_bad_scene_file_is_one_line_and_writes_nothing(tmp_path, capsys, make, fragment):
    bad = tmp_path / "bad.toml"
    bad.write_text(make(EXAMPLE.read_text(encoding="utf-8")), encoding="utf-8")
    out = tmp_path / "out"
    code, printed, err = run(["experiment", "plan", "--scene-file", bad, *TINY, "--out", out],
                             capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"ocgp: error: scene file {bad}: ") and fragment in lines[0]
    assert not out.exists()


def test_scene_and_scene_file_exclude_each_other(tmp_path, capsys):
    code, _, err = run(["experiment", "plan", "--scene", "paper", "--scene-file", EXAMPLE,
                        *TINY, "--out", tmp_path / "x"], capsys)
    assert code == 2 and "not allowed with" in err and len(err.strip().splitlines()) == 1
    config = tmp_path / "c.toml"
    config.write_text(f'scene = "crowded"\nscene_file = "{EXAMPLE}"\n', encoding="utf-8")
    code, _, err = run(["experiment", "plan", "--config", config, *TINY, "--out",
                        tmp_path / "y"], capsys)
    assert code == 2 and "give one of them" in err and len(err.strip().splitlines()) == 1
    # --scene NAME wins over a scene file the config names
    code, _, err = run(["experiment", "plan", "--config", config, "--scene", "paper",
                        "--planner", "straight", *TINY, "--out", tmp_path / "z"], capsys)
    assert code == 0, err
    assert json.loads((tmp_path / "z" / "metrics.json").read_text())["scene"] == "paper/0"


def test_a_sweep_over_a_file_scene_records_it_and_resumes_from_its_folder(
        tmp_path, monkeypatch, capsys):
    out = tmp_path / "sweep"
    code, _, err = run(["experiment", "plan-sweep", "--scene-file", EXAMPLE, "--seeds", "0-1",
                        "--jobs", "1", "--set", 'pairs=["straight"]', "--set",
                        "episode.safe.max_steps=2", "--quiet", "--out", out], capsys)
    assert code == 0, err
    assert (out / "scene.toml").read_text(encoding="utf-8") == EXAMPLE.read_text(
        encoding="utf-8")
    config = tomllib.loads((out / "config.toml").read_text(encoding="utf-8"))
    assert config["episode"]["scene_file"] == "scene.toml"
    rows = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()]
    assert sorted(r["scene"] for r in rows) == ["mixed_row/0", "mixed_row/1"]
    monkeypatch.chdir(tmp_path / "..")
    code, printed, err = run(["experiment", "plan-sweep", "--resume", "--out", out, "--quiet"],
                             capsys)
    assert code == 0, err
    again = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()]
    assert again == rows  # both episodes kept: the same scene, read from the sweep's folder
