"""Pose errors: applying them to poses, and the points of an error ellipse (robust bounds)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.geometry.pose_error import PLANAR_AXES, ellipse_errors, perturb_poses
from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply, rotation_angle

AXES = list(PLANAR_AXES)


def _random_cov(rng: np.random.Generator, n: int) -> np.ndarray:
    scales = np.array([3e-3, 3e-3, 1e-4, 1e-2, 1e-2, 5e-2])
    a = rng.normal(size=(n, 6, 6)) * scales[None, :, None]
    return np.einsum("nij,nkj->nik", a, a)


def test_perturb_poses_moves_position_and_rotates_in_the_world_frame():
    pose = np.array([0.1, -0.2, 0.05, *quat_from_axis_angle(np.array([0.0, 0.0, 1.0]),
                                                           np.array(0.3))])
    err = np.array([0.01, 0.0, -0.002, 0.0, 0.0, 0.2])
    out = perturb_poses(pose, err)
    assert out[:3] == pytest.approx([0.11, -0.2, 0.048])
    expected = quat_multiply(quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.array(0.2)),
                             pose[3:])
    assert out[3:] == pytest.approx(expected)
    assert perturb_poses(pose, np.zeros(6)) == pytest.approx(pose)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_perturb_poses_broadcasts_as_one_pose_at_a_time(seed):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(4, 4))
    poses = np.concatenate([rng.normal(size=(4, 3)), q / np.linalg.norm(q, axis=1)[:, None]], 1)
    errors = rng.normal(size=(3, 1, 6)) * 0.05
    many = perturb_poses(poses[None], errors)
    assert many.shape == (3, 4, 7)
    for s in range(3):
        for i in range(4):
            one = perturb_poses(poses[i], errors[s, 0])
            assert many[s, i] == pytest.approx(one, abs=1e-14)
            assert rotation_angle(poses[i, 3:], one[3:]) == pytest.approx(
                np.linalg.norm(errors[s, 0, 3:]), abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.5, 3.0), st.integers(1, 4))
def test_ellipse_points_lie_on_the_margin_sigma_ellipse_of_the_planar_marginal(seed, margin, n):
    cov = _random_cov(np.random.default_rng(seed), n)
    errors = ellipse_errors(cov, margin)
    assert errors.shape == (2 * 3 + 4, n, 6)
    others = [k for k in range(6) if k not in AXES]
    assert np.all(errors[..., others] == 0.0)
    marginal = cov[:, AXES][:, :, AXES]
    inv = np.linalg.inv(marginal)
    e = errors[..., AXES]
    mahal = np.sqrt(np.einsum("sni,nij,snj->sn", e, inv, e))
    assert mahal == pytest.approx(np.full(mahal.shape, margin), rel=1e-6)
    # The points come in opposite pairs: the ellipse is symmetric about the estimate.
    assert errors[:3] == pytest.approx(-errors[3:6])


def test_ellipse_points_do_not_depend_on_the_units():
    cov = _random_cov(np.random.default_rng(3), 2)
    errors = ellipse_errors(cov, 2.0)
    to_mm = np.diag([1e3, 1e3, 1e3, 1.0, 1.0, 1.0])
    in_mm = ellipse_errors(to_mm @ cov @ to_mm, 2.0)
    assert in_mm @ np.linalg.inv(to_mm) == pytest.approx(errors, rel=1e-6, abs=1e-12)


def test_exact_poses_get_no_points_and_an_exact_axis_gets_no_spread():
    assert ellipse_errors(np.zeros((3, 6, 6)), 2.0).shape == (0, 3, 6)
    cov = np.zeros((2, 6, 6))
    cov[0, 0, 0] = cov[0, 1, 1] = 1e-5  # object 0: x, y only; object 1: exact
    errors = ellipse_errors(cov, 2.0)
    assert np.all(errors[:, 1] == 0.0)
    assert np.all(errors[..., 5] == 0.0)
    radius = np.hypot(errors[:, 0, 0], errors[:, 0, 1])
    nonzero = radius[radius > 0]
    assert nonzero == pytest.approx(np.full(nonzero.size, 2.0 * np.sqrt(1e-5)))
    assert nonzero.size == 8  # four axis points and four diagonals
