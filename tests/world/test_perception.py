"""Perception: noise, latency and occlusion reproducible from the seed; covariance; tips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.errors import ConfigError, InvalidInputError
from ocgp.geometry import tip_angle
from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply
from ocgp.io.config import load_config
from ocgp.world.perception import (
    Z_STD,
    Perception,
    PerceptionConfig,
    PoseEstimate,
    tip_variance,
)


def _poses(n: int, rng: np.random.Generator, tilt_deg: float = 0.0) -> np.ndarray:
    out = np.zeros((n, 7))
    out[:, :2] = rng.uniform(-0.2, 0.2, (n, 2))
    yaw = rng.uniform(-math.pi, math.pi, n)
    q = np.stack([np.zeros(n), np.zeros(n), np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)
    if tilt_deg:
        tilt = quat_from_axis_angle(np.tile([1.0, 0.0, 0.0], (n, 1)),
                                    np.full(n, math.radians(tilt_deg)))
        q = quat_multiply(tilt, q)
    out[:, 3:] = q
    return out


def _run(cfg: PerceptionConfig, seed: int, truth: list[np.ndarray],
         seen: list[np.ndarray] | None = None) -> list[PoseEstimate]:
    p = Perception(cfg, truth[0].shape[0], seed)
    flags = seen or [None] * len(truth)  # type: ignore[list-item]
    out = [p.reset(truth[0], flags[0])]
    out += [p.update(t, s) for t, s in zip(truth[1:], flags[1:], strict=True)]
    return out


NOISY = PerceptionConfig(pose_noise_m=0.003, yaw_noise_deg=3.0, latency_steps=2,
                         occlusion=True)


def test_defaults_are_inactive_and_return_the_truth_bit_for_bit(rng) -> None:
    cfg = PerceptionConfig()
    assert not cfg.active
    truth = [_poses(3, rng, 4.0) for _ in range(4)]
    for t, est in zip(truth, _run(cfg, 0, truth), strict=True):
        assert np.array_equal(est.poses, t)
        assert not est.cov.any() and not est.tip_var.any()
        assert est.seen.all() and not est.age_steps.any()
        assert np.array_equal(est.tip_angles, tip_angle(t))


@pytest.mark.parametrize("change", [
    {"pose_noise_m": 0.001}, {"yaw_noise_deg": 1.0}, {"tilt_noise_deg": 1.0},
    {"latency_steps": 1}, {"occlusion": True}, {"estimator": "camera"}, {"camera": "top"},
    {"unseen_growth_m": 0.02}, {"unseen_growth_deg": 1.0}])
def test_any_option_makes_it_active(change: dict[str, object]) -> None:
    assert PerceptionConfig(**change).active  # type: ignore[arg-type]


def test_config_keys_load_with_one_line_errors() -> None:
    cfg = load_config(PerceptionConfig, None, ["pose_noise_m=0.003", "occlusion=true",
                                               "estimator=camera", "latency_steps=2"])
    assert cfg.pose_noise_m == 0.003 and cfg.occlusion and cfg.latency_steps == 2
    with pytest.raises(ConfigError, match="pose_noise_m"):
        load_config(PerceptionConfig, None, ["pose_noise_m=-1"])
    with pytest.raises(ConfigError, match="estimator"):
        load_config(PerceptionConfig, None, ["estimator=lidar"])


def test_same_seed_same_estimates_other_seed_other_noise(rng) -> None:
    truth = [_poses(4, rng) for _ in range(6)]
    seen = [rng.random(4) < 0.7 for _ in range(6)]
    a, b = _run(NOISY, 7, truth, seen), _run(NOISY, 7, truth, seen)
    c = _run(NOISY, 8, truth, seen)
    for x, y in zip(a, b, strict=True):
        for name in ("poses", "cov", "seen", "age_steps", "tip_angles", "tip_var"):
            assert np.array_equal(getattr(x, name), getattr(y, name))
    assert not np.allclose(a[-1].poses[:, :2], c[-1].poses[:, :2])


def test_the_noise_stream_is_apart_from_default_rng_of_the_same_seed() -> None:
    cfg = PerceptionConfig(pose_noise_m=0.1, tilt_noise_deg=0.0)
    truth = np.zeros((1, 7))
    truth[0, 6] = 1.0
    est = Perception(cfg, 1, 3).reset(truth)
    plain = np.random.default_rng(3).standard_normal(6)
    assert not np.isclose(est.poses[0, 0], 0.1 * plain[0])


def test_noise_has_the_configured_std_and_cov_is_the_noise_model(rng) -> None:
    cfg = PerceptionConfig(pose_noise_m=0.003, yaw_noise_deg=3.0, tilt_noise_deg=1.0)
    n = 4000
    truth = _poses(n, rng)
    est = Perception(cfg, n, 1).reset(truth)
    err = est.poses[:, :2] - truth[:, :2]
    assert np.std(err, axis=0) == pytest.approx([0.003, 0.003], rel=0.05)
    assert np.array_equal(est.poses[:, 2], truth[:, 2])
    # yaw error: the relative rotation's z component
    rel = quat_multiply(est.poses[:, 3:], truth[:, 3:] * [-1, -1, -1, 1])
    rvec = 2 * rel[:, :3] * np.sign(rel[:, 3:])
    assert np.std(rvec, axis=0) == pytest.approx(np.radians([1.0, 1.0, 3.0]), rel=0.05)
    want = np.diag([0.003**2, 0.003**2, Z_STD**2, *np.radians([1.0, 1.0, 3.0]) ** 2])
    assert np.allclose(est.cov, want)


def test_latency_delivers_the_measurement_of_k_steps_before(rng) -> None:
    truth = [_poses(2, rng) for _ in range(7)]
    late = _run(PerceptionConfig(latency_steps=3, tilt_noise_deg=0.0), 0, truth)
    for t in range(7):
        assert np.allclose(late[t].poses, truth[max(t - 3, 0)])
    # with noise: the delayed stream is the undelayed one shifted by k
    cfg = PerceptionConfig(pose_noise_m=0.01)
    now = _run(cfg, 5, truth)
    later = _run(PerceptionConfig(pose_noise_m=0.01, latency_steps=2), 5, truth)
    for t in range(2, 7):
        assert np.array_equal(later[t].poses, now[t - 2].poses)
    assert np.array_equal(later[1].poses, now[0].poses)


def test_unseen_objects_keep_their_estimate_and_grow_their_covariance(rng) -> None:
    cfg = PerceptionConfig(pose_noise_m=0.002, occlusion=True, unseen_growth_m=0.01,
                           unseen_growth_deg=4.0)
    truth = [_poses(2, rng) for _ in range(5)]
    seen = [np.array([True, True]), np.array([True, False]), np.array([True, False]),
            np.array([True, False]), np.array([True, True])]
    est = _run(cfg, 2, truth, seen)
    base = est[0].cov[1].diagonal()
    for k in (1, 2, 3):
        assert np.array_equal(est[k].poses[1], est[0].poses[1])
        assert not est[k].seen[1] and est[k].age_steps[1] == k
        assert np.allclose(est[k].cov[1].diagonal(),
                           base + k * np.array([0.01] * 3 + [math.radians(4.0)] * 3) ** 2)
        assert est[k].tip_var[1] > est[k - 1].tip_var[1]
    assert est[4].seen[1] and est[4].age_steps[1] == 0
    assert np.allclose(est[4].cov[1], est[0].cov[1])
    assert np.abs(est[4].poses[1, :2] - truth[4][1, :2]).max() < 0.02
    # the seen object's noise is the same as with occlusion off (the stream does not depend
    # on what is seen)
    off = _run(PerceptionConfig(pose_noise_m=0.002), 2, truth, seen)
    for k in range(5):
        assert np.array_equal(off[k].poses[0], est[k].poses[0])
        assert off[k].seen.all()


def test_measured_poses_replace_truth_and_noise(rng) -> None:
    truth = _poses(2, rng)
    meas = _poses(2, rng, 3.0)
    cov = np.tile(np.diag([1e-6, 1e-6, 1e-6, 1e-4, 1e-4, 3.0]), (2, 1, 1))
    p = Perception(PerceptionConfig(estimator="camera"), 2, 0)
    est = p.reset(truth, measured=(meas, cov))
    assert np.allclose(est.poses, meas) and np.array_equal(est.cov, cov)
    hidden = meas.copy()
    hidden[0] = np.nan
    est = p.update(truth, np.array([False, True]), measured=(hidden, cov))
    assert np.allclose(est.poses[0], meas[0]) and not est.seen[0]
    assert est.cov[0, 5, 5] > 3.0
    with pytest.raises(InvalidInputError, match="finite"):
        p.update(truth, np.array([True, True]), measured=(np.full((2, 7), np.nan), cov))


def test_tips_come_from_the_estimated_poses(rng) -> None:
    truth = _poses(500, rng, 10.0)
    est = Perception(PerceptionConfig(tilt_noise_deg=2.0), 500, 0).reset(truth)
    assert np.array_equal(est.tip_angles, tip_angle(est.poses))
    err = est.tip_angles - math.radians(10.0)
    assert np.std(err) == pytest.approx(math.radians(2.0), rel=0.1)
    assert np.allclose(est.tip_var, math.radians(2.0) ** 2)


@settings(max_examples=40, deadline=None)
@given(tilt=st.floats(1.0, 60.0), yaw=st.floats(-3.0, 3.0), sx=st.floats(0.1, 3.0),
       sy=st.floats(0.1, 3.0), rho=st.floats(-0.9, 0.9))
def test_tip_variance_matches_finite_differences(tilt: float, yaw: float, sx: float,
                                                 sy: float, rho: float) -> None:
    pose = _poses(1, np.random.default_rng(0))
    pose[0, 3:] = quat_multiply(
        quat_from_axis_angle(np.array([[math.cos(yaw), math.sin(yaw), 0.0]]),
                             np.array([math.radians(tilt)])), np.array([[0, 0, 0, 1.0]]))
    cov = np.zeros((1, 6, 6))
    cov[0, 3:5, 3:5] = 1e-4 * np.array([[sx * sx, rho * sx * sy], [rho * sx * sy, sy * sy]])
    cov[0, 5, 5] = 1.0  # yaw: no effect on the tip
    h = 1e-6
    grad = []
    for k in range(2):
        e = np.zeros((1, 3))
        e[0, k] = h
        plus = tip_angle(np.concatenate(
            [pose[:, :3], quat_multiply(quat_from_axis_angle(e / h, np.array([h])),
                                        pose[:, 3:])], axis=1))
        minus = tip_angle(np.concatenate(
            [pose[:, :3], quat_multiply(quat_from_axis_angle(e / h, np.array([-h])),
                                        pose[:, 3:])], axis=1))
        grad.append((plus - minus)[0] / (2 * h))
    g = np.array(grad)
    assert tip_variance(pose, cov)[0] == pytest.approx(g @ cov[0, 3:5, 3:5] @ g, rel=1e-4)


def test_bad_input_is_one_line() -> None:
    p = Perception(PerceptionConfig(pose_noise_m=0.01), 2, 0)
    with pytest.raises(InvalidInputError, match="before reset"):
        p.update(np.zeros((2, 7)))
    with pytest.raises(InvalidInputError, match=r"true_poses has shape \(3, 7\)"):
        p.reset(np.tile([0, 0, 0, 0, 0, 0, 1.0], (3, 1)))
    with pytest.raises(InvalidInputError, match="seen must be"):
        p.reset(np.tile([0, 0, 0, 0, 0, 0, 1.0], (2, 1)), seen=np.array([1, 0]))
    with pytest.raises(InvalidInputError, match="seed"):
        Perception(PerceptionConfig(), 2, -1)
