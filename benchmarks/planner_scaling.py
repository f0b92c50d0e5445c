"""How a planning decision's cost grows with the data, the objects and a busy machine, on the
real object-centric model and the real SafePlanner (no GP-cost stub, no simulator).

The scene is the paper's five bottles (``ocgp.experiments.scene.catalog.paper_scene(0)``: their
positions, radii and the workspace), the model the planning experiment's
(``PlanConfig().gp``: 10 cm interaction radius, boundary samples, 30 zero samples at the
start), each object's GP filled with ``n_obs`` synthetic observations in its interaction disc
(a smooth ridge of tip angle around its base plus 0.57 deg noise). Then a closed loop of
decisions: decide -> move the end effector to the target -> every object within its radius
learns the synthetic angle there (``MultiObjectModel.observe``, as the experiment's loop),
while the bottles rest with MuJoCo's drift of ~1e-11 m per step. The loop starts 8 cm from the
middle bottle, so that one or two objects learn at each step. ``decide`` is timed alone;
``observe`` (the GP's bordered update) is timed apart.

Cases: five objects with 300 and 5,000 observations each; 20 objects (four rows of five) with
1,000 each; the last two on the exact GP and on the bounded GP (``gp.kind = "sparse"``,
budget 300); the five-object, 300-point case again beside two busy processes (``while 1:
pass``, started and stopped here), with the planner's one BLAS thread and, for comparison,
with the default threads. Ratios come from one run.

Each line also gives the time a decision spends in the objects' GPs off the grid (the end
effector, the segments, the step candidates, the lazily checked edges; the grid's cells are
answered by the cache) and how many points those were. For the exact cases it prints the
floor of any exact GP: one prediction at a point never asked about, on the object with the
most data, is a triangular solve that reads every entry of its factor, and a decision needs
at least one (at the end effector's new position) for each object within reach.

Run: ``.venv/bin/python benchmarks/planner_scaling.py`` (``--quick``: fewer decisions, no
5,000-point case).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ocgp.experiments.plan.episode import PlanConfig
from ocgp.experiments.scene.catalog import paper_scene
from ocgp.geometry import pose_from_xy_yaw
from ocgp.models import MultiObjectModel, initial_robot_poses
from ocgp.planning import HalfPlaneGoal, SafePlanner
from ocgp.planning import safe as safe_module

EE_Z = 0.12
BUDGET = 300
"""Support points of the bounded GP cases (``gp.kind = "sparse"``, ``gp.budget``)."""
NOISE = math.radians(0.57)


def ridge(local_xy: np.ndarray, radius: float) -> np.ndarray:
    """Synthetic tip angle (rad) at object-frame positions: a ridge just outside the base."""
    r = np.hypot(local_xy[:, 0], local_xy[:, 1])
    return 0.1 * np.exp(-0.5 * ((r - radius - 0.012) / 0.008) ** 2)


@dataclass
class Case:
    n_rows: int
    n_obs: int
    budget: int | None = None  # None: the exact GP; else the bounded GP of this budget


def scene(n_rows: int) -> tuple[np.ndarray, np.ndarray, tuple[float, float, float, float],
                                float]:
    """Object poses ``(N, 7)`` and radii: the paper row, or ``n_rows`` copies of it in x."""
    paper = paper_scene(0)
    base = np.array([[s.x, s.y, s.yaw] for s in paper.specs])
    radii = np.array([s.radius for s in paper.specs])
    xs = [0.0] if n_rows == 1 else list(np.linspace(-0.15, 0.15, n_rows))
    rows = [base + np.array([x, 0.0, 0.0]) for x in xs]
    table = np.vstack(rows)
    poses = pose_from_xy_yaw(table[:, 0], table[:, 1], 0.0, table[:, 2])
    return poses, np.tile(radii, len(xs)), paper.workspace, paper.goal_x


def build(poses: np.ndarray, radii: np.ndarray, n_obs: int, budget: int | None,
          rng: np.random.Generator) -> MultiObjectModel:
    """The experiment's model, each object's GP filled with ``n_obs`` synthetic points."""
    cfg = PlanConfig()
    mc = cfg.gp if budget is None else replace(cfg.gp, kind="sparse", budget=budget)
    model = mc.build_object_centric(radii, EE_Z)
    model.beta = cfg.safe.beta
    start = initial_robot_poses(rng, (-0.25, 0.0), mc.init_half_extent, mc.init_samples, EE_Z)
    model.initialise(start, poses)
    r_max = mc.interaction_radius or 0.1
    for i, obj in enumerate(model.models):
        r = radii[i] + 0.004 + (r_max - radii[i] - 0.004) * np.sqrt(rng.uniform(size=n_obs))
        a = rng.uniform(-np.pi, np.pi, n_obs)
        local = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        world = pose_from_xy_yaw(poses[i, 0] + local[:, 0], poses[i, 1] + local[:, 1], EE_Z)
        angles = ridge(local, radii[i]) + rng.normal(0.0, NOISE, n_obs)
        obj.observe_many(world, poses[i], angles)
    return model


def tips_at(ee: np.ndarray, poses: np.ndarray, radii: np.ndarray,
            rng: np.random.Generator) -> np.ndarray:
    local = ee[None, :] - poses[:, :2]
    return ridge(local, radii) + rng.normal(0.0, NOISE, len(poses))


@contextlib.contextmanager
def busy(n: int) -> Iterator[None]:
    """``n`` processes spinning a core each, for the duration of the block."""
    procs = [subprocess.Popen([sys.executable, "-c", "while 1: pass"]) for _ in range(n)]
    try:
        time.sleep(0.5)
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


class Loop:
    """One case's closed loop (model, planner, end effector), run a decision at a time so
    that the cases' decisions can be interleaved: the machine's load then falls on all of
    them alike."""

    def __init__(self, case: Case, seed: int = 0, pinned: bool = True) -> None:
        self.rng = np.random.default_rng(seed)
        self.poses, self.radii, ws, goal_x = scene(case.n_rows)
        t0 = time.perf_counter()
        self.model = build(self.poses, self.radii, case.n_obs, case.budget, self.rng)
        self.setup = time.perf_counter() - t0
        self.planner = SafePlanner(self.model, ws,
                                   HalfPlaneGoal(normal=(1.0, 0.0), offset=goal_x),
                                   PlanConfig().safe, ee_height=EE_Z)
        self.pinned = pinned
        self.start = np.array([-0.08, 0.0])
        self.ee, self.tips = self.start.copy(), np.zeros(len(self.poses))
        self.decide_s: list[float] = []
        self.observe_s: list[float] = []
        self.learnt = 0
        self.planner.decide(self.ee, self.poses, self.tips)  # fills the grid cache
        self.cache = self.model._grids[0]
        self.computed0 = self.cache.n_computed
        self.gp_s: list[float] = []
        self.gp_rows: list[int] = []
        self._gp_clock = [0.0, 0]
        for obj in self.model.models:
            obj.gp.predict = self._timed(obj.gp.predict)  # type: ignore[method-assign]

    def _timed(self, predict: Callable[..., Any]) -> Callable[..., Any]:
        """``predict`` that adds its time and rows to the clock: the GP's off-grid
        predictions (the grid's cells are answered by the cache and are not counted)."""
        clock = self._gp_clock

        def timed(X: np.ndarray, *args: Any, **kwargs: Any) -> Any:
            t = time.perf_counter()
            try:
                return predict(X, *args, **kwargs)
            finally:
                clock[0] += time.perf_counter() - t
                clock[1] += len(X)
        return timed

    def step(self) -> None:
        """One decision (timed), the move, and the observation (timed apart)."""
        pinned = safe_module.one_blas_thread
        if not self.pinned:  # the comparison: BLAS's default threads
            safe_module.one_blas_thread = contextlib.nullcontext  # type: ignore[assignment]
        try:
            self._gp_clock[:] = [0.0, 0]
            t = time.perf_counter()
            d = self.planner.decide(self.ee, self.poses, self.tips)
            self.decide_s.append(time.perf_counter() - t)
            self.gp_s.append(self._gp_clock[0])
            self.gp_rows.append(int(self._gp_clock[1]))
        finally:
            safe_module.one_blas_thread = pinned
        if d.finished:
            self.planner.reset()
            self.ee = self.start.copy()
            return
        before = self.poses
        self.ee = d.target_xy
        self.poses = before.copy()
        self.poses[:, :2] += self.rng.normal(0.0, 1e-11, (len(before), 2))  # resting drift
        self.tips = tips_at(self.ee, self.poses, self.radii, self.rng)
        t = time.perf_counter()
        added = self.model.observe(pose_from_xy_yaw(self.ee[0], self.ee[1], EE_Z), before,
                                   self.tips)
        self.observe_s.append(time.perf_counter() - t)
        self.learnt += int(added.sum())

    def summary(self) -> dict[str, float]:
        n = len(self.decide_s)
        return {
            "median": 1e3 * statistics.median(self.decide_s),
            "p90": 1e3 * float(np.percentile(self.decide_s, 90)),
            "observe": 1e3 * statistics.median(self.observe_s) if self.observe_s else math.nan,
            "gp": 1e3 * statistics.median(self.gp_s),
            "gp_rows": statistics.median(self.gp_rows),
            "recomputed": (self.cache.n_computed - self.computed0) / n,
            "learnt": self.learnt / n,
            "setup": self.setup,
        }


def fresh_point_ms(loop: Loop, repeats: int = 30) -> tuple[float, int]:
    """Median ms of one exact prediction at a point the GP has never been asked about, on the
    object with the most data, and that object's n: the least an exact variance at a new
    position costs (a triangular solve that reads all of the factor's ``n^2 / 2`` entries)."""
    obj = max(loop.model.models, key=lambda m: m.gp.n)
    rng = np.random.default_rng(1)
    times = []
    with safe_module.one_blas_thread():  # as the decisions it is compared with
        for _ in range(repeats):
            x = rng.uniform(-0.05, 0.05, (1, obj.gp.input_dim))
            t = time.perf_counter()
            obj.gp.predict(x)
            times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times), obj.gp.n


def show(label: str, r: dict[str, float]) -> None:
    print(f"{label:<46s} decide median {r['median']:7.2f} ms  p90 {r['p90']:7.2f} ms  "
          f"(GP off-grid {r['gp']:6.2f} ms, {r['gp_rows']:.0f} pts)  "
          f"observe {r['observe']:6.2f} ms  objects learning/step {r['learnt']:.2f}  "
          f"predicted again/step {r['recomputed']:.2f}  (setup {r['setup']:.0f} s)",
          flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="20 decisions per case, no exact 5000-point case")
    parser.add_argument("--decisions", type=int, default=60)
    args = parser.parse_args()
    n = 20 if args.quick else args.decisions
    print("SafePlanner.decide on the object-centric model (paper scene, default settings);")
    print("the cases' decisions interleaved, so that the machine's load falls on all alike")
    cases = {"300": (Case(1, 300), "5 objects x 300 obs, exact GP"),
             "5000": (Case(1, 5000), "5 objects x 5000 obs, exact GP"),
             "5000b": (Case(1, 5000, BUDGET), f"5 objects x 5000 obs, bounded GP ({BUDGET})"),
             "20": (Case(4, 1000), "20 objects x 1000 obs, exact GP"),
             "20b": (Case(4, 1000, BUDGET), f"20 objects x 1000 obs, bounded GP ({BUDGET})")}
    if args.quick:
        del cases["5000"]
    loops = {key: Loop(case) for key, (case, _) in cases.items()}
    for _ in range(n):
        for loop in loops.values():
            loop.step()
    results = {key: loop.summary() for key, loop in loops.items()}
    for key, (_, label) in cases.items():
        show(label, results[key])
    # Quiet and loaded in alternating blocks; beside the busy processes, one BLAS thread and
    # the default threads alternate decision by decision.
    quiet, loaded = Loop(Case(1, 300)), Loop(Case(1, 300))
    unpinned = Loop(Case(1, 300), pinned=False)
    blocks = 4
    for _ in range(blocks):
        for _ in range(n // blocks):
            quiet.step()
        with busy(2):
            for _ in range(n // blocks):
                loaded.step()
                unpinned.step()
    q, ld, up = quiet.summary(), loaded.summary(), unpinned.summary()
    show("5 x 300, quiet blocks", q)
    show("5 x 300, beside two busy processes, 1 BLAS thread", ld)
    show("5 x 300, beside two busy processes, default threads", up)
    base = results["300"]
    floors = {key: fresh_point_ms(loops[key]) for key in ("5000", "20") if key in loops}
    print("targets (ratios of medians in this run):")
    print(f"  5 objects x 300 median {base['median']:.2f} ms (target <= 10 ms)")
    for key, what, target in (("5000", "5000 / 300 obs per object", 1.5),
                              ("20", "20 x 1000 / 5 x 300", 3.0)):
        for suffix, gp in (("", "exact"), ("b", f"bounded {BUDGET}")):
            if key + suffix in results:
                ratio = results[key + suffix]["median"] / base["median"]
                print(f"  {what}, {gp} GP: {ratio:.2f}x (target <= {target:g}x)")
        if key in floors:
            ms, n_gp = floors[key]
            print(f"    exact GP's floor: one new point's variance at n = {n_gp} takes {ms:.2f} ms "
                  f"(a triangular solve over its {4 * n_gp * (n_gp + 1) / 1e6:.0f} MB factor), "
                  f"{ms / base['median']:.2f}x the 5 x 300 median, and a decision needs one at "
                  "least at the end effector's new position for every object within reach")
    print(f"  loaded / quiet, 1 BLAS thread: {ld['median'] / q['median']:.2f}x (target <= 2x); "
          f"default threads: {up['median'] / q['median']:.2f}x")


if __name__ == "__main__":
    main()
