"""Hyperparameter fitting against scikit-learn's GaussianProcessRegressor, in one run.

The same data, kernel, bounds and number of restarts for both: the README's first Python
block (200 points of ``sin(3 x0) + x1^2`` on [-1, 1]^2, ``RBF(0.3, 1.0)``, noise variance
1e-3, ``fit_hyperparameters(n_restarts=2)``), then a larger size. scikit-learn's kernel is
``ConstantKernel(1, (1e-6, 1e3)) * RBF(0.3, (1e-3, 1e3)) + WhiteKernel(1e-3, (1e-8, 1))``,
the bounds of ``ocgp.RBF`` and ``OnlineGP``; both run L-BFGS-B on the log marginal
likelihood with its analytic gradient from the same first start, then uniform restarts in
the bounds (each its own random draws). Prints per size the median wall time of the whole
fit over the seeds, the likelihood evaluations it took, the time of one evaluation (value
and gradient), and the best log marginal likelihood each reached, with one BLAS thread;
then the first size once more with the BLAS threads as the environment sets them (how issue
22 measured: ours limits itself to one thread below ``ONE_THREAD_BELOW`` points,
scikit-learn uses them all).

Run: ``make bench`` or ``.venv/bin/python benchmarks/fit_speed.py [--sizes 200 1000]
[--seeds 3]``.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF as SkRBF
from sklearn.gaussian_process.kernels import ConstantKernel, WhiteKernel
from threadpoolctl import threadpool_limits

import ocgp.gp.fit as gp_fit
from ocgp import RBF, OnlineGP

LENGTHSCALE, VARIANCE, NOISE, RESTARTS = 0.3, 1.0, 1e-3, 2


def readme_data(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The README's first block: ``n`` points drawn one at a time from ``default_rng(0)``."""
    rng = np.random.default_rng(0)
    X = np.empty((n, 2))
    for i in range(n):
        X[i] = rng.uniform(-1, 1, 2)
    return X, np.sin(3 * X[:, 0]) + X[:, 1] ** 2


def ours(X: np.ndarray, y: np.ndarray, seed: int) -> tuple[float, int, float]:
    """(seconds, evaluations, best log marginal likelihood) of ``OnlineGP.fit_hyperparameters``."""
    gp = OnlineGP(RBF(lengthscale=LENGTHSCALE, variance=VARIANCE), noise_variance=NOISE)
    gp.add(X, y)
    count = [0]
    evaluate = gp_fit._evaluate

    def counted(*args, **kwargs):
        count[0] += 1
        return evaluate(*args, **kwargs)

    gp_fit._evaluate = counted
    try:
        start = time.perf_counter()
        result = gp.fit_hyperparameters(n_restarts=RESTARTS, rng=seed)
        seconds = time.perf_counter() - start
    finally:
        gp_fit._evaluate = evaluate
    return seconds, count[0] - 2, result.log_marginal_likelihood  # 2: the fit's own check


class _Counted(GaussianProcessRegressor):
    evaluations = 0

    def log_marginal_likelihood(self, *args, **kwargs):
        type(self).evaluations += 1
        return super().log_marginal_likelihood(*args, **kwargs)


def sklearn_fit(X: np.ndarray, y: np.ndarray, seed: int) -> tuple[float, int, float]:
    """The same for scikit-learn (its restarts drawn from ``random_state=seed``)."""
    kernel = (ConstantKernel(VARIANCE, (1e-6, 1e3)) * SkRBF(LENGTHSCALE, (1e-3, 1e3))
              + WhiteKernel(NOISE, (1e-8, 1.0)))
    gpr = _Counted(kernel, alpha=0.0, n_restarts_optimizer=RESTARTS, random_state=seed)
    _Counted.evaluations = 0
    start = time.perf_counter()
    gpr.fit(X, y)
    seconds = time.perf_counter() - start
    return seconds, _Counted.evaluations, float(gpr.log_marginal_likelihood_value_)


def one_evaluation(X: np.ndarray, y: np.ndarray, repeats: int) -> tuple[float, float]:
    """Median seconds of one value-and-gradient evaluation at the start: ours, scikit-learn's."""
    theta = np.log([VARIANCE, LENGTHSCALE, NOISE])
    kernel = RBF(lengthscale=LENGTHSCALE, variance=VARIANCE)
    gpr = GaussianProcessRegressor(
        ConstantKernel(VARIANCE) * SkRBF(LENGTHSCALE) + WhiteKernel(NOISE), alpha=0.0,
        optimizer=None).fit(X, y)
    times = {"ours": [], "sklearn": []}
    for _ in range(repeats):
        start = time.perf_counter()
        gp_fit.log_marginal_likelihood(kernel, X, y, theta)
        times["ours"].append(time.perf_counter() - start)
        start = time.perf_counter()
        gpr.log_marginal_likelihood(theta, eval_gradient=True)
        times["sklearn"].append(time.perf_counter() - start)
    return float(np.median(times["ours"])), float(np.median(times["sklearn"]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[200, 1000])
    parser.add_argument("--seeds", type=int, default=3,
                        help="seeds of the restarts at the first size (1 at the others)")
    args = parser.parse_args()
    print(f"fit_hyperparameters(n_restarts={RESTARTS}) against GaussianProcessRegressor"
          f"(n_restarts_optimizer={RESTARTS}), RBF, 2-D inputs, one BLAS thread")
    print(f"{'n':>5} {'seeds':>5} {'ours_s':>8} {'sklearn_s':>9} {'ratio':>6} "
          f"{'evals':>11} {'eval_ms':>15} {'best_lml':>23}")
    warnings.simplefilter("ignore")  # both warn that the noise ends at its bound
    with threadpool_limits(limits=1):
        for k, n in enumerate(args.sizes):
            X, y = readme_data(n)
            seeds = range(args.seeds if k == 0 else 1)
            a = [ours(X, y, s) for s in seeds]
            b = [sklearn_fit(X, y, s) for s in seeds]
            ta, tb = (float(np.median([r[0] for r in rs])) for rs in (a, b))
            ea, eb = (int(np.median([r[1] for r in rs])) for rs in (a, b))
            la, lb = max(r[2] for r in a), max(r[2] for r in b)
            per_a, per_b = one_evaluation(X, y, 20 if n <= 500 else 3)
            print(f"{n:>5} {len(seeds):>5} {ta:>8.2f} {tb:>9.2f} {tb / ta:>6.2f} "
                  f"{ea:>5}/{eb:<5} {per_a * 1e3:>7.2f}/{per_b * 1e3:<7.2f} "
                  f"{la:>11.3f}/{lb:<11.3f}")
    n = args.sizes[0]
    X, y = readme_data(n)
    (ta, ea, _), (tb, eb, _) = ours(X, y, 0), sklearn_fit(X, y, 0)
    print(f"{n:>5} {1:>5} {ta:>8.2f} {tb:>9.2f} {tb / ta:>6.2f} {ea:>5}/{eb:<5} "
          "(the environment's BLAS threads)")
    print("ratio: scikit-learn's time over ours (above 1: ours is faster); evals and eval_ms: "
          "ours/scikit-learn's (median over the seeds)")


if __name__ == "__main__":
    main()
