"""Symmetry groups of the shapes and the reduction of object-frame inputs to the fundamental
domain: invariant under the group, idempotent, the cylinder's equal to the axisymmetric
feature map of today's models, and each shape's group the right one."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box, Compound, Cylinder, Part, Symmetry, features, wrap_angle
from shape_cases import boxes, l_shapes, shapes, t_shapes

coordinate = st.floats(-1.0, 1.0, allow_nan=False, allow_subnormal=False)
angle = st.floats(-10.0, 10.0, allow_nan=False)
planar_inputs = arrays(np.float64, (8, 2), elements=coordinate)
heading_inputs = st.tuples(planar_inputs, arrays(np.float64, (8, 1), elements=angle)).map(
    lambda pair: np.concatenate(pair, axis=1))
kinds = st.sampled_from(["axial", "C2", "C4", "none"])


def quarter_turns(points: np.ndarray, k: int) -> np.ndarray:
    """``points`` (x, y[, yaw]) turned by ``k`` quarter turns, exactly (swaps and signs)."""
    out = points.copy()
    x, y = points[:, 0], points[:, 1]
    out[:, 0], out[:, 1] = [(x, y), (-y, x), (-x, -y), (y, -x)][k % 4]
    if points.shape[1] == 3:
        out[:, 2] = points[:, 2] + k * 0.5 * math.pi
    return out


def angle_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.remainder(a - b + math.pi, 2 * math.pi) - math.pi)


@settings(max_examples=200, deadline=None)
@given(kinds, st.one_of(planar_inputs, heading_inputs))
def test_reduction_is_idempotent(kind, inputs) -> None:
    group = Symmetry(kind)
    once = group.reduce(inputs)
    assert np.array_equal(group.reduce(once), once)


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(["C2", "C4"]), st.one_of(planar_inputs, heading_inputs),
       st.integers(0, 3))
def test_discrete_reduction_is_invariant_under_the_group(kind, inputs, k) -> None:
    group = Symmetry(kind)
    if kind == "C2":
        k = 2 * (k % 2)
    turned = group.reduce(quarter_turns(inputs, k))
    plain = group.reduce(inputs)
    assert np.array_equal(turned[:, :2], plain[:, :2])  # exact: quarter turns are exact
    if inputs.shape[1] == 3:
        assert np.all(angle_gap(turned[:, 2], plain[:, 2]) <= 1e-12)


@settings(max_examples=200, deadline=None)
@given(heading_inputs, st.floats(-math.pi, math.pi))
def test_axial_reduction_is_invariant_under_any_rotation(inputs, turn) -> None:
    c, s = math.cos(turn), math.sin(turn)
    turned = inputs.copy()
    turned[:, 0] = c * inputs[:, 0] - s * inputs[:, 1]
    turned[:, 1] = s * inputs[:, 0] + c * inputs[:, 1]
    turned[:, 2] += turn
    group = Symmetry("axial")
    a, b = group.reduce(turned), group.reduce(inputs)
    assert np.allclose(a[:, :2], b[:, :2], rtol=0, atol=1e-12)
    far = np.hypot(inputs[:, 0], inputs[:, 1]) > 1e-6  # the heading of the axis is undefined
    assert np.all(angle_gap(a[far, 2], b[far, 2]) <= 1e-9)


@settings(max_examples=200, deadline=None)
@given(kinds, heading_inputs)
def test_reduction_lands_in_the_fundamental_domain_of_the_same_orbit(kind, inputs) -> None:
    group = Symmetry(kind)
    out = group.reduce(inputs)
    x, y = out[:, 0], out[:, 1]
    radius = np.hypot(inputs[:, 0], inputs[:, 1])
    assert np.allclose(np.hypot(x, y), radius, rtol=1e-15, atol=0)  # a rotation of the input
    nonzero = radius > 0
    if kind == "axial":
        assert np.all(y == 0.0) and np.all(x >= 0.0)
    elif kind == "C4":
        assert np.all(((x > 0) & (-x < y) & (y <= x))[nonzero])
    elif kind == "C2":
        assert np.all(((x > 0) | ((x == 0) & (y >= 0)))[nonzero])
    else:
        assert np.array_equal(out, inputs)
    if kind != "none":
        assert np.all((out[:, 2] >= -math.pi) & (out[:, 2] < math.pi))
        # the heading turned with the point: the same angle between heading and position
        moved = nonzero & (radius > 1e-6)
        before = inputs[moved, 2] - np.arctan2(inputs[moved, 1], inputs[moved, 0])
        after = out[moved, 2] - np.arctan2(y[moved], x[moved])
        assert np.all(angle_gap(before, after) <= 1e-9)


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, (8, 3), elements=coordinate))
def test_cylinder_reduction_is_todays_axisymmetric_radial_feature(position) -> None:
    poses = np.concatenate([position, np.tile([0.0, 0.0, 0.0, 1.0], (8, 1))], axis=1)
    radial = features(poses, "axisymmetric")[:, 0]
    reduced = Cylinder(0.04, 0.2).symmetry.reduce(position[:, :2])
    assert np.array_equal(reduced[:, 0], radial) and np.all(reduced[:, 1] == 0.0)


# ------------------------------------------------------------------ each shape's group
@settings(max_examples=100, deadline=None)
@given(shapes(), planar_inputs)
def test_each_shape_is_unchanged_by_its_group(shape, points) -> None:
    """The detected group is a symmetry: the distance is the same at every image of a point
    (so features reduced by it lose nothing)."""
    group = shape.symmetry
    turns = [0.3, 1.7, -2.9] if group.kind == "axial" else [
        k * 0.5 * math.pi for k in range(4) if group.contains(k * 0.5 * math.pi)]
    d = shape.distance2d(points)
    for turn in turns:
        c, s = math.cos(turn), math.sin(turn)
        images = points @ np.array([[c, -s], [s, c]]).T
        assert np.allclose(shape.distance2d(images), d, rtol=0, atol=1e-12)
    assert np.allclose(shape.distance2d(group.reduce(points)), d, rtol=0, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(st.one_of(boxes(), l_shapes(), t_shapes()))
def test_no_shape_claims_a_larger_group(shape) -> None:
    """A quarter turn (or, for a rectangle or an L, a half turn) outside the group changes the
    footprint: the group is not larger than it says."""
    hx, hy = np.ptp(shape.footprint(), axis=0) / 2
    assume(not math.isclose(hx, hy, rel_tol=1e-6) or shape.symmetry.kind != "C4")
    edge = np.concatenate([shape.footprint(), 0.5 * (shape.footprint()
                                                     + np.roll(shape.footprint(), -1, axis=0))])
    for k in (1, 2):
        turn = k * 0.5 * math.pi
        if shape.symmetry.contains(turn):
            continue
        images = edge @ np.array([[math.cos(turn), -math.sin(turn)],
                                  [math.sin(turn), math.cos(turn)]]).T
        assert np.max(np.abs(shape.distance2d(images))) > 1e-9


def test_the_groups_of_the_shapes() -> None:
    assert Cylinder(0.04, 0.2).symmetry.kind == "axial"
    assert Box([0.05, 0.03, 0.1]).symmetry.kind == "C2"
    assert Box([0.05, 0.05, 0.1]).symmetry.kind == "C4"
    assert Compound.l_shape(0.2, 0.2, 0.05, 0.1).symmetry.kind == "none"
    assert Compound.t_shape(0.2, 0.1, 0.05, 0.1).symmetry.kind == "none"
    plus = Compound([Part(Box([0.1, 0.02, 0.05])), Part(Box([0.02, 0.04, 0.05]), (0.0, 0.06)),
                     Part(Box([0.02, 0.04, 0.05]), (0.0, -0.06))])
    assert plus.symmetry.kind == "C4"
    two_heights = Compound([Part(Box([0.1, 0.02, 0.05])),
                            Part(Box([0.02, 0.04, 0.06]), (0.0, 0.06)),
                            Part(Box([0.02, 0.04, 0.06]), (0.0, -0.06))])
    assert two_heights.symmetry.kind == "none"  # not an extrusion: no group claimed
    square_of_two = Compound([Part(Box([0.05, 0.025, 0.1]), (0.0, 0.025)),
                              Part(Box([0.05, 0.025, 0.1]), (0.0, -0.025))])
    assert square_of_two.symmetry.kind == "C4"
    assert [Symmetry(k).order for k in ("axial", "C2", "C4", "none")] == [None, 2, 4, 1]


def test_wrap_angle_keeps_inside_values_and_wraps_the_rest() -> None:
    inside = np.array([-math.pi, -1.0, 0.0, 3.0])
    assert np.array_equal(wrap_angle(inside), inside)
    assert wrap_angle(np.array([math.pi, 7.0]))[0] == pytest.approx(-math.pi)
    assert wrap_angle(7.0) == pytest.approx(7.0 - 2 * math.pi)


@pytest.mark.parametrize(("make", "needle"), [
    (lambda: Symmetry("C3"), "Symmetry.kind must be one of ['axial', 'C2', 'C4', 'none']; "
                             "got 'C3'"),
    (lambda: Symmetry("C2").reduce([1.0, 2.0, 3.0, 4.0]), "inputs has shape (4,)"),
    (lambda: Symmetry("C4").reduce([[1.0, float("nan")]]), "inputs is not finite"),
    (lambda: Symmetry("axial").reduce("north"), "inputs is not numeric"),
])
def test_bad_symmetry_input_is_one_line(make, needle) -> None:
    with pytest.raises(InvalidInputError) as err:
        make()
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_reduction_copies_and_keeps_the_shape(rng) -> None:
    """The reduction keeps the (m, 2) / (m, 3) shape and copies: the input is not changed."""
    inputs = rng.normal(size=(5, 3))
    kept = inputs.copy()
    for kind in ("axial", "C2", "C4", "none"):
        out = Symmetry(kind).reduce(inputs)
        assert out.shape == (5, 3) and out is not inputs
    assert np.array_equal(inputs, kept)


def test_at_the_origin_only_the_heading_is_reduced() -> None:
    origin = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, -0.5], [0.0, 0.0, 1.0]])
    assert Symmetry("C2").reduce(origin)[:, 2] == pytest.approx([3.0 - math.pi, -0.5, 1.0])
    assert Symmetry("C4").reduce(origin)[:, 2] == pytest.approx(
        [3.0 - math.pi, -0.5, 1.0 - 0.5 * math.pi])
    assert np.array_equal(Symmetry("axial").reduce(origin)[:, 2], np.zeros(3))
    assert np.array_equal(Symmetry("C4").reduce(origin)[:, :2], np.zeros((3, 2)))


cuts = st.tuples(st.floats(-1.0, 1.0, allow_nan=False, allow_subnormal=False),
                 st.floats(-1.0, 1.0, allow_nan=False, allow_subnormal=False)).filter(
    lambda c: math.hypot(*c) > 1e-3)


@settings(max_examples=200, deadline=None)
@given(cuts, st.one_of(planar_inputs, heading_inputs))
def test_a_c2_cut_reduces_into_its_half_plane_idempotently_and_invariantly(cut, inputs) -> None:
    group = Symmetry("C2", cut=cut)
    out = group.reduce(inputs)
    once_more = group.reduce(out)
    assert np.array_equal(once_more, out)
    turned = group.reduce(quarter_turns(inputs, 2))
    assert np.array_equal(turned[:, :2], out[:, :2])
    cx, cy = cut
    cross = cx * out[:, 1] - cy * out[:, 0]
    along = cx * out[:, 0] + cy * out[:, 1]
    nonzero = np.hypot(inputs[:, 0], inputs[:, 1]) > 0
    assert np.all(((cross < 0) | ((cross == 0) & (along >= 0)))[nonzero])
    # each point is itself or its half turn
    same = np.all(out[:, :2] == inputs[:, :2], axis=1)
    flipped = np.all(out[:, :2] == -inputs[:, :2], axis=1)
    assert np.all(same | flipped)


@settings(max_examples=100, deadline=None)
@given(st.one_of(planar_inputs, heading_inputs))
def test_the_default_c2_cut_is_the_half_plane_x_positive_bit_for_bit(inputs) -> None:
    assert np.array_equal(Symmetry("C2").reduce(inputs),
                          Symmetry("C2", cut=(0.0, 1.0)).reduce(inputs))


@pytest.mark.parametrize("half", [(0.04, 0.03), (0.03, 0.05), (0.06, 0.02)])
def test_a_rectangle_cuts_through_its_corners_and_splits_no_face(half) -> None:
    """Points along each face (just off it, corners excluded) all stay or all flip: the
    domain holds two whole adjacent faces, and their half turns the other two."""
    hx, hy = half
    box = Box([hx, hy, 0.08])
    assert box.symmetry == Symmetry("C2", cut=(hx, hy))
    t = np.linspace(-0.95, 0.95, 41)[:, None]
    faces = {"+x": np.hstack([np.full_like(t, hx + 0.01), t * hy]),
             "-x": np.hstack([np.full_like(t, -hx - 0.01), t * hy]),
             "+y": np.hstack([t * hx, np.full_like(t, hy + 0.01)]),
             "-y": np.hstack([t * hx, np.full_like(t, -hy - 0.01)])}
    kept = {}
    for name, points in faces.items():
        same = np.all(box.symmetry.reduce(points) == points, axis=1)
        assert same.all() or not same.any(), name
        kept[name] = bool(same.all())
    assert kept == {"+x": True, "-y": True, "-x": False, "+y": False}
    # the default half plane x > 0 splits both y faces at their middle
    default = Symmetry("C2").reduce(faces["+y"])
    assert 0 < np.all(default == faces["+y"], axis=1).sum() < len(t)


@pytest.mark.parametrize(("make", "needle"), [
    (lambda: Symmetry("C4", cut=(1.0, 1.0)), "Symmetry.cut is for C2 only"),
    (lambda: Symmetry("C2", cut=(0.0, 0.0)), "Symmetry.cut must be a finite, non-zero"),
    (lambda: Symmetry("C2", cut=(float("inf"), 1.0)), "Symmetry.cut must be a finite"),
    (lambda: Symmetry("C2", cut="north"), "Symmetry.cut must be a direction (x, y)"),
])
def test_a_bad_cut_is_one_line(make, needle) -> None:
    with pytest.raises(InvalidInputError) as err:
        make()
    assert needle in str(err.value) and "\n" not in str(err.value)
