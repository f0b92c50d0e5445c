"""The composite model (paper Sec. V): the largest upper bound picks the object, proximity
gating and far thinning, fitting only objects with data of their own, checked settings."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp import InvalidInputError, pose_from_xy_yaw
from ocgp.models import DEFAULT_GP, MultiObjectModel

EE_Z = 0.1


def test_composition_picks_the_largest_upper_bound():
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(1.0, 0.0)])
    multi = MultiObjectModel.build(2, beta=2.0)
    # Object 0: well known, moderate angle near x = -0.05; object 1: unknown there (prior).
    for _ in range(5):
        multi.models[0].observe(pose_from_xy_yaw(-0.05, 0.0, EE_Z), objs[0], 0.1)
    query = pose_from_xy_yaw([-0.05, 0.95], [0.0, 0.0], EE_Z)
    means, variances = multi.predict_each(query, objs)
    upper = means + 2.0 * np.sqrt(variances)
    pred = multi.predict(query, objs)
    np.testing.assert_array_equal(pred.source, np.argmax(upper, axis=0))
    cols = np.arange(2)
    np.testing.assert_allclose(pred.mean, means[pred.source, cols])
    np.testing.assert_allclose(pred.var, variances[pred.source, cols])
    # With beta = 0 the composition is by mean alone: object 0's 0.1 beats object 1's prior 0.
    multi.beta = 0.0
    assert multi.predict(query[:1], objs).source[0] == 0


def test_proximity_gating_and_far_thinning():
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.5, 0.0)])
    multi = MultiObjectModel.build(2, update_radius=0.15, far_keep_every=3)
    robot = pose_from_xy_yaw(-0.05, 0.0, EE_Z)
    masks = [multi.observe(robot, objs, [0.05, 0.0]) for _ in range(9)]
    assert all(m[0] for m in masks)  # near object always learns
    assert sum(m[1] for m in masks) == 3  # far zero-angle samples thinned 1 in 3
    assert multi.models[0].gp.n == 9 and multi.models[1].gp.n == 3
    # A far object with a non-zero angle (moved by something else) is not taught.
    assert not multi.observe(robot, objs, [0.05, 0.2])[1]
    ungated = MultiObjectModel.build(2)
    assert ungated.observe(robot, objs, [0.05, 0.0]).all()


def test_fitting_skips_objects_known_only_from_boundary_samples(rng):
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.5, 0.0)])
    multi = MultiObjectModel.build(2, interaction_radius=0.1)
    multi.initialise_boundary(EE_Z)
    for _ in range(12):
        xy = rng.uniform([-0.08, -0.03], [-0.04, 0.03])
        multi.observe(pose_from_xy_yaw(*xy, EE_Z), objs, [0.05, 0.0])
    assert multi.models[1].n_observed == 0 and multi.models[1].gp.n > 10
    results = multi.fit_hyperparameters()
    assert results[0] is not None and results[1] is None


def test_build_shares_the_defaults_and_passes_the_settings():
    multi = MultiObjectModel.build(3, [0.03, 0.04, 0.05], interaction_radius=0.1, beta=1.5,
                                   update_radius=0.2, far_keep_every=4, zero_angle_tol=0.01)
    assert [m.object_radius for m in multi.models] == [0.03, 0.04, 0.05]
    assert all(m.interaction_radius == 0.1 for m in multi.models)
    assert (multi.beta, multi.update_radius, multi.far_keep_every,
            multi.zero_angle_tol) == (1.5, 0.2, 4, 0.01)
    gp = multi.models[0].gp
    assert gp.kernel.variance == pytest.approx(DEFAULT_GP.signal_std ** 2)
    assert multi.noise_variance == pytest.approx(DEFAULT_GP.noise_std ** 2)


def test_bad_arguments_name_the_field():
    with pytest.raises(InvalidInputError, match="tip_angles"):
        MultiObjectModel.build(2).observe(pose_from_xy_yaw(0, 0, EE_Z),
                                          np.stack([pose_from_xy_yaw(0, 0)] * 2), [0.1])
    with pytest.raises(InvalidInputError, match="beta"):
        MultiObjectModel.build(2, beta=-1.0)
    with pytest.raises(InvalidInputError, match="robot_pose must be one pose"):
        MultiObjectModel.build(1).observe(pose_from_xy_yaw([0, 1], 0, EE_Z),
                                          pose_from_xy_yaw(0, 0)[None], [0.0])
    with pytest.raises(InvalidInputError, match="built for 2"):
        MultiObjectModel.build(2).predict(pose_from_xy_yaw(0, 0, EE_Z),
                                          pose_from_xy_yaw(0, 0)[None])
    with pytest.raises(InvalidInputError, match="at least one object model"):
        MultiObjectModel([])


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda: MultiObjectModel.build(1, interaction_radius=np.inf),
         "interaction_radius must be a finite number > 0 m or None; got inf"),
        (lambda: MultiObjectModel.build(1, object_radii=np.nan), "object_radius must be a finite"),
        (lambda: MultiObjectModel.build(1, beta=np.inf), "beta must be a finite number >= 0"),
        (lambda: MultiObjectModel.build(1, update_radius=np.inf), "update_radius must be a"),
        (lambda: MultiObjectModel.build(1, far_keep_every=-1), "far_keep_every must be >= 0"),
        (lambda: MultiObjectModel.build(1, zero_angle_tol=np.nan), "zero_angle_tol must be a"),
    ],
)
def test_numbers_that_would_become_inf_or_nan_are_refused(make, fragment):
    with pytest.raises(InvalidInputError) as info:
        make()
    assert fragment in str(info.value)


def test_a_batch_asked_again_reuses_only_the_answers_that_still_hold():
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.3, 0.0)])
    multi = MultiObjectModel.build(2, beta=2.0)
    multi.models[0].observe(pose_from_xy_yaw(-0.05, 0.0, EE_Z), objs[0], 0.1)
    multi.models[1].observe(pose_from_xy_yaw(0.25, 0.0, EE_Z), objs[1], 0.05)
    query = pose_from_xy_yaw([-0.05, 0.25, 0.1], [0.0, 0.0, 0.02], EE_Z)
    calls = []
    for m in multi.models:
        original = m.predict_checked

        def counted(robots, pose, _m=m, _orig=original):
            calls.append(_m)
            return _orig(robots, pose)

        m.predict_checked = counted  # type: ignore[method-assign]
    first = multi.predict_each(query, objs)
    moved = objs.copy()
    moved[1, 0] += 0.004  # a robust bound's pose set: only object 1 moves
    multi.predict_each(query, moved)
    assert calls == [multi.models[0], multi.models[1], multi.models[1]]
    again = multi.predict_each(query, objs)
    np.testing.assert_array_equal(again[0], first[0])
    np.testing.assert_array_equal(again[1], first[1])
    # the kept answers are what asking afresh gives
    for i, m in enumerate(multi.models):
        mean, var = type(m).predict_checked(m, query, objs[i])
        np.testing.assert_array_equal(first[0][i], mean)
        np.testing.assert_array_equal(first[1][i], var)
    # learning a point changes the data key: that object alone is asked again
    calls.clear()
    multi.models[0].observe(pose_from_xy_yaw(-0.04, 0.0, EE_Z), objs[0], 0.12)
    multi.predict_each(query, objs)
    assert calls == [multi.models[0]]


def test_an_unseen_object_learns_nothing_from_its_reported_angle():
    # A World reports an unseen object's last estimate, not a measurement: no model learns it.
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.05, 0.0)])
    multi = MultiObjectModel.build(2)
    robot = pose_from_xy_yaw(-0.05, 0.0, EE_Z)
    before = [m.gp.n for m in multi.models]
    added = multi.observe(robot, objs, [0.1, 0.2], seen=np.array([True, False]))
    assert added.tolist() == [True, False]
    assert [m.gp.n for m in multi.models] == [before[0] + 1, before[1]]
    after = pose_from_xy_yaw([0.0, 0.05], [0.0, 0.0])
    step = multi.observe_step(robot, objs, after, [0.1, 0.2], seen=np.array([False, True]))
    assert step.tolist() == [False, True]
    assert multi.observe(robot, objs, [0.1, 0.2], seen=None).tolist() == [True, True]
    with pytest.raises(InvalidInputError, match="seen must be 2 booleans"):
        multi.observe(robot, objs, [0.1, 0.2], seen=np.array([1, 0]))
