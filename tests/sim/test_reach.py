"""The arm's reach rectangle: the largest all-reachable block of the IK grid around the start."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.geometry import Workspace
from ocgp.sim.reach import _largest_rectangle, reach_grid


def _brute_force(ok: np.ndarray, row: int, col: int) -> int:
    ny, nx = ok.shape
    best = 0
    for r0, r1 in itertools.combinations_with_replacement(range(ny), 2):
        for c0, c1 in itertools.combinations_with_replacement(range(nx), 2):
            if r0 <= row <= r1 and c0 <= col <= c1 and ok[r0 : r1 + 1, c0 : c1 + 1].all():
                best = max(best, (r1 - r0 + 1) * (c1 - c0 + 1))
    return best


@settings(max_examples=60, deadline=None)
@given(
    st.integers(2, 6), st.integers(2, 7), st.integers(0, 2**31 - 1), st.floats(0.5, 0.95)
)
def test_largest_rectangle_is_all_true_holds_the_start_and_is_largest(
    ny: int, nx: int, seed: int, density: float
) -> None:
    rng = np.random.default_rng(seed)
    ok = rng.random((ny, nx)) < density
    row, col = int(rng.integers(ny)), int(rng.integers(nx))
    ok[row, col] = True
    r0, r1, c0, c1 = _largest_rectangle(ok, row, col)
    assert ok[r0 : r1 + 1, c0 : c1 + 1].all()
    assert r0 <= row <= r1 and c0 <= col <= c1
    assert (r1 - r0 + 1) * (c1 - c0 + 1) == _brute_force(ok, row, col)


def test_reach_grid_of_the_planning_workspace() -> None:
    ws = Workspace(-0.30, 0.30, -0.20, 0.20)
    reach = reach_grid(ws, np.array([-0.25, 0.0]), 0.12, 0.012)
    rect = reach.rectangle
    assert rect is not None
    assert ws.x_min <= rect.x_min <= -0.25 <= rect.x_max <= ws.x_max
    assert rect.x_max >= 0.22  # the goal region of the planning scenes is in reach
    assert reach.reachable.mean() > 0.8
    assert not reach.reachable.all()  # the far corners are out of reach
    assert "Panda arm reaches" in reach.note
    # Cached per geometry: the same object again.
    assert reach_grid(ws, np.array([-0.25, 0.0]), 0.12, 0.012) is reach
