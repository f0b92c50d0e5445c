"""Occlusion by ray casts: a hand-built scene (a box hides a cylinder, then moves away) and the
real tabletop (a bottle behind another from the oblique camera)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.sim import ObjectSpec, TabletopPushEnv
from ocgp.sim.panda import ARM_PREFIX
from ocgp.sim.visibility import object_sample_points, ray_hits, visible_objects

SCENE = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <camera name="eye" pos="0 -1 0.3" xyaxes="1 0 0 0 0.2 1"/>
    <body name="a" pos="0.25 0 0.1"><geom name="a_geom" type="cylinder" size="0.04 0.1"/></body>
    <body name="b" pos="-0.25 0 0.1"><geom name="b_geom" type="cylinder" size="0.04 0.1"/>
      <geom name="b_cap" type="cylinder" size="0.02 0.01" pos="0 0 0.11"/></body>
    <body name="wall" mocap="true" pos="-0.125 -0.5 0.15">
      <geom name="wall_geom" type="box" size="0.1 0.01 0.15"/></body>
  </worldbody>
</mujoco>
"""


def _scene() -> tuple[mujoco.MjModel, mujoco.MjData, np.ndarray]:
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, np.array([model.geom("a_geom").id, model.geom("b_geom").id])


def test_a_box_hides_a_cylinder_until_it_moves_away() -> None:
    model, data, geoms = _scene()
    assert visible_objects(model, data, "eye", geoms).tolist() == [True, False]
    data.mocap_pos[0] = [-0.25, -0.5, 1.5]  # lift the wall out of the way
    mujoco.mj_forward(model, data)
    assert visible_objects(model, data, "eye", geoms).tolist() == [True, True]
    # Partly hidden: the wall halfway along the line of sight, its edge just past the line
    # to b's axis, hides b's middle column of rays and one side column: 3 of 9 reach it.
    data.mocap_pos[0] = [-0.125 + 0.007 - 0.1, -0.5, 0.15]
    mujoco.mj_forward(model, data)
    assert visible_objects(model, data, "eye", geoms, min_fraction=0.3).tolist() == [True, True]
    assert visible_objects(model, data, "eye", geoms, min_fraction=0.4).tolist() == [True, False]


def test_another_object_hides_one_behind_it() -> None:
    model, data, geoms = _scene()
    data.mocap_pos[0] = [0, 0, 5.0]
    model.body_pos[model.body("a").id] = [-0.25 * 0.6, -0.4, 0.1]  # between eye and b
    mujoco.mj_forward(model, data)
    assert visible_objects(model, data, "eye", geoms).tolist() == [True, False]


def test_sample_points_lie_inside_the_geom() -> None:
    model, data, geoms = _scene()
    origin = data.cam_xpos[0]
    for g in geoms:
        pts = object_sample_points(model, data, origin, int(g))
        local = (pts - data.geom_xpos[g]) @ data.geom_xmat[g].reshape(3, 3)
        r, h = model.geom_size[g][:2]
        assert np.all(np.hypot(local[:, 0], local[:, 1]) < r)
        assert np.all(np.abs(local[:, 2]) < h)


def test_bad_input_is_one_line() -> None:
    model, data, geoms = _scene()
    with pytest.raises(InvalidInputError, match="camera='nope'"):
        visible_objects(model, data, "nope", geoms)
    with pytest.raises(InvalidInputError, match="object_geoms"):
        visible_objects(model, data, "eye", np.array([99]))
    with pytest.raises(InvalidInputError, match="type mjGEOM_PLANE"):
        visible_objects(model, data, "eye", np.array([model.geom("floor").id]))
    with pytest.raises(InvalidInputError, match="min_fraction"):
        visible_objects(model, data, "eye", geoms, min_fraction=0.0)


def test_on_the_tabletop_a_bottle_behind_another_is_hidden_from_the_oblique_camera() -> None:
    front = ObjectSpec.pushing(x=0.0, y=-0.05, height=0.26, name="front")
    back = ObjectSpec.pushing(x=0.0, y=0.05, height=0.16, name="back")
    env = TabletopPushEnv(objects=[front, back], seed=0)
    env.reset()
    model, data, geoms = env.model, env.data, env.physics.object_geoms
    cam = data.cam_xpos[model.camera("oblique").id]
    direction = np.array([0.0, -0.05, 0]) - cam
    direction[2] = 0.0
    direction /= np.linalg.norm(direction)
    behind = np.array([0.0, -0.05]) + 0.10 * direction[:2]
    env.place_object(1, *behind)
    assert visible_objects(model, data, "oblique", geoms).tolist() == [True, False]
    assert visible_objects(model, data, "top", geoms).tolist() == [True, True]
    env.place_object(0, behind[0] + 0.15, behind[1] - 0.1)  # step aside
    assert visible_objects(model, data, "oblique", geoms).tolist() == [True, True]
    env.close()


def test_on_the_tabletop_the_panda_arm_blocks_rays_to_a_bottle_behind_its_tool() -> None:
    env = TabletopPushEnv(objects=[ObjectSpec.pushing(x=0.1, y=0.05)], seed=0, robot="panda")
    env.reset()
    model, data, geoms = env.model, env.data, env.physics.object_geoms
    cam = data.cam_xpos[model.camera("oblique").id].copy()
    sight = np.array([0.1, 0.05]) - cam[:2]
    sight /= np.linalg.norm(sight)
    env.place_ee(*(np.array([0.1, 0.05]) - 0.12 * sight))  # the tool on the line of sight
    points = object_sample_points(model, data, cam, int(geoms[0]))
    hit, _ = ray_hits(model, data, cam, points)
    bottle = model.geom_bodyid[geoms[0]]
    blocked = model.geom_bodyid[hit] != bottle
    assert 1 <= blocked.sum() <= 6  # the rod and the hand hide part of the bottle, not all
    assert all(model.body(int(b)).name.startswith(ARM_PREFIX)
               for b in model.geom_bodyid[hit[blocked]])  # the arm's links, rod included
    assert not visible_objects(model, data, "oblique", geoms, min_fraction=1.0)[0]
    assert visible_objects(model, data, "oblique", geoms)[0]
    env.place_ee(-0.2, -0.1)  # out of the way
    assert visible_objects(model, data, "oblique", geoms, min_fraction=1.0)[0]
    env.close()
