"""A fitted model's report: map bounds around the objects, maps on a grid that match the
model, and a run directory with the figures, metrics and report.html (and no second one over
a finished report)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.experiments.model_report import map_bounds, model_maps, write_model_report
from ocgp.geometry import pose_from_xy_yaw
from ocgp.robotlog import RobotLog, fit_full_state, fit_model


def _log(names=("cup", "can"), attribute="tip_angle"):
    """The EE pushes into the first object along x: the value grows as it goes in."""
    T = 30
    x = np.linspace(-0.1, 0.02, T)
    ee = pose_from_xy_yaw(x, 0.0, 0.12)
    centres = np.array([[0.0, 0.0], [0.2, 0.05]])[: len(names)]
    objects = np.repeat(pose_from_xy_yaw(centres[:, 0], centres[:, 1])[None], T, axis=0)
    values = np.zeros((T, len(names)))
    values[:, 0] = np.clip(x + 0.05, 0.0, None) * 5.0
    return RobotLog(np.arange(T) * 0.1, ee, objects, values, list(names), attribute=attribute)


def test_bounds_and_maps_match_the_model():
    log = _log()
    model = fit_model(log)
    scene = log.object_poses[-1]
    assert map_bounds(scene, 0.1) == pytest.approx((-0.1, 0.3, -0.1, 0.15))
    maps = model_maps(model, scene, (-0.1, 0.3, -0.1, 0.15), 0.01, 0.12)
    assert maps.X.shape == (26, 41) and maps.grid.shape == (41 * 26, 2)
    robots = pose_from_xy_yaw(maps.grid[:, 0], maps.grid[:, 1], 0.12)
    np.testing.assert_array_equal(maps.prediction.mean, model.predict(robots, scene).mean)
    side = model_maps(model, scene, (-10.0, 10.0, -1.0, 1.0), 1e-4, 0.12)
    assert side.X.shape[1] == 400  # at most 400 points a side


def test_report_writes_figures_metrics_and_html(tmp_path):
    log = _log()
    model = fit_model(log)
    done = write_model_report(model, log.object_poses[-1], tmp_path / "rep",
                              model_path=tmp_path / "model.npz", object_names=log.object_names,
                              ee_height=0.12, values=log.values[-1],
                              ee_path=log.ee_poses[:, :2], scene="as at the end",
                              grid_step=0.02, threshold_deg=20.0)
    assert done.worst_case.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert done.objects is not None and done.objects.is_file()
    html = done.report.read_text()
    assert "data:image/png;base64" in html and "as at the end" in html
    metrics = json.loads((tmp_path / "rep" / "metrics.json").read_text())
    assert metrics == done.metrics
    assert metrics["max_mean_deg"] > 5.0 and 0.0 < metrics["safe_fraction"] < 1.0
    assert metrics["points"] == {"cup": model.models[0].gp.n, "can": model.models[1].gp.n}
    assert metrics["grid"]["bounds_m"] == pytest.approx([-0.13, 0.33, -0.13, 0.18])
    with pytest.raises(InvalidInputError, match="already exists"):
        write_model_report(model, log.object_poses[-1], tmp_path / "rep",
                           model_path="model.npz", object_names=log.object_names,
                           ee_height=0.12)


def test_full_state_and_own_units(tmp_path):
    log = _log(names=("box",), attribute="displacement")
    fs = fit_full_state(log)
    done = write_model_report(fs, log.object_poses[-1], tmp_path / "fs",
                              model_path="fs.npz", object_names=["box"], ee_height=0.12,
                              attribute="displacement", object_radii=[0.05], grid_step=0.02)
    assert done.objects is None
    assert done.metrics["units"] == "own" and "max_mean" in done.metrics
    assert done.metrics["points"] == fs.gp.n
    assert done.metrics["grid"]["bounds_m"] == pytest.approx([-0.15, 0.15, -0.15, 0.15])


def test_the_maps_hold_the_whole_path(tmp_path):
    """Issue 21, item 12: the path was cut off where the objects' margin ended."""
    objects = pose_from_xy_yaw(np.array([0.0]), np.array([0.0]))
    path = np.array([[-0.25, 0.0], [-0.1, 0.02], [0.0, 0.3]])
    assert map_bounds(objects, 0.1) == pytest.approx((-0.1, 0.1, -0.1, 0.1))
    assert map_bounds(objects, 0.1, path) == pytest.approx((-0.27, 0.1, -0.1, 0.32))
    log = _log()
    done = write_model_report(fit_model(log), log.object_poses[-1], tmp_path / "rep",
                              model_path="model.npz", object_names=log.object_names,
                              ee_height=0.12, ee_path=np.array([[-0.4, 0.0], [0.0, 0.0]]),
                              grid_step=0.02)
    assert done.metrics["grid"]["bounds_m"][0] == pytest.approx(-0.42)


def test_without_a_known_threshold_no_safe_set_is_made_up(tmp_path):
    """Issue 21, item 12: the report drew a 20 degree threshold whatever the run used."""
    log = _log()
    done = write_model_report(fit_model(log), log.object_poses[-1], tmp_path / "rep",
                              model_path="model.npz", object_names=log.object_names,
                              ee_height=0.12, grid_step=0.02)
    assert done.metrics["threshold_deg"] is None and done.metrics["safe_fraction"] is None
    page = done.report.read_text(encoding="utf-8")
    assert "records no threshold" in page and "20 deg" not in page
    with_one = write_model_report(fit_model(log), log.object_poses[-1], tmp_path / "rep10",
                                  model_path="model.npz", object_names=log.object_names,
                                  ee_height=0.12, grid_step=0.02, threshold_deg=10.0)
    assert with_one.metrics["threshold_deg"] == 10.0
    assert "mean + 2 std = 10 deg" in with_one.report.read_text(encoding="utf-8")
