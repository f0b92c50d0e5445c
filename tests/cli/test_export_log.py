"""``ocgp export-log`` on a real (short) planning episode, then the README's own-data
sequence exactly as written: export-log -> fit -> predict -> report."""

from __future__ import annotations

import numpy as np
import pytest

from cli_runner import run
from ocgp.cli import main
from ocgp.robotlog import read_log

README_SEQUENCE = [
    ["export-log", "runs/ep", "--out", "episode.csv"],
    ["fit", "episode.csv", "--out", "model.npz"],
    ["predict", "model.npz", "--robot", "-0.03,0.032,0.12", "--robot", "-0.03,0,0.12"],
    ["report", "model.npz"],
]
"""The commands the README's own-robot section shows after
``ocgp experiment plan --scene paper --seed 0 --out runs/ep``."""



@pytest.fixture(scope="module")
def episode(tmp_path_factory):
    """``ocgp experiment plan --scene paper --seed 0 --out runs/ep`` at a 40-decision budget."""
    root = tmp_path_factory.mktemp("export")
    out = root / "runs" / "ep"
    assert main(["experiment", "plan", "--scene", "paper", "--seed", "0", "--quiet",
                 "--set", "safe.max_steps=40", "--set", "figures=false", "--out", str(out)]) == 0
    return root


def test_the_readme_sequence_runs_as_written(episode, tmp_path, monkeypatch, capsys):
    import shutil

    shutil.copytree(episode / "runs", tmp_path / "runs")
    monkeypatch.chdir(tmp_path)
    outputs = []
    for argv in README_SEQUENCE:
        code, out, err = run(argv, capsys)
        assert code == 0, (argv, err)
        assert "warning" not in err, (argv, err)
        outputs.append(out)
    assert "41 rows, 5 object(s) (tipping1, tipping2, tipping3, pushing4, tipping5)" in outputs[0]
    assert "next: ocgp fit episode.csv --out model.npz" in outputs[0]
    assert "training pairs: 40 (row k's EE pose with row k-1's object poses)" in outputs[1]
    assert (tmp_path / "model-report" / "report.html").is_file()
    # The log holds what the run recorded: x-y, the observed angles, the radii.
    data = np.load(tmp_path / "runs" / "ep" / "data.npz")
    log = read_log(tmp_path / "episode.csv")
    np.testing.assert_array_equal(log.ee_poses[:, :2], data["ee"])
    np.testing.assert_array_equal(log.object_poses, data["poses"])
    np.testing.assert_array_equal(log.values, data["tips_obs"])
    np.testing.assert_array_equal(log.object_radii, data["radii"])


def test_fit_takes_a_run_directory_or_its_data_npz(episode, tmp_path, capsys):
    run_dir = episode / "runs" / "ep"
    code, from_dir, err = run(["fit", run_dir, "--out", tmp_path / "a.npz"], capsys)
    assert code == 0, err
    code, from_npz, err = run(["fit", run_dir / "data.npz", "--out", tmp_path / "b.npz"], capsys)
    assert code == 0, err
    table = [ln for ln in from_dir.splitlines() if ln.startswith(("tipping", "pushing"))]
    assert len(table) == 5
    assert table == [ln for ln in from_npz.splitlines() if ln.startswith(("tipping", "pushing"))]


def test_npz_output_and_true_values(episode, tmp_path, capsys):
    out = tmp_path / "ep.npz"
    code, stdout, err = run(["export-log", episode / "runs" / "ep", "--out", out,
                             "--values", "true"], capsys)
    assert code == 0, err
    data = np.load(episode / "runs" / "ep" / "data.npz")
    np.testing.assert_array_equal(read_log(out).values, data["tips_true"])


def test_bad_input_is_one_line(episode, tmp_path, capsys):
    run_dir = episode / "runs" / "ep"
    (tmp_path / "taken.csv").write_text("x")
    for argv, message in [
        (["export-log", tmp_path / "none", "--out", tmp_path / "x.csv"], "does not exist"),
        (["export-log", run_dir, "--out", tmp_path / "x.txt"], "expected .csv or .npz"),
        (["export-log", run_dir, "--out", tmp_path / "taken.csv"], "already exists"),
        (["export-log", run_dir, "--out", tmp_path / "x.csv", "--ee-height", "-1"], "> 0 m"),
    ]:
        code, _, err = run(argv, capsys)
        assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert (tmp_path / "taken.csv").read_text() == "x"  # never replaced without --overwrite


def test_the_help_examples_run_as_written(episode, tmp_path, monkeypatch, capsys):
    import shutil

    from robotlog.help_examples import help_examples

    examples = help_examples("export-log")
    assert len(examples) == 2 and all(argv[0] == "export-log" for argv in examples)
    (tmp_path / "runs").mkdir()
    shutil.copytree(episode / "runs" / "ep", tmp_path / "runs" / "plan-paper-safe-oc-s0")
    monkeypatch.chdir(tmp_path)
    for argv in examples:
        code, out, err = run(argv, capsys)
        assert code == 0, (argv, err)
    assert read_log(tmp_path / "episode.csv").n_rows == read_log(tmp_path / "true.npz").n_rows


def test_report_of_a_run_refuses_the_log_options(episode, capsys):
    code, _, err = run(["report", episode / "runs" / "ep", "--object-offset", "0,0,-0.1"], capsys)
    assert code == 2 and "--object-offset applies to a model file" in err
