"""The tidy-up of a row of shapes: centres pushed closer than their circumcircles by the probe
are spread apart first, so that the simulator accepts the new spots."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.experiments.open_loop.multi import PLACE_GAP, spread_apart

centre = st.tuples(st.floats(-0.1, 0.1), st.floats(-0.1, 0.1))


@settings(max_examples=50, deadline=None)
@given(points=st.lists(centre, min_size=2, max_size=4),
       radii=st.lists(st.floats(0.03, 0.07), min_size=4, max_size=4))
def test_every_two_circumcircles_end_apart(points, radii):
    xy, r = np.array(points), np.array(radii[: len(points)])
    out = spread_apart(xy, r)
    for i in range(len(out)):
        for j in range(i + 1, len(out)):
            assert np.hypot(*(out[j] - out[i])) >= r[i] + r[j] + PLACE_GAP - 1e-9


def test_centres_already_apart_are_kept_and_a_pair_moves_along_its_line():
    xy = np.array([[0.0, 0.0], [0.0, 0.2]])
    np.testing.assert_array_equal(spread_apart(xy, np.array([0.05, 0.05])), xy)
    out = spread_apart(np.array([[0.0, 0.0], [0.0, 0.08]]), np.array([0.05, 0.05]))
    np.testing.assert_allclose(out[:, 0], 0.0)
    np.testing.assert_allclose(out.mean(axis=0), [0.0, 0.04])  # symmetric about the middle
    assert np.hypot(*(out[1] - out[0])) >= 0.1 + PLACE_GAP


def test_shape_gap_widens_the_row():
    from ocgp.experiments.open_loop.multi import MultiObjectConfig, multi_scene

    def ys(gap: float) -> np.ndarray:
        cfg = MultiObjectConfig(shapes=("box", "lshape", "box"), shape_gap=gap)
        return np.array([s.y for s in multi_scene(cfg).specs])

    narrow, wide = ys(0.03), ys(0.06)
    assert np.ptp(wide) - np.ptp(narrow) > 0.05  # two gaps, each 3 cm wider (within jitter)
    np.testing.assert_array_equal(ys(0.03), ys(0.03))
