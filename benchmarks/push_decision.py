"""Median wall time of one push-MPC decision (``ocgp.planning.push_mpc``) at its defaults
(128 samples, horizon 3, 3 CEM iterations), on one BLAS thread, for each displacement model
after a given number of pushes.

The object-centric and full-state GPs are trained on pushes whose outcomes come from the
analytic pusher-slider (the cost of a decision depends on the number of points, not on where
they came from); the analytic model integrates every sampled stroke. Each decision makes
``iterations * horizon = 9`` batched predictions of 128 pushes. The figure that counts is the
push experiment's own ``planner_ms_median`` (``ocgp experiment push-sweep`` reports it); this
one is the planner and the model alone, on a box. The full-state GP's cost grows with its
known-zero rings (one set of 48 points each time the object has moved 2 cm).

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/push_decision.py``
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from ocgp.geometry import Box
from ocgp.geometry.outcomes import apply_displacement
from ocgp.geometry.pushes import PushGeometry
from ocgp.models.push_models import FullStatePushModel, ObjectCentricPushModel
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
    model = ObjectCentricPushModel(GEOMETRY) if kind == "oc" else FullStatePushModel(GEOMETRY)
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


def main() -> None:
    rng = np.random.default_rng(0)
    print(f"push MPC decision, defaults {PushMPCConfig()}")
    print(f"{'model':<10} {'pushes':>6} {'median ms':>10} {'p90 ms':>8}")
    for kind, pushes in (("oc", 10), ("oc", 40), ("fs", 40), ("analytic", 0)):
        model = _trained(kind, pushes, rng)
        planner = PushMPC(model, GEOMETRY, GOAL, 0.02, 10.0, WORKSPACE,
                          rng=np.random.default_rng(1))
        times = []
        for k in range(DECISIONS):
            state = np.array([0.01 * k % 0.1, 0.0, 0.1 * k])
            started = time.perf_counter()
            planner.decide([-0.15, 0.0], state)
            times.append(1e3 * (time.perf_counter() - started))
        p90 = float(np.percentile(times, 90))
        print(f"{kind:<10} {pushes:>6} {statistics.median(times):>10.2f} {p90:>8.2f}")


if __name__ == "__main__":
    main()
