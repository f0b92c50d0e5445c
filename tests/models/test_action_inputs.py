"""Action inputs (``gp.action_inputs``): the commanded push direction in the object's frame
(object-centric) or the world's (full-state). Turning the world, the object and the push
together must leave the object-centric input as it was; a symmetry element applied to robot
and push together must too; missing or malformed actions are one line."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box, pose_from_xy_yaw
from ocgp.models import FullStateModel, MultiObjectModel, ObjectCentricModel
from ocgp.models.actions import action_directions, directions_in_frame, towards_nearest
from ocgp.models.defaults import DEFAULT_GP

EE_Z = 0.12
SQUARE = Box((0.03, 0.03, 0.08))
RECTANGLE = Box((0.04, 0.03, 0.08))
SHAPES = {"bottle": None, "square": SQUARE, "rectangle": RECTANGLE}

coord = st.floats(-0.08, 0.08, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)


def turn(v: np.ndarray, a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def model(shape=None, features="xy", symmetry=False, **kw) -> ObjectCentricModel:
    dim = {"xy": 2, "xyz": 3, "axisymmetric": 2, "pose": 7}[features] + 2
    return ObjectCentricModel(DEFAULT_GP.make_gp(dim, ("dx", "dy", "dyaw")), features,
                              outcome="displacement", shape=shape, symmetry=symmetry,
                              action_inputs=True, **kw)


def inputs(m: ObjectCentricModel, robot_xy, object_xyyaw, move) -> np.ndarray:
    robots = pose_from_xy_yaw(robot_xy[:, 0], robot_xy[:, 1], EE_Z)
    obj = pose_from_xy_yaw(object_xyyaw[0], object_xyyaw[1], yaw=object_xyyaw[2])
    inside, X = m.query_inputs(robots, obj, move)
    assert inside is None
    return X


@pytest.mark.parametrize(("name", "features", "symmetry"),
                         [("bottle", "xy", False), ("bottle", "axisymmetric", False),
                          ("rectangle", "xy", False), ("rectangle", "xyz", True),
                          ("square", "xy", True), ("bottle", "xy", True)])
@settings(max_examples=40, deadline=None)
@given(p=st.tuples(coord, coord), o=st.tuples(coord, coord, angle), u=angle, phi=angle,
       shift=st.tuples(coord, coord))
def test_turning_world_and_push_together_leaves_the_input(name, features, symmetry, p, o, u,
                                                          phi, shift):
    m = model(SHAPES[name], features, symmetry)
    robot = np.array([p]) + np.array(o[:2])  # the robot near the object
    local = turn(np.array(p), -o[2])  # the robot in the object's frame
    assume(np.hypot(*p) > 1e-3)
    if symmetry:  # clear of the fundamental domain's edges (a rounding picks either image)
        assume(abs(local[0]) > 1e-6 and abs(local[1]) > 1e-6
               and abs(abs(local[0]) - abs(local[1])) > 1e-6)
    move = 0.01 * np.array([[math.cos(u), math.sin(u)]])
    before = inputs(m, robot, o, move)
    # the rigid motion: turn by phi about the world origin, then shift
    robot2 = turn(robot, phi) + np.array(shift)
    obj2 = (*(turn(np.array(o[:2]), phi) + np.array(shift)), o[2] + phi)
    after = inputs(m, robot2, obj2, turn(move, phi))
    np.testing.assert_allclose(after, before, atol=1e-9)
    assert before.shape == (1, (3 if features == "xyz" else 2) + 2)


@pytest.mark.parametrize(("shape", "order"), [(SQUARE, 4), (RECTANGLE, 2)])
@settings(max_examples=40, deadline=None)
@given(p=st.tuples(coord, coord), u=angle)
def test_a_symmetry_element_on_robot_and_push_gives_one_reduced_input(shape, order, p, u):
    """The object's frame at the origin: the robot at ``g p`` pushing along ``g u`` is the
    same configuration as at ``p`` along ``u`` for every ``g`` of the group."""
    m = model(shape, "xy", symmetry=True)
    P = np.array([p])
    x, y = P[0]
    assume(np.hypot(x, y) > 1e-3 and abs(abs(x) - abs(y)) > 1e-6 and abs(x) > 1e-6
           and abs(y) > 1e-6)
    U = np.array([[math.cos(u), math.sin(u)]])
    ref = inputs(m, P, (0.0, 0.0, 0.0), U)
    for k in range(order):
        g = 2 * math.pi * k / order
        np.testing.assert_allclose(inputs(m, turn(P, g), (0.0, 0.0, 0.0), turn(U, g)), ref,
                                   atol=1e-12)
    # a push along another direction is another input
    other = inputs(m, P, (0.0, 0.0, 0.0), turn(U, 0.5 * math.pi))
    assert not np.allclose(other, ref)


def test_the_direction_is_scaled_and_a_zero_move_has_none():
    dirs = action_directions([[0.02, 0.0], [0.0, 0.0], [-0.003, 0.004]], 3)
    np.testing.assert_allclose(dirs, [[1, 0], [0, 0], [-0.6, 0.8]])
    m = model(RECTANGLE, action_scale=0.05)
    X = inputs(m, np.array([[0.06, 0.01]]), (0.0, 0.0, 0.5 * math.pi), [0.0, 0.01])
    # world +y is the object's +x when the object is turned a quarter
    np.testing.assert_allclose(X[0, 2:], [0.05, 0.0], atol=1e-12)
    frame = pose_from_xy_yaw(0.0, 0.0, yaw=0.25 * math.pi)
    np.testing.assert_allclose(directions_in_frame(np.array([[1.0, 0.0]]), frame),
                               [[math.sqrt(0.5), -math.sqrt(0.5)]])


def test_towards_nearest_points_at_the_nearest_centre():
    moves = towards_nearest(np.array([[0.0, 0.0], [0.29, 0.0]]), np.array([[0.1, 0.0],
                                                                            [0.3, 0.1]]))
    np.testing.assert_allclose(moves, [[0.1, 0.0], [0.01, 0.1]])


def test_the_models_learn_and_predict_the_push_they_are_given():
    """A push along x moves the object; the same position reached along y does not. With
    action inputs the model tells the two apart, without them it averages."""
    obj = pose_from_xy_yaw(0.0, 0.0)
    robots = pose_from_xy_yaw(np.full(6, -0.05), np.linspace(-0.01, 0.01, 6), EE_Z)
    along_x, along_y = np.tile([0.01, 0.0], (6, 1)), np.tile([0.0, 0.01], (6, 1))
    targets = np.tile([0.01, 0.0, 0.0], (6, 1))
    with_actions = model(RECTANGLE)
    without = ObjectCentricModel(DEFAULT_GP.make_gp(2, ("dx", "dy", "dyaw")), "xy",
                                 outcome="displacement", shape=RECTANGLE)
    for k in range(6):
        with_actions.observe(robots[k], obj, targets[k], actions=along_x[k])
        with_actions.observe(robots[k], obj, np.zeros(3), actions=along_y[k])
        without.observe(robots[k], obj, targets[k])
        without.observe(robots[k], obj, np.zeros(3))
    q = pose_from_xy_yaw(-0.05, 0.0, EE_Z)
    dx_x = with_actions.predict_outcome(q, obj, actions=[0.01, 0.0])[0][0, 0]
    dx_y = with_actions.predict_outcome(q, obj, actions=[0.0, 0.01])[0][0, 0]
    assert dx_x > 0.008 and abs(dx_y) < 0.002
    assert 0.003 < without.predict_outcome(q, obj)[0][0, 0] < 0.007


def test_full_state_takes_the_world_direction():
    fs = FullStateModel(1, DEFAULT_GP.make_gp(6, ("dx[0]", "dy[0]", "dyaw[0]")),
                        outcome="displacement", action_inputs=True, action_scale=0.03)
    X = fs.inputs(pose_from_xy_yaw(0.1, 0.2, EE_Z), pose_from_xy_yaw(0.0, 0.0, yaw=1.0)[None],
                  [0.0, -0.02])
    np.testing.assert_allclose(X[0], [0.1, 0.2, 0.0, 0.0, 0.0, -0.03])
    assert fs.input_dim == 6
    fs.initialise(pose_from_xy_yaw([0.1, 0.2], [0.0, 0.0], EE_Z),
                  pose_from_xy_yaw(0.0, 0.0)[None])  # known samples need no action
    assert fs.gp.n == 2


@pytest.mark.parametrize(("call", "fragment"), [
    (lambda m, r, o: m.predict_outcome(r, o), "pass actions, the commanded moves (1, 2)"),
    (lambda m, r, o: m.observe(r, o, np.zeros(3)), "pass actions"),
    (lambda m, r, o: m.predict_outcome(r, o, actions=[[0.01, 0.0, 0.0]]),
     "actions must be 1 finite commanded move(s)"),
    (lambda m, r, o: m.predict_outcome(r, o, actions=[math.nan, 0.0]), "actions must be"),
])
def test_missing_or_bad_actions_are_one_line(call, fragment):
    m = model(RECTANGLE)
    with pytest.raises(InvalidInputError) as info:
        call(m, pose_from_xy_yaw(-0.05, 0.0, EE_Z), pose_from_xy_yaw(0.0, 0.0))
    assert fragment in str(info.value)
    assert "\n" not in str(info.value)


def test_action_inputs_refuse_input_noise_and_the_grid():
    with pytest.raises(InvalidInputError, match="does not combine with input_noise"):
        model(RECTANGLE, input_noise=True)
    multi = MultiObjectModel.build(1, outcome="displacement", shapes=[RECTANGLE],
                                   action_inputs=True)
    assert multi.models[0].gp.input_dim == 4
    with pytest.raises(InvalidInputError, match="predict_grid has no actions"):
        multi.predict_grid(pose_from_xy_yaw(0.0, 0.0, EE_Z), pose_from_xy_yaw(0.0, 0.0)[None])


def test_a_saved_model_keeps_its_action_inputs(tmp_path):
    multi = MultiObjectModel.build(2, outcome="displacement", shapes=[RECTANGLE, SQUARE],
                                   symmetry=True, action_inputs=True, action_scale=0.03)
    objects = np.stack([pose_from_xy_yaw(0.0, 0.0, yaw=0.3), pose_from_xy_yaw(0.2, 0.0)])
    after = objects.copy()
    after[:, 0] += 0.004
    robot = pose_from_xy_yaw(-0.05, 0.01, EE_Z)
    multi.observe_step(robot, objects, after, actions=[0.01, 0.002])
    multi.save(tmp_path / "m.npz")
    with np.load(tmp_path / "m.npz") as data:
        loaded = MultiObjectModel.from_arrays(dict(data))
    assert loaded.action_inputs and loaded.models[1].action_scale == 0.03
    queries = pose_from_xy_yaw([-0.05, 0.15], [0.0, 0.02], EE_Z)
    moves = [[0.01, 0.0], [0.0, -0.01]]
    for a, b in zip(multi.predict_outcome_each(queries, objects, actions=moves),
                    loaded.predict_outcome_each(queries, objects, actions=moves), strict=True):
        np.testing.assert_array_equal(a, b)
    fs = FullStateModel(2, DEFAULT_GP.make_gp(8, [f"{n}[{i}]" for i in range(2)
                                                  for n in ("dx", "dy", "dyaw")]),
                        outcome="displacement", action_inputs=True)
    fs.observe_step(robot, objects, after, actions=[0.01, 0.0])
    again = FullStateModel.from_arrays(fs.to_arrays())
    assert again.action_inputs and again.input_dim == 8


def test_without_the_option_nothing_changes():
    plain = ObjectCentricModel(outcome="displacement", shape=RECTANGLE,
                               gp=DEFAULT_GP.make_gp(2, ("dx", "dy", "dyaw")))
    assert not plain.action_inputs and "action_scale" not in plain.to_arrays()
    fs = FullStateModel(1)
    assert fs.input_dim == 4 and "action_scale" not in fs.to_arrays()
