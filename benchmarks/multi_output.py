"""Cost of k outputs on one shared factor against one output, in one run (issue 23's target:
k = 3 costs at most 1.3x k = 1 per add and per prediction at n = 1000).

Prints, for the exact :class:`~ocgp.gp.OnlineGP` at n points (2-D inputs, RBF): the median time
of one ``add`` (the online hot path, one point at a time, the GP growing from n) and of one
``predict`` (mean and variance) of m = 1, 100 and 2,500 points (the last takes the locality
path), for k = 1 and k = 3, measured interleaved (k = 1, then k = 3, repeated) so that a busy
machine slows both alike, and the ratio k3/k1. Then the same for the bounded
:class:`~ocgp.gp.SparseOnlineGP` beyond its budget (``O(M^2)`` updates on a support of M
points). One BLAS thread.

Run: ``make bench`` or ``.venv/bin/python benchmarks/multi_output.py [--n 1000 --repeats 200]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
from threadpoolctl import threadpool_limits

from ocgp import RBF, OnlineGP
from ocgp.gp import SparseOnlineGP

LENGTHSCALE, VARIANCE, NOISE = 0.1, 1.0, 1e-3
K = 3
TARGET = 1.3


def data(rng: np.random.Generator, n: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    X = rng.uniform(0.0, 1.0, (n, 2))
    Y = np.stack([np.sin(6 * X[:, 0] + j) * np.cos(4 * X[:, 1]) for j in range(k)], axis=1)
    return X, Y


def interleaved(first: Callable[[int], object], second: Callable[[int], object],
                repeats: int) -> tuple[float, float]:
    """Median seconds of ``first(i)`` and ``second(i)``, called alternately ``repeats`` times."""
    a, b = [], []
    for i in range(repeats):
        start = time.perf_counter()
        first(i)
        a.append(time.perf_counter() - start)
        start = time.perf_counter()
        second(i)
        b.append(time.perf_counter() - start)
    return float(np.median(a)), float(np.median(b))


def row(what: str, one: float, many: float) -> bool:
    ratio = many / one
    ok = ratio <= TARGET
    print(f"{what:<34} {1e6 * one:>12.1f} {1e6 * many:>12.1f} {ratio:>8.3f}  "
          f"{'ok' if ok else 'OVER'}")
    return ok


def bench(gp1: OnlineGP, gp3: OnlineGP, X: np.ndarray, Y: np.ndarray, n: int, repeats: int,
          rng: np.random.Generator, label: str) -> bool:
    """Adds of points n, n+1, ... and predictions at fixed queries, k = 1 against k = K."""
    ok = row(f"{label} add (one point)", *interleaved(
        lambda i: gp1.add(X[n + i], Y[n + i, 0]), lambda i: gp3.add(X[n + i], Y[n + i]),
        repeats))
    for m in (1, 100, 2500):
        Xs = rng.uniform(0.0, 1.0, (m, 2))
        gp1.predict(Xs)
        gp3.predict(Xs)  # caches (dense factor, locality index) built, as after any update
        reps = max(15, repeats // (1 + m // 100))
        ok &= row(f"{label} predict m = {m}", *interleaved(
            lambda i, Xs=Xs: gp1.predict(Xs), lambda i, Xs=Xs: gp3.predict(Xs), reps))
    return ok


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--budget", type=int, default=500)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    n, repeats = args.n, args.repeats
    X, Y = data(rng, n + repeats, K)

    print(f"k = {K} outputs on one factor against k = 1 (2-D inputs, RBF, medians, "
          "one BLAS thread)")
    header = f"{'':<34} {'k=1 [us]':>12} {f'k={K} [us]':>12} {'ratio':>8}"
    print(header)
    print("-" * len(header))

    def exact(k: int) -> OnlineGP:
        gp = OnlineGP(RBF(lengthscale=LENGTHSCALE, variance=VARIANCE), NOISE, n_outputs=k)
        gp.add(X[:n], Y[:n, 0] if k == 1 else Y[:n])
        return gp

    ok = bench(exact(1), exact(K), X, Y, n, repeats, rng, f"exact n={n}")

    def bounded(k: int) -> SparseOnlineGP:
        gp = SparseOnlineGP(RBF(lengthscale=LENGTHSCALE, variance=VARIANCE), NOISE,
                            budget=args.budget, n_outputs=k)
        gp.add(X[:n], Y[:n, 0] if k == 1 else Y[:n])
        return gp

    sparse1, sparse3 = bounded(1), bounded(K)
    ok &= bench(sparse1, sparse3, X, Y, n, repeats, rng,
                f"bounded M={sparse1.n_support}")
    print(f"target: every ratio <= {TARGET} ({'met' if ok else 'NOT met'})")


if __name__ == "__main__":
    with threadpool_limits(1):
        main()
