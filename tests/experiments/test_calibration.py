"""The calibration report: its scores on known Gaussians, the prequential predictions, and
the report in plan, open-loop and long runs (contract: ``coverage_1sigma``,
``coverage_2sigma``, ``nlpd``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.experiments.calibration import (
    CONTACT_DEG,
    NOMINAL_1SIGMA,
    NOMINAL_2SIGMA,
    RELIABILITY_LEVELS,
    PrequentialRecord,
    calibration_summary,
    predict_before_learning,
)


def test_a_calibrated_gaussian_covers_its_nominal_shares():
    rng = np.random.default_rng(0)
    sigma = rng.uniform(0.01, 0.2, 200_000)
    mean = rng.normal(0, 1, sigma.size)
    y = mean + sigma * rng.normal(size=sigma.size)
    out = calibration_summary(y, mean, sigma**2)
    assert out["coverage_1sigma"] == pytest.approx(NOMINAL_1SIGMA, abs=0.005)
    assert out["coverage_2sigma"] == pytest.approx(NOMINAL_2SIGMA, abs=0.003)
    assert out["reliability"]["observed"] == pytest.approx(list(RELIABILITY_LEVELS), abs=0.005)
    # NLPD of a Gaussian: E[0.5 log(2 pi s^2) + 0.5] over the sigmas
    assert out["nlpd"] == pytest.approx(np.mean(0.5 * np.log(2 * np.pi * sigma**2)) + 0.5,
                                        abs=0.01)


def test_an_over_confident_model_lies_below_the_diagonal():
    rng = np.random.default_rng(1)
    y = rng.normal(0, 0.1, 50_000)
    out = calibration_summary(y, np.zeros_like(y), np.full(y.size, 0.05**2))
    assert out["coverage_2sigma"] < 0.7
    assert all(o < lv for o, lv in zip(out["reliability"]["observed"], RELIABILITY_LEVELS,
                                       strict=True))


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(1e-6, 1)),
                min_size=1, max_size=40))
def test_shares_are_monotone_in_the_level_and_within_zero_one(rows):
    y, mean, var = (np.array(c) for c in zip(*rows, strict=True))
    out = calibration_summary(y, mean, var)
    observed = out["reliability"]["observed"]
    assert all(0.0 <= v <= 1.0 for v in observed)
    assert observed == sorted(observed)
    assert out["coverage_1sigma"] <= out["coverage_2sigma"]
    assert out["n"] == len(rows) and np.isfinite(out["nlpd"])


def test_the_contact_part_scores_only_the_observations_measured_above_one_degree():
    """Resting bottles inside a wide noise floor hide an over-confident contact model from
    the pooled coverage; the contact part shows it."""
    rng = np.random.default_rng(2)
    rest = rng.normal(0, np.deg2rad(0.1), 9000)  # wide bounds, tiny errors
    touched = np.deg2rad(5.0) + rng.normal(0, np.deg2rad(1.0), 1000)  # sigma said: 0.5 deg
    y = np.concatenate([rest, touched])
    mean = np.concatenate([np.zeros(9000), np.full(1000, np.deg2rad(5.0))])
    var = np.concatenate([np.full(9000, np.deg2rad(0.6) ** 2), np.full(1000,
                                                                       np.deg2rad(0.5) ** 2)])
    out = calibration_summary(y, mean, var)
    assert out["coverage_2sigma"] > 0.9
    contact = out["contact"]
    assert contact["n"] == int(np.sum(np.abs(y) > np.deg2rad(CONTACT_DEG))) == 1000
    assert contact["coverage_2sigma"] == pytest.approx(0.683, abs=0.04)  # 2 x 0.5 = 1 sd
    only = calibration_summary(touched, mean[9000:], var[9000:])
    assert contact["coverage_2sigma"] == only["coverage_2sigma"]
    assert contact["nlpd"] == pytest.approx(only["nlpd"])
    assert calibration_summary(rest, mean[:9000], var[:9000])["contact"] == {
        "coverage_1sigma": None, "coverage_2sigma": None, "nlpd": None, "n": 0}


def test_no_observation_and_zero_variance_are_reported_not_crashed():
    empty = calibration_summary([], [], [])
    assert empty["n"] == 0 and empty["coverage_2sigma"] is None
    zero = calibration_summary([0.1, 0.0], [0.0, 0.0], [0.0, 1e-4])
    assert zero["nlpd"] is None and zero["n_zero_variance"] == 1
    with pytest.raises(ValueError, match="one shape"):
        calibration_summary([0.1], [0.0, 0.0], [1.0])


def test_record_collects_and_scores():
    rec = PrequentialRecord()
    rec.add([0.1, 0.2], [0.1, 0.0], [0.01, 0.01])
    rec.add(np.zeros(0), np.zeros(0), np.zeros(0))
    assert len(rec) == 2 and rec.summary()["n"] == 2
    assert rec.arrays()["y"].tolist() == [0.1, 0.2]


def test_prequential_prediction_scores_near_objects_and_changes_no_model():
    from ocgp.geometry import pose_from_xy_yaw
    from ocgp.models import FullStateModel, MultiObjectModel

    objects = pose_from_xy_yaw(np.array([0.0, 0.5]), np.array([0.0, 0.0]), 0.1)
    oc = MultiObjectModel.build(2, object_radii=0.04, interaction_radius=0.1)
    robot = pose_from_xy_yaw(-0.05, 0.0, 0.05)
    oc.observe(robot, objects, np.array([0.05, 0.0]))
    before = [m.gp.n for m in oc.models]
    y, mean, var = predict_before_learning(oc, robot, objects, np.array([0.06, 0.0]), 0.1)
    assert y.tolist() == [0.06] and mean.shape == var.shape == (1,)
    assert var[0] > oc.models[0].noise_variance and [m.gp.n for m in oc.models] == before
    fs = FullStateModel(2)
    y, mean, var = predict_before_learning(fs, robot, objects, np.array([0.06, 0.01]), 0.1)
    assert y.tolist() == [0.06] and var[0] >= fs.noise_variance
    far = pose_from_xy_yaw(0.25, 0.3, 0.05)
    assert predict_before_learning(oc, far, objects, np.zeros(2), 0.1)[0].size == 0
    # an unseen object measured nothing: not scored (a full-state model: not that step)
    hidden = np.array([False, True])
    assert predict_before_learning(oc, robot, objects, np.array([0.06, 0.0]), 0.1,
                                   seen=hidden)[0].size == 0
    assert predict_before_learning(fs, robot, objects, np.array([0.06, 0.0]), 0.1,
                                   seen=hidden)[0].size == 0
    y, _, _ = predict_before_learning(oc, robot, objects, np.array([0.06, 0.0]), 0.1,
                                      seen=np.array([True, False]))
    assert y.tolist() == [0.06]


def test_a_plan_run_without_figures_still_reports_calibration(tmp_path):
    from ocgp.cli import main

    out = tmp_path / "plan"
    assert main(["experiment", "plan", "--set", "safe.max_steps=20", "--set", "figures=false",
                 "--out", str(out), "--quiet"]) == 0
    cal = json.loads((out / "metrics.json").read_text())["calibration"]
    assert {"coverage_1sigma", "coverage_2sigma", "nlpd", "reliability"} <= set(cal)


def test_the_calibration_section_draws_the_reliability_diagram(tmp_path):
    from ocgp.experiments.calibration_figure import calibration_section
    from ocgp.io.rundir import RunDir

    rng = np.random.default_rng(2)
    y = rng.normal(0, 0.1, 300)
    good = calibration_summary(y, np.zeros_like(y), np.full(300, 0.01))
    with RunDir(tmp_path / "run") as run:
        title, name, caption = calibration_section(
            run, {"calibrated": good, "empty": calibration_summary([], [], [])})
    assert (tmp_path / "run" / name).is_file() and "over-confident" in caption
    assert "no observation" in caption and "300 observations" in caption
