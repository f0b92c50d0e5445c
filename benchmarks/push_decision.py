"""Median wall time of one push-MPC decision (``ocgp.planning.push_mpc``) at its defaults
(128 samples, horizon 3, 3 CEM iterations), on one BLAS thread, for each displacement model
after a given number of pushes.

The object-centric and full-state GPs are trained on pushes whose outcomes come from the
analytic pusher-slider (the cost of a decision depends on the number of points, not on where
they came from); the analytic model integrates every sampled stroke. Each decision makes
``iterations * horizon = 9`` batched predictions of 128 pushes. The figure that counts is the
push experiment's own ``planner_ms_median`` (``ocgp experiment push-sweep`` reports it); this
one is the planner and the model alone, on a box. The full-state GP's cost grows with its
known-zero rings (one set of 48 points each time the object has moved 2 cm). The GPs are
built with the push task's defaults (``push.per_depth``, ``push.fit_after``).

The last row is a decision among bottles: the planner of a real ``ocgp experiment push --scene
bottles`` episode (seed 0, ``oc``, four tipping bottles: their object-centric tip bound on
every sampled path, both ways round the box, and the box kept clear of them) after its first
five pushes, asked again at the box's pose then.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/push_decision.py``
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from ocgp.experiments.push.config import PushConfig, PushTaskConfig
from ocgp.geometry import Box
from ocgp.geometry.outcomes import apply_displacement
from ocgp.geometry.pushes import PushGeometry
from ocgp.models.push_models import FullStatePushModel, ObjectCentricPushModel, PushGPSettings
from ocgp.models.pusher_slider import PusherSliderModel
from ocgp.planning.push_mpc import PushMPC, PushMPCConfig

GEOMETRY = PushGeometry(Box((0.04, 0.03, 0.08)), 0.012)
WORKSPACE = (-0.35, 0.35, -0.25, 0.25)
GOAL = (0.15, 0.05, 0.5)
DECISIONS = 30


def _trained(kind: str, pushes: int, rng: np.random.Generator):  # noqa: ANN202
    truth = PusherSliderModel(GEOMETRY)
    if kind == "analytic":
        return truth
    task = PushTaskConfig()
    gp = PushGPSettings(per_depth=task.per_depth, fit_after=task.fit_after)
    model = (ObjectCentricPushModel(GEOMETRY, gp) if kind == "oc"
             else FullStatePushModel(GEOMETRY, gp))
    if kind == "fs":
        model.initialise(np.zeros(3))
    state = np.zeros(3)
    for _ in range(pushes):  # an episode's pushes: the object moves by each one
        angle = rng.uniform(-np.pi, np.pi)
        lo, hi = GEOMETRY.offset_range([angle])
        push = np.array([angle, rng.uniform(lo[0], hi[0]), rng.uniform(0.005, 0.04)])
        moved = truth.predict_push(push[None], state[None])[0][0]
        model.observe_push(push, state, moved)
        state = apply_displacement(state[0], state[1], state[2], moved)
        state[:2] = np.clip(state[:2], -0.1, 0.1)
    return model


def _among_bottles(pushes: int = 5) -> tuple[PushMPC, np.ndarray, np.ndarray]:
    """The planner of a bottles episode after its first ``pushes`` pushes, the end effector's
    position and the box's planar state then."""
    from dataclasses import replace

    from ocgp.experiments.push.episode import PushEpisode, planar

    cfg = PushConfig(scene="bottles", seed=0, figures=False)
    episode = PushEpisode(replace(cfg, push=replace(cfg.push, max_pushes=pushes)))
    episode.run()
    assert episode.bound is not None
    episode.bound.poses = np.array(episode.obs.object_poses[1:])
    return episode.planner, np.array(episode.obs.ee_xy), planar(episode.obs.object_poses[0])


def _time(planner: PushMPC, ee: np.ndarray, states: list[np.ndarray]) -> list[float]:
    times = []
    for state in states:
        started = time.perf_counter()
        planner.decide(ee, state)
        times.append(1e3 * (time.perf_counter() - started))
    return times


def main() -> None:
    rng = np.random.default_rng(0)
    print(f"push MPC decision, defaults {PushMPCConfig()}")
    print(f"{'model':<10} {'pushes':>6} {'median ms':>10} {'p90 ms':>8}")
    for kind, pushes in (("oc", 10), ("oc", 40), ("fs", 40), ("analytic", 0)):
        model = _trained(kind, pushes, rng)
        planner = PushMPC(model, GEOMETRY, GOAL, 0.02, 10.0, WORKSPACE,
                          rng=np.random.default_rng(1))
        states = [np.array([0.01 * k % 0.1, 0.0, 0.1 * k]) for k in range(DECISIONS)]
        _row(kind, pushes, _time(planner, np.array([-0.15, 0.0]), states))
    planner, ee, state = _among_bottles()
    _row("oc+bottles", 5, _time(planner, ee, [state] * DECISIONS))


def _row(kind: str, pushes: int, times: list[float]) -> None:
    p90 = float(np.percentile(times, 90))
    print(f"{kind:<10} {pushes:>6} {statistics.median(times):>10.2f} {p90:>8.2f}")


if __name__ == "__main__":
    main()
