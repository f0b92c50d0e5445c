"""The planning-grid cache (models.grid_cache through MultiObjectModel.predict_grid) equals a
full re-prediction after any sequence of observations and moves, and the composition rules."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp import InvalidInputError, pose_from_xy_yaw
from ocgp.geometry import check_pose
from ocgp.models import MultiObjectModel

EE_Z = 0.12
GRID_X, GRID_Y = np.meshgrid(np.linspace(-0.25, 0.25, 15), np.linspace(0.0, 0.6, 17))
GRID = pose_from_xy_yaw(GRID_X.ravel(), GRID_Y.ravel(), EE_Z)
START = np.array([[-0.1, 0.3], [0.05, 0.25], [0.15, 0.4]])


def _objects(xy: np.ndarray, yaw: np.ndarray, tilt: float = 0.0) -> np.ndarray:
    poses = pose_from_xy_yaw(xy[:, 0], xy[:, 1], 0.0, yaw)
    if tilt:  # a small tilt about x, so that the rest frame has work to do
        half = 0.5 * tilt
        q = np.array([math.sin(half), 0.0, 0.0, math.cos(half)])
        x, y, z, w = q
        p = poses[:, 3:]
        poses[:, 3:] = np.stack([w * p[:, 0] + p[:, 3] * x + (y * p[:, 2] - z * p[:, 1]),
                                 w * p[:, 1] + p[:, 3] * y + (z * p[:, 0] - x * p[:, 2]),
                                 w * p[:, 2] + p[:, 3] * z + (x * p[:, 1] - y * p[:, 0]),
                                 w * p[:, 3] - x * p[:, 0] - y * p[:, 1] - z * p[:, 2]], 1)
    return poses


def _full(multi: MultiObjectModel, objs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pred = multi.predict(GRID, objs)
    return pred.mean, pred.var


step = st.one_of(
    st.tuples(st.just("observe"), st.integers(0, 2), st.floats(-0.12, 0.12),
              st.floats(-0.12, 0.12), st.floats(0.0, 0.3)),
    st.tuples(st.just("observe"), st.integers(0, 2), st.just(0.0), st.just(0.05),
              st.just(0.1)),  # the same point again: an ill-conditioned GP
    st.tuples(st.just("move"), st.integers(0, 2), st.sampled_from([-0.02, -0.001, 0.0, 0.004]),
              st.floats(0.001, 0.03), st.floats(-0.5, 0.5)),
    st.tuples(st.just("nudge"), st.integers(0, 2), st.floats(-1e-10, 1e-10),
              st.floats(-1e-10, 1e-10), st.floats(-1e-12, 1e-12)),
    st.tuples(st.just("decide"), st.just(0), st.just(0.0), st.just(0.0), st.just(0.0)),
)


@settings(max_examples=30, deadline=None)
@given(st.lists(step, min_size=1, max_size=12), st.sampled_from([None, 0.1]),
       st.sampled_from(["rest", "pose"]), st.sampled_from(["max_ucb", "nearest"]),
       st.sampled_from([0.0, 0.05]))
def test_grid_cache_equals_full_prediction_after_any_sequence(steps, radius, frame,
                                                              composition, tilt):
    """observe (a point near one object, the others see it too), move (a push), nudge (MuJoCo's
    resting drift, below the tolerance), decide: the cached grid equals a full prediction."""
    multi = MultiObjectModel.build(3, 0.04, frame=frame, interaction_radius=radius,
                                   composition=composition)
    if radius is not None:
        multi.initialise_boundary(EE_Z, spacing=0.03)
    xy, yaw = START.copy(), np.zeros(3)
    objs = _objects(xy, yaw, tilt)
    nudged = False
    for kind, i, a, b, c in [*steps, ("decide", 0, 0.0, 0.0, 0.0)]:
        if kind == "observe":
            robot = pose_from_xy_yaw(xy[i, 0] + a, xy[i, 1] + b, EE_Z)
            multi.observe(robot, objs, np.full(3, c))
        elif kind in ("move", "nudge"):
            xy[i] += (a, b)
            yaw[i] += c
            objs = _objects(xy, yaw, tilt)
        cached = multi.predict_grid(GRID, objs)
        mean, var = _full(multi, objs)
        # a nudge may reuse cells within the frame tolerance until they are predicted again;
        # sequences of observations and moves alone are held to 1e-9
        nudged = nudged or kind == "nudge"
        tol = 1e-6 if nudged else 1e-9
        np.testing.assert_allclose(cached.mean, mean, rtol=0, atol=tol)
        np.testing.assert_allclose(cached.var, var, rtol=0, atol=tol)


def test_only_objects_that_learnt_or_moved_are_predicted_again():
    multi = MultiObjectModel.build(3, 0.04, interaction_radius=0.1)
    multi.initialise_boundary(EE_Z, spacing=0.03)
    objs = _objects(START, np.zeros(3))
    multi.predict_grid(GRID, objs)
    cache = multi._grids[0]
    assert (cache.n_computed, cache.n_reused) == (3, 0)
    multi.predict_grid(GRID, objs)
    assert (cache.n_computed, cache.n_reused) == (3, 3)
    # A point near object 0 only (beyond the others' interaction radius).
    # Its frame held: its cells are brought up to date by the new point's row.
    multi.observe(pose_from_xy_yaw(-0.12, 0.3, EE_Z), objs, [0.02, 0.0, 0.0])
    multi.predict_grid(GRID, objs)
    assert (cache.n_computed, cache.n_reused, cache.n_extended) == (3, 5, 1)
    # Object 2 pushed by 1 cm; object 1 drifting by 1e-12 m keeps its cells.
    moved = objs.copy()
    moved[2, 0] += 0.01
    moved[1, 1] += 1e-12
    multi.predict_grid(GRID, moved)
    assert (cache.n_computed, cache.n_reused, cache.n_extended) == (4, 7, 1)
    np.testing.assert_allclose(multi.predict_grid(GRID, moved).mean, _full(multi, moved)[0],
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("kind", ["exact", "sparse"])
def test_objects_that_only_learn_are_updated_incrementally(kind):
    """Without an interaction radius every object learns every point (``oc_plain``): resting
    objects' cells are extended by the new rows, equal to a full prediction to 1e-9; a bounded
    GP that summarised its data is predicted afresh (still equal)."""
    from ocgp.gp import RBF
    from ocgp.gp.sparse import SparseOnlineGP
    from ocgp.models import ObjectCentricModel

    rng = np.random.default_rng(4)
    if kind == "exact":
        multi = MultiObjectModel.build(3, 0.04)
    else:
        models = [ObjectCentricModel(SparseOnlineGP(RBF(lengthscale=0.02, variance=0.09),
                                                    noise_variance=1e-4, budget=12),
                                     object_radius=0.04) for _ in range(3)]
        multi = MultiObjectModel(models)
    objs = _objects(START, np.zeros(3))
    cache = None
    for _ in range(40):
        target = rng.integers(3)
        robot = pose_from_xy_yaw(*(START[target] + rng.uniform(-0.06, 0.06, 2)), EE_Z)
        multi.observe(robot, objs, rng.uniform(0.0, 0.2, 3))
        cached = multi.predict_grid(GRID, objs)
        mean, var = _full(multi, objs)
        np.testing.assert_allclose(cached.mean, mean, rtol=0, atol=1e-9)
        np.testing.assert_allclose(cached.var, var, rtol=0, atol=1e-9)
        cache = multi._grids[0]
    assert cache is not None
    if kind == "exact":
        assert (cache.n_computed, cache.n_extended) == (3, 3 * 39)
    else:  # extended while under the budget of 12 points, then every answer is a fresh one
        assert cache.n_extended >= 3 * 10 and cache.n_computed >= 3 * 25
        assert not any(m.gp.holds_data for m in multi.models)


def test_beyond_the_memory_bound_objects_are_predicted_afresh():
    multi = MultiObjectModel.build(1, 0.04)
    objs = _objects(START[:1], np.zeros(1))
    multi.predict_grid(GRID, objs)
    cache = multi._grids[0]
    cache.max_kept = 3 * GRID.shape[0]  # V of up to three points
    for k in range(5):
        multi.observe(pose_from_xy_yaw(-0.1 + 0.01 * k, 0.3, EE_Z), objs, [0.05])
        np.testing.assert_allclose(multi.predict_grid(GRID, objs).var, _full(multi, objs)[1],
                                   rtol=0, atol=1e-9)
    assert cache.n_extended == 3 and cache.n_computed == 3
    with pytest.raises(InvalidInputError, match="max_kept must be an integer >= 0; got -1"):
        type(cache)(GRID, 1, max_kept=-1)


def test_zero_tolerance_reuses_only_identical_frames():
    multi = MultiObjectModel.build(2, 0.04, interaction_radius=0.1, frame_tolerance=0.0)
    objs = _objects(START[:2], np.zeros(2))
    multi.predict_grid(GRID, objs)
    drift = objs.copy()
    drift[0, 0] += 1e-15
    multi.predict_grid(GRID, drift)
    assert multi._grids[0].n_computed == 3


def test_a_changed_gp_behind_the_models_back_is_noticed():
    multi = MultiObjectModel.build(1, 0.04)
    objs = _objects(START[:1], np.zeros(1))
    before = multi.predict_grid(GRID, objs).mean.copy()
    multi.models[0].gp.add(np.array([[-0.01, 0.0]]), [0.2])
    after = multi.predict_grid(GRID, objs).mean
    assert not np.allclose(before, after)
    np.testing.assert_allclose(after, _full(multi, objs)[0], rtol=0, atol=1e-12)
    multi.models[0].gp.kernel.theta = multi.models[0].gp.kernel.theta + 0.1
    np.testing.assert_allclose(multi.predict_grid(GRID, objs).var, _full(multi, objs)[1],
                               rtol=0, atol=1e-12)


def test_the_cached_answers_cannot_be_modified():
    multi = MultiObjectModel.build(2, 0.04)
    objs = _objects(START[:2], np.zeros(2))
    pred = multi.predict_grid(GRID, objs)
    pred.mean[:] = 1.0  # the composed answer is the caller's own copy
    np.testing.assert_allclose(multi.predict_grid(GRID, objs).mean, _full(multi, objs)[0])


def test_nearest_composition_picks_the_nearest_object():
    """Without an interaction radius, an untouched far object's prior upper bound wins every
    max_ucb query; "nearest" lets only the nearest object answer."""
    objs = _objects(np.array([[0.0, 0.0], [0.5, 0.0]]), np.zeros(2))
    query = pose_from_xy_yaw([-0.05, 0.02, 0.3, 0.55], [0.0, 0.01, 0.0, 0.0], EE_Z)
    paper = MultiObjectModel.build(2)
    nearest = MultiObjectModel.build(2, composition="nearest")
    for model in (paper, nearest):
        for _ in range(5):
            model.models[0].observe(query[0], objs[0], 0.01)
    np.testing.assert_array_equal(nearest.predict(query, objs).source, [0, 0, 1, 1])
    assert paper.predict(query[:1], objs).source[0] == 1  # the untrained prior wins
    means, variances = nearest.predict_each(query, objs)
    pred = nearest.predict(query, objs)
    np.testing.assert_array_equal(pred.mean, means[[0, 0, 1, 1], np.arange(4)])
    np.testing.assert_array_equal(pred.var, variances[[0, 0, 1, 1], np.arange(4)])
    np.testing.assert_array_equal(nearest.predict_grid(query, objs).source, [0, 0, 1, 1])


def test_composition_is_checked_saved_and_loaded(tmp_path):
    with pytest.raises(InvalidInputError, match="composition must be one of max_ucb, nearest"):
        MultiObjectModel.build(2, composition="sum")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="frame_tolerance"):
        MultiObjectModel.build(2, frame_tolerance=-1.0)
    model = MultiObjectModel.build(2, composition="nearest", frame_tolerance=1e-8)
    model.save(tmp_path / "m.npz")
    from ocgp.models import load_model

    loaded = load_model(tmp_path / "m.npz")
    assert isinstance(loaded, MultiObjectModel)
    assert (loaded.composition, loaded.frame_tolerance) == ("nearest", 1e-8)
    old = {k: v for k, v in model.to_arrays().items()
           if k not in ("composition", "frame_tolerance")}
    assert MultiObjectModel.from_arrays(old).composition == "max_ucb"  # files before it


def test_default_predict_is_the_papers_composition():
    multi = MultiObjectModel.build(3, 0.04, interaction_radius=0.1)
    multi.initialise_boundary(EE_Z, spacing=0.03)
    objs = _objects(START, np.zeros(3))
    multi.observe(pose_from_xy_yaw(-0.1, 0.25, EE_Z), objs, [0.05, 0.0, 0.0])
    means, variances = multi.predict_each(GRID, objs)
    source = np.argmax(means + 2.0 * np.sqrt(variances), axis=0)
    pred = multi.predict(GRID, check_pose(objs))
    np.testing.assert_array_equal(pred.source, source)
    np.testing.assert_array_equal(pred.mean, means[source, np.arange(len(source))])
