"""Goal regions, the point check, and the one Workspace type the planners take."""

from __future__ import annotations

import numpy as np
import pytest

import ocgp.geometry
from ocgp.errors import InvalidInputError
from ocgp.planning import DiscGoal, GoalRegion, HalfPlaneGoal, Workspace
from ocgp.planning.regions import check_xy


def test_the_planners_workspace_is_the_geometry_one():
    assert Workspace is ocgp.geometry.Workspace
    ws = Workspace.coerce((-0.2, 0.2, 0.0, 0.5))
    assert (ws.x_min, ws.x_max, ws.y_min, ws.y_max) == (-0.2, 0.2, 0.0, 0.5)
    assert ws.size == pytest.approx((0.4, 0.5))
    assert ws.contains(np.array([[0.0, 0.1], [0.3, 0.1]])).tolist() == [True, False]
    assert ws.clip(np.array([0.3, -1.0])).tolist() == [0.2, 0.0]
    with pytest.raises(InvalidInputError, match="x_min < x_max"):
        Workspace(0.1, 0.1, 0.0, 1.0)
    with pytest.raises(InvalidInputError, match="workspace"):
        Workspace.coerce((0.0, 1.0, 0.0))


def test_check_xy_errors_name_the_argument():
    with pytest.raises(InvalidInputError, match=r"ee_xy has shape \(3,\)"):
        check_xy([0.0, 1.0, 2.0], "ee_xy")
    with pytest.raises(InvalidInputError, match="ee_xy is not finite"):
        check_xy([0.0, np.inf], "ee_xy")


def test_half_plane_goal():
    goal = HalfPlaneGoal.y_at_least(0.4)
    assert isinstance(goal, GoalRegion)
    pts = np.array([[0.0, 0.5], [0.0, 0.3], [1.0, 0.4]])
    assert goal.contains(pts).tolist() == [True, False, True]
    assert goal.distance(pts) == pytest.approx([0.0, 0.1, 0.0])
    inner = goal.inner_point(pts, 0.01)
    assert inner[:, 1] == pytest.approx([0.5, 0.41, 0.41])
    assert inner[:, 0] == pytest.approx(pts[:, 0])
    # A slanted normal is normalised and the offset with it.
    slanted = HalfPlaneGoal(normal=(0.0, 2.0), offset=0.8)
    assert slanted.distance(np.array([0.0, 0.3])) == pytest.approx(0.1)
    with pytest.raises(InvalidInputError, match="normal must be non-zero"):
        HalfPlaneGoal(normal=(0.0, 0.0), offset=1.0)


def test_disc_goal():
    goal = DiscGoal(center=(0.1, 0.5), radius=0.05)
    pts = np.array([[0.1, 0.5], [0.1, 0.6], [0.1, 0.54]])
    assert goal.contains(pts).tolist() == [True, False, True]
    assert goal.distance(pts) == pytest.approx([0.0, 0.05, 0.0])
    inner = goal.inner_point(pts, 0.01)
    assert inner[0] == pytest.approx([0.1, 0.5])
    assert inner[1] == pytest.approx([0.1, 0.54])
    assert goal.contains(inner).all()
    # Depth larger than the radius: the centre.
    assert goal.inner_point(np.array([0.3, 0.5]), 1.0) == pytest.approx([0.1, 0.5])
    with pytest.raises(InvalidInputError, match="radius must be > 0"):
        DiscGoal(center=(0.0, 0.0), radius=0.0)
