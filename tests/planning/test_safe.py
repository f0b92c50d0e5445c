"""SafePlanner, the mode machine, against stub models of known mean and sigma (no GP, no sim)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.planning import (
    MODES,
    DiscGoal,
    HalfPlaneGoal,
    SafePlanner,
    SafePlannerConfig,
    Workspace,
)
from ocgp.planning.stubs import FieldModel

WS = Workspace(-0.3, 0.3, 0.0, 0.6)
GOAL = HalfPlaneGoal.y_at_least(0.5)
NO_OBJECTS = np.zeros((0, 7))
CFG = SafePlannerConfig(threshold_deg=10.0)
H = CFG.threshold
LOW_SIGMA = 0.005  # rad: well known everywhere


def const(value):
    return lambda xy, objs: np.full(len(xy), value)


def wall(y0=0.3, width=0.02, height=0.5, gap_x=None, gap_w=0.03):
    """Mean field: a ridge of tip angle along y = y0, optionally with a gap at gap_x."""

    def mean(xy, objs):
        ridge = height * np.exp(-0.5 * ((xy[:, 1] - y0) / width) ** 2)
        if gap_x is None:
            return ridge
        return ridge * (1.0 - np.exp(-0.5 * ((xy[:, 0] - gap_x) / gap_w) ** 2))

    return mean


def upper_on_segment(model, a, b, beta=CFG.beta, spacing=2e-4):
    """Largest upper bound on the segment a -> b sampled at ``spacing``."""
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / spacing)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    xy = a + t * (b - a)
    mean, var = model.predict(pose_from_xy_yaw(xy[:, 0], xy[:, 1]), NO_OBJECTS)
    return float(np.max(mean + beta * np.sqrt(var)))


def run(planner, ee, objects=NO_OBJECTS, steps=400, tips=None, on_step=None):
    """Drive the planner with the target as the next position; returns the decisions."""
    decisions = []
    ee = np.asarray(ee, dtype=float)
    for _ in range(steps):
        d = planner.decide(ee, objects, tips)
        decisions.append((ee.copy(), d))
        if d.finished:
            break
        if on_step is not None:
            on_step(ee, d)
        ee = d.target_xy
    return decisions


# ---------------------------------------------------------------------------- validation


def test_constructor_and_decide_validate_inputs():
    model = FieldModel(const(0.0), const(LOW_SIGMA))
    with pytest.raises(InvalidInputError, match="model must have predict"):
        SafePlanner(object(), WS, GOAL)
    with pytest.raises(InvalidInputError, match="goal must have contains"):
        SafePlanner(model, WS, goal=(0.0, 0.5))
    with pytest.raises(InvalidInputError, match="does not meet workspace"):
        SafePlanner(model, WS, HalfPlaneGoal.y_at_least(2.0))
    with pytest.raises(InvalidInputError, match="config must be a SafePlannerConfig"):
        SafePlanner(model, WS, GOAL, config={"beta": 2.0})
    planner = SafePlanner(model, WS, GOAL, CFG)
    with pytest.raises(InvalidInputError, match=r"ee_xy has shape \(3,\)"):
        planner.decide(np.zeros(3), NO_OBJECTS)
    with pytest.raises(InvalidInputError, match="object_poses"):
        planner.decide(np.zeros(2), np.zeros((2, 6)))
    objs = pose_from_xy_yaw(np.array([0.0, 0.1]), np.array([0.3, 0.3]))
    with pytest.raises(InvalidInputError, match=r"last_tip_angles has shape \(3,\); expected"):
        planner.decide(np.zeros(2), objs, np.zeros(3))


def test_bad_model_output_is_reported():
    bad = FieldModel(const(0.0), const(LOW_SIGMA))
    bad.predict = lambda robot_poses, object_poses: (np.zeros(3), np.zeros(3))  # type: ignore
    planner = SafePlanner(bad, WS, GOAL, CFG)
    with pytest.raises(InvalidInputError, match=r"model.predict returned mean \(3,\)"):
        planner.decide(np.array([0.0, 0.05]), NO_OBJECTS)
    nan = FieldModel(const(float("nan")), const(LOW_SIGMA))
    with pytest.raises(InvalidInputError, match="non-finite"):
        SafePlanner(nan, WS, GOAL, CFG).decide(np.array([0.0, 0.05]), NO_OBJECTS)


# ---------------------------------------------------------------------------- exploit


def test_follows_the_safe_gap_to_the_goal():
    model = FieldModel(wall(gap_x=0.15), const(LOW_SIGMA))
    planner = SafePlanner(model, WS, GOAL, CFG, ee_height=0.12)
    decisions = run(planner, [-0.1, 0.05])
    final = decisions[-1][1]
    assert final.mode == "done"
    assert GOAL.contains(decisions[-1][0])
    modes = {d.mode for _, d in decisions}
    assert modes == {"exploit", "done"}
    crossing = [ee for ee, _ in decisions if abs(ee[1] - 0.3) < 0.02]
    assert crossing and all(abs(p[0] - 0.15) < 0.03 for p in crossing)
    for ee, d in decisions[:-1]:
        assert np.linalg.norm(d.target_xy - ee) <= CFG.step_size + 1e-9
        assert upper_on_segment(model, ee, d.target_xy) < H
        assert d.target_pose[2] == 0.12
        assert d.target_pose[:2] == pytest.approx(d.target_xy)


def test_checks_the_whole_segment_not_only_its_end():
    # A 3 mm ridge along y = 0.2 for x < 0.1: grid nodes on both sides of it are safe, so only
    # the segment checks (lazy edge checks and the step check) can see it.
    def mean(xy, objs):
        ridge = 0.5 * np.exp(-0.5 * ((xy[:, 1] - 0.2) / 0.0015) ** 2)
        return ridge * (xy[:, 0] < 0.1)

    model = FieldModel(mean, const(LOW_SIGMA))
    planner = SafePlanner(model, WS, GOAL, CFG)
    decisions = run(planner, [-0.2, 0.05])
    assert decisions[-1][1].mode == "done"
    for ee, d in decisions[:-1]:
        assert upper_on_segment(model, ee, d.target_xy, spacing=5e-5) < H
        if (ee[1] - 0.2) * (d.target_xy[1] - 0.2) < 0:  # the move crosses y = 0.2
            assert min(ee[0], d.target_xy[0]) >= 0.1 - 1e-9


def test_disc_goal_is_reached_and_entered():
    model = FieldModel(const(0.0), const(LOW_SIGMA))
    goal = DiscGoal(center=(0.2, 0.45), radius=0.03)
    planner = SafePlanner(model, WS, goal, CFG)
    decisions = run(planner, [-0.2, 0.05])
    assert decisions[-1][1].mode == "done"
    assert goal.contains(decisions[-1][0])
    # Open space: the path is nearly straight.
    length = sum(np.linalg.norm(d.target_xy - ee) for ee, d in decisions[:-1])
    assert length < 1.05 * (np.linalg.norm(np.array([0.4, 0.4])) - 0.03) + 0.01


def test_replans_from_current_object_poses():
    # One object whose bump blocks the way; where it stands decides which side is taken.
    def mean(xy, objs):
        d2 = np.sum((xy[:, None, :] - objs[None, :, :2]) ** 2, axis=-1)
        return np.max(0.5 * np.exp(-0.5 * d2 / 0.05**2), axis=1)

    model = FieldModel(mean, const(LOW_SIGMA))
    planner = SafePlanner(model, WS, GOAL, CFG)
    ee = np.array([0.0, 0.1])
    left = planner.decide(ee, pose_from_xy_yaw(-0.05, 0.25)[None])
    planner.reset()
    right = planner.decide(ee, pose_from_xy_yaw(0.05, 0.25)[None])
    assert left.mode == right.mode == "exploit"

    def x_at_row(d):
        path = d.path_xy
        return path[np.argmin(np.abs(path[:, 1] - 0.25)), 0]

    assert x_at_row(left) > 0.02 and x_at_row(right) < -0.02


# ---------------------------------------------------------------------------- safety property


@st.composite
def bump_fields(draw):
    n = draw(st.integers(1, 6))
    centers = np.array([[draw(st.floats(-0.3, 0.3)), draw(st.floats(0.0, 0.6))] for _ in range(n)])
    amps = np.array([draw(st.floats(0.05, 0.5)) for _ in range(n)])
    widths = np.array([draw(st.floats(0.02, 0.08)) for _ in range(n)])
    sigma_far = draw(st.floats(0.01, 0.2))
    known = np.array([draw(st.floats(-0.3, 0.3)), draw(st.floats(0.0, 0.6))])
    ee = known + np.array([draw(st.floats(-0.05, 0.05)), draw(st.floats(-0.05, 0.05))])
    return centers, amps, widths, sigma_far, known, WS.clip(ee)


def make_field(centers, amps, widths, sigma_far, known):
    def mean(xy, objs):
        d2 = np.sum((xy[:, None, :] - centers[None]) ** 2, axis=-1)
        return np.max(amps * np.exp(-0.5 * d2 / widths**2), axis=1)

    def std(xy, objs):
        r = np.linalg.norm(xy - known, axis=-1)
        return LOW_SIGMA + (sigma_far - LOW_SIGMA) * np.clip((r - 0.08) / 0.1, 0.0, 1.0)

    return FieldModel(mean, std)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(field=bump_fields(), steps=st.integers(1, 6))
def test_every_move_stays_in_the_safe_set(field, steps):
    centers, amps, widths, sigma_far, known, ee = field
    model = make_field(centers, amps, widths, sigma_far, known)
    cfg = SafePlannerConfig(threshold_deg=10.0, segment_spacing=0.001, max_grid_points=600)
    planner = SafePlanner(model, WS, GOAL, cfg)
    # The fields' slopes are below 0.61 * 0.5 / 0.02 + 0.2 / 0.1 < 18 rad/m, so between two
    # checked samples 1 mm apart the upper bound can exceed them by at most ~9 mrad.
    tol = 18.0 * 0.0005 * (1 + cfg.beta)
    for _ in range(steps):
        d = planner.decide(ee, NO_OBJECTS)
        assert d.mode in MODES
        if d.mode in ("exploit", "explore"):
            assert upper_on_segment(model, ee, d.target_xy, spacing=1e-4) < H + tol
            assert np.linalg.norm(d.target_xy - ee) <= cfg.step_size + 1e-9
        if d.finished:
            break
        ee = d.target_xy


# ---------------------------------------------------------------------------- explore


def frontier_field(right_sigma=0.15, left_mean=0.5, left_sigma=LOW_SIGMA, y0=0.2):
    """Known and free below y0; beyond, left half known-unsafe, right half uncertain."""

    def mean(xy, objs):
        beyond = xy[:, 1] > y0
        return np.where(beyond & (xy[:, 0] < 0.0), left_mean, 0.0)

    def std(xy, objs):
        beyond = xy[:, 1] > y0
        return np.where(beyond, np.where(xy[:, 0] < 0.0, left_sigma, right_sigma), LOW_SIGMA)

    return FieldModel(mean, std)


def test_explores_the_uncertain_frontier_when_blocked():
    model = frontier_field()
    planner = SafePlanner(model, WS, GOAL, CFG)
    ee = np.array([-0.15, 0.12])
    d = planner.decide(ee, NO_OBJECTS)
    assert d.mode == "explore"
    # The expander borders the uncertain (right) half, not the known-unsafe (left) one.
    assert d.expander_xy[0] >= -1e-9 and d.expander_xy[1] <= 0.2
    assert d.frontier_xy[1] > 0.2 and d.frontier_xy[0] >= 0.0
    assert d.info["frontier_sigma_deg"] == pytest.approx(math.degrees(0.15))
    assert np.linalg.norm(d.target_xy - d.expander_xy) < np.linalg.norm(ee - d.expander_xy)
    assert upper_on_segment(model, ee, d.target_xy) < H


def test_explore_prefers_the_more_uncertain_of_equal_frontiers():
    def std(xy, objs):
        beyond = xy[:, 1] > 0.2
        return np.where(beyond, np.where(xy[:, 0] < 0.0, 0.1, 0.2), LOW_SIGMA)

    model = FieldModel(const(0.0), std)
    cfg = SafePlannerConfig(threshold_deg=10.0, explore_risk_weight=0.0)
    d = SafePlanner(model, WS, GOAL, cfg).decide(np.array([-0.0075, 0.1]), NO_OBJECTS)
    assert d.mode == "explore"
    assert d.frontier_xy[0] >= 0.0
    assert d.info["frontier_sigma_deg"] == pytest.approx(math.degrees(0.2))


class LearningStub(FieldModel):
    """Known mean everywhere; sigma shrinks around the positions the loop observed."""

    def __init__(self, mean, sigma_f=0.15, lengthscale=0.03, start=(0.0, 0.05)):
        self.visited = [np.asarray(start, dtype=float)]
        self.sigma_f, self.ls = sigma_f, lengthscale

        def std(xy, objs):
            v = np.array(self.visited)
            d2 = np.min(np.sum((xy[:, None, :] - v[None]) ** 2, axis=-1), axis=1)
            return LOW_SIGMA + self.sigma_f * np.sqrt(1.0 - np.exp(-0.5 * d2 / self.ls**2))

        super().__init__(mean, std)

    def visit(self, xy):
        self.visited.append(np.asarray(xy, dtype=float).copy())


def test_explores_then_exploits_as_the_safe_set_grows():
    model = LearningStub(wall(gap_x=0.15))
    planner = SafePlanner(model, WS, GOAL, CFG)
    decisions = run(planner, [0.0, 0.05], steps=600, on_step=lambda ee, d: model.visit(d.target_xy))
    modes = [d.mode for _, d in decisions]
    assert modes[-1] == "done", decisions[-1][1].reason
    assert modes[0] == "explore" and "exploit" in modes
    assert modes.index("exploit") > modes.index("explore")
    for ee, d in decisions[:-1]:
        # Probing: moves into space that is not yet known are short.
        if d.mode == "explore" and d.info["cautious"] is False:
            assert np.linalg.norm(d.target_xy - ee) <= CFG.step_size + 1e-9
        assert wall(gap_x=0.15)(d.target_xy[None], NO_OBJECTS)[0] < H


# ---------------------------------------------------------------------------- stuck


def test_stuck_when_the_goal_is_cut_off_by_known_unsafe_cells():
    model = FieldModel(wall(), const(LOW_SIGMA))
    planner = SafePlanner(model, WS, GOAL, CFG)
    ee = np.array([0.0, 0.1])
    d = planner.decide(ee, NO_OBJECTS)
    assert d.mode == "stuck" and d.finished
    assert "cut off" in d.reason or "no frontier" in d.reason
    assert d.target_xy == pytest.approx(ee)


def test_stuck_when_enclosed():
    def mean(xy, objs):
        return np.where(np.linalg.norm(xy - np.array([0.0, 0.1]), axis=1) < 0.004, 0.0, 0.5)

    planner = SafePlanner(FieldModel(mean, const(LOW_SIGMA)), WS, GOAL, CFG)
    d = planner.decide(np.array([0.0, 0.1]), NO_OBJECTS)
    assert d.mode == "stuck"
    assert "no safe move" in d.reason


def test_steps_out_of_a_pocket_smaller_than_the_grid():
    center = np.array([0.0075, 0.0975])  # at least 1 cm from every grid node

    def mean(xy, objs):
        return np.where(np.linalg.norm(xy - center, axis=1) < 0.009, 0.0, 0.5)

    model = FieldModel(mean, const(LOW_SIGMA))
    planner = SafePlanner(model, WS, GOAL, CFG)
    ee = center + np.array([-0.004, 0.0])
    d = planner.decide(ee, NO_OBJECTS)
    assert d.mode == "explore" and "safest point nearby" in d.reason
    assert np.linalg.norm(d.target_xy - ee) == pytest.approx(CFG.probe_step)
    assert upper_on_segment(model, ee, d.target_xy) < H


def test_stuck_after_probing_a_frontier_that_never_opens():
    # Uncertain beyond y = 0.2, and the stub never learns: probes cannot grow the safe set.
    ws = Workspace(-0.05, 0.05, 0.0, 0.4)
    goal = HalfPlaneGoal.y_at_least(0.35)
    model = FieldModel(const(0.0), lambda xy, o: np.where(xy[:, 1] > 0.2, 0.15, LOW_SIGMA))
    cfg = SafePlannerConfig(threshold_deg=10.0, max_steps=400)
    decisions = run(SafePlanner(model, ws, goal, cfg), [0.0, 0.05], steps=500)
    last = decisions[-1][1]
    assert last.mode == "stuck"
    assert "probed" in last.reason or "no movement" in last.reason
    assert len(decisions) < 300


def test_stuck_when_the_budget_is_spent():
    planner = SafePlanner(
        FieldModel(const(0.0), const(LOW_SIGMA)), WS, GOAL, SafePlannerConfig(max_steps=3)
    )
    decisions = run(planner, [0.0, 0.05])
    assert [d.mode for _, d in decisions] == ["exploit"] * 3 + ["stuck"]
    assert "max_steps=3" in decisions[-1][1].reason
    planner.reset()
    assert planner.step_count == 0
    assert planner.decide(np.array([0.0, 0.05]), NO_OBJECTS).mode == "exploit"


def test_done_in_the_goal():
    planner = SafePlanner(FieldModel(const(0.0), const(LOW_SIGMA)), WS, GOAL, CFG)
    d = planner.decide(np.array([0.0, 0.55]), NO_OBJECTS)
    assert d.mode == "done" and d.finished
    assert d.target_xy == pytest.approx([0.0, 0.55])


# ---------------------------------------------------------------------------- retreat


def test_retreats_along_the_path_on_a_near_threshold_observation():
    model = FieldModel(const(0.0), const(LOW_SIGMA))
    cfg = SafePlannerConfig(threshold_deg=10.0, retreat_margin_deg=2.0, max_retreat_steps=3)
    planner = SafePlanner(model, WS, GOAL, cfg)
    objs = pose_from_xy_yaw(np.array([0.0, 0.1]), np.array([0.3, 0.3]))
    ee = np.array([0.0, 0.05])
    path = [ee]
    for _ in range(4):
        ee = planner.decide(ee, objs, np.zeros(2)).target_xy
        path.append(ee)
    high = np.array([0.0, math.radians(8.5)])  # above 10 - 2 deg
    d = planner.decide(ee, objs, high)
    assert d.mode == "retreat"
    assert "object 1" in d.reason
    assert np.linalg.norm(d.target_xy - ee) == pytest.approx(cfg.step_size)
    assert d.target_xy == pytest.approx(path[-2])  # one step back along the way it came
    # Consecutive retreats keep going back, then a persisting tilt is accepted.
    d2 = planner.decide(d.target_xy, objs, high)
    assert d2.mode == "retreat" and d2.target_xy == pytest.approx(path[-3])
    d3 = planner.decide(d2.target_xy, objs, high)
    assert d3.mode == "retreat"
    d4 = planner.decide(d3.target_xy, objs, high)
    assert d4.mode == "exploit"
    # ... until it grows by the margin again.
    d5 = planner.decide(d4.target_xy, objs, high + math.radians(2.5))
    assert d5.mode == "retreat"


def test_below_the_retreat_level_it_moves_on_cautiously():
    model = FieldModel(const(0.0), const(LOW_SIGMA))
    planner = SafePlanner(model, WS, GOAL, CFG)
    objs = pose_from_xy_yaw(0.0, 0.3)[None]
    ee = np.array([0.0, 0.05])
    d = planner.decide(ee, objs, np.array([math.radians(3.0)]))  # pushing something
    assert d.mode == "exploit" and d.info["cautious"]
    assert np.linalg.norm(d.target_xy - ee) == pytest.approx(CFG.probe_step)


def test_retreats_when_its_position_becomes_unsafe():
    # The object moved onto the end effector: the position itself is predicted unsafe.
    def mean(xy, objs):
        d2 = np.sum((xy[:, None, :] - objs[None, :, :2]) ** 2, axis=-1)
        return np.max(0.5 * np.exp(-0.5 * d2 / 0.03**2), axis=1)

    planner = SafePlanner(FieldModel(mean, const(LOW_SIGMA)), WS, GOAL, CFG)
    ee = np.array([0.0, 0.1])
    d = planner.decide(ee, pose_from_xy_yaw(0.0, 0.11)[None])
    assert d.mode == "retreat"
    assert "predicted unsafe" in d.reason
    # No history: it takes the least unsafe direction, away from the object.
    assert d.target_xy[1] < ee[1]


def test_a_retreat_no_checked_move_serves_goes_back_the_way_it_came():
    # crowded seed 6 / random seed 12: the end effector pushed a bottle, the bottle moved,
    # and the model now certifies no move at all (its upper bound is above the threshold
    # everywhere, least toward +x, where the bottle actually is). The old retreat took a full
    # step in that least unsafe direction, into the bottle; it must take the travelled path.
    def mean(xy, objs):
        if objs[0, 1] > 0.25:  # the bottle has not moved yet: all is known safe
            return np.zeros(len(xy))
        return 0.5 - xy[:, 0]

    cfg = SafePlannerConfig(threshold_deg=10.0, max_retreat_steps=3)
    planner = SafePlanner(FieldModel(mean, const(LOW_SIGMA)), WS, GOAL, cfg)
    still = pose_from_xy_yaw(0.1, 0.3)[None]
    ee = np.array([0.0, 0.05])
    path = [ee]
    for _ in range(3):
        ee = planner.decide(ee, still, np.zeros(1)).target_xy
        path.append(ee)
    moved = pose_from_xy_yaw(0.1, 0.2)[None]
    d = planner.decide(ee, moved, np.zeros(1))
    assert d.mode == "retreat" and "predicted unsafe" in d.reason
    assert d.segment_max_upper >= H  # no checked move exists
    assert d.target_xy == pytest.approx(path[-2])  # back along the path, not toward +x
    d2 = planner.decide(d.target_xy, moved, np.zeros(1))
    assert d2.mode == "retreat" and d2.target_xy == pytest.approx(path[-3])


# ---------------------------------------------------------------------------- cost


def test_queries_per_decision_are_bounded():
    model = LearningStub(wall(gap_x=0.15))
    cfg = SafePlannerConfig(threshold_deg=10.0, max_grid_points=1500)
    planner = SafePlanner(model, WS, GOAL, cfg)
    assert planner.grid.n <= 1500
    decisions = run(planner, [0.0, 0.05], steps=40, on_step=lambda ee, d: model.visit(d.target_xy))
    for _, d in decisions:
        assert d.n_queried <= planner.grid.n + 600
        assert d.elapsed_s >= 0.0
    calls_per_decision = model.n_calls / len(decisions)
    assert calls_per_decision <= 4


def test_stuck_when_patience_runs_out():
    model = FieldModel(const(0.0), lambda xy, o: np.where(xy[:, 1] > 0.2, 0.15, LOW_SIGMA))
    cfg = SafePlannerConfig(threshold_deg=10.0, patience_steps=4, max_probes_per_cell=100)
    decisions = run(SafePlanner(model, WS, GOAL, cfg), [0.0, 0.05], steps=50)
    assert [d.mode for _, d in decisions][-1] == "stuck"
    assert len(decisions) == 6
    assert "patience_steps" in decisions[-1][1].reason


def test_caution_ignores_tilts_within_the_observation_noise():
    model = FieldModel(const(0.0), const(LOW_SIGMA), noise_variance=math.radians(1.0) ** 2)
    planner = SafePlanner(model, WS, GOAL, CFG)
    objs = pose_from_xy_yaw(0.0, 0.3)[None]
    ee = np.array([0.0, 0.05])
    calm = planner.decide(ee, objs, np.array([math.radians(2.0)]))
    assert not calm.info["cautious"]
    assert np.linalg.norm(calm.target_xy - ee) == pytest.approx(CFG.step_size)
    pushing = planner.decide(calm.target_xy, objs, np.array([math.radians(4.0)]))
    assert pushing.info["cautious"]


def test_unsafe_position_retreats_are_capped_then_stuck_is_reported():
    """Where everything is predicted unsafe: max_retreat_steps retreats, then a stuck report."""
    model = FieldModel(const(math.radians(20.0)), const(LOW_SIGMA))  # unsafe everywhere
    cfg = SafePlannerConfig(threshold_deg=10.0, max_retreat_steps=2)
    planner = SafePlanner(model, WS, GOAL, cfg)
    objs = pose_from_xy_yaw(0.0, 0.3)[None]
    ee = np.array([0.0, 0.05])
    modes = []
    for _ in range(8):
        d = planner.decide(ee, objs)
        modes.append(d.mode)
        if d.finished:
            break
        ee = d.target_xy
    assert modes == ["retreat", "retreat", "stuck"]
