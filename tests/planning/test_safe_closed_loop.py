"""Closed loop on a toy world: the planner, learning models and moving objects, no MuJoCo.

The world is five bottles as discs in a row the end effector cannot pass without contact:
tipping bottles tilt in proportion to how far they are pushed into (12 rad/m), sliding bottles
are pushed out of the way. The model is the paper's composition -- one small exact GP per
object on the end effector's xy offset in the object's frame, worst case of the upper bounds --
written here in a few lines of numpy so that the test needs neither ``ocgp.gp`` nor a simulator.
The planner must reach the far side without any bottle ever tipping past the threshold.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import cho_solve, solve_triangular

from ocgp.geometry import pose_from_xy_yaw
from ocgp.planning import HalfPlaneGoal, SafePlanner, SafePlannerConfig, Workspace

THRESHOLD_DEG = 10.0
EE_HEIGHT = 0.12


class TinyGP:
    """Exact GP regression with an RBF kernel, zero prior mean (Rasmussen & Williams, Alg. 2.1)."""

    def __init__(self, lengthscale: float, sigma_f: float, noise_variance: float) -> None:
        self.ls, self.sf2, self.noise = lengthscale, sigma_f**2, noise_variance
        self.X = np.zeros((0, 2))
        self.y = np.zeros(0)
        self._chol = None

    def _k(self, a, b):
        d2 = np.sum(a * a, 1)[:, None] + np.sum(b * b, 1)[None, :] - 2.0 * a @ b.T
        return self.sf2 * np.exp(-0.5 * np.maximum(d2, 0.0) / self.ls**2)

    def add(self, x, y):
        self.X = np.vstack([self.X, x])
        self.y = np.append(self.y, y)
        self._chol = None

    def predict(self, q):
        if len(self.y) == 0:
            return np.zeros(len(q)), np.full(len(q), self.sf2)
        if self._chol is None:
            self._chol = np.linalg.cholesky(
                self._k(self.X, self.X) + self.noise * np.eye(len(self.y))
            )
            self._alpha = cho_solve((self._chol, True), self.y)
        ks = self._k(q, self.X)
        v = solve_triangular(self._chol, ks.T, lower=True)
        return ks @ self._alpha, np.maximum(self.sf2 - np.sum(v * v, 0), 0.0)


class ToyComposite:
    """Per-object GPs on the offset to the object; the composite keeps the max upper bound."""

    def __init__(self, n_objects: int, beta: float, noise_std: float = 0.005) -> None:
        self.gps = [TinyGP(0.025, 0.15, noise_std**2) for _ in range(n_objects)]
        self.beta = beta
        self.noise_variance = noise_std**2

    def observe(self, robot_pose, object_poses, tip_angles):
        for gp, obj, angle in zip(self.gps, object_poses, tip_angles, strict=True):
            gp.add(robot_pose[None, :2] - obj[:2], angle)

    def predict(self, robot_poses, object_poses):
        xy = robot_poses[:, :2]
        best_u = np.full(len(xy), -np.inf)
        mean = np.zeros(len(xy))
        var = np.zeros(len(xy))
        for gp, obj in zip(self.gps, object_poses, strict=True):
            m, v = gp.predict(xy - obj[:2])
            u = m + self.beta * np.sqrt(v)
            take = u > best_u
            best_u = np.where(take, u, best_u)
            mean = np.where(take, m, mean)
            var = np.where(take, v, var)
        return mean, var


class DiscWorld:
    """Bottles (radius 3 cm) and an end effector (radius 3.5 cm) as discs on the table."""

    def __init__(self, xs, y_row, slides, k_tip=12.0, slide_tip=0.02):
        self.pos = np.stack([np.asarray(xs, float), np.full(len(xs), y_row)], 1)
        self.slides = np.asarray(slides, dtype=bool)
        self.reach = 0.03 + 0.035
        self.k_tip, self.slide_tip = k_tip, slide_tip

    def poses(self):
        return pose_from_xy_yaw(self.pos[:, 0], self.pos[:, 1], 0.0)

    def _contact(self, p):
        d = p - self.pos
        dist = np.linalg.norm(d, axis=1)
        return d, dist, np.maximum(0.0, self.reach - dist)

    def move(self, a, b):
        """Move the end effector a -> b in 2 mm substeps; worst and final tip angles (rad)."""
        worst = np.zeros(len(self.pos))
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / 0.002)))
        for t in np.arange(1, n + 1) / n:
            d, dist, pen = self._contact(a + t * (b - a))
            for i in np.flatnonzero(pen > 0):
                if self.slides[i]:
                    self.pos[i] -= d[i] / max(dist[i], 1e-9) * pen[i]
                    worst[i] = max(worst[i], self.slide_tip)
                else:
                    worst[i] = max(worst[i], self.k_tip * pen[i])
        _, dist, pen = self._contact(b)
        touching = dist <= self.reach + 1e-6
        final = np.where(self.slides, touching * self.slide_tip, self.k_tip * pen)
        return worst, final


def episode(seed: int, sliding: int | None, max_steps: int = 500):
    rng = np.random.default_rng(seed)
    xs = np.linspace(-0.2, 0.2, 5) + rng.uniform(-0.005, 0.005, 5)
    slides = np.zeros(5, dtype=bool)
    if sliding is not None:
        slides[sliding] = True
    world = DiscWorld(xs, 0.3, slides)
    cfg = SafePlannerConfig(threshold_deg=THRESHOLD_DEG, max_grid_points=900, max_steps=max_steps)
    model = ToyComposite(5, cfg.beta)
    # Initialisation as in the paper: zero-angle samples in the empty space around the start.
    start = np.array([0.0, 0.06]) + rng.uniform(-0.02, 0.02, 2)
    for _ in range(25):
        q = start + rng.uniform(-0.05, 0.05, 2)
        pose = pose_from_xy_yaw(q[0], q[1], EE_HEIGHT)
        model.observe(pose, world.poses(), rng.normal(0.0, 0.005, 5))
    planner = SafePlanner(
        model, Workspace(-0.25, 0.25, 0.0, 0.6), HalfPlaneGoal.y_at_least(0.5), cfg, EE_HEIGHT
    )
    ee, tips, worst = start, None, 0.0
    modes: dict[str, int] = {}
    for _ in range(max_steps + 1):
        d = planner.decide(ee, world.poses(), tips)
        modes[d.mode] = modes.get(d.mode, 0) + 1
        if d.finished:
            break
        swept, final = world.move(ee, d.target_xy)
        worst = max(worst, float(swept.max()))
        ee = d.target_xy
        tips = final + rng.normal(0.0, 0.005, 5)
        model.observe(d.target_pose, world.poses(), tips)
    return d, math.degrees(worst), modes


@pytest.mark.slow
@pytest.mark.parametrize(("seed", "sliding"), [(2, 2), (4, 4), (8, 3)])
def test_learns_its_way_through_the_row_without_tipping_a_bottle(seed, sliding):
    decision, worst_deg, modes = episode(seed, sliding)
    assert decision.mode == "done", decision.reason
    assert worst_deg < THRESHOLD_DEG
    assert modes.get("explore", 0) > 0  # it had to learn before it could exploit


def test_straight_through_the_row_tips_a_bottle():
    # The naive baseline's failure that the safe planner avoids: the same world, no model.
    world = DiscWorld(np.linspace(-0.2, 0.2, 5), 0.3, np.zeros(5, dtype=bool))
    swept, _ = world.move(np.array([0.05, 0.06]), np.array([0.05, 0.55]))
    assert math.degrees(swept.max()) > THRESHOLD_DEG
