"""Push geometry in the object's frame: contacts against the shapes' own distances, strokes,
offset ranges, the end effector's path round the object."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box, Compound, Cylinder
from ocgp.geometry.pushes import (
    PushGeometry,
    check_pushes,
    densify,
    path_length,
    push_paths,
    straight_clear,
    to_object,
    to_world,
)

EE = 0.012
SHAPES = {
    "box": Box((0.04, 0.03, 0.08)),
    "cylinder": Cylinder(0.04, 0.2),
    "lshape": Compound.l_shape(0.10, 0.08, 0.04, 0.16),
}


@pytest.fixture(scope="module")
def geometries() -> dict[str, PushGeometry]:
    return {name: PushGeometry(shape, EE) for name, shape in SHAPES.items()}


def test_a_push_through_a_box_face_meets_it_at_the_face(geometries) -> None:
    g = geometries["box"]
    pushes = np.array([[0.0, 0.0, 0.03], [0.0, 0.01, 0.03], [math.pi / 2, 0.0, 0.02],
                       [math.pi, 0.02, 0.01]])
    t = g.contact_distance(pushes)
    np.testing.assert_allclose(t, [-0.052, -0.052, -0.042, -0.052], atol=1e-6)
    points, normals = g.contact(pushes)
    np.testing.assert_allclose(points, [[-0.04, 0.0], [-0.04, 0.01], [0.0, -0.03],
                                        [0.04, -0.02]], atol=1e-6)
    np.testing.assert_allclose(normals, [[1, 0], [1, 0], [0, 1], [-1, 0]], atol=1e-6)
    start, touch, end = g.stroke(pushes)
    np.testing.assert_allclose(touch - start, 0.02 * np.column_stack(
        [np.cos(pushes[:, 0]), np.sin(pushes[:, 0])]), atol=1e-9)
    np.testing.assert_allclose(np.hypot(*(end - touch).T), pushes[:, 2], atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(angle=st.floats(-math.pi, math.pi), u=st.floats(-1.0, 1.0),
       name=st.sampled_from(["box", "cylinder"]))
def test_the_disc_touches_the_footprint_at_contact_and_not_before(geometries, angle, u,
                                                                   name) -> None:
    """On convex footprints the table's contacts are continuous, and interpolated within
    1.5 mm; the L's concave corner is the known exception below."""
    _touches_at_contact_and_not_before(geometries, angle, u, name)


@pytest.mark.xfail(strict=True, reason=(
    "known defect: the contact table is interpolated bilinearly across the L's concave "
    "corner, where the first contact jumps from one arm to the other, so a push aimed there "
    "touches about 4 mm off (the fix: exact contacts in the cells whose corners jump)"))
@pytest.mark.parametrize(("angle", "u"), [(-1.5, 0.1875), (-1.5, 0.125)])
def test_an_l_shape_s_concave_corner_is_interpolated_across(geometries, angle, u) -> None:
    _touches_at_contact_and_not_before(geometries, angle, u, "lshape")


def _touches_at_contact_and_not_before(geometries, angle, u, name) -> None:
    g = geometries[name]
    lo, hi = g.offset_range([angle])
    push = np.array([[angle, float(lo[0] + 0.5 * (u + 1) * (hi[0] - lo[0])), 0.02]])
    start, touch, _ = g.stroke(push)
    shape = SHAPES[name]
    assert shape.distance2d(touch)[0] == pytest.approx(EE, abs=1.5e-3)
    d = np.array([math.cos(angle), math.sin(angle)])
    before = start + np.linspace(0.0, 0.017, 12)[:, None] * d
    assert np.all(shape.distance2d(before) > EE - 1e-4)
    point, normal = g.contact(push)
    assert shape.distance2d(point)[0] == pytest.approx(0.0, abs=1.5e-3)
    assert float(normal[0] @ d) > 0.0  # the inward normal faces along the push


def test_offsets_span_the_footprint_across_the_direction(geometries) -> None:
    g = geometries["box"]
    lo, hi = g.offset_range([0.0, math.pi / 2])
    np.testing.assert_allclose(hi, [0.8 * 0.03, 0.8 * 0.04], atol=1e-9)
    np.testing.assert_allclose(lo, -hi, atol=1e-9)
    clipped = g.clip([[7.0, 1.0, 1.0]], (0.005, 0.04))
    assert -math.pi <= clipped[0, 0] < math.pi
    assert clipped[0, 2] == 0.04
    assert clipped[0, 1] == pytest.approx(g.offset_range([clipped[0, 0]])[1][0])


def test_world_and_object_frames_are_inverse() -> None:
    rng = np.random.default_rng(0)
    states = np.column_stack([rng.uniform(-1, 1, (20, 2)), rng.uniform(-4, 4, 20)])
    points = rng.normal(size=(20, 2))
    np.testing.assert_allclose(to_object(states, to_world(states, points)), points, atol=1e-12)


def test_the_path_goes_round_the_object_clear_of_it(geometries) -> None:
    g = geometries["lshape"]
    rng = np.random.default_rng(1)
    m = 30
    states = np.column_stack([rng.uniform(-0.1, 0.1, (m, 2)), rng.uniform(-3, 3, m)])
    angles = rng.uniform(-math.pi, math.pi, m)
    lo, hi = g.offset_range(angles)
    pushes = np.column_stack([angles, 0.5 * (lo + hi), np.full(m, 0.03)])
    ee = states[:, :2] + 0.2 * np.column_stack([np.cos(angles + 2), np.sin(angles + 2)])
    paths = push_paths(g, ee, states, pushes)
    assert paths.shape == (m, 14, 2)
    for i in range(m):
        approach = densify(paths[i, :-2], 0.002)
        local = to_object(np.repeat(states[i:i + 1], len(approach), 0), approach)
        assert np.all(SHAPES["lshape"].distance2d(local) > EE), i
    np.testing.assert_allclose(paths[:, 0], ee)
    start, _, end = g.stroke(pushes)
    np.testing.assert_allclose(paths[:, -2], to_world(states, start), atol=1e-12)
    np.testing.assert_allclose(paths[:, -1], to_world(states, end), atol=1e-12)


def test_densify_keeps_every_piece_short() -> None:
    pts = densify([[0, 0], [0.1, 0], [0.1, 0], [0.1, 0.05]], 0.02)
    assert np.all(np.hypot(*np.diff(pts, axis=0).T) <= 0.02 + 1e-12)
    np.testing.assert_allclose(pts[-1], [0.1, 0.05])
    assert len(pts) == 1 + 5 + 3


def test_bad_pushes_are_one_line() -> None:
    with pytest.raises(InvalidInputError, match=r"pushes has shape \(2, 2\); expected"):
        check_pushes(np.zeros((2, 2)))
    with pytest.raises(InvalidInputError, match="standoff must be a positive length"):
        PushGeometry(SHAPES["box"], EE, standoff=-1.0)


def test_the_longer_way_round_turns_the_other_way(geometries) -> None:
    g = geometries["box"]
    state = np.zeros((1, 3))
    ee = np.array([[0.0, -0.1]])  # below the box; the push starts on its left
    push = np.array([[0.0, 0.0, 0.02]])
    short = push_paths(g, ee, state, push)[0]
    other = push_paths(g, ee, state, push, longer=True)[0]
    np.testing.assert_allclose(short[[0, -2, -1]], other[[0, -2, -1]])
    assert np.all(short[1:-3, 1] < 0.0)  # clockwise below the box
    assert np.any(other[1:-3, 1] > 0.05)  # anticlockwise, over the top
    for path in (short, other):
        local = densify(path[:-2], 0.002)
        assert np.all(SHAPES["box"].distance2d(local) > EE)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(SHAPES)), st.floats(-math.pi, math.pi), st.floats(-1.0, 1.0),
       st.floats(-math.pi, math.pi), st.floats(0.0, 0.2), st.floats(0.0, 0.02))
def test_a_shortcut_path_keeps_its_clearance_or_goes_round(geometries, name, angle, u,
                                                           ee_angle, ee_dist,
                                                           clearance) -> None:
    g = geometries[name]
    state = np.array([[0.02, -0.01, 0.4]])
    lo, hi = g.offset_range(np.array([angle]))
    push = np.array([[angle, float(lo[0] + 0.5 * (u + 1) * (hi[0] - lo[0])), 0.03]])
    r = SHAPES[name].circumradius + EE + 0.005 + ee_dist
    ee = state[:, :2] + r * np.array([[math.cos(ee_angle), math.sin(ee_angle)]])
    plain = push_paths(g, ee, state, push)[0]
    short = push_paths(g, ee, state, push, shortcut=clearance)[0]
    assert short.shape == plain.shape
    np.testing.assert_allclose(short[[0, -3, -2, -1]], plain[[0, -3, -2, -1]])
    start = to_world(state, g.stroke(push)[0])
    if straight_clear(g, ee, state, start, clearance)[0]:
        # straight: every arc point on the segment, the disc that far clear of the footprint
        pts = densify(short[:-2], 0.0005)
        local = to_object(np.repeat(state, len(pts), 0), pts)
        assert np.all(SHAPES[name].distance2d(local) - EE >= clearance - 2e-3)
        assert path_length(short[None, :-2])[0] <= path_length(plain[None, :-2])[0] + 1e-9
    else:
        np.testing.assert_allclose(short, plain)


def test_behind_the_object_the_shortcut_is_straight_and_short(geometries) -> None:
    g = geometries["box"]
    state = np.zeros((1, 3))
    push = np.array([[0.0, 0.0, 0.03]])  # along +x through the middle
    start = to_world(state, g.stroke(push)[0])
    ee = start + np.array([[-0.01, 0.01]])  # just behind the stroke's start, a little aside
    assert straight_clear(g, ee, state, start, 0.005)[0]
    path = push_paths(g, ee, state, push, shortcut=0.005)[0]
    np.testing.assert_allclose(path_length(path[None, :-2])[0], math.hypot(0.01, 0.01))
    round_ = push_paths(g, ee, state, push)[0]  # out to the reach circle and back in
    assert path_length(round_[None, :-2])[0] > path_length(path[None, :-2])[0]
    # across the box is never straight
    far = np.array([[0.1, 0.0]])
    assert not straight_clear(g, far, state, start, 0.0)[0]
    with pytest.raises(InvalidInputError, match="clearance must be a length"):
        straight_clear(g, far, state, start, -0.01)


def test_path_length_of_polylines() -> None:
    paths = np.array([[[0.0, 0.0], [3.0, 4.0], [3.0, 4.0], [3.0, 5.0]],
                      [[1.0, 1.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]])
    np.testing.assert_allclose(path_length(paths), [6.0, 0.0])
