"""Objects of other shapes than a cylinder (``ObjectSpec.shape``): their derived quantities,
and a box and an L in a real MuJoCo scene: their mass properties, standing still, pushed,
tipped. Cylinders keep their own code path bit for bit."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box, Compound, Cylinder, shape_to_dict
from ocgp.sim import ObjectSpec, SceneConfig, TabletopPhysics
from ocgp.sim.env import TabletopPushEnv


def _full_inertia(model: mujoco.MjModel, body: int) -> np.ndarray:
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.body_iquat[body])
    rot = rot.reshape(3, 3)
    return rot @ np.diag(model.body_inertia[body]) @ rot.T


def _physics(spec: ObjectSpec, **scene: object) -> TabletopPhysics:
    physics = TabletopPhysics(SceneConfig(objects=(spec,), **scene))  # type: ignore[arg-type]
    physics.reset(np.array([-0.15, 0.0]))
    return physics


def _push(physics: TabletopPhysics, to_x: float) -> None:
    start = physics.ee_xy
    steps = int(math.ceil((to_x - start[0]) / 0.01))
    for k in range(1, steps + 1):
        physics.move_ee(np.array([min(start[0] + 0.01 * k, to_x), start[1]]))


# ------------------------------------------------------------------ the spec
def test_a_shape_sets_radius_and_height_and_a_cylinder_is_stored_as_none() -> None:
    box = ObjectSpec.box((0.03, 0.02, 0.1), mass=0.4, friction=0.5)
    assert box.shape == Box((0.03, 0.02, 0.1)) and box.name == "box"
    assert box.height == pytest.approx(0.2) and box.com_height == pytest.approx(0.1)
    assert box.radius == pytest.approx(math.hypot(0.03, 0.02))
    assert box.circumradius == box.radius and box.body_shape is box.shape
    lshape = ObjectSpec.lshape(0.12, 0.1, 0.04, 0.1, com_height=0.03)
    assert isinstance(lshape.shape, Compound) and lshape.com_height == 0.03
    assert lshape.radius == pytest.approx(lshape.shape.circumradius)
    cylinder = ObjectSpec(shape=Cylinder(0.05, 0.3), com_height=0.1)
    assert cylinder == ObjectSpec(radius=0.05, height=0.3, com_height=0.1)
    assert cylinder.shape is None and cylinder.body_shape == Cylinder(0.05, 0.3)
    from_dict = ObjectSpec(shape={"kind": "box", "half_extents": [0.03, 0.02, 0.1]},
                           com_height=0.1)
    assert from_dict.shape == box.shape
    moved = box.replace(x=0.1, yaw=0.3)
    assert moved.shape == box.shape and moved.radius == box.radius


def test_a_bad_shape_is_one_line_naming_the_field() -> None:
    with pytest.raises(InvalidInputError, match=r"^ObjectSpec\.shape must be None, a Cyl"):
        ObjectSpec(shape="box")
    with pytest.raises(InvalidInputError, match=r"^ObjectSpec\.shape\.half_extents must be"):
        ObjectSpec(shape={"kind": "box", "half_extents": [0.03, -0.02, 0.1]})
    with pytest.raises(InvalidInputError, match=r"com_height must lie inside the body"):
        ObjectSpec.box((0.03, 0.03, 0.05), com_height=0.12)


def test_the_support_distance_turns_with_the_yaw_and_sets_tipping() -> None:
    box = ObjectSpec.box((0.03, 0.02, 0.1), friction=0.2)
    assert box.support_distance((1.0, 0.0)) == pytest.approx(0.03)
    assert box.support_distance((0.0, -2.0)) == pytest.approx(0.02)
    assert box.at(0.0, 0.0, math.pi / 2).support_distance((1.0, 0.0)) == pytest.approx(0.02)
    assert box.support_distance() == pytest.approx(0.02)  # the least over directions
    diagonal = box.support_distance((1.0, 1.0))
    assert diagonal == pytest.approx((0.03 + 0.02) / math.sqrt(2.0))
    assert box.critical_angle == pytest.approx(math.atan2(0.02, 0.1))
    assert box.critical_angle_along((1.0, 0.0)) == pytest.approx(math.atan2(0.03, 0.1))
    # friction 0.2 lies between 0.02 / 0.12 and 0.03 / 0.12: tips along y, slides along x
    assert box.tips_at(0.12, (0.0, 1.0)) and not box.tips_at(0.12, (1.0, 0.0))
    with pytest.raises(InvalidInputError, match="direction must be a non-zero"):
        box.support_distance((0.0, 0.0))
    # an L's least support is the distance to the nearest edge of its convex hull
    lshape = ObjectSpec.lshape(0.12, 0.1, 0.04, 0.1)
    hull = lshape.body_shape.footprint()
    angles = np.linspace(-math.pi, math.pi, 20001)
    support = np.max(np.cos(angles)[:, None] * hull[:, 0] + np.sin(angles)[:, None] * hull[:, 1],
                     axis=1)
    assert lshape.support_distance() == pytest.approx(float(np.min(support)), abs=1e-6)


def test_the_cylinder_quantities_keep_their_formulas_bit_for_bit() -> None:
    spec = ObjectSpec.tipping()
    r, h, m = spec.radius, spec.height, spec.mass
    ixx = m * (3.0 * r**2 + h**2) / 12.0
    assert spec.inertia == (ixx, ixx, 0.5 * m * r**2)
    assert spec.critical_angle == math.atan2(r, spec.com_height)
    assert spec.support_distance((0.3, 1.0)) == r and spec.circumradius == r
    assert spec.tips_at(0.12, (0.0, 1.0)) == (spec.friction > r / 0.12)
    assert "shape" not in SceneConfig(objects=(spec,)).summary()["objects"][0]


def test_the_scene_summary_holds_a_shape_as_plain_data() -> None:
    box = ObjectSpec.box((0.03, 0.02, 0.1))
    [entry] = SceneConfig(objects=(box,)).summary()["objects"]
    assert entry["shape"] == shape_to_dict(box.shape) and entry["mass"] == box.mass


def test_overlap_checks_use_the_circumradius() -> None:
    box = ObjectSpec.box((0.05, 0.05, 0.1))  # circumradius 0.0707, half width 0.05
    with pytest.raises(InvalidInputError, match=r"objects\[1\].*overlaps objects\[0\]"):
        SceneConfig(objects=(box, ObjectSpec.tipping(x=0.1)))
    SceneConfig(objects=(box, ObjectSpec.tipping(x=0.115)))
    env = TabletopPushEnv(objects=[box], seed=0)
    with pytest.raises(InvalidInputError, match="puts the end effector inside objects"):
        env.reset(options={"ee_xy": (-0.075, 0.0)})


# ------------------------------------------------------------------ in MuJoCo
@pytest.mark.parametrize("spec", [ObjectSpec.box((0.04, 0.025, 0.08), mass=0.7, yaw=0.4),
                                  ObjectSpec.lshape(mass=0.3, com_height=0.035)],
                         ids=["box", "lshape"])
def test_mass_and_inertia_in_mujoco_are_the_shapes(spec: ObjectSpec) -> None:
    physics = TabletopPhysics(SceneConfig(objects=(spec,)))
    model, body = physics.model, int(physics._obj_body[0])
    uniform = spec.body_shape.mass_properties(mass=spec.mass)
    assert model.body_mass[body] == pytest.approx(spec.mass, rel=1e-12)
    np.testing.assert_allclose(model.body_ipos[body], [*uniform.com[:2], spec.com_height],
                               atol=1e-12)
    np.testing.assert_allclose(_full_inertia(model, body), uniform.inertia, rtol=0,
                               atol=1e-9 * float(np.max(uniform.inertia)))
    n_parts = len(spec.shape.parts) if isinstance(spec.shape, Compound) else 1
    assert len(physics._solid_geom) == n_parts
    assert all(model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX for g in physics._solid_geom)


@pytest.mark.parametrize("spec", [ObjectSpec.box((0.04, 0.025, 0.08), x=0.05, yaw=0.4),
                                  ObjectSpec.lshape(x=0.05, yaw=-0.3)], ids=["box", "lshape"])
def test_a_shape_stands_still_where_it_was_placed(spec: ObjectSpec) -> None:
    physics = _physics(spec)
    before = physics.object_poses()[0]
    for _ in range(3):
        physics.move_ee(np.array([-0.15, 0.05]))
        physics.move_ee(np.array([-0.15, 0.0]))
    after = physics.object_poses()[0]
    np.testing.assert_allclose(after[:2], [spec.x, spec.y], atol=1e-4)
    np.testing.assert_allclose(after, before, atol=1e-4)  # contacts settle by ~3e-5 m
    assert physics.tip_angles()[0] < math.radians(0.1) and physics.at_rest()


@pytest.mark.parametrize("spec", [ObjectSpec.box((0.03, 0.04, 0.04), friction=0.2, x=0.05),
                                  ObjectSpec.lshape(friction=0.2, x=0.05, yaw=0.5)],
                         ids=["box", "lshape"])
def test_a_low_push_moves_a_shape(spec: ObjectSpec) -> None:
    physics = _physics(spec, ee_height=0.03)
    assert not spec.tips_at(0.03, (1.0, 0.0))
    _push(physics, 0.05)
    pose = physics.object_poses()[0]
    assert pose[0] > spec.x + 0.02  # pushed along
    assert physics.tip_angles()[0] < math.radians(5.0)  # slid, not tipped
    ee_contacts, _ = physics.contacts()
    assert ee_contacts[0]


def test_a_tall_box_pushed_high_tips() -> None:
    spec = ObjectSpec.box((0.03, 0.03, 0.12), friction=0.9, com_height=0.08, x=0.05)
    assert spec.tips_at(0.12, (1.0, 0.0))
    physics = _physics(spec)
    _push(physics, 0.03)
    assert physics.tip_angles()[0] > math.radians(5.0)
    assert physics.object_poses()[0][0] == pytest.approx(spec.x, abs=0.03)  # about its edge


def test_a_lying_compound_gets_rolling_friction_on_every_part() -> None:
    physics = _physics(ObjectSpec.lshape(x=0.05))
    physics.set_lying(np.array([True]))
    model = physics.model
    assert np.all(model.geom_condim[physics._solid_geom] == 6)
    physics.set_lying(np.array([False]))
    assert np.all(model.geom_condim[physics._solid_geom] == 4)
    geoms, owners = physics.solid_geoms
    assert [model.geom(int(g)).name for g in geoms] == ["obj0_geom_part0", "obj0_geom_part1"]
    assert owners.tolist() == [0, 0] and physics.object_geoms.tolist() == [int(geoms[0])]


def test_a_box_and_an_l_in_the_environment_step_and_are_observed() -> None:
    specs = [ObjectSpec.box((0.03, 0.03, 0.1), friction=0.2, x=0.0),
             ObjectSpec.lshape(x=0.0, y=0.15, friction=0.2)]
    env = TabletopPushEnv(objects=specs, seed=0, ee_height=0.05, obs_noise_std=0.0)
    env.reset(options={"ee_xy": (-0.1, 0.0)})
    start = env.physics.object_poses()[:, :2].copy()
    for _ in range(20):
        obs, _, _, _, info = env.step([0.008, 0.0])
    moved = np.hypot(*(obs["object_poses"][:, :2] - start).T)
    assert moved[0] > 0.03 and moved[1] < 1e-3  # the box pushed along, the L untouched
    assert not info["fallen"].any()
    with pytest.raises(InvalidInputError, match=r"place_object\(0.*overlaps objects\[1\]"):
        env.place_object(0, 0.0, 0.09, 0.0)  # centres 0.06 apart; circumradii sum 0.124


@pytest.mark.parametrize("yaw", [0.0, math.pi / 2], ids=["long-way", "narrow-way"])
def test_the_support_distance_along_the_push_predicts_tip_or_slide(yaw: float) -> None:
    # friction 0.2 lies between 0.015 / 0.12 and 0.04 / 0.12: a push along x at 0.12 m slides
    # the box lying the long way (lever 0.04 m) and tips it turned (lever 0.015 m)
    spec = ObjectSpec.box((0.04, 0.015, 0.1), friction=0.2, com_height=0.05, x=0.05, yaw=yaw)
    physics = _physics(spec)
    front = spec.x - spec.support_distance((1.0, 0.0)) - 0.012
    for k in range(1, 30):
        physics.move_ee(np.array([front + 0.002 * k, 0.0]))
    tipped = physics.tip_angles()[0] > math.radians(20.0)
    assert tipped == spec.tips_at(0.12, (1.0, 0.0)) == (yaw != 0.0)
    if not tipped:
        assert physics.object_poses()[0][0] > spec.x + 0.03  # slid along instead
