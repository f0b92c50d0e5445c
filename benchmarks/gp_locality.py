"""Locality in batched prediction: mean and variance at 10,000 queries spread over the
workspace, n = 1000 observations of one bottle (lengthscale 0.02 m), against the dense
GEMM-plus-solve floor measured in the same run.

The observations lie in the bottle's frame within its interaction radius (0.10 m, where the
object-centric model learns), the queries uniformly over the planning workspace (0.7 m x
0.5 m) with the bottle at its centre (the worst case: the most queries near the data). Prints
the medians of:

* the dense floor: the cross-covariance ``K(X, Q)`` for all queries, one blocked triangular
  solve with them, and the mean's GEMV (what ``OnlineGP.predict`` did before locality);
* the same dense work on only the queries that need a triangular solve: the exact GP's own
  floor, since an exact answer solves for each of them with every point of the factor (the
  cut-off reaches across the whole interaction disc);
* the exact GP's local prediction (queries with no data within the kernel's cut-off keep the
  prior; of the others, those whose kernel row is so small that the variance the data
  explain there is provably below 1e-10 of the kernel variance need no triangular solve,
  ``ocgp.gp.posterior``; the rest are solved exactly);
* the bounded GP's (``SparseOnlineGP``, budget 500, so summarised on its support), which
  predicts densely on a support under 256 points and locally above (each cell of queries sees
  only the support points within the cut-off): shown on the bottle's data and on a full
  support spread over the whole workspace;

each with its ratio to the floor and its largest difference from the dense answer of the
same GP.

Run: ``make bench`` or ``.venv/bin/python benchmarks/gp_locality.py [--n 1000 --m 10000]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from threadpoolctl import threadpool_limits

from ocgp.gp import RBF, OnlineGP, SparseOnlineGP, online, posterior, sparse

LENGTHSCALE, SIGNAL, NOISE = 0.02, math.radians(17.0) ** 2, math.radians(0.6) ** 2


def median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def interleaved(fns, repeats: int, before=None) -> dict[str, float]:
    """Median seconds of each of ``fns`` (name -> function), timed one after another within
    each of ``repeats`` rounds; ``before[name]()`` runs untimed before that one's call."""
    before = before or {}
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            if name in before:
                before[name]()
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: float(np.median(t)) for name, t in times.items()}


def bottle_data(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Object-frame inputs within 0.10 m and a tip angle that rises pushing from one side."""
    r = 0.1 * np.sqrt(rng.uniform(0, 1, n))
    t = rng.uniform(-np.pi, np.pi, n)
    X = np.c_[r * np.cos(t), r * np.sin(t)]
    y = 0.3 * np.tanh((X[:, 0] + 0.02) / 0.02) * np.exp(-np.sum(X**2, axis=1) / 0.005)
    return X, y + rng.normal(0, math.sqrt(NOISE), n)


def dense_floor(gp: OnlineGP, Q: np.ndarray) -> None:
    n = gp.n
    V = gp._factor.solve(gp.kernel(gp._X[:n], Q))
    _ = V.T @ gp._z[:n], np.einsum("ij,ij->j", V, V)


def dense(gp: OnlineGP, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    saved = online._LOCAL_MIN_QUERIES, sparse._LOCAL_MIN_QUERIES
    online._LOCAL_MIN_QUERIES = sparse._LOCAL_MIN_QUERIES = 10**12
    try:
        return gp.predict(Q)
    finally:
        online._LOCAL_MIN_QUERIES, sparse._LOCAL_MIN_QUERIES = saved


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--m", type=int, default=10_000)
    parser.add_argument("--budget", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    X, y = bottle_data(rng, args.n)
    Q = np.c_[rng.uniform(-0.35, 0.35, args.m), rng.uniform(-0.25, 0.25, args.m)]
    exact = OnlineGP(RBF(LENGTHSCALE, SIGNAL), NOISE)
    exact.add(X, y)
    bounded = SparseOnlineGP(RBF(LENGTHSCALE, SIGNAL), NOISE, budget=args.budget)
    bounded.add(X, y)
    exact.predict(Q[:300])  # build the dense buffer and the index once, as after any update
    bounded.predict(Q[:300])

    # One BLAS thread on a shared machine: the methods are timed in turn within each repeat,
    # so that the ratios compare runs under the same load.
    grown = OnlineGP(RBF(LENGTHSCALE, SIGNAL), NOISE)
    grown.add(X, y)
    extra, extra_y = bottle_data(np.random.default_rng(1), args.repeats)
    grown.predict(Q[:300])
    added = iter(range(args.repeats))

    def after_add() -> None:
        i = next(added)
        grown.add(extra[i], extra_y[i])  # not timed: what the prediction pays for it is

    # The queries whose explained variance the data can lift above the bound: an exact answer
    # must solve for each of them, with every point of the factor (no fewer here: the
    # cut-off reaches across the whole interaction disc).
    need = np.sum(exact.kernel(X, Q) ** 2, axis=0) > posterior.VARIANCE_DROP * SIGNAL * NOISE
    times = interleaved({"floor": lambda: dense_floor(exact, Q),
                         "needed": lambda: dense_floor(exact, Q[need]),
                         "exact": lambda: exact.predict(Q),
                         "after": lambda: grown.predict(Q),
                         "bounded": lambda: bounded.predict(Q)},
                        args.repeats, before={"after": after_add})
    floor = times["floor"]
    index = exact._neighbours()
    near = float(np.mean(index.near(Q))) if index is not None else 1.0
    solved = float(np.mean(need))
    print(f"{args.m:,} queries over the workspace, n = {args.n} observations of one bottle "
          f"(lengthscale {LENGTHSCALE} m); cut-off radius "
          f"{index.radius if index is not None else float('nan'):.3f} m; "
          f"{100 * near:.0f}% of the queries have data within it, {100 * solved:.0f}% need "
          "a triangular solve")
    print(f"{'method':<50} {'ms':>9} {'/floor':>7} {'max |diff| mean, var':>24}")
    print(f"{'dense floor: K(X,Q), blocked trsm, GEMV':<50} {1e3 * floor:>9.1f} {1.0:>7.2f}")
    needed = times["needed"]
    print(f"{'the same on only the queries that need a solve':<50} {1e3 * needed:>9.1f} "
          f"{needed / floor:>7.2f}   (the exact GP's own floor)")
    for name, gp, key in ((f"exact GP, local (n = {exact.n})", exact, "exact"),
                          (f"exact GP, local, right after an add (n = {grown.n})", grown,
                           "after"),
                          (f"bounded GP, local ({bounded.n_support} support points)", bounded,
                           "bounded")):
        t = times[key]
        mean, var = gp.predict(Q)
        ref_mean, ref_var = dense(gp, Q)
        diff = f"{np.abs(mean - ref_mean).max():.1e}, {np.abs(var - ref_var).max():.1e}"
        print(f"{name:<50} {1e3 * t:>9.1f} {t / floor:>7.2f} {diff:>24}")
    t_dense_bounded = median_seconds(lambda: dense(bounded, Q), args.repeats)
    print(f"{'bounded GP, dense (for comparison)':<50} {1e3 * t_dense_bounded:>9.1f} "
          f"{t_dense_bounded / floor:>7.2f}")
    # Where locality pays in the bounded GP: a full support spread over the whole workspace.
    W = np.c_[rng.uniform(-0.35, 0.35, 4 * args.budget), rng.uniform(-0.25, 0.25,
                                                                      4 * args.budget)]
    wide = SparseOnlineGP(RBF(LENGTHSCALE, SIGNAL), NOISE, budget=args.budget)
    wide.add(W, np.sin(W[:, 0] / 0.03) * 0.1)
    wide.predict(Q[:300])
    t_local = median_seconds(lambda: wide.predict(Q), args.repeats)
    t_dense = median_seconds(lambda: dense(wide, Q), args.repeats)
    mean, var = wide.predict(Q)
    ref_mean, ref_var = dense(wide, Q)
    diff = f"{np.abs(mean - ref_mean).max():.1e}, {np.abs(var - ref_var).max():.1e}"
    print(f"bounded GP, {wide.n_support} support points over the whole workspace: local "
          f"{1e3 * t_local:.1f} ms, dense {1e3 * t_dense:.1f} ms (local/dense "
          f"{t_local / t_dense:.2f}), max |diff| {diff}")
    print("target: at most 0.25 x the floor, equal to dense to 1e-9")


if __name__ == "__main__":
    with threadpool_limits(1):
        main()
