"""``ocgp experiment push`` and ``push-sweep`` end to end at a small size, and their one-line
errors."""

from __future__ import annotations

import json

import pytest
from tests.cli_runner import run

pytest.importorskip("mujoco")

TINY = ["--set", "push.max_pushes=2", "--set", "mpc.samples=16", "--set", "mpc.iterations=1",
        "--set", "mpc.horizon=2"]


def test_a_push_episode_writes_its_run_directory_with_figures(tmp_path, capsys) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "run"
    code, printed, err = run(["experiment", "push", "--object", "lshape", "--model", "oc",
                              "--seed", "1", *TINY, "--out", out], capsys)
    assert code == 0, err
    assert "lshape oc seed 1:" in printed and f"run directory: {out}" in printed
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["figures"] == "written" and metrics["pushes"] == 2
    for name in ("config.toml", "data.npz", "pushes.jsonl", "push_path.png",
                 "push_predictions.png", "displacement_field.png", "report.html"):
        assert (out / name).is_file(), name
    assert len((out / "pushes.jsonl").read_text().splitlines()) == 2


def test_a_sweep_prints_its_table(tmp_path, capsys) -> None:
    code, printed, err = run(["experiment", "push-sweep", "--seeds", "0", "--models",
                              "scripted,analytic@1.5", *TINY, "--out", tmp_path / "s",
                              "--quiet"], capsys)
    assert code == 0, err
    assert "| scripted | " in printed and "| analytic@1.5 | " in printed
    assert (tmp_path / "s" / "summary.json").is_file()


@pytest.mark.parametrize(("argv", "fragment"), [
    (["experiment", "push", "--set", "push.goal_tol_m=-1"],
     "key 'push.goal_tol_m' = -1 is out of range"),
    (["experiment", "push", "--set", "mpc.depth_min_m=0.1"],
     "mpc.depth_min_m=0.1 exceeds mpc.depth_max_m=0.04"),
    (["experiment", "push", "--set", "push.retreat_margin_deg=12"],
     "push.retreat_margin_deg=12 must be below push.threshold_deg=10"),
    (["experiment", "push-sweep", "--models", "oc,nope"], "--models: 'nope' is not one of"),
    (["experiment", "push-sweep", "--models", "oc@2"], "--models: 'oc@2' is not one of"),
    (["experiment", "push-sweep", "--seed", "3"], "push-sweep takes --seeds"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, argv, fragment) -> None:
    out = tmp_path / "out"
    code, _, err = run([*argv, "--out", out, "--quiet"], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("ocgp: error: ") and fragment in lines[0], lines[0]
    assert not out.exists()
