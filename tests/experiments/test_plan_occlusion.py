"""Occlusion in the planning loop: an object the camera does not see measured nothing, so its
model learns nothing and the calibration report does not score it; the metrics say how much
of the scene was seen."""

from __future__ import annotations

import numpy as np

from ocgp.experiments.plan.episode import PlanConfig, _Episode
from ocgp.io.config import load_config


def test_hidden_bottles_learn_nothing_and_the_metrics_count_them():
    # The oblique camera looks along the paper scene's row: the bottles behind the first are
    # hidden by it (measured: 1 to 2 of 5 seen at the start of seeds 0-2).
    cfg = load_config(PlanConfig, None, [
        "scene=paper", "seed=0", "figures=false", "safe.max_steps=40",
        "perception.pose_noise_m=0.003", "perception.yaw_noise_deg=3",
        "perception.occlusion=true", "perception.camera=oblique"])
    episode = _Episode(cfg, progress=False)
    start = [m.gp.n for m in episode.model.models]
    episode.run()
    seen = episode.arrays()["seen"]
    never = ~seen.any(axis=0)
    assert never.any() and not never.all()
    for i in np.flatnonzero(never):
        assert episode.model.models[i].gp.n == start[i]
    metrics = episode.metrics(wall_s=0.0)["perception"]
    assert metrics["never_seen"] == int(never.sum())
    assert metrics["seen_share"] == round(float(seen.mean()), 4) < 1.0


def test_an_unseen_bottle_the_end_effector_may_touch_counts_as_at_the_threshold():
    # Its reported angle is its last estimate: the planner must back away, not push it blind.
    from ocgp.experiments.plan.limits import BLIND_MARGIN_M, blind_contacts

    poses = np.zeros((4, 7))
    poses[:, 6] = 1.0
    poses[:, 0] = [0.05, 0.05, 0.08, 0.08]
    cov = np.zeros((4, 6, 6))
    cov[3, 0, 0] = cov[3, 1, 1] = 0.01 ** 2  # uncertain: 3 sigma = 3 cm more reach
    radii, ee = np.full(4, 0.03), 0.012
    assert 0.03 + ee + BLIND_MARGIN_M < 0.08 < 0.03 + ee + BLIND_MARGIN_M + 0.03
    tips = np.radians([1.0, 12.0, 0.5, 0.5])
    seen = np.zeros(4, dtype=bool)
    told = blind_contacts(tips, np.zeros(2), poses, cov, seen, radii, ee, np.radians(10.0))
    np.testing.assert_allclose(np.degrees(told), [10.0, 12.0, 0.5, 10.0])
    assert blind_contacts(tips, np.zeros(2), poses, cov, np.ones(4, dtype=bool), radii, ee,
                          0.2) is tips
