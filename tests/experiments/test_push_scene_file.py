"""The push task from a scene file (``ocgp experiment push --scene-file``): the ``[push]``
object is the one moved to the file's goal among the file's other objects, the run records the
file and runs again from its own folder to the same bytes, and a file the push task cannot use
is one line naming the field."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ocgp.cli import main
from ocgp.errors import InvalidInputError
from ocgp.experiments.push.config import PushConfig
from ocgp.experiments.push.episode import run_push
from ocgp.experiments.push.scene import push_scene
from ocgp.experiments.scene.catalog import scene_file_path
from ocgp.experiments.scene.io import read_scene_file, scene_from_text, scene_to_toml
from ocgp.io.config import load_config

pytest.importorskip("mujoco")

SMALL = ["push.max_pushes=2", "mpc.samples=24", "mpc.iterations=2", "mpc.horizon=2",
         "figures=false"]

FILE = """\
name = "pushme"
start = [-0.22, 0.02]

[workspace]
x_min = -0.30
x_max = 0.30
y_min = -0.22
y_max = 0.22

[goal]
x_min = 0.25

[push]
object = "crate"
goal = [0.12, 0.03, -0.4]

[[objects]]
name = "bottle"
label = "tipping"
shape = { kind = "cylinder", radius = 0.04, height = 0.2 }
mass = 0.5
friction = 0.9
com_height = 0.055
x = 0.05
y = 0.19

[[objects]]
name = "crate"
shape = { kind = "box", half_extents = [0.04, 0.03, 0.08] }
mass = 0.4
friction = 0.2
com_height = 0.08
x = -0.06
y = 0.0
yaw = 0.2
vary = { yaw = 0.3, mass = 0.04 }
"""


def _cfg(path: Path, *sets: str) -> PushConfig:
    return load_config(PushConfig, None, [*SMALL, f"scene_file={str(path)!r}", *sets])


def test_the_file_gives_the_object_its_goal_and_the_objects_around_it(tmp_path) -> None:
    path = tmp_path / "pushme.toml"
    path.write_text(FILE)
    cfg = _cfg(path, "seed=3")
    assert cfg.scene == "file"
    scene = push_scene(cfg)
    assert [s.name for s in scene.specs] == ["crate", "bottle"]  # the pushed one first
    np.testing.assert_allclose(scene.goal, [0.12, 0.03, -0.4])
    np.testing.assert_allclose(scene.ee_start, [-0.22, 0.02])
    assert scene.start[:2].tolist() == [-0.06, 0.0]
    assert abs(scene.start[2] - 0.2) <= 0.3 and scene.start[2] != 0.2  # the seed's yaw
    assert (scene.workspace.x_min, scene.workspace.y_max) == (-0.30, 0.22)
    assert scene.specs[0].body_shape.kind == "box" and scene.name == "crate"
    same = push_scene(_cfg(path, "seed=3"))
    assert same.start.tolist() == scene.start.tolist()
    assert push_scene(_cfg(path, "seed=4")).start[2] != scene.start[2]


def test_a_file_run_records_the_file_and_runs_again_to_the_same_bytes(tmp_path) -> None:
    path = tmp_path / "elsewhere" / "pushme.toml"
    path.parent.mkdir()
    path.write_text(FILE)
    metrics = run_push(_cfg(path, "seed=1", "model=oc"), tmp_path / "a", progress=False)
    assert metrics["object"] == "crate" and metrics["scene"] == "file"
    assert metrics["bottles"] == 1 and metrics["pushes"] == 2
    assert metrics["goal"] == [0.12, 0.03, -0.4]
    assert (tmp_path / "a" / "scene.toml").read_text() == FILE
    assert 'scene_file = "scene.toml"' in (tmp_path / "a" / "config.toml").read_text()
    path.unlink()  # the run needs only its own folder
    code = main(["experiment", "push", "--config", str(tmp_path / "a" / "config.toml"),
                 "--out", str(tmp_path / "b"), "--quiet"])
    assert code == 0
    assert (tmp_path / "a" / "data.npz").read_bytes() == (tmp_path / "b" / "data.npz").read_bytes()
    with np.load(tmp_path / "a" / "data.npz") as data:
        assert data["step_poses"].shape[1] == 2
        np.testing.assert_allclose(data["goal"], [0.12, 0.03, -0.4])


def test_the_shipped_push_scene_round_trips_and_the_sweep_names_it(tmp_path,
                                                                   monkeypatch) -> None:
    scene, text = read_scene_file(scene_file_path("push_box_bottles"))
    assert scene.push is not None and scene.push.object == "box"
    assert scene_from_text(scene_to_toml(scene)) == scene
    monkeypatch.chdir(tmp_path)
    code = main(["experiment", "push-sweep", "--scene-file", "push_box_bottles", "--seeds",
                 "0", "--models", "scripted", "--out", "sweep", "--quiet",
                 *[a for s in SMALL for a in ("--set", s)]])
    assert code == 0
    summary = json.loads((tmp_path / "sweep" / "summary.json").read_text())
    assert summary["object"] == "box" and summary["scene"] == "file"
    assert summary["rows"][0]["bottles"] == 3
    assert math.isfinite(summary["rows"][0]["final_pos_err_m"])


@pytest.mark.parametrize(("edit", "fragment"), [
    (lambda t: t.replace('[push]\nobject = "crate"\ngoal = [0.12, 0.03, -0.4]\n', ""),
     "push is missing: the push task needs a [push] table"),
    (lambda t: t.replace('object = "crate"', 'object = "crat"'),
     "push.object = 'crat' is none of the file's objects ('bottle', 'crate')"),
    (lambda t: t.replace("goal = [0.12, 0.03, -0.4]", "goal = [0.12, 0.03, nan]"),
     "push.goal = [0.12, 0.03, nan] is not a list of three finite numbers"),
])
def test_a_file_the_push_task_cannot_use_is_one_line(edit, fragment, tmp_path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(edit(FILE))
    with pytest.raises(InvalidInputError) as info:
        run_push(_cfg(path), tmp_path / "run", progress=False)
    message = str(info.value)
    assert "\n" not in message and f"scene file {path}" in message
    assert fragment in message, message
    assert not (tmp_path / "run").exists()  # refused before a run directory is made


def test_the_command_line_takes_the_file_and_refuses_an_object_with_it(tmp_path,
                                                                       capsys) -> None:
    path = tmp_path / "pushme.toml"
    path.write_text(FILE)
    code = main(["experiment", "push", "--scene-file", str(path), "--object", "lshape",
                 "--out", str(tmp_path / "run"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.count("\n") == 0
    assert "--object lshape" in err and "[push] table" in err
    with pytest.raises(SystemExit) as info:
        main(["experiment", "push", "--scene-file", str(path), "--scene", "bottles"])
    assert info.value.code == 2
    assert "not allowed with argument --scene-file" in capsys.readouterr().err
