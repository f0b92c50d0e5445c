"""Scenes a fitted model is asked about: from a log row, the model file's metadata or given
poses; the object count and poses checked; predictions of every kind of model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp.errors import InvalidInputError, InvalidPoseError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.models import FullStateModel, MultiObjectModel, ObjectCentricModel
from ocgp.robotlog import fit_full_state, fit_model, predict_scene, save_model
from ocgp.robotlog.modelfile import load_model_file
from ocgp.robotlog.scene import (
    check_scene,
    display_units,
    model_object_names,
    scene_at_row,
    scene_from_metadata,
    scene_of_poses,
    with_identity_orientation,
)


def test_scene_at_a_row_has_the_path_up_to_it(make_log):
    log = make_log(T=6)
    scene = scene_at_row(log, 3, "ep.csv")
    np.testing.assert_array_equal(scene.object_poses, log.object_poses[2])
    np.testing.assert_array_equal(scene.values, log.values[2])
    np.testing.assert_array_equal(scene.ee_path, log.ee_poses[:3, :2])
    assert scene.description == "as at row 3 of ep.csv"
    assert scene_at_row(log, -1).description == f"as at row 6 of {log.source}"
    with pytest.raises(InvalidInputError, match="row 7 is out of range"):
        scene_at_row(log, 7)


def test_scene_from_metadata_is_the_fitted_logs_last_row(tmp_path, make_log):
    log = make_log(T=8)
    path = save_model(fit_model(log), tmp_path / "m.npz", log)
    model, meta = load_model_file(path)
    scene = scene_from_metadata(meta)
    assert scene is not None and scene.description == f"as at the last row of {log.source}"
    np.testing.assert_array_equal(scene.object_poses, log.object_poses[-1])
    np.testing.assert_array_equal(scene.values, log.values[-1])
    assert scene_from_metadata({}) is None
    assert model_object_names(model, meta) == ["bottle1", "bottle2"]
    assert model_object_names(model, {}) == ["obj0", "obj1"]


def test_given_poses_get_the_identity_orientation_and_are_checked():
    poses = with_identity_orientation([[0.1, 0.0, 0.0], [0, 0, 0, 0, 0, 0.6, 0.8]])
    np.testing.assert_array_equal(poses[0], [0.1, 0, 0, 0, 0, 0, 1])
    model = MultiObjectModel.build(2)
    scene = check_scene(scene_of_poses(poses * [1, 1, 1, 2, 2, 2, 2], "given"), model,
                        ["a", "b"], "--objects")
    np.testing.assert_allclose(np.linalg.norm(scene.object_poses[:, 3:], axis=1), 1.0)
    assert scene.values is None and scene.ee_path.shape == (0, 2)
    with pytest.raises(InvalidInputError, match=r"--objects has 1 pose\(s\); the model has 2 "
                                                r"object\(s\) \(a, b\)"):
        check_scene(scene_of_poses(poses[:1], "given"), model, ["a", "b"], "--objects")
    with pytest.raises(InvalidPoseError, match="zero-norm quaternion"):
        check_scene(scene_of_poses(np.zeros((2, 7)), "given"), model, ["a", "b"])


def test_predictions_of_each_kind_of_model(make_log):
    log = make_log(T=15)
    robots = pose_from_xy_yaw(np.linspace(-0.1, 0.2, 7), 0.0, 0.12)
    scene = log.object_poses[-1]
    multi = fit_model(log)
    pred = predict_scene(multi, robots, scene)
    want = multi.predict(robots, scene)
    np.testing.assert_array_equal(pred.mean, want.mean)
    np.testing.assert_array_equal(pred.source, want.source)
    assert pred.each_mean is not None and pred.each_mean.shape == (2, 7)
    one = ObjectCentricModel(interaction_radius=0.1)
    one.observe_many(robots, scene[0], np.full(7, 0.1))
    pred = predict_scene(one, robots, scene[:1])
    np.testing.assert_array_equal(pred.mean, one.predict(robots, scene[0])[0])
    assert pred.source is None and pred.each_mean is None
    fs = fit_full_state(log)
    assert isinstance(fs, FullStateModel)
    np.testing.assert_array_equal(predict_scene(fs, robots, scene).var,
                                  fs.predict(robots, scene)[1])


def test_display_units():
    assert display_units("tip_angle") == (180.0 / math.pi, "deg")
    assert display_units("displacement") == (1.0, "")
