"""``ocgp report`` at the command line: what it says about a path that is neither a model
file nor a run directory (issue 21, item 11)."""

from __future__ import annotations

from ocgp.cli import main


def test_a_missing_path_is_called_neither_model_nor_run(tmp_path, capsys) -> None:
    assert main(["report", str(tmp_path / "runs" / "typo")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "does not exist" in err and "model file" in err and "run directory" in err
    assert "ocgp model file" not in err


def test_a_model_fitted_on_a_run_reports_the_runs_threshold(tmp_path, capsys) -> None:
    """Issue 21, item 12: ``ocgp report model.npz`` drew 20 degrees for a run at 10; the model
    now records its run's threshold, and a model that records none draws none."""
    import json

    run = tmp_path / "run"
    assert main(["experiment", "plan", "--scene", "paper", "--seed", "0", "--set",
                 "safe.max_steps=3", "--set", "figures=false", "--set", "safe.threshold_deg=7",
                 "--quiet", "--out", str(run)]) == 0
    assert main(["fit", str(run), "--out", str(tmp_path / "model.npz")]) == 0
    assert main(["report", str(tmp_path / "model.npz"), "--grid-step", "0.02"]) == 0
    metrics = json.loads((tmp_path / "model-report" / "metrics.json").read_text("utf-8"))
    assert metrics["threshold_deg"] == 7.0
    assert main(["export-log", str(run), "--out", str(tmp_path / "ep.csv")]) == 0
    assert main(["fit", str(tmp_path / "ep.csv"), "--out", str(tmp_path / "csv.npz")]) == 0
    capsys.readouterr()
    assert main(["report", str(tmp_path / "csv.npz"), "--grid-step", "0.02"]) == 0
    assert "records no safe-set threshold" in capsys.readouterr().out
    metrics = json.loads((tmp_path / "csv-report" / "metrics.json").read_text("utf-8"))
    assert metrics["threshold_deg"] is None and metrics["safe_fraction"] is None
