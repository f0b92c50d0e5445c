"""The bounded GP over a long stream: cost per update flat, memory flat, calibrated throughout.

A synthetic stream of object-frame-like observations (2-D inputs within a bottle's 0.10 m
interaction radius, denser near its surface, a tip angle that rises when pushing from one
side, sensor noise 0.6 deg; lengthscale 0.02 m, signal std 17 deg) is learnt point by point
by ``SparseOnlineGP`` (budget ``--budget``), each point predicted first (prequential). Prints,
measured in this one run:

* the median update time of the first 1000 updates after the budget filled and of the last
  1000 (target: last within 1.5x of first);
* the process RSS after the budget filled and its maximum (target: flat);
* the prequential RMSE over the first 5,000 points against the exact GP's on the same points
  (target: within 10%);
* the 2-sigma coverage in every window of 5,000 points (target: >= 0.85 throughout).

Run: ``make bench`` or ``.venv/bin/python benchmarks/gp_stream.py [--n 50000 --budget 1000]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from threadpoolctl import threadpool_limits

from ocgp.experiments.long.run import rss_mb
from ocgp.gp import RBF, OnlineGP, SparseOnlineGP

LENGTHSCALE, SIGNAL, NOISE = 0.02, math.radians(17.0) ** 2, math.radians(0.6) ** 2


def stream(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Object-frame inputs: half uniform in the 0.10 m disc, half within 2 cm of a 4 cm
    bottle's surface; the angle rises when pushing from -x, zero far from the bottle."""
    r = np.where(rng.uniform(size=n) < 0.5, 0.1 * np.sqrt(rng.uniform(0, 1, n)),
                 rng.uniform(0.04, 0.06, n))
    t = rng.uniform(-np.pi, np.pi, n)
    X = np.c_[r * np.cos(t), r * np.sin(t)]
    push = np.clip((0.06 - r) / 0.02, 0.0, 1.0) * np.clip(-np.cos(t), 0.0, 1.0)
    y = 0.35 * push**1.5 + 0.02 * np.sin(X[:, 1] / 0.02)
    return X, y + rng.normal(0, math.sqrt(NOISE), n)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=50_000, help="observations in the stream")
    parser.add_argument("--budget", type=int, default=1000)
    parser.add_argument("--exact-n", type=int, default=5000,
                        help="points the exact GP is compared on (the first of the stream)")
    parser.add_argument("--window", type=int, default=5000, help="points per coverage window")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    X, y = stream(rng, args.n)
    kernel = RBF(LENGTHSCALE, SIGNAL)
    bounded = SparseOnlineGP(kernel, NOISE, budget=args.budget)
    update = np.zeros(args.n)
    mean, var = np.zeros(args.n), np.zeros(args.n)
    rss: list[tuple[int, float]] = []
    filled_at = None
    started = time.perf_counter()
    for i in range(args.n):
        m, v = bounded.predict(X[i])
        mean[i], var[i] = m[0], v[0]
        t0 = time.perf_counter()
        bounded.add(X[i], y[i])
        update[i] = time.perf_counter() - t0
        if filled_at is None and bounded.sparse:
            filled_at = i + 1
            rss.append((i, rss_mb()))
        if i % 1000 == 999:
            rss.append((i, rss_mb()))
    wall = time.perf_counter() - started

    exact_n = min(args.exact_n, args.n)
    exact = OnlineGP(kernel, NOISE)
    exact_mean = np.zeros(exact_n)
    for i in range(exact_n):
        exact_mean[i] = exact.predict(X[i])[0][0]
        exact.add(X[i], y[i])

    err = mean - y
    sigma = np.sqrt(var + NOISE)
    print(f"bounded GP over a stream of {args.n:,} observations, budget {args.budget} "
          f"({bounded.n_support} support points at the end; {wall:.1f} s in all)")
    if filled_at is None:
        print("the budget never filled: use a larger --n or a smaller --budget")
        return
    first = update[filled_at : filled_at + 1000]
    last = update[-1000:]
    print(f"budget filled at observation {filled_at:,}; median update of the first 1000 after "
          f"it {1e3 * np.median(first):.3f} ms, of the last 1000 {1e3 * np.median(last):.3f} ms"
          f": last/first {np.median(last) / np.median(first):.2f} (target <= 1.5)")
    after_fill = [m for i, m in rss if i >= filled_at - 1]
    print(f"RSS after the budget filled {after_fill[0]:.1f} MB, at the end {rss[-1][1]:.1f} MB, "
          f"max {max(m for _, m in rss):.1f} MB: growth after filling "
          f"{max(after_fill) - after_fill[0]:.1f} MB (target: flat)")
    rmse_b = math.degrees(math.sqrt(np.mean(err[:exact_n] ** 2)))
    rmse_e = math.degrees(math.sqrt(np.mean((exact_mean - y[:exact_n]) ** 2)))
    print(f"prequential RMSE over the first {exact_n:,}: bounded {rmse_b:.3f} deg, exact "
          f"{rmse_e:.3f} deg: ratio {rmse_b / rmse_e:.3f} (target <= 1.10)")
    covers = [float(np.mean(np.abs(err[a : a + args.window]) <= 2 * sigma[a : a + args.window]))
              for a in range(0, args.n, args.window)]
    print(f"2-sigma coverage per window of {args.window:,}: "
          f"{', '.join(f'{c:.3f}' for c in covers)}; min {min(covers):.3f} (target >= 0.85)")


if __name__ == "__main__":
    with threadpool_limits(1):
        main()
