"""The robust bound over the objects' pose uncertainty (``safe.pose_margin``)."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.planning import SafePlanner
from ocgp.planning.config import SafePlannerConfig
from ocgp.planning.query import ModelQuery
from ocgp.planning.regions import HalfPlaneGoal
from ocgp.planning.robust import robust_pose_sets, worst_of
from ocgp.planning.stubs import FieldModel, bottle_row_field

OBJS = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])


def _cov(std_m: float, std_yaw: float = 0.0, n: int = 1) -> np.ndarray:
    cov = np.zeros((n, 6, 6))
    cov[:, 0, 0] = cov[:, 1, 1] = std_m**2
    cov[:, 5, 5] = std_yaw**2
    return cov


def test_worst_of_takes_the_largest_upper_bound_per_point():
    means = np.array([[0.0, 1.0, 0.5], [0.4, 0.0, 0.5]])
    stds = np.array([[0.1, 0.0, 0.0], [0.0, 0.2, 0.1]])
    mean, std = worst_of(means, stds, beta=2.0)
    assert mean.tolist() == [0.4, 1.0, 0.5] and std.tolist() == [0.0, 0.0, 0.1]


def test_robust_query_is_the_worst_over_the_ellipse_of_a_bump():
    model = bottle_row_field(peak=0.2, width=0.02, sigma_far=0.01, sigma_near=0.01,
                             known_radius=10.0)
    sets = robust_pose_sets(OBJS, _cov(0.003), 2.0)
    plain = ModelQuery(model, OBJS, 0.0, 2.0)
    robust = ModelQuery(model, OBJS, 0.0, 2.0, sets)
    xy = np.array([[0.03, 0.0], [0.0, 0.04], [0.02, 0.02]])
    u_plain, u_robust = plain.upper(xy), robust.upper(xy)
    assert np.all(u_robust > u_plain)
    # the bump's worst case within 6 mm: the object 6 mm closer along the line to the point
    closer = 0.2 * np.exp(-0.5 * (np.linalg.norm(xy, axis=1) - 0.006) ** 2 / 0.02**2) + 0.02
    assert u_robust == pytest.approx(closer, rel=1e-3)
    assert robust.n_points == xy.shape[0] * (1 + len(sets))
    assert robust.predict_at_estimate(xy)[0] == pytest.approx(plain.predict(xy)[0])


def _planner(margin: float) -> SafePlanner:
    model = bottle_row_field(peak=0.3, width=0.02, sigma_far=0.05, sigma_near=0.005,
                             known_radius=0.08, known_center=(-0.15, 0.0))
    cfg = SafePlannerConfig(threshold_deg=7.0, pose_margin=margin, max_steps=50)
    return SafePlanner(model, (-0.2, 0.2, -0.1, 0.1), HalfPlaneGoal((1.0, 0.0), 0.15), cfg)


def test_margin_zero_or_no_covariance_decides_as_the_paper_planner():
    objs = np.array([[-0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
    ref = _planner(0.0).decide([-0.18, 0.0], objs)
    for planner, kw in ((_planner(0.0), {"pose_cov": _cov(0.003)}), (_planner(2.0), {})):
        d = planner.decide([-0.18, 0.0], objs, **kw)
        assert d.mode == ref.mode and np.array_equal(d.target_xy, ref.target_xy)
        assert d.n_safe == ref.n_safe


def test_the_robust_planner_keeps_further_from_an_uncertain_object():
    objs = np.array([[-0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
    plain = _planner(0.0).decide([-0.18, 0.0], objs)
    robust = _planner(2.0).decide([-0.18, 0.0], objs, pose_cov=_cov(0.004))
    assert robust.n_safe < plain.n_safe
    assert robust.n_queried > plain.n_queried


def test_a_bad_pose_covariance_fails_in_one_line():
    objs = np.array([[-0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
    with pytest.raises(InvalidInputError, match=r"pose_cov must be finite \(6, 6\) or \(1, 6, 6\)"):
        _planner(2.0).decide([-0.18, 0.0], objs, pose_cov=np.zeros((2, 6, 6)))
    bad = _cov(0.003)
    bad[0, 0, 0] = -1.0
    with pytest.raises(InvalidInputError, match="pose_cov has a negative eigenvalue"):
        _planner(2.0).decide([-0.18, 0.0], objs, pose_cov=bad)


def test_field_model_sees_the_moved_poses():
    seen = []

    def mean(xy, objs):
        seen.append(objs.copy())
        return np.zeros(len(xy))

    model = FieldModel(mean, lambda xy, objs: np.zeros(len(xy)))
    sets = robust_pose_sets(OBJS, _cov(0.002, 0.05), 1.0)
    ModelQuery(model, OBJS, 0.0, 2.0, sets).predict(np.zeros((2, 2)))
    assert len(seen) == 1 + len(sets) == 1 + 2 * 3 + 4
    moved = np.array([s[0, :2] for s in seen[1:]])
    assert np.max(np.linalg.norm(moved, axis=1)) == pytest.approx(0.002, rel=1e-9)


def test_a_place_the_ellipses_enclose_is_left_back_along_the_path():
    # Safe at the estimate everywhere; unsafe everywhere once the object may be 2 mm off.
    def mean(xy, objs):
        return np.where(np.abs(objs[0, 0] + 0.1) > 1e-3, 1.0, 0.0) * np.ones(len(xy))

    model = FieldModel(mean, lambda xy, objs: np.full(len(xy), 0.001))
    cfg = SafePlannerConfig(threshold_deg=7.0, pose_margin=2.0)
    planner = SafePlanner(model, (-0.2, 0.2, -0.1, 0.1), HalfPlaneGoal((1.0, 0.0), 0.15), cfg)
    objs = np.array([[-0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
    first = planner.decide([-0.18, 0.0], objs, pose_cov=_cov(0.0))
    assert first.mode == "exploit"
    here = first.target_xy
    second = planner.decide(here, objs, pose_cov=_cov(0.001))
    assert second.mode == "retreat"
    assert "error ellipses" in second.reason
    assert np.linalg.norm(second.target_xy - np.array([-0.18, 0.0])) < np.linalg.norm(
        here - np.array([-0.18, 0.0]))


def test_pocket_retreats_end_in_stuck_after_max_retreat_steps():
    def mean(xy, objs):
        return np.where(np.abs(objs[0, 0] + 0.1) > 1e-3, 1.0, 0.0) * np.ones(len(xy))

    model = FieldModel(mean, lambda xy, objs: np.full(len(xy), 0.001))
    cfg = SafePlannerConfig(threshold_deg=7.0, pose_margin=2.0, max_retreat_steps=2)
    planner = SafePlanner(model, (-0.2, 0.2, -0.1, 0.1), HalfPlaneGoal((1.0, 0.0), 0.15), cfg)
    objs = np.array([[-0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
    ee = np.array([-0.18, 0.0])
    for _ in range(3):  # walk out a path of three steps, with exact poses
        ee = planner.decide(ee, objs, pose_cov=_cov(0.0)).target_xy
    modes = [planner.decide(ee, objs, pose_cov=_cov(0.001)).mode for _ in range(3)]
    assert modes == ["retreat", "retreat", "stuck"]
