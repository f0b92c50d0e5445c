"""The static tracker: fused estimates of untouched objects, calibrated; restarts on contact."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import tip_angle
from ocgp.geometry.poses import rest_pose_checked
from ocgp.world.perception import Perception, PerceptionConfig
from ocgp.world.tracking import StaticTracker

NOISE = PerceptionConfig(pose_noise_m=0.003, yaw_noise_deg=3.0)
FAR = np.array([5.0, 5.0])  # an end effector nowhere near the objects


def _row(n: int, spacing: float = 0.2, tilt_deg: float = 0.0) -> np.ndarray:
    poses = np.zeros((n, 7))
    poses[:, 0] = np.arange(n) * spacing
    half = math.radians(tilt_deg) / 2
    poses[:, 3], poses[:, 6] = math.sin(half), math.cos(half)
    return poses


def _track(truth: np.ndarray, steps: int, seed: int, ee_path: list[np.ndarray] | None = None,
           radius: float = 0.03) -> tuple[StaticTracker, list[tuple[np.ndarray, np.ndarray]]]:
    n = truth.shape[0]
    perception = Perception(NOISE, n, seed)
    tracker = StaticTracker(np.full(n, radius), 0.012, 1e-4, 0.1, contact="restart")
    est = perception.reset(truth)
    out = [tracker.reset(est.poses, est.cov, FAR)]
    for k in range(steps):
        est = perception.update(truth)
        ee = FAR if ee_path is None else ee_path[k]
        out.append(tracker.update(est.poses, est.cov, est.seen, ee))
    return tracker, out


def _still(truth: np.ndarray, seed: int, steps: int) -> tuple[Perception, StaticTracker]:
    """A perception and a fuse tracker after ``steps`` frames of ``truth`` standing still,
    the end effector far away."""
    n = truth.shape[0]
    perception = Perception(NOISE, n, seed)
    tracker = StaticTracker(np.full(n, 0.03), 0.012, 1e-4, 0.1)
    est = perception.reset(truth)
    tracker.reset(est.poses, est.cov, FAR)
    for _ in range(steps):
        est = perception.update(truth)
        tracker.update(est.poses, est.cov, est.seen, FAR)
    return perception, tracker


def test_untouched_objects_get_tighter_estimates_whose_covariance_is_calibrated():
    truth = _row(200)
    tracker, out = _track(truth, 40, seed=1)
    poses, cov = out[-1]
    err = poses[:, :2] - truth[:, :2]
    rms = float(np.sqrt(np.mean(err**2)))
    assert rms < 0.003 / 3  # 3 mm per frame, fused over 40 frames
    # the gate's false alarms (0.1 % a step) restart a few; the others share one history
    whole = tracker.fused == 40
    assert whole.mean() > 0.9
    reported = np.sqrt(cov[whole, 0, 0])
    assert np.allclose(reported, reported[0])
    # not over-confident: normalised errors have at most unit variance (200 objects x 2
    # axes); below it by the drift allowed for creep that did not happen
    z2 = np.mean(err**2 / np.stack([cov[:, 0, 0], cov[:, 1, 1]], axis=1))
    assert 0.5 < z2 < 1.2
    # the tilt and height stay as measured, and so the tip angles
    est_cov_z = cov[:, 2, 2]
    assert est_cov_z == pytest.approx(np.full(200, NOISE.noise_std()[2] ** 2))


def test_a_tilted_object_keeps_its_measured_tilt_and_its_rest_pose_is_the_fused_one():
    truth = _row(30, tilt_deg=4.0)
    n = truth.shape[0]
    perception, tracker = _still(truth, seed=2, steps=9)
    est = perception.update(truth)
    poses, _ = tracker.update(est.poses, est.cov, est.seen, FAR)
    assert tip_angle(poses) == pytest.approx(tip_angle(est.poses), abs=1e-9)
    rest = rest_pose_checked(poses, np.full(n, 0.03))
    assert rest[:, :2] == pytest.approx(tracker.state[:, :2], abs=1e-5)


def test_objects_the_end_effector_may_push_restart_from_the_measurement():
    truth = _row(3, spacing=0.07)  # 0 and 1 touch (radius 3 cm, 1 cm gap); 2 stands apart
    truth[2, 0] = 0.5
    path = [FAR] * 20 + [np.array([-0.05, 0.0])]  # the last move sweeps by object 0
    tracker, out = _track(truth, 21, seed=3, ee_path=path)
    assert tracker.fused.tolist() == [0, 0, 21]
    poses, cov = out[-1]
    assert cov[0, 0, 0] == pytest.approx(0.003**2)  # the measurement's own covariance
    assert cov[2, 0, 0] < 0.003**2 / 10


def test_a_jump_restarts_and_an_unseen_object_passes_through():
    truth = _row(2)
    perception, tracker = _still(truth, seed=4, steps=10)
    moved = truth.copy()
    moved[0, 0] += 0.02  # pushed 2 cm by something the tracker did not see
    est = perception.update(moved)
    poses, _ = tracker.update(est.poses, est.cov, est.seen, FAR)
    assert tracker.fused.tolist() == [0, 11]
    assert poses[0, :2] == pytest.approx(est.poses[0, :2])
    est = perception.update(moved)
    poses, _ = tracker.update(est.poses, est.cov, np.array([True, False]), FAR)
    assert tracker.fused.tolist() == [1, 0]
    assert poses[1] == pytest.approx(est.poses[1])
    tracker.forget(0)
    est = perception.update(moved)
    tracker.update(est.poses, est.cov, est.seen, FAR)
    assert tracker.fused[0] == 0


def test_a_lifted_end_effector_sweeps_past_nothing():
    truth = _row(1)
    perception = Perception(NOISE, 1, 5)
    tracker = StaticTracker([0.03], 0.012, 1e-4, 0.1)
    est = perception.reset(truth)
    tracker.reset(est.poses, est.cov, np.array([-0.5, 0.0]))
    est = perception.update(truth)
    tracker.update(est.poses, est.cov, est.seen, np.array([0.5, 0.0]), lifted=True)
    assert tracker.fused.tolist() == [1]


def test_bad_input_is_one_line():
    with pytest.raises(InvalidInputError, match="radii must be"):
        StaticTracker([[0.03]], 0.012, 1e-4, 0.1)
    with pytest.raises(InvalidInputError, match="drift_m must be finite"):
        StaticTracker([0.03], 0.012, -1.0, 0.1)
    tracker = StaticTracker([0.03, 0.03], 0.012, 1e-4, 0.1)
    with pytest.raises(InvalidInputError, match="holds 2 objects"):
        tracker.reset(np.zeros((1, 7)), np.zeros((1, 6, 6)), FAR)
    with pytest.raises(InvalidInputError, match="before reset"):
        tracker.update(_row(2), np.zeros((2, 6, 6)), np.ones(2, bool), FAR)


def test_fusing_through_contact_keeps_a_pushed_still_object_tight_and_catches_a_slide():
    truth = _row(1)
    n = 1
    perception = Perception(NOISE, n, 6)
    tracker = StaticTracker([0.03], 0.012, 1e-4, 0.1, contact="fuse")
    est = perception.reset(truth)
    tracker.reset(est.poses, est.cov, FAR)
    near = [np.array([-0.045, 0.0]), np.array([-0.042, 0.0])]  # in contact, back and forth
    for k in range(30):
        est = perception.update(truth)
        poses, cov = tracker.update(est.poses, est.cov, est.seen, near[k % 2])
    assert np.sqrt(cov[0, 0, 0]) < 0.0015  # fused while touched: tighter than 3 mm
    assert abs(poses[0, 0] - truth[0, 0]) < 0.003
    slid = truth.copy()
    slid[0, 0] += 0.012
    caught = None
    for k in range(4):
        est = perception.update(slid)
        tracker.update(est.poses, est.cov, est.seen, near[k % 2])
        if tracker.fused[0] == 0:
            caught = k
            break
    assert caught is not None  # a 12 mm slide is caught within a few steps
    with pytest.raises(InvalidInputError, match="contact must be"):
        StaticTracker([0.03], 0.012, 1e-4, 0.1, contact="ignore")  # type: ignore[arg-type]


def test_a_sim_world_tracks_and_restarts_an_object_put_down_by_hand():
    from ocgp.sim import ObjectSpec, TabletopPushEnv
    from ocgp.world.sim_world import SimWorld

    specs = [ObjectSpec.tipping(x=0.0, y=0.0), ObjectSpec.pushing(x=0.1, y=0.12)]
    world = SimWorld(TabletopPushEnv(objects=specs, seed=1, ee_start=(-0.2, -0.1)),
                     perception=PerceptionConfig(pose_noise_m=0.003, yaw_noise_deg=3.0,
                                                 tracker="static"), seed=1)
    world.reset(seed=1)
    for _ in range(5):
        obs = world.step(np.array([-0.2, -0.1]))  # stand still, far from both
    assert world.tracker is not None and world.tracker.fused.tolist() == [5, 5]
    assert obs.pose_cov[0, 0, 0] < 0.003**2 / 3
    obs = world.controls.place_object(1, 0.15, 0.1)
    assert world.tracker.fused.tolist() == [6, 0]
    assert obs.pose_cov[1, 0, 0] == pytest.approx(0.003**2)
    world.controls.place_ee(0.0, -0.1)  # lifted over: nothing restarts
    assert world.tracker.fused.tolist() == [7, 1]
    world.close()


def test_the_tracker_settings_alone_do_not_switch_perception_on():
    assert not PerceptionConfig(tracker="static").active
    assert not PerceptionConfig(tracker_drift_m=0.001, tracker_contact="restart").active
    assert PerceptionConfig(tracker="static", pose_noise_m=0.003).active
