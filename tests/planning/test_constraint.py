"""planning.constraint: the Constraint type, its reductions, and one planner that limits the tip
angle or how far objects move, with the same code."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.geometry.outcomes import DISPLACEMENT, TIP, TIP_DISPLACEMENT
from ocgp.models import MultiObjectModel
from ocgp.planning import (
    Constraint,
    HalfPlaneGoal,
    SafePlanner,
    SafePlannerConfig,
    displacement_constraint,
    tip_constraint,
)
from ocgp.planning.memory import RetreatState, retreat_trigger

WS = (-0.2, 0.2, -0.2, 0.2)
GOAL = HalfPlaneGoal(normal=(1.0, 0.0), offset=0.15)
# Two objects: one that tips where the robot is near (0, 0.1), one that slides near (0, -0.1).
OBJS = np.stack([pose_from_xy_yaw(0.0, 0.1), pose_from_xy_yaw(0.0, -0.1)])


def _bump(xy: np.ndarray, at: np.ndarray, height: float) -> np.ndarray:
    return height * np.exp(-np.sum((xy - at) ** 2, axis=-1) / (2 * 0.03**2))


class OutcomeStub:
    """Each object's tip+displacement outcome as known fields: object 0 tips (up to 0.5 rad)
    and does not move; object 1 slides 4 cm along x and does not tip. A small constant std."""

    outcome = TIP_DISPLACEMENT
    noise_variance = 1e-6

    def __init__(self) -> None:
        self.calls = 0

    def predict_outcome_each(self, robot_poses, object_poses):
        self.calls += 1
        xy = np.asarray(robot_poses)[:, :2]
        objs = np.asarray(object_poses)
        mean = np.zeros((2, len(xy), 4))
        mean[0, :, 0] = _bump(xy, objs[0, :2], 0.5)
        mean[1, :, 1] = _bump(xy, objs[1, :2], 0.04)
        return mean, np.full_like(mean, 1e-8)

    def predict(self, robot_poses, object_poses):  # the tip output, max over objects
        mean, var = self.predict_outcome_each(robot_poses, object_poses)
        pick = np.argmax(mean[:, :, 0], axis=0)
        cols = np.arange(mean.shape[1])
        return mean[pick, cols, 0], var[pick, cols, 0]


def _safe_near(planner: SafePlanner, xy: tuple[float, float]) -> bool:
    maps = planner.evaluate_grid(OBJS)
    i = int(np.argmin(np.abs(maps.xs - xy[0])))
    j = int(np.argmin(np.abs(maps.ys - xy[1])))
    return bool(maps.safe[j, i])


def test_tip_constraint_is_the_configs_numbers_bit_for_bit():
    for cfg in (SafePlannerConfig(), SafePlannerConfig(threshold_deg=7.0, retreat_margin_deg=2.0,
                                                       caution_tip_deg=0.3, beta=1.5)):
        c = tip_constraint(cfg)
        assert c.bound == cfg.threshold and c.beta == cfg.beta
        assert c.level == cfg.retreat_level  # radians(7 - 2), not radians(7) - radians(2)
        assert c.min_sigma == cfg.explore_min_sigma
        assert c.caution == math.radians(cfg.caution_tip_deg)
        assert c.reads_tip and c.unit == "rad" and c.outputs == ("tip",)
        assert c.setting_text(c.bound) == f"{cfg.threshold_deg} deg"


def test_displacement_constraint_keeps_the_tip_settings_proportions():
    c = displacement_constraint(0.01)
    assert c.outputs == ("dx", "dy") and c.norm == "planar" and c.unit == "m"
    assert not c.reads_tip
    assert c.retreat_margin == pytest.approx(0.002) and c.level == pytest.approx(0.008)
    assert c.caution == pytest.approx(0.001) and c.min_sigma == pytest.approx(0.0005)
    assert c.text(0.0123) == "12.30 mm"


@pytest.mark.parametrize(("kwargs", "fragment"), [
    ({"outputs": ("dz",)}, "constraint outputs ['dz'] are not outputs of outcome"),
    ({"outputs": ("dx", "dyaw"), "norm": "planar"}, "have units"),
    ({"outputs": ("dx", "dy")}, "norm 'value' limits one output"),
    ({"outputs": ("dx",), "norm": "max"}, "constraint norm is"),
    ({"outputs": ("dx",), "bound": -1.0}, "constraint bound must be a finite number > 0"),
    ({"outputs": ("dx",), "beta": float("nan")}, "constraint beta"),
    ({"outputs": ("dx",), "retreat_margin": 0.5}, "retreat_margin = 0.5 must be below"),
    ({"outputs": ("dx",), "retreat_level": 0.2}, "retreat_level must be finite and below"),
])
def test_bad_constraints_fail_in_one_line(kwargs, fragment):
    args = {"outcome": DISPLACEMENT, "bound": 0.1, **kwargs}
    with pytest.raises(InvalidInputError, match=None) as info:
        Constraint(**args)
    assert fragment in str(info.value) and "\n" not in str(info.value)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-0.1, 0.1), min_size=4, max_size=4),
       st.lists(st.floats(0.0, 0.01), min_size=4, max_size=4))
def test_planar_reduction_is_the_norm_of_the_means_and_the_sum_of_variances(mu, var):
    c = displacement_constraint(0.05, outcome=TIP_DISPLACEMENT)
    cols = c.columns(TIP_DISPLACEMENT.output_names)
    assert cols == [1, 2]
    mean, v = c.reduce(np.array([mu]), np.array([var]), cols)
    assert mean[0] == pytest.approx(math.hypot(mu[1], mu[2]), abs=1e-15)
    assert v[0] == pytest.approx(var[1] + var[2], abs=1e-15)
    # an observed step's outcome reduces the same way
    obs = c.observed(np.array([mu, mu]), 2)
    assert obs.shape == (2,) and obs[0] == pytest.approx(math.hypot(mu[1], mu[2]), abs=1e-15)


def test_observed_outcomes_are_checked_in_one_line():
    c = displacement_constraint(0.01)
    with pytest.raises(InvalidInputError,
                       match=r"last_outcomes has shape \(2,\); expected \(2, 3\)"):
        c.observed(np.zeros(2), 2)
    with pytest.raises(InvalidInputError, match="last_outcomes is not finite"):
        c.observed(np.full((2, 3), np.nan), 2)
    assert c.observed(None, 2) is None


def test_one_planner_limits_tipping_or_displacement():
    cfg = SafePlannerConfig(threshold_deg=10.0)
    tip = SafePlanner(OutcomeStub(), WS, GOAL, cfg)
    moved = SafePlanner(OutcomeStub(), WS, GOAL, cfg, constraint=displacement_constraint(0.01, cfg))
    # the tip-limited planner keeps off the tipper and not the slider; the other the opposite
    assert not _safe_near(tip, (0.0, 0.1)) and _safe_near(tip, (0.0, -0.1))
    assert _safe_near(moved, (0.0, 0.1)) and not _safe_near(moved, (0.0, -0.1))
    assert _safe_near(tip, (-0.15, 0.0)) and _safe_near(moved, (-0.15, 0.0))
    # a decision runs on either; the displacement one reads each object's last outcome
    d = moved.decide((-0.15, 0.0), OBJS, np.zeros((2, 3)))  # dx, dy, dyaw of each
    assert d.mode in ("explore", "exploit") and "upper_at_ee_mm" in d.info
    with pytest.raises(InvalidInputError, match="last_outcomes has shape"):
        moved.decide((-0.15, 0.0), OBJS, np.zeros(2))


def test_a_displacement_constraint_needs_a_model_of_each_objects_outcome():
    from ocgp.planning.stubs import FieldModel

    tip_only = FieldModel(lambda xy, o: 0.0, lambda xy, o: 0.01)
    with pytest.raises(InvalidInputError, match="needs a model with outcome and predict_outcome"):
        SafePlanner(tip_only, WS, GOAL, constraint=displacement_constraint(0.01))
    tip_model = MultiObjectModel.build(2, 0.04, interaction_radius=0.1)
    with pytest.raises(InvalidInputError, match=r"outcome 'tip' has outputs \(tip\) without"):
        SafePlanner(tip_model, WS, GOAL, constraint=displacement_constraint(0.01))


def test_the_retreat_rule_reads_the_constraints_levels():
    cfg = SafePlannerConfig()
    c = displacement_constraint(0.01, cfg)
    reason, _ = retreat_trigger(RetreatState(), np.array([0.009, 0.0]), 0.0, cfg, c)
    assert reason == ("object 0 moved (planar dx, dy) 9.00 mm, within 2.0 mm of the 10.0 mm "
                      "threshold")
    assert retreat_trigger(RetreatState(), np.array([0.007, 0.0]), 0.0, cfg, c)[0] == ""
    reason, _ = retreat_trigger(RetreatState(), None, 0.0105, cfg, c)
    assert reason == "the current position is predicted unsafe (upper bound 10.50 mm >= 10.0 mm)"


def test_a_real_model_learns_a_slide_and_the_planner_keeps_off_it():
    """MultiObjectModel of tip+displacement, fed the outcomes of pushes on object 1 (it slid
    3 cm each time, did not tip): the displacement-limited planner's safe set excludes where
    those pushes were made, the tip-limited planner's does not."""
    model = MultiObjectModel.build(2, 0.04, interaction_radius=0.1, outcome=TIP_DISPLACEMENT)
    model.initialise_boundary(0.0, 0.02)
    for y in np.linspace(-0.13, -0.07, 5):
        robot = pose_from_xy_yaw(-0.05, y)
        after = OBJS.copy()
        after[1, 0] += 0.03
        model.observe_step(robot, OBJS, after, np.zeros(2))
    cfg = SafePlannerConfig(threshold_deg=10.0)
    tip = SafePlanner(model, WS, GOAL, cfg)
    moved = SafePlanner(model, WS, GOAL, cfg, constraint=displacement_constraint(
        0.01, cfg, outcome=TIP_DISPLACEMENT))
    assert not _safe_near(moved, (-0.05, -0.1))
    assert _safe_near(tip, (-0.05, -0.1))
    assert TIP.name == "tip"
