"""Symmetry reduction of the object-centric input (``gp.symmetry``) and the displacement
outputs turned with it: the response of a symmetric object to a robot at ``g p`` is its
response at ``p`` turned by ``g``, and the model must learn and predict exactly that."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box, Compound, from_object_frame, pose_from_xy_yaw
from ocgp.models import ObjectCentricModel
from ocgp.models.outcome_map import OutcomeMap

QUARTER = 0.5 * math.pi
SQUARE = Box((0.03, 0.03, 0.08))
RECTANGLE = Box((0.04, 0.03, 0.08))
CASES = {"C4": (SQUARE, 4), "C2": (RECTANGLE, 2), "axial": (None, None)}

coord = st.floats(-0.09, 0.09, allow_nan=False)
small = st.floats(-0.01, 0.01, allow_nan=False)


def turn(v: np.ndarray, angle: float) -> np.ndarray:
    """Rows ``(x, y)`` of ``v`` turned by ``angle`` (rad) counter-clockwise."""
    c, s = math.cos(angle), math.sin(angle)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def away_from_edges(points: np.ndarray, kind: str) -> bool:
    """Whether every point lies clear of the fundamental domain's edges (where a rounding of
    1e-17 may pick the other image) and of the origin."""
    x, y = points[:, 0], points[:, 1]
    if np.any(np.hypot(x, y) < 1e-3):
        return False
    if kind == "C4":
        return bool(np.all(np.abs(np.abs(x) - np.abs(y)) > 1e-6))
    if kind == "C2":
        return bool(np.all(np.abs(x) > 1e-6))
    return True


def group_angles(order: int | None, draw: float) -> list[float]:
    return [draw] if order is None else [k * 2 * math.pi / order for k in range(order)]


@pytest.mark.parametrize("kind", list(CASES))
@settings(max_examples=40, deadline=None)
@given(p=st.tuples(coord, coord), d=st.tuples(small, small, small),
       a=st.floats(-math.pi, math.pi))
def test_reduction_is_invariant_and_the_outputs_turn_back(kind, p, d, a):
    shape, order = CASES[kind]
    outputs = OutcomeMap("tip+displacement", "xy", shape, symmetry=True)
    P = np.array([p])
    assume(away_from_edges(P, kind))
    D = np.array([[0.1, *d]])
    X, theta = outputs.reduce(P)
    reduced = outputs.to_reduced(D, theta)
    for g in group_angles(order, a):
        gP = turn(P, g)
        gD = D.copy()
        gD[:, 1:3] = turn(D[:, 1:3], g)
        gX, gtheta = outputs.reduce(gP)
        np.testing.assert_allclose(gX, X, atol=1e-12)  # one input per orbit
        np.testing.assert_allclose(outputs.to_reduced(gD, gtheta), reduced, atol=1e-12)
    # back from the reduced frame: the mean turns, the variances of dx and dy with it
    var = np.array([[1.0, 2.0, 3.0, 4.0]])
    mean_back, var_back = outputs.from_reduced(reduced, var, theta)
    np.testing.assert_allclose(mean_back, D, atol=1e-12)
    c, s = math.cos(theta[0]), math.sin(theta[0])
    np.testing.assert_allclose(var_back[0], [1.0, c * c * 2 + s * s * 3, s * s * 2 + c * c * 3,
                                             4.0], atol=1e-12)


def learn(model: ObjectCentricModel, obj: np.ndarray, local: np.ndarray,
          targets: np.ndarray) -> None:
    robots = from_object_frame(pose_from_xy_yaw(local[:, 0], local[:, 1], 0.12), obj)
    for j in range(local.shape[0]):
        model.observe(robots[j], obj, targets[j])


@pytest.mark.parametrize("kind", ["C4", "C2"])
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), yaw=st.floats(-math.pi, math.pi))
def test_a_symmetric_box_model_predicts_the_turned_response(kind, seed, yaw):
    shape, order = CASES[kind]
    rng = np.random.default_rng(seed)
    obj = pose_from_xy_yaw(0.05, -0.02, 0.0, yaw)
    local = rng.uniform(-0.08, 0.08, (12, 2))
    queries = rng.uniform(-0.08, 0.08, (10, 2))
    assume(away_from_edges(local, kind) and away_from_edges(queries, kind))
    targets = np.column_stack([rng.uniform(0, 0.2, 12), rng.normal(scale=0.005, size=(12, 2)),
                               rng.normal(scale=0.05, size=12)])
    model = ObjectCentricModel(outcome="tip+displacement", shape=shape, symmetry=True)
    learn(model, obj, local, targets)
    q_robots = from_object_frame(pose_from_xy_yaw(queries[:, 0], queries[:, 1], 0.12), obj)
    mean, var = model.predict_outcome(q_robots, obj)
    for g in group_angles(order, 0.0)[1:]:
        # the same data seen from a turned side: inputs and displacements turned by g
        turned = targets.copy()
        turned[:, 1:3] = turn(targets[:, 1:3], g)
        other = ObjectCentricModel(outcome="tip+displacement", shape=shape, symmetry=True)
        learn(other, obj, turn(local, g), turned)
        np.testing.assert_allclose(other.gp.X, model.gp.X, atol=1e-9)
        np.testing.assert_allclose(other.gp.y, model.gp.y, atol=1e-9)
        # and a query from the turned side is answered by the turned prediction
        g_robots = from_object_frame(pose_from_xy_yaw(*turn(queries, g).T, 0.12), obj)
        g_mean, g_var = model.predict_outcome(g_robots, obj)
        np.testing.assert_allclose(g_mean[:, [0, 3]], mean[:, [0, 3]], atol=1e-9)
        np.testing.assert_allclose(g_mean[:, 1:3], turn(mean[:, 1:3], g), atol=1e-9)
        swap = [2, 1] if round(g / QUARTER) % 2 else [1, 2]
        np.testing.assert_allclose(g_var[:, 1:3], var[:, swap], atol=1e-9)
        np.testing.assert_allclose(g_var[:, [0, 3]], var[:, [0, 3]], atol=1e-9)


def test_an_l_has_no_symmetry_to_reduce_and_off_changes_nothing():
    shape = Compound.l_shape(0.1, 0.08, 0.04, 0.16)
    rng = np.random.default_rng(3)
    local = rng.uniform(-0.08, 0.08, (8, 2))
    targets = rng.normal(scale=0.005, size=(8, 3))
    obj = pose_from_xy_yaw(0.0, 0.0, 0.0, 0.7)
    models = [ObjectCentricModel(outcome="displacement", shape=shape, symmetry=s)
              for s in (True, False)]
    for model in models:
        learn(model, obj, local, targets)
        np.testing.assert_allclose(model.gp.X, local, atol=1e-12)
    np.testing.assert_array_equal(models[0].gp.y, models[1].gp.y)


def test_a_square_learns_a_push_on_one_face_for_all_four():
    """The point of the reduction: data from one side predict the other three."""
    obj = pose_from_xy_yaw(0.0, 0.0)
    local = np.column_stack([np.linspace(-0.06, -0.035, 6), np.zeros(6)])  # on the -x face
    targets = np.column_stack([np.full(6, 0.008), np.zeros(6), np.zeros(6)])  # slides +x
    model = ObjectCentricModel(outcome="displacement", shape=SQUARE, symmetry=True)
    plain = ObjectCentricModel(outcome="displacement", shape=SQUARE)
    for m in (model, plain):
        learn(m, obj, local, targets)
    robot = pose_from_xy_yaw(0.0, 0.045, 0.12)  # on the +y face: the push is along -y
    mean, _ = model.predict_outcome(robot, obj)
    np.testing.assert_allclose(mean[0], [0.0, -0.008, 0.0], atol=5e-4)
    assert np.all(np.abs(plain.predict_outcome(robot, obj)[0]) < 1e-3)  # knows ~nothing there


def test_symmetry_needs_planar_features():
    with pytest.raises(InvalidInputError, match="symmetry needs features 'xy' or 'xyz'"):
        ObjectCentricModel(features="pose", symmetry=True)
