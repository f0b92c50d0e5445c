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


COARSE = PerceptionConfig(pose_noise_m=0.01, yaw_noise_deg=10.0)
EE_HEIGHT = 0.1


def _geometry_tracker(n: int, **kw: object) -> StaticTracker:
    return StaticTracker(np.full(n, 0.03), 0.012, 1e-4, 0.1, contact_geometry=True,
                         ee_height=EE_HEIGHT, **kw)  # type: ignore[arg-type]


def test_an_estimate_inside_the_pusher_is_moved_just_out_of_it_along_the_line():
    truth = _row(3, spacing=0.3)
    tracker = _geometry_tracker(3)
    exact = np.zeros((3, 6, 6)) + np.eye(6) * 1e-6
    tracker.reset(truth, exact, FAR)
    # the disc overlaps object 0 by 5 mm along (1, 1)/sqrt(2), and is far from the others
    d = np.array([1.0, 1.0]) / math.sqrt(2)
    ee = truth[0, :2] - (0.042 - 0.005) * d
    tracker.update(truth, exact, np.ones(3, bool), ee)
    gap = np.linalg.norm(tracker.state[0, :2] - ee)
    assert gap == pytest.approx(0.042 - 0.001, abs=1e-9)  # out, less the 1 mm slack
    moved = tracker.state[0, :2] - truth[0, :2]
    assert moved / np.linalg.norm(moved) == pytest.approx(d, abs=1e-9)
    assert tracker.state[1:, :2] == pytest.approx(truth[1:, :2], abs=1e-9)
    assert tracker.projected.tolist() == [1, 0, 0]
    # an unseen object cannot overlap the disc either: its held estimate is moved out too
    tracker.update(truth, exact, np.array([False, True, True]), ee)
    assert np.linalg.norm(tracker.state[0, :2] - ee) == pytest.approx(0.041, abs=1e-9)
    assert tracker.projected.tolist() == [2, 0, 0]
    # one the end effector passes over is left as perceived
    low = StaticTracker(np.full(3, 0.03), 0.012, 1e-4, 0.1, contact_geometry=True,
                        ee_height=EE_HEIGHT, heights=[0.05, 0.2, 0.2])
    low.reset(truth, exact, FAR)
    low.update(truth, exact, np.ones(3, bool), ee)
    assert low.projected.tolist() == [0, 0, 0]


def test_a_tilted_object_is_kept_clear_where_its_axis_crosses_the_pushers_height():
    """A bottle pushed over by 5 deg leans 8.7 mm at 10 cm: the pusher touching its side
    there is not inside it, although it is inside its rest footprint."""
    truth = _row(1, tilt_deg=5.0)  # tipped about x: its axis leans towards -y, pushed from +y
    exact = np.eye(6)[None] * 1e-6
    tracker = _geometry_tracker(1)
    tracker.reset(truth, exact, FAR)
    lean = EE_HEIGHT * math.tan(math.radians(5.0))
    ee = np.array([0.0, -lean + 0.042])  # touching the side it was pushed on
    tracker.update(truth, exact, np.ones(1, bool), ee)
    assert tracker.projected.tolist() == [0]
    assert np.linalg.norm(ee - truth[0, :2]) < 0.042  # inside the rest footprint, all the same


def test_the_pushers_geometry_follows_a_creeping_bottle_that_vision_cannot():
    """A bottle creeps 0.2 mm a step away from a pusher that follows it in contact, seen with
    1 cm of noise: fused without the geometry the estimate lags by millimetres with a
    covariance that does not say so; with it the pusher holds it in place."""
    steps = 40
    errors = {}
    for geometry in (False, True):
        perception = Perception(COARSE, 1, 11)
        kw: dict[str, object] = {"contact_geometry": True, "ee_height": EE_HEIGHT} \
            if geometry else {}
        tracker = StaticTracker([0.03], 0.012, 1e-4, 0.1, **kw)  # type: ignore[arg-type]
        truth = _row(1)
        est = perception.reset(truth)
        tracker.reset(est.poses, est.cov, FAR)
        worst = 0.0
        for k in range(steps):
            truth = truth.copy()
            truth[0, 0] += 2e-4
            ee = np.array([truth[0, 0] - 0.042, 0.0])
            est = perception.update(truth)
            poses, _ = tracker.update(est.poses, est.cov, est.seen, ee)
            if k >= steps // 2:
                worst = max(worst, abs(poses[0, 0] - truth[0, 0]))
        errors[geometry] = worst
    assert errors[True] < 0.5 * errors[False]
    assert errors[True] < 0.006


def test_the_geometry_uses_the_pusher_of_the_measurements_moment():
    truth = _row(1)
    exact = np.eye(6)[None] * 1e-6
    tracker = _geometry_tracker(1, latency_steps=1)
    tracker.reset(truth, exact, FAR)
    inside = np.array([-0.035, 0.0])
    tracker.update(truth, exact, np.ones(1, bool), inside)  # measured when it was far
    assert tracker.projected.tolist() == [0]
    tracker.update(truth, exact, np.ones(1, bool), FAR)  # measured when it was inside
    assert tracker.projected.tolist() == [1]


def test_bad_geometry_settings_are_one_line():
    with pytest.raises(InvalidInputError, match="contact_geometry needs a finite ee_height"):
        StaticTracker([0.03], 0.012, 1e-4, 0.1, contact_geometry=True)
    with pytest.raises(InvalidInputError, match="heights must be 1 numbers"):
        StaticTracker([0.03], 0.012, 1e-4, 0.1, heights=[0.1, 0.2])
    with pytest.raises(InvalidInputError, match="latency_steps must be an integer"):
        StaticTracker([0.03], 0.012, 1e-4, 0.1, latency_steps=-1)


def test_a_sim_world_hands_the_tracker_its_pusher_and_objects():
    from ocgp.sim import ObjectSpec, TabletopPushEnv
    from ocgp.world.sim_world import SimWorld

    specs = [ObjectSpec.tipping(x=0.0, y=0.0)]
    env = TabletopPushEnv(objects=specs, seed=1, ee_start=(-0.2, -0.1))
    world = SimWorld(env, perception=PerceptionConfig(
        pose_noise_m=0.01, tracker="static", tracker_contact_geometry=True, latency_steps=2),
        seed=1)
    assert world.tracker is not None and world.tracker.contact_geometry
    assert world.tracker.ee_height == env.ee_height
    assert world.tracker.heights.tolist() == [specs[0].height]
    world.reset(seed=1)
    # the true pose, with the pusher against it, is never moved by more than the slack
    obs = world.step(np.array([-0.2, -0.1]))
    assert obs.object_poses.shape == (1, 7)
    world.close()


def test_a_bottle_leaning_away_from_the_pusher_is_in_contact_with_it():
    """Tipped 5 deg away from the pusher, an estimate 5 mm too far from it is drawn to the
    contact, and its covariance along the line shrinks; upright, the same estimate is left."""
    for tilt, drawn in ((5.0, True), (0.0, False)):
        truth = _row(1, tilt_deg=tilt)  # leaning towards -y
        lean = EE_HEIGHT * math.tan(math.radians(tilt))
        ee = np.array([0.0, -lean + 0.042])  # in contact on its +y side
        cov = np.zeros((1, 6, 6)) + np.eye(6) * (0.003**2)
        tracker = _geometry_tracker(1)
        biased = truth.copy()
        biased[0, 1] -= 0.005  # seen 5 mm further from the pusher
        tracker.reset(biased, cov, FAR)
        tracker.update(biased, cov, np.ones(1, bool), ee)
        error = abs(tracker.state[0, 1] - truth[0, 1])
        if drawn:
            assert tracker.contacts.tolist() == [1]
            assert error < 0.0015
            assert tracker.cov[0, 1, 1] < 0.3 * 0.003**2
        else:
            assert tracker.contacts.tolist() == [0]
            assert error > 0.004


def test_a_single_outlier_is_set_aside_when_confirmation_is_asked():
    truth = _row(1)
    exact = np.eye(6)[None] * (0.003**2)
    for confirm in (1, 2):
        tracker = StaticTracker([0.03], 0.012, 1e-4, 0.1, confirm_steps=confirm)
        tracker.reset(truth, exact, FAR)
        for _ in range(5):
            tracker.update(truth, exact, np.ones(1, bool), FAR)
        outlier = truth.copy()
        outlier[0, 0] += 0.03  # one frame 3 cm off (10 sigma)
        poses, _ = tracker.update(outlier, exact, np.ones(1, bool), FAR)
        if confirm == 1:
            assert tracker.fused.tolist() == [0]
            assert poses[0, 0] == pytest.approx(outlier[0, 0])
        else:
            assert tracker.held.tolist() == [1]
            assert tracker.fused.tolist() == [6]
            assert poses[0, 0] == pytest.approx(truth[0, 0], abs=1e-9)
            tracker.update(outlier, exact, np.ones(1, bool), FAR)  # twice in a row: moved
            assert tracker.fused.tolist() == [0]
    with pytest.raises(InvalidInputError, match="confirm_steps must be an integer"):
        StaticTracker([0.03], 0.012, 1e-4, 0.1, confirm_steps=0)


def test_an_unseen_object_keeps_its_tracked_estimate_and_grows_only_if_it_can_be_touched():
    truth = _row(2, spacing=0.3)
    perception, _ = _still(truth, seed=8, steps=0)
    tracker = StaticTracker(np.full(2, 0.03), 0.012, 1e-4, 0.1, unseen_growth=(0.01, 5.0))
    est = perception.reset(truth)
    tracker.reset(est.poses, est.cov, FAR)
    for _ in range(20):
        est = perception.update(truth)
        tracker.update(est.poses, est.cov, est.seen, FAR)
    fused = tracker.state.copy()
    sd = np.sqrt(tracker.cov[:, 0, 0])
    hidden = np.array([False, False])
    far_off = truth.copy()
    far_off[:, 0] += 0.05  # what a held, stale measurement might say
    near_1 = truth[1, :2] - np.array([0.043, 0.0])  # the end effector beside object 1
    poses, cov = tracker.update(far_off, est.cov, hidden, near_1)
    assert tracker.state == pytest.approx(fused)  # kept, not restarted from the held one
    assert tracker.fused.tolist() == [20, 20]
    assert np.sqrt(cov[0, 0, 0]) == pytest.approx(math.hypot(sd[0], 1e-4))  # drift only
    assert np.sqrt(cov[1, 0, 0]) > 0.01  # it may have been pushed: a push's growth
    with pytest.raises(InvalidInputError, match="unseen_growth must be two finite"):
        StaticTracker([0.03], 0.012, 1e-4, 0.1, unseen_growth=(-1.0, 5.0))
