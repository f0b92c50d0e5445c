"""Object-pose noise in the tipping models: the inputs' Jacobian in the pose error against the
analytic one (pose frame) and against finite differences of ``features(to_object_frame(...))``
(rest frame, tilt included); the NIGP term per observation and per query against central
differences of the model's own prediction in the pose error (object-centric, composite with
its grid cache, full-state plain and gated); the angle noise; and everything off by default.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError
from ocgp.geometry import features, rest_pose, tip_angle, to_object_frame
from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply
from ocgp.gp import RBF, OnlineGP
from ocgp.models import FullStateModel, GatedFullStateModel, MultiObjectModel
from ocgp.models.object_centric import ObjectCentricModel
from ocgp.models.pose_noise import perturb_pose


def pose(x, y, yaw, tilt=0.0, tilt_dir=0.0, z=0.0):
    q_yaw = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.array(yaw))
    axis = np.array([np.cos(tilt_dir), np.sin(tilt_dir), 0.0])
    q = quat_multiply(quat_from_axis_angle(axis, np.array(tilt)), q_yaw)
    return np.concatenate([[x, y, z], q])


def robot(x, y, z=0.05):
    return np.array([x, y, z, 0.0, 0.0, 0.0, 1.0])


def rotation(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def a_cov(rng, scale=1.0):
    A = rng.normal(size=(6, 6)) * np.array([3e-3, 3e-3, 1e-3, 0.02, 0.02, 0.05]) * scale
    return A @ A.T


def fd_mean_slope(predict_mean, object_pose, h=1e-6):
    """d mu / d e (m, 6) by central differences of a prediction in the pose error."""
    cols = []
    for k in range(6):
        e = np.zeros(6)
        e[k] = h
        cols.append((predict_mean(perturb_pose(object_pose, e))
                     - predict_mean(perturb_pose(object_pose, -e))) / (2 * h))
    return np.stack(cols, axis=-1)


@settings(max_examples=50, deadline=None)
@given(x=st.floats(-0.3, 0.3), y=st.floats(-0.3, 0.3), yaw=st.floats(-3.1, 3.1),
       tilt=st.floats(0.0, 0.5), tilt_dir=st.floats(-3.1, 3.1),
       rx=st.floats(-0.15, 0.15), ry=st.floats(-0.15, 0.15))
def test_pose_frame_jacobian_is_the_analytic_one(x, y, yaw, tilt, tilt_dir, rx, ry):
    obj = pose(x, y, yaw, tilt, tilt_dir)
    r = robot(x + rx, y + ry)
    model = ObjectCentricModel(OnlineGP(RBF(0.02)), features="xyz", frame="pose")
    J = model.input_jacobian(r[None], obj)[0]
    R = rotation(obj[3:])
    v = r[:3] - obj[:3]
    expected = np.zeros((3, 6))
    for k in range(3):
        e = np.eye(3)[k]
        expected[:, k] = -R.T @ e
        expected[:, 3 + k] = -R.T @ np.cross(e, v)
    np.testing.assert_allclose(J, expected, atol=1e-8)


@settings(max_examples=40, deadline=None)
@given(yaw=st.floats(-3.1, 3.1), tilt=st.floats(0.02, 0.4), tilt_dir=st.floats(-3.1, 3.1),
       dist=st.floats(0.02, 0.12), bearing=st.floats(-3.1, 3.1),
       feats=st.sampled_from(["xy", "xyz", "pose", "axisymmetric"]))
def test_rest_frame_jacobian_matches_finite_differences_of_the_features(yaw, tilt, tilt_dir,
                                                                        dist, bearing, feats):
    """(The robot is kept 2 cm off the axis, outside the bottle: on it, the axisymmetric
    radius has no derivative.)"""
    obj = pose(0.1, -0.05, yaw, tilt, tilt_dir, z=0.02)
    r = robot(0.1 + dist * np.cos(bearing), -0.05 + dist * np.sin(bearing))
    model = ObjectCentricModel(features=feats, frame="rest", object_radius=0.03,
                               base_offset=0.02)

    def inputs(p):
        return features(to_object_frame(r, rest_pose(p, 0.03, 0.02)), feats)

    J = model.input_jacobian(r[None], obj)[0]
    fd = fd_mean_slope(inputs, obj, h=1e-5)
    np.testing.assert_allclose(J, fd, atol=1e-6)
    # the tilt moves the rest frame: its columns are not those of the literal pose frame
    literal = ObjectCentricModel(features=feats, frame="pose").input_jacobian(r[None], obj)[0]
    assert not np.allclose(J[:, 3:5], literal[:, 3:5], atol=1e-4)


def trained(rng, **kw):
    model = ObjectCentricModel(OnlineGP(RBF(0.03, 0.1), 1e-4), features="xy",
                               interaction_radius=0.15, object_radius=0.03, **kw)
    obj = pose(0.0, 0.0, 0.3)
    pts = rng.uniform(-0.08, 0.08, (40, 2))
    for p in pts:
        model.observe(robot(*p), obj, 0.2 * np.exp(-np.sum((p - 0.02) ** 2) / 0.002))
    return model, obj


def test_observation_noise_is_the_slope_of_the_prediction_in_the_pose_error(rng):
    model, obj = trained(rng, input_noise=True)
    r = robot(0.03, 0.01)
    slope = fd_mean_slope(lambda p: model.predict(r[None], p)[0], obj)[0]
    cov = a_cov(rng)
    model.observe(r, obj, 0.1, pose_cov=cov)
    assert model.gp.extra_noise[-1] == pytest.approx(slope @ cov @ slope, rel=1e-5)
    assert model.gp.extra_noise[-1] > 1e-6


def test_query_noise_is_the_slope_of_the_prediction_in_the_pose_error(rng):
    model, obj = trained(rng, input_noise=True)
    rs = np.stack([robot(0.03, 0.01), robot(-0.02, 0.04), robot(0.5, 0.5)])  # last: outside
    mean, var = model.predict(rs, obj)
    slope = fd_mean_slope(lambda p: model.predict(rs, p)[0], obj)
    cov = a_cov(rng)
    model.set_pose_covariance(cov)
    mean2, var2 = model.predict(rs, obj)
    np.testing.assert_array_equal(mean2, mean)
    np.testing.assert_allclose(var2 - var, np.einsum("mi,ij,mj->m", slope, cov, slope),
                               rtol=1e-5, atol=1e-14)
    assert var2[2] == 0.0 and var2[0] > var[0]


def test_composite_grid_follows_the_pose_covariance(rng):
    models = [trained(rng, input_noise=True)[0] for _ in range(2)]
    composite = MultiObjectModel(models)
    objects = np.stack([pose(0.0, 0.0, 0.3), pose(0.2, 0.0, 0.0)])
    grid = np.stack([robot(x, y) for x in np.linspace(-0.1, 0.3, 9)
                     for y in np.linspace(-0.1, 0.1, 5)])
    plain = composite.predict_grid(grid, objects)
    covs = np.stack([a_cov(rng), a_cov(rng, 2.0)])
    composite.set_pose_covariance(covs)
    noisy = composite.predict_grid(grid, objects)
    fresh = composite.predict(grid, objects)
    np.testing.assert_allclose(noisy.var, fresh.var, atol=1e-15)
    assert np.all(noisy.var >= plain.var - 1e-15) and np.any(noisy.var > plain.var + 1e-8)
    composite.set_pose_covariance(None)
    np.testing.assert_array_equal(composite.predict_grid(grid, objects).var, plain.var)
    added = composite.observe(robot(0.01, 0.0), objects, [0.05, 0.0], pose_cov=covs)
    assert added.tolist() == [True, False] and models[0].gp.extra_noise[-1] > 0


def test_off_by_default_the_pose_covariance_changes_nothing(rng):
    a, obj = trained(rng)
    b, _ = trained(np.random.default_rng(12345))
    c, _ = trained(np.random.default_rng(12345))
    r = robot(0.03, 0.01)
    b.observe(r, obj, 0.1, pose_cov=a_cov(rng))
    c.observe(r, obj, 0.1)
    b.set_pose_covariance(a_cov(rng))
    grid = np.stack([robot(x, 0.0) for x in np.linspace(-0.1, 0.1, 7)])
    for pb, pc in zip(b.predict(grid, obj), c.predict(grid, obj), strict=True):
        assert pb.tobytes() == pc.tobytes()
    assert b.to_arrays().keys() == c.to_arrays().keys()
    assert "input_noise" not in c.to_arrays()


def test_angle_noise_grows_with_the_tilt_and_the_outcome(rng):
    model = ObjectCentricModel(OnlineGP(RBF(0.03, 0.1), 1e-4), angle_noise=0.01)
    tilted = pose(0.0, 0.0, 0.0, tilt=0.1)
    model.observe(robot(0.04, 0.0), tilted, 0.05)
    model.observe(robot(0.05, 0.0), tilted, 0.3)
    np.testing.assert_allclose(model.gp.extra_noise, [0.01 * 0.1, 0.01 * 0.3])
    np.testing.assert_allclose(model.observation_variance([0.0, 0.4], tilted),
                               1e-4 + 0.01 * np.array([0.1, 0.4]))
    model.initialise(np.stack([robot(-0.1, 0.0)]), tilted)  # known zeros: no extra noise
    assert model.gp.extra_noise[-1] == 0.0
    back = ObjectCentricModel.from_arrays(model.to_arrays())
    assert back.angle_noise == 0.01 and not back.input_noise
    np.testing.assert_array_equal(back.gp.extra_noise, model.gp.extra_noise)


@pytest.mark.parametrize("gated", [False, True])
def test_full_state_angle_noise_grows_with_the_scene_and_the_outcome(gated):
    # The tip model (one output): the regime is the larger of the most tilted object's tilt
    # and the learnt angle (a regression once crashed here, indexing a (1,) target as (1, k)).
    kw = dict(interaction_radius=0.3) if gated else {}
    cls = GatedFullStateModel if gated else FullStateModel
    model = cls(2, OnlineGP(RBF(0.05, 0.1), 1e-4, input_dim=6), angle_noise=0.01, **kw)
    objects = np.stack([pose(0.0, 0.0, 0.0, tilt=0.1), pose(0.1, 0.0, 0.0)])
    n = model.gp.n
    model.observe(robot(0.04, 0.0), objects, [0.05, 0.0])
    model.observe(robot(0.05, 0.0), objects, [0.3, 0.0], pose_cov=np.zeros((2, 6, 6)))
    np.testing.assert_allclose(model.gp.extra_noise[n:], [0.01 * 0.1, 0.01 * 0.3])


@pytest.mark.parametrize("gated", [False, True])
@pytest.mark.parametrize("state", ["xy", "pose"])
def test_full_state_input_noise_matches_the_slope_in_each_pose_error(rng, gated, state):
    n = 2
    kw = dict(interaction_radius=0.3) if gated else {}
    cls = GatedFullStateModel if gated else FullStateModel
    dim = 2 + n * {"xy": 2, "pose": 7}[state]
    model = cls(n, OnlineGP(RBF(0.05, 0.1), 1e-4, input_dim=dim), state, input_noise=True,
                **kw)
    objects = np.stack([pose(0.0, 0.0, 0.3, tilt=0.05), pose(0.1, 0.02, -0.4)])
    for p in rng.uniform(-0.08, 0.08, (30, 2)):
        model.observe(robot(*p), objects + np.r_[rng.normal(0, 0.01, 2), np.zeros(5)],
                      [0.1 * np.exp(-np.sum(p**2) / 0.003), 0.0])
    rs = np.stack([robot(0.02, 0.01), robot(-0.03, 0.02)])
    mean, var = model.predict(rs, objects)
    covs = np.stack([a_cov(rng), a_cov(rng)])
    expected = np.zeros(2)
    for i in range(n):
        def mean_at(p, i=i):
            moved = objects.copy()
            moved[i] = p
            return model.predict(rs, moved)[0]
        slope = fd_mean_slope(mean_at, objects[i])
        expected += np.einsum("mi,ij,mj->m", slope, covs[i], slope)
    model.set_pose_covariance(covs)
    mean2, var2 = model.predict(rs, objects)
    np.testing.assert_array_equal(mean2, mean)
    np.testing.assert_allclose(var2 - var, expected, rtol=1e-5, atol=1e-14)
    model.observe(rs[0], objects, [0.02, 0.0], pose_cov=covs)
    assert model.gp.extra_noise[-1] == pytest.approx(expected[0], rel=1e-5)
    back = cls.from_arrays(model.to_arrays())
    assert back.input_noise


def test_bad_pose_covariance_is_one_clear_error(rng):
    model, obj = trained(rng, input_noise=True)
    for bad in (np.eye(3), np.full((6, 6), np.nan), np.diag([1.0, 1, 1, 1, 1, -1]),
                np.triu(np.ones((6, 6)))):
        with pytest.raises(InvalidInputError, match="pose_cov"):
            model.set_pose_covariance(bad)
        with pytest.raises(InvalidInputError, match="pose_cov"):
            model.observe(robot(0.0, 0.0), obj, 0.0, pose_cov=bad)
    assert tip_angle(obj) == pytest.approx(0.0, abs=1e-12)
