"""The planning grid (8-neighbour edges, corner cutting, local search) and segment sampling."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError
from ocgp.planning import PlanningGrid, Workspace
from ocgp.planning.grid import sample_segments, segment_max


def test_grid_covers_workspace_and_respects_budget():
    ws = Workspace(-0.25, 0.25, 0.0, 0.6)
    grid = PlanningGrid(ws, 0.01, 800)
    assert grid.n <= 800
    assert grid.points.min(axis=0) == pytest.approx([-0.25, 0.0])
    assert grid.points.max(axis=0) == pytest.approx([0.25, 0.6])
    assert grid.resolution >= 0.01
    fine = PlanningGrid(ws, 0.05, 10_000)
    assert (fine.nx, fine.ny) == (11, 13)


def test_grid_edges_are_the_8_neighbourhood():
    grid = PlanningGrid(Workspace(0.0, 0.3, 0.0, 0.2), 0.1, 100)  # 4 x 3 nodes
    nx, ny = grid.nx, grid.ny
    expected = (nx - 1) * ny + nx * (ny - 1) + 2 * (nx - 1) * (ny - 1)
    assert len(grid.edge_a) == expected
    pairs = {tuple(sorted(p)) for p in zip(grid.edge_a, grid.edge_b, strict=True)}
    assert len(pairs) == expected  # each edge once
    d = np.abs(grid.points[grid.edge_a] - grid.points[grid.edge_b])
    assert np.all(d <= np.array([grid.dx, grid.dy]) + 1e-12)
    diag = grid.corner_a >= 0
    # The corners of a diagonal edge are the two other cells of its square.
    for a, b, ca, cb in zip(
        grid.edge_a[diag], grid.edge_b[diag], grid.corner_a[diag], grid.corner_b[diag], strict=True
    ):
        square = {tuple(grid.points[i]) for i in (a, b, ca, cb)}
        assert len(square) == 4


def test_edge_mask_forbids_corner_cutting():
    grid = PlanningGrid(Workspace(0.0, 0.1, 0.0, 0.1), 0.1, 100)  # 2 x 2 nodes
    ok = np.array([True, False, False, True])  # only the diagonal's ends are usable
    mask = grid.edge_mask(ok)
    assert not mask.any()
    assert grid.edge_mask(np.ones(4, dtype=bool)).all()


def test_cells_within_matches_brute_force(rng):
    grid = PlanningGrid(Workspace(-0.2, 0.2, 0.0, 0.4), 0.02, 2000)
    for _ in range(20):
        xy = rng.uniform([-0.25, -0.05], [0.25, 0.45])
        r = rng.uniform(0.0, 0.06)
        got = set(grid.cells_within(xy, r).tolist())
        want = set(np.flatnonzero(np.linalg.norm(grid.points - xy, axis=1) <= r).tolist())
        assert got == want


@settings(max_examples=60, deadline=None)
@given(
    start=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
    ends=st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=5),
    spacing=st.floats(0.001, 0.5),
)
def test_sample_segments_cover_each_segment(start, ends, spacing):
    start = np.array(start)
    ends = np.array(ends)
    pts, off = sample_segments(start, ends, spacing)
    assert off[0] == 0 and off[-1] == len(pts)
    for k, end in enumerate(ends):
        seg = pts[off[k] : off[k + 1]]
        assert len(seg) >= 1
        assert seg[-1] == pytest.approx(end)
        chain = np.vstack([start, seg])
        assert np.all(np.linalg.norm(np.diff(chain, axis=0), axis=1) <= spacing + 1e-9)
        # Every sample lies on the segment.
        d = end - start
        if np.linalg.norm(d) > 1e-12:
            cross = d[0] * (seg[:, 1] - start[1]) - d[1] * (seg[:, 0] - start[0])
            assert np.allclose(cross, 0.0, atol=1e-9)
    values = np.arange(len(pts), dtype=float)
    assert segment_max(values, off).tolist() == [off[k + 1] - 1 for k in range(len(ends))]


def test_edge_index_finds_every_edge_by_its_node_pair():
    grid = PlanningGrid(Workspace(0.0, 0.3, 0.0, 0.2), 0.1, 100)
    assert len(grid.edge_index) == len(grid.edge_a)
    for i, (a, b) in enumerate(zip(grid.edge_a, grid.edge_b, strict=True)):
        assert grid.edge_index[(int(min(a, b)), int(max(a, b)))] == i


def test_grid_needs_four_points():
    with pytest.raises(InvalidInputError, match="max_points must be >= 4; got 3"):
        PlanningGrid(Workspace(0.0, 0.3, 0.0, 0.2), 0.1, 3)
