"""Depth and segmentation back-projected to the world: the table top lies at z = 0, a bottle's
points on its surface, and pixels round-trip through ocgp.sim.render.camera_pixels."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ocgp.errors import InvalidInputError, RenderUnavailableError
from ocgp.sim import ObjectSpec, TabletopPushEnv
from ocgp.sim.depth import DepthCamera, back_project, object_points
from ocgp.sim.render import camera_pixels

SCENE = """
<mujoco>
  <visual><global offwidth="320" offheight="240"/></visual>
  <worldbody>
    <camera name="down" pos="0 0 1" xyaxes="1 0 0 0 1 0" fovy="60"/>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="box" pos="0 0 0.05"><geom name="box_geom" type="box" size="0.03 0.02 0.05"/>
    </body>
  </worldbody>
</mujoco>
"""


def _camera_or_skip(model: mujoco.MjModel, height: int, width: int) -> DepthCamera:
    try:
        return DepthCamera(model, height=height, width=width)
    except RenderUnavailableError as exc:
        pytest.skip(f"no OpenGL here: {exc}")


def test_a_box_seen_from_above_has_its_top_face_at_its_height() -> None:
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = _camera_or_skip(model, 240, 320)
    try:
        depth, seg = cam.depth_and_segmentation(data, "down")
        floor, box = cam.object_points(data, "down", np.array([0, 1]))
    finally:
        cam.close()
    assert depth.shape == seg.shape == (240, 320)
    assert np.abs(floor[:, 2]).max() < 1e-4
    assert np.abs(box[:, 2] - 0.10).max() < 1e-4  # right below: only its top face is in view
    assert np.abs(box[:, 0]).max() <= 0.03 and np.abs(box[:, 1]).max() <= 0.02
    # the face's pixels cover its area: 6 cm x 4 cm at 0.9 m with f = 120 / tan(30 deg)
    focal = 120 / np.tan(np.radians(30))
    assert len(box) == pytest.approx(0.06 * 0.04 * (focal / 0.9) ** 2, rel=0.1)


def test_tabletop_points_lie_on_the_table_and_the_bottles() -> None:
    specs = [ObjectSpec.tipping(x=-0.1), ObjectSpec.pushing(x=0.1, y=0.05)]
    env = TabletopPushEnv(objects=specs, seed=0)
    env.reset()
    table = env.model.geom("table").id
    try:
        clouds = object_points(env.model, env.data, "oblique",
                               np.array([table, *env.physics.object_geoms]), 240, 320)
    except RenderUnavailableError as exc:
        pytest.skip(f"no OpenGL here: {exc}")
    assert np.abs(clouds[0][:, 2]).max() < 1e-4
    poses = env.physics.object_poses()
    for spec, pose, cloud in zip(specs, poses, clouds[1:], strict=True):
        assert len(cloud) > 200
        radial = np.hypot(cloud[:, 0] - pose[0], cloud[:, 1] - pose[1])
        on_side = cloud[:, 2] < spec.height - 1e-3
        assert np.abs(radial[on_side] - spec.radius).max() < 1e-3
        assert np.all(radial <= spec.radius + 1e-3)
        assert np.all((cloud[:, 2] > -1e-4) & (cloud[:, 2] < spec.height + 1e-4))
    env.close()


def test_back_projection_inverts_camera_pixels() -> None:
    env = TabletopPushEnv(objects=[ObjectSpec.tipping()], seed=0)
    env.reset()
    model, data = env.model, env.data
    rng = np.random.default_rng(0)
    points = rng.uniform([-0.3, -0.2, 0.0], [0.3, 0.2, 0.3], (50, 3))
    for camera in ("oblique", "top"):
        px = camera_pixels(model, data, camera, points, (240, 320))
        cam = model.camera(camera).id
        rot = data.cam_xmat[cam].reshape(3, 3)
        depth = -((points - data.cam_xpos[cam]) @ rot)[:, 2]
        # camera_pixels gives continuous coordinates; a pixel (row, col) is centred at +0.5
        back = back_project(model, data, camera, px[:, 1] - 0.5, px[:, 0] - 0.5, depth,
                            (240, 320))
        assert np.allclose(back, points, atol=1e-9)
    with pytest.raises(InvalidInputError, match="camera='nope'"):
        back_project(model, data, "nope", np.zeros(1), np.zeros(1), np.ones(1), (240, 320))
    env.close()
