"""Fitting a log: one batch per object equals observing step by step, for both models;
boundary samples and the log's radii; a model of the wrong size is refused."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.models import FullStateModel, MultiObjectModel
from ocgp.robotlog import DEFAULT_GP, fit_full_state, fit_model, observe_log


def test_batch_learning_equals_step_by_step_observe(make_log):
    log = make_log(T=15)
    batch = fit_model(log, interaction_radius=0.10, boundary_spacing=None)
    steps = MultiObjectModel.build(2, 0.04, DEFAULT_GP, interaction_radius=0.10)
    robot, objects, values = log.pairs()
    for k in range(robot.shape[0]):
        steps.observe(robot[k], objects[k], values[k])
    queries = pose_from_xy_yaw(np.linspace(-0.1, 0.2, 25), 0.0, 0.12)
    a, b = batch.predict(queries, log.object_poses[-1]), steps.predict(queries,
                                                                       log.object_poses[-1])
    np.testing.assert_allclose(a.mean, b.mean, atol=1e-8)
    np.testing.assert_allclose(a.var, b.var, atol=1e-8)

    fs_batch = fit_full_state(log)
    fs_steps = FullStateModel(2, DEFAULT_GP.make_gp(6))
    for k in range(robot.shape[0]):
        fs_steps.observe(robot[k], objects[k], values[k])
    m1, v1 = fs_batch.predict(queries, log.object_poses[-1])
    m2, v2 = fs_steps.predict(queries, log.object_poses[-1])
    np.testing.assert_allclose(m1, m2, atol=1e-8)
    np.testing.assert_allclose(v1, v2, atol=1e-8)
    with pytest.raises(InvalidInputError, match="model has 1 objects"):
        observe_log(MultiObjectModel.build(1), log)


def test_fit_model_adds_boundary_samples_with_the_logs_radii(make_log):
    log = make_log(T=15, radii=[0.04, 0.03])
    model = fit_model(log, fit_hyperparameters=True)
    for m, r in zip(model.models, (0.04, 0.03), strict=True):
        assert m.object_radius == r and m.gp.n > 60  # boundary circle: 2 pi 0.1 / 0.01 = 63
