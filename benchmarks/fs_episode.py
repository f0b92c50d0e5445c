"""The full-state GP's locality work per planning step, before and after the kept cut-off
profile and the screened neighbour search (``ocgp.gp.local``), on inputs shaped like a
crowded-scene episode's: 24-D (the robot's x-y and 11 bottles' x-y), one point added per
step, and 1300 queries per step that share every object coordinate (the planning grid). The
inputs are synthetic (:func:`episode_inputs`); real episodes: ``ocgp experiment plan-sweep``'s
``planner_ms_median``.

At each of a few GP sizes ``n`` it times, within the same repeats (one BLAS thread):

* before: the direct radius search (:func:`~ocgp.gp.local.cutoff_radius`, probing 24
  directions at 721 radii), a fresh KD-tree over the n points and its query (what
  ``OnlineGP._neighbours`` and ``near`` did after every add);
* after: :func:`~ocgp.gp.local.cached_cutoff_radius` and a new
  :class:`~ocgp.gp.local.NeighbourIndex`'s ``near``;
* the whole ``OnlineGP.predict`` at those queries right after an add (for scale);

and checks that the radius and every ``near`` answer are the same (they must be: the
predictions are bit-identical, ``tests/gp/test_local.py``).

Run: ``.venv/bin/python benchmarks/fs_episode.py [--sizes 50,200,800,2000 --repeats 15]``.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree
from threadpoolctl import threadpool_limits

from ocgp.gp import RBF, OnlineGP, local

LENGTHSCALE, SIGNAL, NOISE = 0.02, math.radians(17.0) ** 2, math.radians(0.6) ** 2
DIM, QUERIES = 24, 1300


def episode_inputs(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` training inputs of a robot walking about a 0.7 m x 0.4 m workspace among bottles,
    one of which slides 5 mm about every tenth step, and the planning grid of queries at the
    last arrangement (object coordinates shared)."""
    objects = rng.uniform(-0.3, 0.3, DIM - 2)
    P = np.empty((n, DIM))
    half = np.array([0.35, 0.2])
    xy = np.zeros(2)
    for i in range(n):  # a walk of 1 cm steps, kept inside the workspace
        xy = np.clip(xy + rng.normal(0, 0.01, 2), -half, half)
        P[i, :2] = xy
        if rng.uniform() < 0.1:
            j = 2 * int(rng.integers(0, (DIM - 2) // 2))
            objects[j : j + 2] += rng.normal(0, 0.005, 2)
        P[i, 2:] = objects
    gx, gy = np.meshgrid(np.linspace(-0.35, 0.35, 50), np.linspace(-0.2, 0.2, 26))
    Q = np.empty((gx.size, DIM))
    Q[:, 0], Q[:, 1], Q[:, 2:] = gx.ravel(), gy.ravel(), objects
    return P, Q


def interleaved(fns: dict[str, Callable[[], object]], repeats: int) -> dict[str, float]:
    """Median seconds of each function, timed in turn within each repeat."""
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: float(np.median(t)) for name, t in times.items()}


def time_step(gp: OnlineGP, points: np.ndarray, Q: np.ndarray, tol: float, radius: float,
              repeats: int) -> dict[str, float]:
    """Median seconds of the radius and the neighbour search, before and after, and of the
    whole prediction right after an add."""

    def predict_after_add() -> None:
        gp._index_cache = None  # as right after an add: the index is made anew
        gp.predict(Q)

    return interleaved({
        "radius old": lambda: local.cutoff_radius(gp.kernel, DIM, tol),
        "radius new": lambda: local.cached_cutoff_radius(gp.kernel, DIM, tol),
        "near old": lambda: cKDTree(points).query(Q, k=1, distance_upper_bound=radius),
        "near new": lambda: local.NeighbourIndex(points, radius).near(Q),
        "predict": predict_after_add,
    }, repeats)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="50,200,800,2000")
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    rng = np.random.default_rng(0)
    P, Q = episode_inputs(rng, max(sizes) + 1)
    y = 0.2 * np.tanh(P[:, 0] / 0.03)
    gp = OnlineGP(RBF(LENGTHSCALE, SIGNAL), NOISE)
    print(f"{DIM}-D full-state inputs, {Q.shape[0]} queries sharing the object coordinates; "
          f"medians of {args.repeats} (ms)")
    print(f"{'n':>6} {'radius old':>11} {'new':>8} {'near old':>9} {'new':>8} "
          f"{'step old':>9} {'new':>8} {'ratio':>6} {'predict':>8} {'near %':>7}")
    for n in sizes:
        gp.add(P[gp.n : n], y[gp.n : n])
        points = P[:n]
        tol = local.kernel_tolerance(gp.kernel, NOISE, n)
        radius = local.cutoff_radius(gp.kernel, DIM, tol)
        assert radius is not None and radius == local.cached_cutoff_radius(gp.kernel, DIM, tol)
        old = np.isfinite(cKDTree(points).query(Q, k=1, distance_upper_bound=radius)[0])
        assert np.array_equal(old, local.NeighbourIndex(points, radius).near(Q))

        t = time_step(gp, points, Q, tol, radius, args.repeats)
        step_old = t["radius old"] + t["near old"]
        step_new = t["radius new"] + t["near new"]
        ms = {k: 1e3 * v for k, v in t.items()}
        print(f"{n:>6} {ms['radius old']:>11.3f} {ms['radius new']:>8.3f} "
              f"{ms['near old']:>9.3f} {ms['near new']:>8.3f} {1e3 * step_old:>9.3f} "
              f"{1e3 * step_new:>8.3f} {step_old / step_new:>6.1f} {ms['predict']:>8.2f} "
              f"{100 * old.mean():>6.0f}%")
    print("(predict: the whole OnlineGP.predict right after an add, with the new index)")


if __name__ == "__main__":
    with threadpool_limits(1):
        main()
