"""Median wall time of one SafePlanner decision with five objects, on stub models.

Two stubs: an analytic field (the model costs ~nothing, so this is the planner's own overhead:
grid graph, Dijkstra, expander choice, segment checks) and a stand-in with the arithmetic of five
exact GP predictions on ``n_support`` points each -- only for queries within an interaction
radius of the object, as the object-centric model does, or for every query (the worst case).
The figure that counts is measured by the planning experiment on the real scene with the real
models (``ocgp experiment plan-sweep`` reports ``planner ms (median)``); this one tracks the
planner.

Run: ``.venv/bin/python benchmarks/planner_decision.py``
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ocgp.geometry import pose_from_xy_yaw
from ocgp.planning import HalfPlaneGoal, SafePlanner, SafePlannerConfig, TippingModel, Workspace
from ocgp.planning.stubs import KernelCostModel, bottle_row_field

WORKSPACE = Workspace(-0.25, 0.25, 0.0, 0.6)
GOAL = HalfPlaneGoal.y_at_least(0.5)
XS = np.array([-0.2, -0.1, 0.0, 0.1, 0.2])
OBJECTS = pose_from_xy_yaw(XS, np.full(5, 0.3), 0.0)


class Timed:
    """Wraps a model and adds up the wall time spent in its predict."""

    def __init__(self, model: TippingModel) -> None:
        self.model = model
        self.noise_variance = model.noise_variance
        self.seconds = 0.0

    def predict(self, robot_poses: np.ndarray, object_poses: np.ndarray) -> Sequence[ArrayLike]:
        t0 = time.perf_counter()
        out = self.model.predict(robot_poses, object_poses)
        self.seconds += time.perf_counter() - t0
        return out


def time_decisions(
    raw_model: TippingModel, n: int, label: str, y_range: tuple[float, float] = (0.04, 0.12)
) -> None:
    model = Timed(raw_model)
    planner = SafePlanner(model, WORKSPACE, GOAL, SafePlannerConfig(), ee_height=0.12)
    rng = np.random.default_rng(0)
    times: list[float] = []
    queried: list[int] = []
    modes: dict[str, int] = {}
    for _ in range(n):
        ee = np.array([rng.uniform(-0.05, 0.05), rng.uniform(*y_range)])
        t0 = time.perf_counter()
        d = planner.decide(ee, OBJECTS, np.zeros(5))
        times.append(time.perf_counter() - t0)
        queried.append(d.n_queried)
        modes[d.mode] = modes.get(d.mode, 0) + 1
    ms = sorted(1e3 * t for t in times)
    share = model.seconds / sum(times)
    print(
        f"{label:<40s} median {statistics.median(ms):6.2f} ms  p90 {ms[int(0.9 * len(ms))]:6.2f} ms"
        f"  (predict {100 * share:.0f}%)  points/decision {int(np.median(queried))}"
        f"  grid {planner.grid.nx}x{planner.grid.ny}  modes {modes}"
    )


def main() -> None:
    print("SafePlanner.decide, 5 objects, default config (stub models; the real figure comes")
    print("from the planning experiment on the MuJoCo scene with the real GPs)")
    field = bottle_row_field(peak=0.5, known_center=(0.0, 0.08), known_radius=0.08)
    time_decisions(field, 60, "analytic stub (planner overhead)")
    for n_support in (300, 1000):
        model = KernelCostModel(n_objects=5, n_support=n_support, interaction_radius=0.1)
        label = f"GP-cost stub, 5 x {n_support} pts, radius 0.1 m"
        time_decisions(model, 30, label, y_range=(0.22, 0.24))
    model = KernelCostModel(n_objects=5, n_support=300)
    time_decisions(model, 10, "GP-cost stub, 5 x 300 pts, every query")


if __name__ == "__main__":
    main()
