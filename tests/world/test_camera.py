"""The camera estimator: cylinder fits on synthetic partial views (no GL), and on the real
tabletop's rendered depth (positions within a few mm, a tipped bottle's tilt)."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError, RenderUnavailableError
from ocgp.geometry import tip_angle, yaw_of
from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply, rotate
from ocgp.sim import ObjectSpec, TabletopPushEnv
from ocgp.world.camera import YAW_VAR, CameraEstimator, fit_cylinder
from ocgp.world.perception import Perception, PerceptionConfig


def _tilted(tilt_deg: float, towards: float, yaw: float) -> np.ndarray:
    spin = np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)])
    axis = np.array([-math.sin(towards), math.cos(towards), 0.0])
    return quat_multiply(quat_from_axis_angle(axis, np.array(math.radians(tilt_deg))), spin)


def _visible_surface(base: np.ndarray, q: np.ndarray, r: float, h: float, eye: np.ndarray,
                     rng: np.random.Generator, noise: float = 3e-4) -> np.ndarray:
    """Points of the side and the top cap that face ``eye`` (a one-sided view)."""
    phi = rng.uniform(-math.pi, math.pi, 4000)
    t = rng.uniform(0, h, 4000)
    side = np.stack([r * np.cos(phi), r * np.sin(phi), t], axis=1)
    normal_side = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
    rho = r * np.sqrt(rng.uniform(0, 1, 1500))
    psi = rng.uniform(-math.pi, math.pi, 1500)
    cap = np.stack([rho * np.cos(psi), rho * np.sin(psi), np.full(1500, h)], axis=1)
    local = np.concatenate([side, cap])
    normals = np.concatenate([normal_side, np.tile([0.0, 0.0, 1.0], (1500, 1))])
    world = base + rotate(np.tile(q, (len(local), 1)), local)
    wn = rotate(np.tile(q, (len(local), 1)), normals)
    facing = np.einsum("ij,ij->i", wn, eye - world) > 0
    return world[facing] + rng.normal(0, noise, (int(facing.sum()), 3))


@settings(max_examples=25, deadline=None)
@given(x=st.floats(-0.2, 0.2), y=st.floats(-0.15, 0.15), tilt=st.floats(0.0, 30.0),
       towards=st.floats(-math.pi, math.pi), yaw=st.floats(-3.0, 3.0),
       r=st.floats(0.03, 0.05), h=st.floats(0.16, 0.26))
def test_a_one_sided_view_gives_the_pose_within_a_millimetre(
        x: float, y: float, tilt: float, towards: float, yaw: float, r: float, h: float) -> None:
    rng = np.random.default_rng(0)
    q = _tilted(tilt, towards, yaw)
    base = np.array([x, y, 0.0])
    eye = np.array([-0.135, -0.855, 0.655])  # the oblique camera of the default scene
    pts = _visible_surface(base, q, r, h, eye, rng)
    fit = fit_cylinder(pts, r, h, viewpoint=eye,
                       reference=np.array([0, 0, 0, 0, 0, math.sin(yaw / 2), math.cos(yaw / 2)]))
    assert np.linalg.norm(fit.pose[:3] - base) < 1e-3
    truth = np.concatenate([base, q])
    assert abs(tip_angle(fit.pose) - tip_angle(truth)) < math.radians(0.3)
    axis_err = np.degrees(np.arccos(np.clip(
        rotate(fit.pose[3:], np.array([0, 0, 1.0])) @ rotate(q, np.array([0, 0, 1.0])), -1, 1)))
    assert axis_err < 0.3
    assert fit.cov[5, 5] == YAW_VAR  # the yaw of an axisymmetric object is not measured
    assert np.all(np.linalg.eigvalsh(fit.cov) > 0)
    if tilt < 1.0:  # upright: the reference's yaw is kept
        assert abs(yaw_of(fit.pose) - yaw) < 0.05


def test_fit_input_is_checked_in_one_line() -> None:
    with pytest.raises(InvalidInputError, match="points must be"):
        fit_cylinder(np.zeros((5, 3)), 0.04, 0.2)
    with pytest.raises(InvalidInputError, match="radius and height"):
        fit_cylinder(np.random.default_rng(0).normal(size=(50, 3)), 0.0, 0.2)


def _estimator_or_skip(env: TabletopPushEnv, camera: str = "oblique") -> CameraEstimator:
    specs = env.object_specs
    try:
        return CameraEstimator(env.model, env.data, camera, env.physics.object_geoms,
                               [s.radius for s in specs], [s.height for s in specs])
    except RenderUnavailableError as exc:
        pytest.skip(f"no OpenGL here: {exc}")


def test_on_the_tabletop_visible_bottles_are_fitted_within_a_few_mm() -> None:
    rng = np.random.default_rng(3)
    specs = [ObjectSpec.tipping(x=-0.15, y=0.05), ObjectSpec.pushing(x=0.12, y=0.08, yaw=0.7),
             ObjectSpec.random(rng, x=0.0, y=-0.08)]
    env = TabletopPushEnv(objects=specs, seed=0)
    env.reset()
    for camera in ("oblique", "top"):
        est = _estimator_or_skip(env, camera)
        try:
            m = est.estimate()
        finally:
            est.close()
        truth = env.physics.object_poses()
        assert m.seen.all(), camera
        assert np.abs(m.poses[:, :3] - truth[:, :3]).max() < 0.003, camera
        assert np.degrees(tip_angle(m.poses)).max() < 0.5
        # what Perception takes: the measured poses with their covariance
        p = Perception(PerceptionConfig(estimator="camera"), 3, 0)
        out = p.reset(truth, seen=m.seen, measured=m.measured)
        assert np.array_equal(out.poses, m.poses) and np.all(out.cov[:, 5, 5] == YAW_VAR)
    env.close()


def test_a_tipped_bottle_has_its_tilt_recovered() -> None:
    env = TabletopPushEnv(objects=[ObjectSpec.tipping(x=0.0, y=0.0)], seed=0)
    env.reset()
    model, data = env.model, env.data
    adr = model.jnt_qposadr[model.joint("obj0_free").id]
    q = _tilted(12.0, 0.8, 0.3)  # tipped 12 deg about its base, posed directly
    data.qpos[adr:adr + 7] = [0.02, -0.01, 0.0, q[3], *q[:3]]
    mujoco.mj_forward(model, data)
    truth = env.physics.object_poses()
    est = _estimator_or_skip(env)
    try:
        m = est.estimate()
    finally:
        est.close()
    assert m.seen[0]
    assert np.linalg.norm(m.poses[0, :3] - truth[0, :3]) < 0.003
    assert abs(np.degrees(tip_angle(m.poses)[0]) - 12.0) < 0.5
    assert m.cov[0, 3, 3] < math.radians(1.0) ** 2
    env.close()


def test_an_object_out_of_view_is_unseen() -> None:
    env = TabletopPushEnv(objects=[ObjectSpec.tipping(x=0.0, y=0.0)], seed=0)
    env.reset()
    model, data = env.model, env.data
    adr = model.jnt_qposadr[model.joint("obj0_free").id]
    data.qpos[adr:adr + 3] = [0.0, 0.0, 50.0]  # far above every camera's view
    mujoco.mj_forward(model, data)
    est = _estimator_or_skip(env)
    try:
        m = est.estimate()
    finally:
        est.close()
    assert not m.seen[0] and m.n_points[0] == 0 and np.isnan(m.poses[0]).all()
    env.close()


def test_without_gl_it_says_so_in_one_line() -> None:
    code = ("from ocgp.errors import RenderUnavailableError\n"
            "from ocgp.sim import ObjectSpec, TabletopPushEnv\n"
            "from ocgp.world.camera import CameraEstimator\n"
            "env = TabletopPushEnv(objects=[ObjectSpec.tipping()], seed=0)\n"
            "try:\n"
            "    CameraEstimator(env.model, env.data, 'oblique', env.physics.object_geoms,"
            " [0.04], [0.2])\n"
            "except RenderUnavailableError as exc:\n"
            "    print('UNAVAILABLE', exc)\n")
    env = {**os.environ, "MUJOCO_GL": "no-such-backend"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("UNAVAILABLE")]
    assert len(lines) == 1 and "OpenGL" in lines[0]


def test_a_partly_hidden_bottle_is_fitted_and_a_fully_hidden_one_unseen() -> None:
    """A tall bottle in front hides about half of a short one from the oblique camera: the
    visible sliver is enough for a fit within a few mm (measured 0.2 mm); right behind it,
    no pixel shows and it is unseen."""
    front = ObjectSpec.pushing(x=0.0, y=-0.05, height=0.26, name="front")
    back = ObjectSpec.pushing(x=0.0, y=0.05, height=0.16, name="back")
    env = TabletopPushEnv(objects=[front, back], seed=0)
    env.reset()
    cam = env.data.cam_xpos[env.model.camera("oblique").id]
    sight = np.array([0.0, -0.05]) - cam[:2]
    sight /= np.linalg.norm(sight)
    across = np.array([-sight[1], sight[0]])
    env.place_object(1, *(np.array([0.0, -0.05]) + 0.10 * sight + 0.04 * across))
    est = _estimator_or_skip(env)
    try:
        m = est.estimate()
        truth = env.physics.object_poses()
        assert m.seen[0] and np.linalg.norm(m.poses[0, :3] - truth[0, :3]) < 0.003
        assert 0 < m.n_points[1] < m.n_points[0]
        assert m.seen[1] and np.linalg.norm(m.poses[1, :3] - truth[1, :3]) < 0.003
        # the next estimate starts from this one and keeps its yaw
        again = est.estimate()
        assert np.allclose(again.poses[m.seen], m.poses[m.seen], atol=1e-6)
        env.place_object(1, *(np.array([0.0, -0.05]) + 0.10 * sight))  # right behind
        hidden = est.estimate()
        assert hidden.seen.tolist() == [True, False] and hidden.n_points[1] == 0
    finally:
        est.close()
    env.close()


def test_an_unknown_camera_is_one_line_before_any_gl() -> None:
    env = TabletopPushEnv(objects=[ObjectSpec.tipping()], seed=0)
    with pytest.raises(InvalidInputError, match="camera='front' is not a camera"):
        CameraEstimator(env.model, env.data, "front", env.physics.object_geoms, [0.04], [0.2])
    env.close()
