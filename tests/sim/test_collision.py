"""Segment-segment distance and the capsule gaps the simulator plans moves with."""

from __future__ import annotations

import numpy as np

from ocgp.sim.collision import capsule_gaps, segment_distance


def _brute(p0, p1, q0, q1, k=201):  # type: ignore[no-untyped-def]
    s = np.linspace(0.0, 1.0, k)
    a = p0 + s[:, None] * (p1 - p0)
    b = q0 + s[:, None] * (q1 - q0)
    return np.min(np.linalg.norm(a[:, None] - b[None], axis=-1))


def test_segment_distance_matches_dense_sampling(rng: np.random.Generator) -> None:
    for _ in range(25):
        p0, p1, q0, q1 = rng.normal(size=(4, 3))
        d = segment_distance(p0, p1, q0, q1)
        assert d <= _brute(p0, p1, q0, q1) + 1e-12
        assert d >= _brute(p0, p1, q0, q1) - 0.03  # the sampling's resolution


def test_segment_distance_of_points_parallel_and_crossing_segments() -> None:
    o = np.zeros(3)
    assert segment_distance(o, o, np.array([3.0, 4.0, 0.0]), np.array([3.0, 4.0, 0.0])) == 5.0
    x = np.array([1.0, 0.0, 0.0])
    assert segment_distance(o, x, o + [0, 1, 0], x + [0, 1, 0]) == 1.0
    assert segment_distance(o - x, o + x, np.array([0, -1, 0.5]), np.array([0, 1, 0.5])) == 0.5


def test_capsule_gaps_measure_from_the_axis_minus_the_reach() -> None:
    bases = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    axes = np.array([[0.0, 0.0, 0.2], [0.2, 0.0, 0.0]])  # upright; lying along +x
    points = np.array([[0.1, 0.0, 0.1], [0.0, 0.0, 0.5], [1.1, 0.3, 0.0]])
    gaps = capsule_gaps(points, bases, axes, np.array([0.2, 0.2]), np.array([0.05, 0.05]))
    np.testing.assert_allclose(gaps[0], [0.05, 0.25, np.hypot(1.1, 0.3) - 0.05])
    np.testing.assert_allclose(gaps[1], [np.hypot(0.9, 0.1) - 0.05, np.hypot(1.0, 0.5) - 0.05,
                                         0.25])  # fmt: skip
