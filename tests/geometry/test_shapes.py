"""Object shapes (issue 23): signed distance, pivot, outline and mass properties of the
cylinder, the box and compounds of boxes, against their definitions and brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial import ConvexHull

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box, Compound, Cylinder, Part, Shape
from shape_cases import (
    boundary_samples,
    inside_oracle,
    shapes,
    solid_oracle,
)

planar = arrays(np.float64, (24, 2), elements=st.floats(-0.5, 0.5))
spatial = arrays(np.float64, (24, 3), elements=st.floats(-0.5, 0.7))


def test_every_shape_is_a_shape() -> None:
    for shape in (Cylinder(0.04, 0.2), Box([0.05, 0.03, 0.1]),
                  Compound.l_shape(0.2, 0.15, 0.05, 0.1), Compound.t_shape(0.2, 0.1, 0.04, 0.1)):
        assert isinstance(shape, Shape)


# ------------------------------------------------------------------ footprint distance
@settings(max_examples=150, deadline=None)
@given(shapes())
def test_distance_is_zero_on_the_outline(shape) -> None:
    edge = boundary_samples(shape, 0.005)
    assert np.max(np.abs(shape.distance2d(edge))) <= 1e-12


@settings(max_examples=150, deadline=None)
@given(shapes(), planar)
def test_distance_is_negative_inside_and_positive_outside(shape, points) -> None:
    d = shape.distance2d(points)
    clear = np.abs(d) > 1e-9
    assert np.array_equal((d < 0)[clear], inside_oracle(shape, points)[clear])


@settings(max_examples=150, deadline=None)
@given(shapes(), planar, planar)
def test_distance_is_one_lipschitz(shape, a, b) -> None:
    gap = np.abs(shape.distance2d(a) - shape.distance2d(b))
    assert np.all(gap <= np.hypot(*(a - b).T) + 1e-12)


@settings(max_examples=60, deadline=None)
@given(shapes(), planar)
def test_distance_matches_dense_sampling_of_the_outline(shape, points) -> None:
    spacing = 5e-4
    edge = boundary_samples(shape, spacing)
    brute = np.min(np.hypot(*(points[:, None, :] - edge[None, :, :]).transpose(2, 0, 1)), axis=1)
    d = np.abs(shape.distance2d(points))
    assert np.all(d <= brute + 1e-12)  # no sample is nearer than the true boundary
    assert np.all(brute <= d + spacing)  # and one is within the sampling step of it


# ------------------------------------------------------------------ solid distance
@settings(max_examples=100, deadline=None)
@given(shapes(), spatial)
def test_solid_distance_sign_and_lipschitz(shape, points) -> None:
    d = shape.distance3d(points)
    clear = np.abs(d) > 1e-9
    assert np.array_equal((d < 0)[clear], solid_oracle(shape, points)[clear])
    other = points[::-1]
    gap = np.abs(d - shape.distance3d(other))
    assert np.all(gap <= np.linalg.norm(points - other, axis=1) + 1e-12)


@pytest.mark.parametrize("shape", [Cylinder(0.05, 0.12), Box([0.05, 0.03, 0.04]),
                                   Compound.l_shape(0.12, 0.09, 0.04, 0.06),
                                   Compound.t_shape(0.12, 0.08, 0.03, 0.05)])
def test_solid_distance_matches_dense_sampling_of_the_surface(shape, rng) -> None:
    h = 1.5e-3
    edge = boundary_samples(shape, h)
    zs = np.linspace(0.0, shape.height, int(math.ceil(shape.height / h)) + 1)
    walls = np.concatenate([np.column_stack([edge, np.full(len(edge), z)]) for z in zs])
    lo, hi = np.min(edge, axis=0), np.max(edge, axis=0)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + h, h), np.arange(lo[1], hi[1] + h, h))
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    cap = grid[inside_oracle(shape, grid)]
    faces = np.concatenate([np.column_stack([cap, np.full(len(cap), z)])
                            for z in (0.0, shape.height)])
    surface = np.concatenate([walls, faces])
    points = rng.uniform([-0.15, -0.15, -0.05], [0.15, 0.15, 0.2], size=(40, 3))
    brute = np.min(np.linalg.norm(points[:, None, :] - surface[None, :, :], axis=-1), axis=1)
    d = np.abs(shape.distance3d(points))
    assert np.all(d <= brute + 1e-12)
    assert np.all(brute <= d + 2 * h)


def test_compound_of_two_heights_is_exact_outside() -> None:
    step = Compound([Part(Box([0.05, 0.05, 0.05])), Part(Box([0.05, 0.05, 0.1]), (0.1, 0.0))])
    assert not step.uniform_height and step.height == pytest.approx(0.2)
    # above the low part, beside the tall one: nearest is the low part's top or the tall wall
    d = step.distance3d([[0.0, 0.0, 0.13], [0.02, 0.0, 0.15]])
    assert d == pytest.approx([0.03, min(0.05, 0.03)])
    assert step.distance3d([[0.1, 0.0, 0.15]])[0] < 0


# ------------------------------------------------------------------ pivot
directions = arrays(np.float64, (16, 2), elements=st.floats(-1.0, 1.0)).filter(
    lambda d: np.all(np.hypot(d[:, 0], d[:, 1]) > 1e-3))


@settings(max_examples=150, deadline=None)
@given(shapes(), directions)
def test_pivot_is_on_the_base_outline_and_farthest_along_the_push(shape, d) -> None:
    pivot = shape.pivot(d)
    assert pivot.shape == (16, 3) and np.all(pivot[:, 2] == 0.0)
    # on the boundary of the footprint's convex hull: the base edge it tips about, or the line
    # across a notch (an L pushed along its diagonal tips about the line joining its arms)
    if isinstance(shape, Compound):
        hull = ConvexHull(shape.footprint())
        reach_out = pivot[:, :2] @ hull.equations[:, :2].T + hull.equations[:, 2]
        assert np.max(np.abs(np.max(reach_out, axis=1))) <= 1e-12
    else:  # convex: on the outline itself
        assert np.max(np.abs(shape.distance2d(pivot[:, :2]))) <= 1e-12
    unit = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    reach = np.max(unit @ boundary_samples(shape, 1e-3).T, axis=1)
    # maximal up to the tie tolerance (a relative 1e-9) inside which a face counts as square on
    assert np.all(np.sum(pivot[:, :2] * unit, axis=1) >= reach - 1e-9 * shape.circumradius)


def test_pivot_of_a_cylinder_is_the_rim_point_and_of_a_box_face_its_middle() -> None:
    np.testing.assert_allclose(Cylinder(0.04, 0.2).pivot([[3.0, 4.0]]), [[0.024, 0.032, 0.0]],
                               rtol=1e-15)
    box = Box([0.05, 0.03, 0.1])
    np.testing.assert_array_equal(box.pivot([[1.0, 0.0], [0.0, -2.0], [1.0, 1.0]]),
                                  [[0.05, 0.0, 0.0], [0.0, -0.03, 0.0], [0.05, 0.03, 0.0]])
    assert np.array_equal(box.pivot([[0.0, 0.0]]), np.zeros((1, 3)))  # upright: no pivot
    ell = Compound.l_shape(0.2, 0.2, 0.05, 0.1)
    corners = ell.footprint()[[1, 3]]  # the outer corners of the ends of the two arms
    np.testing.assert_allclose(ell.pivot([[1.0, 1.0]])[0, :2], corners.mean(axis=0), atol=1e-15)


# ------------------------------------------------------------------ outline, sizes
def test_outline_is_the_closed_ccw_footprint() -> None:
    for shape in (Cylinder(0.04, 0.2), Box([0.05, 0.03, 0.1]),
                  Compound.l_shape(0.2, 0.15, 0.05, 0.1)):
        poly, line = shape.footprint(32), shape.outline(32)
        assert np.array_equal(line[:-1], poly) and np.array_equal(line[-1], poly[0])
        x, y = poly[:, 0], poly[:, 1]
        signed = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        exact = shape.area if not isinstance(shape, Cylinder) else 0.5 * 32 * 0.04**2 * math.sin(
            2 * math.pi / 32)
        assert signed == pytest.approx(exact, rel=1e-12)


def test_l_and_t_are_centred_on_their_footprint_with_the_given_sizes() -> None:
    ell = Compound.l_shape(0.2, 0.15, 0.05, 0.1)
    poly = ell.footprint()
    assert len(poly) == 6
    assert np.ptp(poly, axis=0) == pytest.approx([0.2, 0.15])
    assert ell.area == pytest.approx(0.2 * 0.05 + 0.1 * 0.05)
    assert ell.mass_properties(mass=1.0).com == pytest.approx([0.0, 0.0, 0.05], abs=1e-15)
    tee = Compound.t_shape(0.2, 0.1, 0.04, 0.08)
    assert len(tee.footprint()) == 8
    assert np.ptp(tee.footprint(), axis=0) == pytest.approx([0.2, 0.14])
    assert tee.circumradius == pytest.approx(np.max(np.hypot(*tee.footprint().T)))


def test_boxes_side_by_side_make_one_rectangle() -> None:
    pair = Compound([Part(Box([0.05, 0.05, 0.1]), (-0.05, 0.0)),
                     Part(Box([0.05, 0.05, 0.1]), (0.05, 0.0))])
    assert len(pair.footprint()) == 4
    assert pair.distance2d([[0.0, 0.0]])[0] == pytest.approx(-0.05)  # the seam is not an edge
    assert pair.symmetry.kind == "C2"


# ------------------------------------------------------------------ mass properties
def _voxel_mass_properties(shape, density: float, cells: int = 90):
    """Mass, centre of mass and inertia by midpoint integration over a voxel grid."""
    edge = boundary_samples(shape, 1e-3)
    lo = np.array([*np.min(edge, axis=0), 0.0])
    hi = np.array([*np.max(edge, axis=0), shape.height])
    axes = [lo[k] + (np.arange(cells) + 0.5) * (hi[k] - lo[k]) / cells for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    cell = float(np.prod((hi - lo) / cells))
    inside = grid[solid_oracle(shape, grid)]
    mass = density * cell * len(inside)
    com = inside.mean(axis=0)
    r = inside - com
    inertia = density * cell * (np.sum(r * r) * np.eye(3) - r.T @ r)
    return mass, com, inertia


@pytest.mark.parametrize("shape", [Cylinder(0.04, 0.2), Box([0.05, 0.03, 0.1]),
                                   Compound.l_shape(0.2, 0.15, 0.05, 0.1),
                                   Compound.t_shape(0.2, 0.1, 0.04, 0.08),
                                   Compound([Part(Box([0.05, 0.02, 0.03]), (0.01, 0.0), 0.3),
                                             Part(Box([0.02, 0.04, 0.06]),
                                                  (0.01 + 0.07 * math.cos(0.3),
                                                   0.07 * math.sin(0.3)), 0.3)])])
def test_mass_properties_match_voxel_integration(shape) -> None:
    props = shape.mass_properties(density=800.0)
    mass, com, inertia = _voxel_mass_properties(shape, 800.0)
    assert props.mass == pytest.approx(800.0 * shape.volume, rel=1e-12)
    assert props.mass == pytest.approx(mass, rel=0.01)
    voxel = max(shape.circumradius * 2, shape.height) / 90
    assert props.com == pytest.approx(com, abs=0.5 * voxel)
    scale = np.max(np.abs(props.inertia))
    assert np.max(np.abs(props.inertia - inertia)) <= 0.02 * scale
    assert np.allclose(props.inertia, props.inertia.T)
    by_mass = shape.mass_properties(mass=props.mass)
    assert by_mass.inertia == pytest.approx(props.inertia, rel=1e-12)
    moments, axes = props.principal()
    assert axes @ np.diag(moments) @ axes.T == pytest.approx(props.inertia, abs=1e-15)
    assert np.linalg.det(axes) == pytest.approx(1.0)


def test_cylinder_inertia_is_the_bottles() -> None:
    """The same moments :class:`ocgp.sim.ObjectSpec` gives a bottle today."""
    from ocgp.sim import ObjectSpec

    bottle = ObjectSpec.tipping()
    props = Cylinder(bottle.radius, bottle.height).mass_properties(mass=bottle.mass)
    assert props.diagonal == pytest.approx(bottle.inertia, rel=1e-15)


# ------------------------------------------------------------------ validation
@pytest.mark.parametrize(("make", "needle"), [
    (lambda: Cylinder(-0.01, 0.2), "Cylinder.radius must be a finite number > 0 (m); got -0.01"),
    (lambda: Cylinder(0.04, float("nan")), "Cylinder.height must be a finite number > 0 (m); "
                                            "got nan"),
    (lambda: Cylinder("wide", 0.2), "Cylinder.radius must be a finite number > 0 (m); got 'wide'"),
    (lambda: Cylinder(True, 0.2), "Cylinder.radius"),
    (lambda: Box([0.1, 0.2]), "Box.half_extents must be 3 finite numbers > 0"),
    (lambda: Box([0.1, -0.2, 0.1]), "Box.half_extents must be 3 finite numbers > 0 (m, half "
                                    "sizes along x, y, z); got [0.1, -0.2, 0.1]"),
    (lambda: Box("big"), "Box.half_extents"),
    (lambda: Part(Box([0.1, 0.1, 0.1]), (0.0, float("inf"))), "Part.offset must be 2 finite"),
    (lambda: Part(Box([0.1, 0.1, 0.1]), yaw="north"), "Part.yaw must be a finite number (rad); "
                                                      "got 'north'"),
    (lambda: Part(Cylinder(0.1, 0.1)), "Part.box must be a Box"),
    (lambda: Compound([]), "Compound.parts must be a non-empty sequence of Part"),
    (lambda: Compound([Part(Box([0.1, 0.1, 0.1])), Part(Box([0.1, 0.1, 0.1]), (0.1, 0.0))]),
     "Compound.parts overlap"),
    (lambda: Compound([Part(Box([0.1, 0.1, 0.1])), Part(Box([0.1, 0.1, 0.1]), (0.5, 0.0))]),
     "Compound.parts do not form one piece"),
    (lambda: Compound([Part(Box([0.1, 0.1, 0.1])), Part(Box([0.1, 0.1, 0.1]), (0.2, 0.2))]),
     "Compound.parts touch at a single corner"),
    (lambda: Compound([Part(Box([0.15, 0.05, 0.1]), (0.0, 0.1)),
                       Part(Box([0.15, 0.05, 0.1]), (0.0, -0.1)),
                       Part(Box([0.05, 0.05, 0.1]), (0.1, 0.0)),
                       Part(Box([0.05, 0.05, 0.1]), (-0.1, 0.0))]),
     "Compound.parts do not form one piece without holes"),
    (lambda: Compound.l_shape(0.2, 0.04, 0.05, 0.1), "Compound.l_shape width must be below"),
    (lambda: Compound.t_shape(0.2, 0.1, 0.0, 0.1), "Compound.t_shape width must be a finite"),
    (lambda: Cylinder(0.04, 0.2).mass_properties(), "Cylinder.mass_properties needs exactly "
                                                    "one of mass= (kg) or density="),
    (lambda: Box([0.1, 0.1, 0.1]).mass_properties(mass=1.0, density=2.0), "exactly one"),
    (lambda: Box([0.1, 0.1, 0.1]).mass_properties(mass=-1.0), "Box.mass_properties mass must "
                                                              "be a finite number > 0 (kg); "
                                                              "got -1.0"),
    (lambda: Cylinder(0.04, 0.2).footprint(2), "n (points of a circle) must be an integer >= 3"),
    (lambda: Box([0.1, 0.1, 0.1]).distance2d([0.0, 0.0]), "points has shape (2,); expected "
                                                          "(m, 2)"),
    (lambda: Box([0.1, 0.1, 0.1]).distance3d([[0.0, 0.0, float("nan")]]), "points is not "
                                                                          "finite"),
    (lambda: Box([0.1, 0.1, 0.1]).pivot([[1.0, 0.0, 0.0]]), "directions has shape (1, 3)"),
])
def test_bad_input_is_one_line_naming_field_and_value(make, needle) -> None:
    with pytest.raises(InvalidInputError) as err:
        make()
    message = str(err.value)
    assert needle in message and "\n" not in message


def test_shapes_are_values() -> None:
    assert Cylinder(0.04, 0.2) == Cylinder(0.04, 0.2)
    assert Compound.l_shape(0.2, 0.15, 0.05, 0.1) == Compound.l_shape(0.2, 0.15, 0.05, 0.1)
    assert len({Box([0.1, 0.1, 0.1]), Box((0.1, 0.1, 0.1)), Box([0.1, 0.1, 0.2])}) == 2
    with pytest.raises(AttributeError):
        Cylinder(0.04, 0.2).radius = 1.0  # type: ignore[misc]
