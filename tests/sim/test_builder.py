"""The MuJoCo model composed from the packaged table asset and a SceneConfig's bottles and EE."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from ocgp.sim import ObjectSpec, SceneConfig, build_mjcf, build_model, build_spec
from ocgp.sim.builder import object_colour


def _five() -> SceneConfig:
    specs = [
        ObjectSpec.tipping(x=-0.16, y=0.05),
        ObjectSpec.pushing(x=-0.08, y=-0.05, yaw=0.4),
        ObjectSpec(radius=0.035, height=0.22, mass=0.8, com_height=0.07, friction=0.5, x=0.0),
        ObjectSpec.tipping(x=0.08, y=0.05, mass=0.7),
        ObjectSpec.pushing(x=0.16, y=-0.05),
    ]
    return SceneConfig(objects=specs)


def test_five_bottle_scene_has_the_bodies_geoms_and_actuators_it_should() -> None:
    scene = _five()
    model = build_model(scene)
    # world, the end effector, five bottles; the world's floor, table, slab, 4 legs, 4 strips,
    # the EE's sphere and rod, and a cylinder and a visual cap per bottle.
    assert model.nbody == 1 + 1 + 5
    assert model.ngeom == 11 + 2 + 2 * 5
    assert (model.njnt, model.nq, model.nv, model.nu) == (2 + 5, 2 + 7 * 5, 2 + 6 * 5, 2)
    assert [model.camera(i).name for i in range(model.ncam)] == ["top", "oblique", "behind",
                                                                  "side"]
    assert model.opt.timestep == scene.timestep
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    colliding = [model.geom(i).name for i in range(model.ngeom) if model.geom_contype[i]]
    assert colliding == ["table", "ee_geom"] + [f"obj{i}_geom" for i in range(5)]


def test_bottles_carry_their_spec_mass_com_inertia_size_friction_and_pose() -> None:
    scene = _five()
    model = build_model(scene)
    for i, spec in enumerate(scene.objects):
        body, geom = model.body(f"obj{i}"), model.geom(f"obj{i}_geom")
        assert model.body_mass[body.id] == pytest.approx(spec.mass, rel=1e-9)
        np.testing.assert_allclose(model.body_ipos[body.id], [0.0, 0.0, spec.com_height])
        np.testing.assert_allclose(model.body_inertia[body.id], spec.inertia, rtol=1e-8)
        np.testing.assert_allclose(model.geom_size[geom.id][:2], [spec.radius, spec.height / 2])
        np.testing.assert_allclose(
            model.geom_friction[geom.id], [spec.friction, spec.friction * spec.radius / 3, 1e-4]
        )
        assert model.geom_condim[geom.id] == 4
        np.testing.assert_allclose(model.body_pos[body.id], [spec.x, spec.y, 0.0])
        yaw = 2.0 * math.atan2(model.body_quat[body.id][3], model.body_quat[body.id][0])
        assert yaw == pytest.approx(spec.yaw, abs=1e-8)
        np.testing.assert_allclose(model.geom_rgba[geom.id][:3], object_colour(i))
        assert model.jnt_type[model.joint(f"obj{i}_free").id] == mujoco.mjtJoint.mjJNT_FREE
    # The table's friction is 0, so a bottle-table contact uses the bottle's value.
    assert np.all(model.geom_friction[model.geom("table").id] == 0.0)


def test_end_effector_is_limited_to_the_workspace_and_critically_damped() -> None:
    scene = SceneConfig(workspace=(-0.3, 0.32, -0.2, 0.22), ee_kp=2000.0, ee_force_limit=15.0)
    model = build_model(scene)
    ws = scene.workspace
    assert tuple(model.jnt_range[model.joint("ee_x").id]) == (ws.x_min, ws.x_max)
    assert tuple(model.jnt_range[model.joint("ee_y").id]) == (ws.y_min, ws.y_max)
    assert model.body_mass[model.body("ee").id] == scene.ee_mass == 0.2
    ee_geom = model.geom("ee_geom").id
    assert model.geom_priority[ee_geom] == 1 and model.geom_size[ee_geom][0] == scene.ee_radius
    assert model.geom_friction[ee_geom][0] == scene.ee_friction
    for name, (low, high) in (("act_x", (ws.x_min, ws.x_max)), ("act_y", (ws.y_min, ws.y_max))):
        act = model.actuator(name).id
        assert model.actuator_gainprm[act][0] == scene.ee_kp
        np.testing.assert_allclose(
            model.actuator_biasprm[act][:3], [0.0, -scene.ee_kp, -scene.ee_kv], rtol=1e-8
        )
        assert tuple(model.actuator_forcerange[act]) == (-15.0, 15.0)
        assert tuple(model.actuator_ctrlrange[act]) == (low, high)
    assert model.actuator_forcelimited.all()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.xpos[model.body("ee").id][2] == pytest.approx(scene.ee_height)


def test_table_and_cameras_follow_the_workspace() -> None:
    scene = SceneConfig(objects=[], workspace=(0.0, 0.6, -0.1, 0.3), table_margin=0.05)
    model = build_model(scene)
    table = model.geom("table").id
    np.testing.assert_allclose(model.geom_pos[table], [0.3, 0.1, 0.0])
    np.testing.assert_allclose(model.geom_size[table][:2], [0.35, 0.25])
    np.testing.assert_allclose(model.cam_pos[model.camera("top").id][:2], [0.3, 0.1])
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for name in ("oblique", "behind"):  # both look at the workspace centre
        cam = model.camera(name).id
        forward = -data.cam_xmat[cam].reshape(3, 3)[:, 2]
        to_centre = np.array([0.3, 0.1, 0.05]) - data.cam_xpos[cam]
        assert forward @ to_centre / np.linalg.norm(to_centre) > 0.999
    side = model.camera("side").id  # looks behind the centre, where an arm would stand
    forward = -data.cam_xmat[side].reshape(3, 3)[:, 2]
    span = 0.3  # the workspace's larger half-extent
    to_target = np.array([0.3 - 0.6 * span, 0.1, 0.2]) - data.cam_xpos[side]
    assert forward @ to_target / np.linalg.norm(to_target) > 0.999
    assert data.cam_xpos[side][2] > data.cam_xpos[model.camera("behind").id][2]


def test_numbers_are_rounded_as_the_original_mjcf_text_had_them() -> None:
    """The recorded runs were made with values written to 9 significant digits."""
    spec = ObjectSpec.tipping(mass=0.123456789123)
    model = build_model(SceneConfig(objects=[spec]))
    assert model.body_mass[model.body("obj0").id] == 0.123456789


def test_spec_and_xml_describe_the_same_scene() -> None:
    scene = _five()
    spec = build_spec(scene)
    assert isinstance(spec, mujoco.MjSpec) and spec.body("obj4") is not None
    xml = build_mjcf(scene)
    assert 'name="obj4"' in xml and "table_leg3" in xml
    again = mujoco.MjModel.from_xml_string(xml)
    assert again.nbody == 7 and again.body_mass[again.body("obj2").id] == pytest.approx(0.8)
