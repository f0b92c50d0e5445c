"""The cross-entropy push planner on stub displacement models: one prediction per horizon step
for all samples (counted), the rollout equals stepping the model by hand, it reaches a goal on
a model it can trust, and it keeps its hard limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box
from ocgp.geometry.outcomes import apply_displacement
from ocgp.geometry.pushes import PushGeometry
from ocgp.planning.push_mpc import NEAR_SLACK_M, PushMPC, PushMPCConfig, goal_error
from ocgp.planning.push_scripted import ScriptedPusher

G = PushGeometry(Box((0.04, 0.03, 0.08)), 0.012)
WS = (-0.35, 0.35, -0.25, 0.25)


class LinearStub:
    """The object moves by the stroke's depth along the push, turns by ``-offset * k``; a
    fixed variance; counts its calls and the rows of each."""

    noise_variance = np.array([1e-6, 1e-6, 1e-4])

    def __init__(self, var: float = 1e-6, turn: float = 8.0) -> None:
        self.var, self.turn = var, turn
        self.calls: list[int] = []

    def predict_push(self, pushes, states):
        p = np.asarray(pushes)
        self.calls.append(p.shape[0])
        mean = np.column_stack([p[:, 2] * np.cos(p[:, 0]), p[:, 2] * np.sin(p[:, 0]),
                                -self.turn * p[:, 1] * p[:, 2] / 0.03])
        return mean, np.full_like(mean, self.var)


class ZeroStub(LinearStub):
    """Knows nothing: predicts no motion with a large variance."""

    def predict_push(self, pushes, states):
        mean, var = super().predict_push(pushes, states)
        return np.zeros_like(mean), np.full_like(var, 1e-3)


def _planner(model, goal=(0.15, 0.05, 0.3), **cfg) -> PushMPC:
    return PushMPC(model, G, goal, 0.02, 10.0, WS, PushMPCConfig(**cfg),
                   np.random.default_rng(0))


@pytest.mark.parametrize(("horizon", "iterations", "samples"), [(3, 3, 128), (2, 1, 16),
                                                               (4, 2, 64)])
def test_one_prediction_per_horizon_step_for_all_samples(horizon, iterations, samples) -> None:
    model = LinearStub()
    decision = _planner(model, horizon=horizon, iterations=iterations,
                        samples=samples).decide([-0.15, 0.0], [0.0, 0.0, 0.0])
    assert model.calls == [samples] * (horizon * iterations)
    assert decision.predict_calls == horizon * iterations
    assert decision.plan.shape == (horizon, 3)


def test_the_rollout_equals_stepping_the_model_by_hand() -> None:
    model = LinearStub(turn=5.0)
    planner = _planner(model, horizon=3)
    pushes = planner._to_pushes(planner._uniform(7))
    state = np.array([0.02, -0.01, 0.4])
    roll = planner.rollout(state, [-0.15, 0.0], pushes)
    s = np.repeat(state[None], 7, axis=0)
    for t in range(3):
        mean, var = model.predict_push(pushes[:, t], s)
        np.testing.assert_allclose(roll["mean"][:, t], mean)
        s = apply_displacement(s[:, 0], s[:, 1], s[:, 2], mean)
        np.testing.assert_allclose(roll["states"][:, t + 1], s, atol=1e-15)
    np.testing.assert_allclose(roll["var"].sum(axis=1), 3 * 1e-6)


def test_on_a_model_it_can_trust_it_reaches_the_goal() -> None:
    model = LinearStub()
    goal = np.array([0.15, 0.05, 0.3])
    planner = _planner(model, goal=tuple(goal))
    state, ee = np.array([0.0, 0.0, 0.0]), np.array([-0.15, 0.0])
    pushes = 0
    for _ in range(30):
        if goal_error(state[None], goal, 0.02, math.radians(10.0))[0] <= 1.0:
            break
        pushes += 1
        d = planner.decide(ee, state)
        assert d.mode == "push" and not d.exploratory
        mean, _ = model.predict_push(d.push[None], state[None])
        state = apply_displacement(state[0], state[1], state[2], mean[0])
    else:
        pytest.fail("the goal was not reached in 30 pushes")
    assert pushes <= 12


def test_a_model_that_knows_nothing_explores() -> None:
    decision = _planner(ZeroStub()).decide([-0.15, 0.0], [0.0, 0.0, 0.0])
    assert decision.mode == "push" and decision.exploratory
    assert decision.cost["info"] > 0


def test_the_pushed_object_keeps_clear_of_obstacles() -> None:
    model = LinearStub()
    goal = (0.2, 0.0, 0.0)
    obstacles = np.array([[0.1, 0.0, 0.04]])  # a bottle on the straight way
    planner = PushMPC(model, G, goal, 0.02, 10.0, WS, PushMPCConfig(), np.random.default_rng(1),
                      obstacles=obstacles)
    state, ee = np.array([0.0, 0.0, 0.0]), np.array([-0.15, 0.0])
    for _ in range(10):
        d = planner.decide(ee, state)
        roll = planner.rollout(state, ee, d.plan[None])
        assert roll["feasible"][0]
        gap = np.hypot(*(roll["states"][0, 1:, :2] - obstacles[0, :2]).T)
        assert np.all(gap > 0.04 + G.shape.circumradius)
        state = roll["states"][0, 1]


class Forbidding:
    bound = math.radians(10.0)

    def upper(self, points):
        return np.full(points.shape[0], 1.0)


def test_no_sequence_within_the_limits_is_stuck() -> None:
    planner = PushMPC(LinearStub(), G, (0.1, 0.0, 0.0), 0.02, 10.0, WS, PushMPCConfig(),
                      constraint=Forbidding())
    decision = planner.decide([-0.15, 0.0], [0.0, 0.0, 0.0])
    assert decision.mode == "stuck" and decision.feasible == 0


def test_the_scripted_pusher_aims_at_the_goal_and_steers_the_turn() -> None:
    pusher = ScriptedPusher(G, (0.1, 0.1, 0.0), 0.02)
    d = pusher.decide([0, 0], [0.0, 0.0, 0.0])
    assert d.push[0] == pytest.approx(math.pi / 4)
    assert d.push[1] == pytest.approx(0.0)
    assert d.push[2] == pytest.approx(0.04)
    turn_left = ScriptedPusher(G, (0.1, 0.0, 0.5), 0.02).decide([0, 0], [0.0, 0.0, 0.0])
    assert turn_left.push[1] < 0.0  # an offset to the right turns it anticlockwise


def test_bad_settings_are_one_line() -> None:
    with pytest.raises(InvalidInputError, match="exceeds mpc.depth_max_m"):
        PushMPC(LinearStub(), G, (0, 0, 0), 0.02, 10.0, WS,
                PushMPCConfig(depth_min_m=0.05, depth_max_m=0.01))
    with pytest.raises(InvalidInputError, match="tolerances must be positive"):
        PushMPC(LinearStub(), G, (0, 0, 0), 0.0, 10.0, WS)


def test_the_workspace_check_equals_checking_every_path_point() -> None:
    from ocgp.geometry import Workspace
    from ocgp.geometry.pushes import push_paths

    planner = _planner(LinearStub(), horizon=1)
    ws = Workspace.coerce(WS)
    rng = np.random.default_rng(5)
    for _ in range(20):  # objects near the edges and corners
        state = np.array([rng.uniform(-0.33, 0.33), rng.uniform(-0.23, 0.23),
                          rng.uniform(-3, 3)])
        ee = state[:2] + rng.uniform(-0.12, 0.12, 2)
        pushes = planner._to_pushes(planner._uniform(64))
        roll = planner.rollout(state, ee, pushes)
        paths = push_paths(G, np.repeat(ee[None], 64, 0), np.repeat(state[None], 64, 0),
                           pushes[:, 0])
        inside = ((paths[..., 0] >= ws.x_min) & (paths[..., 0] <= ws.x_max)
                  & (paths[..., 1] >= ws.y_min) & (paths[..., 1] <= ws.y_max)).all(axis=1)
        after = roll["states"][:, 1, :2]
        def edge(p, keep=G.reach):
            return np.minimum.reduce([p[..., 0] - ws.x_min, ws.x_max - p[..., 0],
                                      p[..., 1] - ws.y_min, ws.y_max - p[..., 1]]) - keep

        centre_ok = (edge(after) >= 0) | (edge(after) >= edge(state[:2]) - NEAR_SLACK_M)
        np.testing.assert_array_equal(roll["feasible"], inside & centre_ok)


class DiscBound:
    """A tip bound above the threshold inside a disc (an unknown bottle's zone); counts the
    points it is asked about."""

    bound = math.radians(10.0)

    def __init__(self, centre, radius) -> None:
        self.centre, self.radius, self.asked = np.asarray(centre), radius, 0

    def upper(self, points):
        self.asked += points.shape[0]
        inside = np.hypot(*(points - self.centre).T) < self.radius
        return np.where(inside, 1.0, 0.0)


def test_the_constrained_rollout_goes_the_other_way_only_where_the_shorter_breaks_it() -> None:
    from ocgp.geometry import Workspace
    from ocgp.geometry.pushes import push_paths

    bound = DiscBound([0.0, -0.12], 0.06)  # a bottle below the box, the end effector left
    planner = PushMPC(LinearStub(), G, (0.15, 0.05, 0.3), 0.02, 10.0, WS,
                      PushMPCConfig(horizon=2), np.random.default_rng(0), constraint=bound)
    ws = Workspace.coerce(WS)
    state, ee = np.array([0.0, 0.0, 0.2]), np.array([-0.13, -0.02])
    pushes = planner._to_pushes(planner._uniform(200))
    roll = planner.rollout(state, ee, pushes)
    keeps = []
    for way in (False, True):  # every sample checked both ways, as a reference
        paths = push_paths(G, np.repeat(ee[None], 200, 0), np.repeat(state[None], 200, 0),
                           pushes[:, 0], longer=way)
        inside = ((paths[..., 0] >= ws.x_min) & (paths[..., 0] <= ws.x_max)
                  & (paths[..., 1] >= ws.y_min) & (paths[..., 1] <= ws.y_max)).all(axis=1)
        up = bound.upper(paths[:, 1:].reshape(-1, 2)).reshape(200, -1)
        keeps.append(inside & (up.max(axis=1) < bound.bound))
    np.testing.assert_array_equal(roll["longer"], ~keeps[0] & keeps[1])
    after = roll["states"][:, 1, :2]
    keep = G.reach
    centre_ok = ((after[:, 0] >= ws.x_min + keep) & (after[:, 0] <= ws.x_max - keep)
                 & (after[:, 1] >= ws.y_min + keep) & (after[:, 1] <= ws.y_max - keep))
    np.testing.assert_array_equal(roll["feasible"], (keeps[0] | keeps[1]) & centre_ok)
    assert 0 < roll["longer"].sum() < 200 and (~keeps[0]).sum() < 200  # both cases occur


def test_an_object_pushed_too_near_an_edge_may_still_be_pushed_back() -> None:
    from ocgp.geometry import Workspace

    ws = Workspace.coerce(WS)
    planner = _planner(LinearStub(), goal=(0.0, -0.1, 0.0), horizon=1)
    state = np.array([0.0, ws.y_min + 0.6 * G.reach, 0.0])  # nearer the edge than its reach
    pushes = planner._to_pushes(planner._uniform(400))
    roll = planner.rollout(state, [0.0, 0.0], pushes)
    dy = roll["states"][:, 1, 1] - state[1]
    assert roll["feasible"].any()
    # only away from the edge, along it, or nearer by at most the slack
    assert np.all(dy[roll["feasible"]] >= -NEAR_SLACK_M - 1e-12)
    assert np.any(dy < -NEAR_SLACK_M) and not np.any(roll["feasible"][dy < -NEAR_SLACK_M])
    decision = planner.decide([0.0, 0.0], state)
    assert decision.mode == "push"


class DriftStub(LinearStub):
    """Every push moves the object a little along +x (a GP's mean between its data)."""

    def predict_push(self, pushes, states):
        mean, var = super().predict_push(pushes, states)
        return np.tile([0.001, 0.0, 0.0], (mean.shape[0], 1)), var


def test_a_model_that_predicts_a_little_drift_everywhere_is_not_stuck_near_an_obstacle() -> None:
    obstacles = np.array([[0.2, 0.0, 0.15]])  # the object is already too near it (on +x)
    planner = PushMPC(DriftStub(), G, (-0.1, 0.0, 0.0), 0.02, 10.0, WS, PushMPCConfig(),
                      np.random.default_rng(0), obstacles=obstacles)
    state = np.array([0.0, 0.0, 0.0])
    assert planner._gaps(state[None])[0, 0] < 0
    assert planner.decide([-0.15, 0.0], state).mode == "push"


def test_the_travel_term_is_the_way_to_each_strokes_start() -> None:
    from ocgp.geometry.pushes import path_length, push_paths, to_world

    model = LinearStub()
    planner = _planner(model, horizon=2, travel_weight=0.5)
    pushes = planner._to_pushes(planner._uniform(9))
    state, ee = np.array([0.02, -0.01, 0.4]), np.array([-0.15, 0.0])
    roll = planner.rollout(state, ee, pushes)
    s = np.repeat(state[None], 9, axis=0)
    way = path_length(push_paths(G, np.repeat(ee[None], 9, 0), s, pushes[:, 0])[:, :-2])
    # back at the first stroke's start, then the way to the second's from there
    start = to_world(s, G.stroke(pushes[:, 0])[0])
    s1 = roll["states"][:, 1]
    way += path_length(push_paths(G, start, s1, pushes[:, 1])[:, :-2])
    np.testing.assert_allclose(roll["travel"], way)
    sc = planner.score(state, roll)
    np.testing.assert_allclose(sc["travel"], 0.5 * way / 0.02)
    off = _planner(model, horizon=2)
    off_roll = off.rollout(state, ee, pushes)
    np.testing.assert_allclose(off_roll["travel"], 0.0)
    np.testing.assert_allclose(sc["total"] - off.score(state, off_roll)["total"],
                               sc["travel"])


class TurnStub(LinearStub):
    """Every push turns the object in place by ``-turn * offset * depth / 3 cm``, from
    whichever face: only the way to the stroke tells the faces apart."""

    def predict_push(self, pushes, states):
        mean, var = super().predict_push(pushes, states)
        mean[:, :2] = 0.0
        return mean, var


def test_with_the_travel_term_it_turns_the_object_from_the_side_it_is_on() -> None:
    state, ee = np.array([0.0, 0.0, 0.0]), np.array([0.0, -0.1])  # the end effector below
    below = []
    for seed in range(4):
        planner = PushMPC(TurnStub(), G, (0.0, 0.0, 0.6), 0.02, 10.0, WS,
                          PushMPCConfig(travel_weight=1.0), np.random.default_rng(seed))
        d = planner.decide(ee, state)
        assert d.mode == "push" and not d.exploratory
        below.append(math.sin(d.push[0]) > 0.7)  # pushed along +y: from the face below
    assert all(below)


def test_following_the_object_the_rollout_stays_behind_it() -> None:
    from ocgp.geometry.pushes import to_world

    model = LinearStub()
    planner = _planner(model, horizon=2, follow_m=0.005, travel_weight=1.0)
    push = np.array([[[0.0, 0.0, 0.03], [0.0, 0.0, 0.03]]])  # twice along +x through the middle
    state = np.zeros(3)
    start = to_world(state[None], G.stroke(push[:, 0])[0])[0]
    roll = planner.rollout(state, start, push)
    # the first stroke from where the end effector is; the second straight from the first's
    # end (standoff back) to its start, as far as the object moved less nothing
    assert roll["travel"][0] == pytest.approx(0.0, abs=1e-9)
    round_ = _planner(model, horizon=2, travel_weight=1.0).rollout(state, start, push)
    assert round_["travel"][0] > 0.025  # back to the start, out to the reach circle and in
    assert _planner(model, horizon=2, follow_m=0.005).rollout(
        state, start, push)["travel"][0] == 0.0
