"""An episode's outcome judged on the peak tip angle inside each step, the robot's records,
and ``--rerun`` failing soft."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ocgp.cli import main
from ocgp.experiments.plan.outcome import episode_outcome, judged_tips, robot_metrics
from ocgp.planning import HalfPlaneGoal

GOAL = HalfPlaneGoal(normal=(1.0, 0.0), offset=0.2)


def records(peak=True):
    ee = np.array([[-0.2, 0.0], [0.0, 0.0], [0.25, 0.0]])
    rest = np.radians([[0.0, 0.0], [5.0, 1.0], [4.0, 0.0]])
    data = {"ee": ee, "tips_true": rest}
    if peak:  # the first bottle swung to 12 deg inside step 1 and came back to 5
        data["tips_peak"] = np.radians([[0.0, 0.0], [12.0, 1.0], [4.5, 0.0]])
    return data


def test_a_swing_past_the_threshold_inside_a_step_is_a_violation():
    data = records()
    out = episode_outcome(data["ee"], judged_tips(data), GOAL, math.radians(10.0), 0)
    assert out["violations"] == 1 and not out["success"] and out["max_tip_deg"] == 12.0
    rest = records(peak=False)
    out = episode_outcome(rest["ee"], judged_tips(rest), GOAL, math.radians(10.0), 0)
    assert out["violations"] == 0 and out["success"] and out["max_tip_deg"] == 5.0


def test_robot_metrics_count_steps_not_the_start():
    data = records()
    data["arm_contacts"] = np.array([[True, False], [False, True], [False, False]])
    data["ik_error_m"] = np.array([9.0, 0.001, 0.003])
    data["reachable"] = np.array([False, True, False])
    out = robot_metrics(data)
    assert out == {"arm_contacts": 1, "ik_error_m_median": 0.002, "unreachable_steps": 1,
                   "max_tip_rest_deg": 5.0}
    assert robot_metrics(records(peak=False)) == {"arm_contacts": 0, "ik_error_m_median": None,
                                                  "unreachable_steps": 0}


def test_a_floating_run_records_the_peak_and_judges_on_it(tmp_path, capsys):
    out = tmp_path / "straight"
    assert main(["experiment", "plan", "--planner", "straight", "--set", "figures=false",
                 "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    data = np.load(out / "data.npz")
    assert metrics["robot"] == "floating" and metrics["arm_contacts"] == 0
    if "tips_peak" in data:  # the environment reports the peak inside each step
        assert np.all(data["tips_peak"] >= data["tips_true"] - 1e-12)
        assert metrics["max_tip_deg"] == round(float(np.rad2deg(data["tips_peak"].max())), 3)
        assert metrics["max_tip_deg"] >= metrics["max_tip_rest_deg"]


def test_rerun_failure_is_a_warning_and_keeps_the_episode(tmp_path, capsys, monkeypatch):
    export = pytest.importorskip("ocgp.experiments.plan.rerun_export")

    def broken(run_dir):
        raise OSError("disk full")

    monkeypatch.setattr(export, "write_episode_rrd", broken)
    out = tmp_path / "r"
    assert main(["experiment", "plan", "--planner", "straight", "--set", "figures=false",
                 "--rerun", "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["rerun"] == "failed" and "disk full" in metrics["rerun_error"]
    assert "disk full" in capsys.readouterr().err
    assert (out / "data.npz").is_file() and metrics["steps"] > 0


def test_rerun_writes_the_recording(tmp_path, capsys):
    pytest.importorskip("ocgp.experiments.plan.rerun_export")
    out = tmp_path / "r"
    assert main(["experiment", "plan", "--planner", "straight", "--set", "figures=false",
                 "--rerun", "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["rerun"] == "written" and (out / "episode.rrd").stat().st_size > 0


@pytest.mark.slow
def test_panda_episode_plans_in_the_arms_reach_and_records_the_arm(tmp_path, capsys):
    out = tmp_path / "panda"
    assert main(["experiment", "plan", "--robot", "panda", "--seed", "1", "--set",
                 "safe.max_steps=4", "--set", "figures=false", "--out", str(out),
                 "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["robot"] == "panda" and metrics["steps"] == 4
    assert metrics["ik_error_m_median"] is not None and metrics["ik_error_m_median"] < 0.01
    assert metrics["unreachable_steps"] >= 0 and metrics["arm_contacts"] >= 0
    data = np.load(out / "data.npz")
    assert data["arm_contacts"].shape == data["tips_true"].shape
    assert data["ik_error_m"].shape == (5,) and data["reachable"].dtype == bool

    from ocgp.experiments.plan.episode import PlanConfig, _Episode

    episode = _Episode(PlanConfig(robot="panda", figures=False), progress=False)
    reach = episode.world.description.robot_workspace
    assert episode.planner.workspace.as_tuple() == reach.as_tuple()
    assert "reach" in episode.robot_note.lower()
