"""Cost of one online GP update against the O(n^2) floor and a scikit-learn refit.

Prints, for 2-D inputs and n in {250, 500, 1000, 2000, 4000}, in one process: the median time of
one ``OnlineGP.add`` at size n; one ``solve_triangular`` of size n with one right-hand side (the
floor of any exact update); scikit-learn refitting n + 1 points; and the ratios. Then the time to
predict mean and variance at 10,000 points for n = 1000.

Run: ``make bench`` or ``.venv/bin/python benchmarks/gp_online.py [--sizes 250 500]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.linalg import cholesky, solve_triangular
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF as SkRBF
from sklearn.gaussian_process.kernels import ConstantKernel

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


if __name__ == "__main__":
    main()
