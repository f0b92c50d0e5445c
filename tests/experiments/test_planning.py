"""Planning episodes end to end: one short real episode per planner, the sweep, the demo."""

from __future__ import annotations

import json

import pytest

from ocgp.cli import main
from ocgp.experiments.sweep.run import parse_seeds

CONTRACT = ("success", "reached_goal", "fallen", "max_tip_deg", "violations", "steps",
            "observations", "planner_ms_median", "wall_s")


def test_safe_object_centric_episode_reaches_the_goal_safely(tmp_path, capsys):
    out = tmp_path / "plan"
    # A real episode: MuJoCo, five object-centric GPs and the safe planner on paper seed 1.
    code = main(["experiment", "plan", "--scene", "paper", "--seed", "1", "--planner", "safe",
                 "--model", "oc", "--out", str(out), "--quiet"])
    stdout = capsys.readouterr().out
    assert code == 0
    assert stdout.splitlines()[0].startswith("success: True")
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(CONTRACT) <= set(metrics)
    assert metrics["success"] and metrics["reached_goal"]
    assert metrics["violations"] == 0 and metrics["fallen"] == 0
    assert metrics["max_tip_deg"] < metrics["threshold_deg"]
    assert metrics["observations"] == metrics["steps"] > 0
    for name in ("config.toml", "data.npz", "paths.png", "maps.png", "tips.png", "episode.gif",
                 "calibration.png", "report.html"):
        assert (out / name).is_file(), name
    report = (out / "report.html").read_text()
    assert "data:image/gif;base64" in report and "success" in report
    assert "Calibration of the predictive uncertainty" in report
    cal = metrics["calibration"]  # contract keys
    assert {"coverage_1sigma", "coverage_2sigma", "nlpd"} <= set(cal) and cal["n"] > 0
    assert 0 <= cal["coverage_1sigma"] <= cal["coverage_2sigma"] <= 1


def test_straight_line_violates_the_threshold(tmp_path, capsys):
    out = tmp_path / "straight"
    assert main(["experiment", "plan", "--planner", "straight", "--set", "figures=false",
                 "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["reached_goal"] and not metrics["success"]
    assert metrics["violations"] > 0 and metrics["fallen"] >= 1
    assert metrics["observations"] == 0


def test_sweep_writes_table_and_plot(tmp_path, capsys):
    out = tmp_path / "sweep"
    code = main(["experiment", "plan-sweep", "--seeds", "0-1", "--set", "pairs=[\"straight\"]",
                 "--jobs", "2", "--out", str(out), "--quiet"])
    stdout = capsys.readouterr().out
    assert code == 0 and "| straight | 0/2 |" in stdout
    rows = (out / "results.csv").read_text().splitlines()
    assert rows[0].startswith("pair,seed,success") and len(rows) == 3
    assert (out / "summary.md").is_file() and (out / "sweep.png").is_file()
    summary = json.loads((out / "metrics.json").read_text())["pairs"]["straight"]
    assert summary["violated"] == 2


def test_config_of_a_run_reproduces_it(tmp_path, capsys):
    first, second = tmp_path / "a", tmp_path / "b"
    args = ["experiment", "plan", "--planner", "straight", "--seed", "4", "--set",
            "figures=false", "--quiet"]
    assert main([*args, "--out", str(first)]) == 0
    assert main(["experiment", "plan", "--config", str(first / "config.toml"), "--quiet",
                 "--out", str(second)]) == 0
    a = json.loads((first / "metrics.json").read_text())
    b = json.loads((second / "metrics.json").read_text())
    for key in ("success", "max_tip_deg", "violations", "steps"):
        assert a[key] == b[key]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["experiment", "plan", "--set", "safe.beta=-1"],
         "key 'safe.beta' = -1 is out of range (expected > 0 and <= 10)"),
        (["experiment", "plan", "--set", "safe.retreat_margin_deg=12"],
         "[safe] retreat_margin_deg = 12 must be below threshold_deg = 10"),
        (["experiment", "plan", "--set", "gp.lenghtscale=0.1"], "gp.lengthscale"),
        (["experiment", "plan", "--set", "fall_angle_deg=\"steep\""], "fall_angle_deg"),
        (["experiment", "plan", "--set", "gp.fit_hyperparameters=true"],
         "gp.fit_hyperparameters"),
        (["experiment", "plan", "--planner", "straight", "--set", "gp.action_inputs=true"],
         "gp.action_inputs = true is for the open-loop experiments"),
        (["experiment", "plan-sweep", "--seeds", "3-1"], "3-1"),
        (["experiment", "plan-sweep", "--seed", "3"], "--seeds"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, args, fragment):
    code = main([*args, "--out", str(tmp_path / "x"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert fragment in err and len(err.strip().splitlines()) == 1


def test_parse_seeds():
    assert parse_seeds("0-3,7") == [0, 1, 2, 3, 7]
    assert parse_seeds("5") == [5]


def test_composition_uses_the_planners_beta():
    """The composite must select objects by the same upper bound the planner checks."""
    from dataclasses import replace

    from ocgp.experiments.plan.episode import PlanConfig, _Episode

    cfg = PlanConfig(figures=False)
    cfg = replace(cfg, safe=replace(cfg.safe, beta=3.0))
    episode = _Episode(cfg, progress=False)
    assert episode.model.beta == 3.0 == episode.planner.config.beta
