"""End-to-end runs of ``ocgp experiment single|multi`` at a small size, through the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ocgp.cli import main
from ocgp.experiments.metrics import METRIC_KEYS, predictive_scores

SMALL = ["--set", "moments=2", "--set", "grid_step=0.04", "--set", "render=false", "--quiet"]


def run(args, capsys):
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def check_metrics_contract(path):
    metrics = json.loads(path.read_text())
    for model in ("object_centric", "full_state"):
        for subset in ("reprobe", "reprobe_contact", "prequential"):
            assert set(METRIC_KEYS) <= set(metrics[model][subset])
    return metrics


def test_single_tipping_end_to_end_and_reproducible(tmp_path, capsys):
    out = tmp_path / "tip"
    code, stdout, _ = run(["experiment", "single", "--object", "tipping", "--seed", "3",
                           "--out", str(out), *SMALL], capsys)
    assert code == 0
    assert "reprobe_contact" in stdout and str(out) in stdout
    for name in ("config.toml", "data.npz", "metrics.json", "maps.png", "errors.png",
                 "path.png", "calibration.png", "report.html"):
        assert (out / name).is_file(), name
    metrics = check_metrics_contract(out / "metrics.json")
    cal = metrics["calibration"]  # contract keys, the object-centric model's, then per model
    assert {"coverage_1sigma", "coverage_2sigma", "nlpd"} <= set(cal)
    assert set(cal["models"]) == {"object_centric", "full_state"}
    assert cal["coverage_2sigma"] == cal["models"]["object_centric"]["coverage_2sigma"]
    scene = metrics["scene"]
    assert not any(scene["fallen"])
    assert 5.0 < scene["probe_max_tip_deg"][0] < 30.0  # tips, and recovers (not fallen)
    oc, fs = metrics["object_centric"], metrics["full_state"]
    assert oc["reprobe_contact"]["n"] > 0
    assert oc["reprobe"]["nlpd"] < fs["reprobe"]["nlpd"]
    with np.load(out / "data.npz") as data:
        assert data["ee"].shape[1] == 7 and data["y_obs"].shape[1] == 1
        assert set(np.unique(data["phase"])) == {0, 1}
        assert np.rad2deg(data["y_true"][-1, 0]) < 2.0  # released: back upright
    report = (out / "report.html").read_text()
    assert "data:image/png;base64" in report and "reprobe_contact" in report

    again = tmp_path / "again"
    code, _, _ = run(["experiment", "single", "--config", str(out / "config.toml"),
                      "--out", str(again), "--quiet"], capsys)
    assert code == 0
    first = json.loads((out / "metrics.json").read_text())
    second = json.loads((again / "metrics.json").read_text())
    first.pop("wall_s"), second.pop("wall_s")
    assert first == second


def test_single_pushing_moves_the_bottle(tmp_path, capsys):
    out = tmp_path / "push"
    code, _, _ = run(["experiment", "single", "--object", "pushing", "--no-relocate",
                      "--out", str(out), *SMALL], capsys)
    assert code == 0
    metrics = check_metrics_contract(out / "metrics.json")
    assert metrics["scene"]["probe_displacement_m"][0] >= 0.10
    assert metrics["scene"]["probe_max_tip_deg"][0] < 3.0
    assert metrics["scene"]["relocated"] is False


def test_multi_end_to_end(tmp_path, capsys):
    out = tmp_path / "multi"
    code, _, _ = run(["experiment", "multi", "--objects", "2", "--out", str(out), *SMALL],
                     capsys)
    assert code == 0
    metrics = check_metrics_contract(out / "metrics.json")
    assert len(metrics["scene"]["objects"]) == 2
    assert metrics["scene"]["probe_displacement_m"][1] > 0.05  # the pushing bottle moved
    assert metrics["object_centric"]["reprobe"]["n"] > 0


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--set", "moment=3"], "unknown key 'moment'"),
        (["--set", "moments=many"], "moments"),
        (["--set", "step=0.5"], "step"),
        (["--config", "no/such/file.toml"], "no/such/file.toml"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, fragment):
    out = tmp_path / "bad"
    code, stdout, stderr = run(["experiment", "single", "--out", str(out), *args], capsys)
    assert code == 2
    assert fragment in stderr
    assert len(stderr.strip().splitlines()) == 1
    assert not out.exists()  # nothing half-written


def test_existing_run_directory_is_not_overwritten(tmp_path, capsys):
    out = tmp_path / "keep"
    out.mkdir()
    (out / "precious.txt").write_text("data")
    code, _, stderr = run(["experiment", "single", "--out", str(out), *SMALL], capsys)
    assert code == 2 and "keep" in stderr
    assert (out / "precious.txt").read_text() == "data"


def test_predictive_scores_match_hand_computation():
    y = np.array([0.1, 0.0, 0.3])
    mean = np.array([0.1, 0.05, 0.0])
    var = np.array([0.0, 0.01, 0.0])  # last: |err| = 0.3 > 2 * 0.1, not covered
    scores = predictive_scores(y, mean, var, 0.01)
    s2 = var + 0.01
    nlpd = np.mean(0.5 * np.log(2 * np.pi * s2) + 0.5 * (y - mean) ** 2 / s2)
    assert scores["nlpd"] == pytest.approx(nlpd)
    assert scores["rmse_deg"] == pytest.approx(np.rad2deg(np.sqrt(np.mean((y - mean) ** 2))))
    assert scores["coverage_2sigma"] == pytest.approx(2 / 3)
    assert scores["n"] == 3
    assert predictive_scores(y[:0], mean[:0], var[:0], 0.01)["rmse_deg"] is None


def test_rigid_tidy_up_keeps_every_bottle_where_its_neighbours_were():
    """The multi-object relocation is one rigid motion: relative poses are unchanged."""
    from ocgp.experiments.open_loop.multi import MultiObjectConfig, _rigid_tidy_up, multi_scene
    from ocgp.geometry import pose_from_xy_yaw, to_object_frame
    from ocgp.sim import TabletopPushEnv

    scene = multi_scene(MultiObjectConfig(objects=3, seed=5))
    env = TabletopPushEnv(objects=scene.specs, seed=5, workspace=scene.workspace)
    env.reset(seed=5)
    before = env.physics.object_poses()
    after = np.array([pose_from_xy_yaw(x, y, 0.0, yaw)
                      for x, y, yaw in _rigid_tidy_up(np.random.default_rng(1), before,
                                                            env.workspace)])
    assert np.all(np.hypot(*(after[:, :2] - before[:, :2]).T) >= 0.06)
    for i in range(3):
        for j in range(3):
            rel_before = to_object_frame(before[j], before[i])
            rel_after = to_object_frame(after[j], after[i])
            np.testing.assert_allclose(rel_after[:2], rel_before[:2], atol=1e-6)
            assert abs(np.dot(rel_after[3:], rel_before[3:])) == pytest.approx(1.0, abs=1e-6)


def test_the_gp_section_is_also_called_gp_as_in_the_planning_configs():
    """``gp.kind`` and ``gp.budget`` (the names the planning and long experiments use) set
    the open-loop experiments' ``model`` section."""
    from ocgp.experiments.open_loop.multi import MultiObjectConfig
    from ocgp.experiments.open_loop.single import SingleObjectConfig
    from ocgp.io.config import config_to_toml, load_config

    for cls in (SingleObjectConfig, MultiObjectConfig):
        cfg = load_config(cls, overrides=["gp.kind=sparse", "gp.budget=50"])
        assert (cfg.model.kind, cfg.model.budget) == ("sparse", 50)
        assert load_config(cls, overrides=["model.kind=sparse"]).model.kind == "sparse"
        assert "[model]" in config_to_toml(cfg)
