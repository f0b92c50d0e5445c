"""Shapes as MuJoCo bodies: the mass, centre of mass and inertia MuJoCo computes from the
geoms equal the shapes' own mass properties, an explicit inertial is taken as given, and
MuJoCo's distance from a small sphere to the body is the shape's signed distance."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box, Compound, Cylinder, MassProperties, Part
from ocgp.sim.shape_geoms import add_shape_geoms, set_inertial

SHAPES = {
    "cylinder": Cylinder(0.04, 0.2),
    "box": Box([0.05, 0.03, 0.08]),
    "square": Box([0.04, 0.04, 0.06]),
    "lshape": Compound.l_shape(0.2, 0.15, 0.05, 0.1),
    "tshape": Compound.t_shape(0.2, 0.1, 0.04, 0.08),
    "turned": Compound([Part(Box([0.05, 0.02, 0.03]), (0.01, 0.0), 0.3),
                        Part(Box([0.02, 0.04, 0.06]),
                             (0.01 + 0.07 * math.cos(0.3), 0.07 * math.sin(0.3)), 0.3)]),
}


def _body_model(shape, *, density=None, mass=None, explicit=None, probe=None):
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="obj", pos=[0.3, -0.2, 0.0],
                                   quat=[math.cos(0.35), 0.0, 0.0, math.sin(0.35)])
    body.add_freejoint(name="obj_free")
    add_shape_geoms(body, shape, name="obj_geom", density=density, mass=mass, friction=0.5)
    if explicit is not None:
        set_inertial(body, explicit)
    if probe is not None:
        ball = spec.worldbody.add_body(name="probe", pos=list(probe))
        ball.add_geom(name="probe_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                      size=[0.005, 0.0, 0.0])
    return spec.compile()


def _full_inertia(model, body: int) -> np.ndarray:
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.body_iquat[body])
    rot = rot.reshape(3, 3)
    return rot @ np.diag(model.body_inertia[body]) @ rot.T


@pytest.mark.parametrize("kind", sorted(SHAPES))
def test_mujoco_mass_properties_equal_the_shapes(kind) -> None:
    shape = SHAPES[kind]
    props = shape.mass_properties(density=700.0)
    model = _body_model(shape, density=700.0)
    assert model.body_mass[1] == pytest.approx(props.mass, rel=1e-12)
    np.testing.assert_allclose(model.body_ipos[1], props.com, rtol=0, atol=1e-12)
    scale = float(np.max(np.abs(props.inertia)))
    np.testing.assert_allclose(_full_inertia(model, 1), props.inertia, rtol=0,
                               atol=1e-10 * scale)
    by_mass = _body_model(shape, mass=props.mass)
    assert by_mass.body_mass[1] == pytest.approx(props.mass, rel=1e-12)


@pytest.mark.parametrize("kind", ["cylinder", "turned"])
def test_an_explicit_inertial_is_taken_as_given(kind) -> None:
    shape = SHAPES[kind]
    uniform = shape.mass_properties(mass=0.5)
    # a bottle-like body: the mass lower than the geometry's centre
    low = MassProperties(0.5, uniform.com * np.array([1.0, 1.0, 0.5]), uniform.inertia)
    model = _body_model(shape, mass=2.0, explicit=low)
    assert model.body_mass[1] == pytest.approx(0.5, rel=1e-12)
    np.testing.assert_allclose(model.body_ipos[1], low.com, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_full_inertia(model, 1), low.inertia, rtol=0,
                               atol=1e-10 * float(np.max(low.inertia)))


@pytest.mark.parametrize("kind", sorted(SHAPES))
def test_mujoco_distance_to_a_sphere_is_the_shapes_distance(kind, rng) -> None:
    """Spheres around the body: MuJoCo's geom distance (nearest over the body's geoms) is the
    shape's 3-D signed distance of the sphere's centre minus its radius."""
    shape = SHAPES[kind]
    pose_xy, yaw = np.array([0.3, -0.2]), 0.7
    c, s = math.cos(yaw), math.sin(yaw)
    checked = 0
    while checked < 4:
        local = np.array([*rng.uniform(-0.2, 0.2, 2), rng.uniform(-0.05, 0.3)])
        if shape.distance3d(local[None])[0] < 0.01:  # MuJoCo's distance is for separate geoms
            continue
        checked += 1
        world = np.array([pose_xy[0] + c * local[0] - s * local[1],
                          pose_xy[1] + s * local[0] + c * local[1], local[2]])
        model = _body_model(shape, density=700.0, probe=world)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        probe = model.geom("probe_geom").id
        gaps = [mujoco.mj_geomDistance(model, data, g, probe, 1.0, None)
                for g in range(model.ngeom) if model.geom_bodyid[g] == 1]
        assert min(gaps) == pytest.approx(shape.distance3d(local[None])[0] - 0.005, abs=1e-6)


def test_geoms_are_named_and_bad_input_is_one_line() -> None:
    model = _body_model(SHAPES["lshape"], density=700.0)
    assert [model.geom(i).name for i in range(model.ngeom)] == ["obj_geom_part0",
                                                               "obj_geom_part1"]
    assert model.geom_friction[0] == pytest.approx([0.5, 0.5 * SHAPES["lshape"].circumradius
                                                    / 3, 1e-4])
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="obj")
    for kwargs, needle in (({}, "exactly one of mass="),
                           ({"density": 700.0, "friction": -1.0}, "friction must be a finite")):
        with pytest.raises(InvalidInputError, match=needle) as err:
            add_shape_geoms(body, SHAPES["box"], name="g", **kwargs)
        assert "\n" not in str(err.value)
    with pytest.raises(InvalidInputError, match="shape must be a Cylinder, Box or Compound"):
        add_shape_geoms(body, "box", name="g", density=1.0)  # type: ignore[arg-type]
