"""Cost of one online GP update against the O(n^2) floor and a scikit-learn refit.

Prints, for 2-D inputs and n in {250, 500, 1000, 2000, 4000}, in one process: the median time of
one ``OnlineGP.add`` at size n; one ``solve_triangular`` of size n with one right-hand side (the
floor of any exact update); scikit-learn refitting n + 1 points; and the ratios. Then the time to
predict mean and variance at 10,000 points for n = 1000. Then two targets of the exact GP's
cheaper update: one ``add`` at n = 300 against the packed triangular solve it contains (within
3x), and a prediction right after an ``add`` against one before it at n in {1000, 4000} (no
dense rebuild of the factor: a ratio near 1). One BLAS thread.

Run: ``make bench`` or ``.venv/bin/python benchmarks/gp_online.py [--sizes 250 500]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.linalg import cholesky, solve_triangular
from scipy.linalg.blas import dtpsv
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF as SkRBF
from sklearn.gaussian_process.kernels import ConstantKernel
from threadpoolctl import threadpool_limits

from ocgp import RBF, OnlineGP

LENGTHSCALE, VARIANCE, NOISE = 0.1, 1.0, 1e-3


def median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def data(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    X = rng.uniform(0.0, 1.0, (n, 2))
    return X, np.sin(6 * X[:, 0]) * np.cos(4 * X[:, 1])


def bench_size(n: int, rng: np.random.Generator, repeats: int) -> dict[str, float]:
    X, y = data(rng, n + repeats)
    gp = OnlineGP(RBF(lengthscale=LENGTHSCALE, variance=VARIANCE), noise_variance=NOISE)
    gp.add(X[:n], y[:n])
    add_times = []
    for i in range(n, n + repeats):
        start = time.perf_counter()
        gp.add(X[i], y[i])
        add_times.append(time.perf_counter() - start)

    K = RBF(lengthscale=LENGTHSCALE, variance=VARIANCE)(X[:n]) + NOISE * np.eye(n)
    L = np.ascontiguousarray(cholesky(K, lower=True))
    rhs = rng.normal(size=n)
    floor = median_seconds(lambda: solve_triangular(L, rhs, lower=True, check_finite=False),
                           repeats)

    kernel = ConstantKernel(VARIANCE, "fixed") * SkRBF(LENGTHSCALE, "fixed")
    sk = GaussianProcessRegressor(kernel, alpha=NOISE, optimizer=None)
    refit = median_seconds(lambda: sk.fit(X[: n + 1], y[: n + 1]), max(2, repeats // 10))
    add = float(np.median(add_times))
    return {"n": n, "add": add, "floor": floor, "refit": refit}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000, 4000])
    parser.add_argument("--repeats", type=int, default=40)
    parser.add_argument("--predict-n", type=int, default=1000)
    parser.add_argument("--predict-m", type=int, default=10_000)
    args = parser.parse_args()
    rng = np.random.default_rng(0)

    print("OnlineGP.add vs the O(n^2) floor and a scikit-learn refit (2-D inputs, medians)")
    header = (f"{'n':>6} {'add [ms]':>10} {'floor [ms]':>11} {'add/floor':>10} "
              f"{'sklearn refit [ms]':>19} {'refit/add':>10}")
    print(header)
    print("-" * len(header))
    for n in args.sizes:
        r = bench_size(n, rng, args.repeats)
        print(f"{r['n']:>6} {1e3 * r['add']:>10.3f} {1e3 * r['floor']:>11.3f} "
              f"{r['add'] / r['floor']:>10.2f} {1e3 * r['refit']:>19.1f} "
              f"{r['refit'] / r['add']:>10.0f}")
    print("targets: add/floor <= 2 and refit/add >= 100 at n = 2000")

    X, y = data(rng, args.predict_n)
    gp = OnlineGP(RBF(lengthscale=LENGTHSCALE, variance=VARIANCE), noise_variance=NOISE)
    gp.add(X, y)
    Xs = rng.uniform(0, 1, (args.predict_m, 2))
    gp.predict(Xs[:10])  # build the dense factor cache once, as after any update
    t = median_seconds(lambda: gp.predict(Xs), 3)
    print(f"predict mean+variance at {args.predict_m} points, n = {args.predict_n}: "
          f"{1e3 * t:.1f} ms")
    add_vs_packed_solve(rng, 300, args.repeats * 5)
    for n in (1000, 4000):
        predict_after_add(rng, n, 1000, args.repeats)


def add_vs_packed_solve(rng: np.random.Generator, n: int, repeats: int) -> None:
    """One add at size n against the one packed solve (dtpsv) it needs, interleaved."""
    X, y = data(rng, n + repeats)
    gp = OnlineGP(RBF(lengthscale=LENGTHSCALE, variance=VARIANCE), noise_variance=NOISE)
    gp.add(X[:n], y[:n])
    packed = gp._factor.packed.copy()
    rhs = rng.normal(size=n)
    adds, solves = [], []
    for i in range(repeats):
        start = time.perf_counter()
        dtpsv(n, packed, rhs, lower=0, trans=1)
        solves.append(time.perf_counter() - start)
        start = time.perf_counter()
        gp.add(X[n + i], y[n + i])
        adds.append(time.perf_counter() - start)
        gp._factor.truncate(n)  # back to size n for the next repeat (the buffers stay)
    add, solve = float(np.median(adds)), float(np.median(solves))
    print(f"add at n = {n}: {1e6 * add:.1f} us; packed solve dtpsv: {1e6 * solve:.1f} us; "
          f"add/solve {add / solve:.2f} (target <= 3)")


def predict_after_add(rng: np.random.Generator, n: int, m: int, repeats: int) -> None:
    """Predicting m points right after an add against predicting them again (no add)."""
    X, y = data(rng, n + repeats)
    gp = OnlineGP(RBF(lengthscale=LENGTHSCALE, variance=VARIANCE), noise_variance=NOISE)
    gp.add(X[:n], y[:n])
    Xs = rng.uniform(0, 1, (m, 2))
    gp.predict(Xs)
    after, before = [], []
    for i in range(repeats):
        gp.add(X[n + i], y[n + i])
        start = time.perf_counter()
        gp.predict(Xs)
        after.append(time.perf_counter() - start)
        start = time.perf_counter()
        gp.predict(Xs)
        before.append(time.perf_counter() - start)
    a, b = float(np.median(after)), float(np.median(before))
    print(f"predict {m} points at n = {n}: right after an add {1e3 * a:.1f} ms, with no add "
          f"since the last {1e3 * b:.1f} ms; after/before {a / b:.2f} (target <= 1, noise aside)")


if __name__ == "__main__":
    with threadpool_limits(1):
        main()
