"""The planner's model query: poses at the end-effector height, checks, counts, grid maps."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.planning import PlanningGrid, Workspace
from ocgp.planning.query import ModelQuery, grid_maps
from ocgp.planning.stubs import FieldModel

OBJS = np.array([[0.1, 0.2, 0.0, 0.0, 0.0, 0.0, 1.0]])


def test_predict_builds_poses_counts_points_and_returns_std():
    seen = {}

    def mean(xy, objs):
        seen["objs"] = objs
        return xy[:, 0]

    model = FieldModel(mean, lambda xy, objs: np.full(len(xy), 0.2))
    query = ModelQuery(model, OBJS, ee_height=0.12, beta=2.0)
    xy = np.array([[0.0, 0.0], [0.3, 0.1]])
    mu, sd = query.predict(xy)
    assert mu == pytest.approx([0.0, 0.3]) and sd == pytest.approx([0.2, 0.2])
    assert query.upper(xy) == pytest.approx([0.4, 0.7])
    assert query.n_points == 4 and model.n_calls == 2
    assert seen["objs"] is OBJS


def test_predict_checks_what_the_model_returns():
    wrong = FieldModel(lambda xy, o: 0.0, lambda xy, o: 0.1)
    wrong.predict = lambda poses, objs: (np.zeros(3), np.zeros(3))  # type: ignore[method-assign]
    with pytest.raises(InvalidInputError, match=r"returned mean \(3,\) and var \(3,\) for 2"):
        ModelQuery(wrong, OBJS, 0.0, 2.0).predict(np.zeros((2, 2)))
    nan = FieldModel(lambda xy, o: np.nan, lambda xy, o: 0.1)
    with pytest.raises(InvalidInputError, match="non-finite"):
        ModelQuery(nan, OBJS, 0.0, 2.0).predict(np.zeros((2, 2)))


def test_negative_variance_is_clipped_to_zero_std():
    model = FieldModel(lambda xy, o: 0.0, lambda xy, o: 0.0)
    model.predict = lambda poses, objs: (np.zeros(1), np.array([-1e-12]))  # type: ignore
    assert ModelQuery(model, OBJS, 0.0, 2.0).predict(np.zeros((1, 2)))[1].tolist() == [0.0]


def test_grid_maps_are_images_with_the_safe_set():
    grid = PlanningGrid(Workspace(0.0, 0.3, 0.0, 0.2), 0.1, 100)
    mean = grid.points[:, 1]  # rises with y
    maps = grid_maps(grid, mean, np.full(grid.n, 0.01), beta=2.0, threshold=0.15)
    assert maps.mean.shape == maps.upper.shape == maps.safe.shape == (grid.ny, grid.nx)
    assert maps.upper[:, 0] == pytest.approx([0.02, 0.12, 0.22])
    assert maps.safe[:, 0].tolist() == [True, True, False]
    assert maps.xs is grid.xs and maps.ys is grid.ys
