"""How long the library's priors take to learn between episodes: the meta-learnt
hyperparameters (summed marginal likelihoods over the library's objects of one kind) and the
pooled mean's pseudo-points, on a real library (``--library DIR``, e.g. a lifelong sweep's
``libraries/chain-0``) or on the first N of its objects repeated to reach ``--objects``.

Printed per library size: objects, points in the fit (each object thinned to
``--max-points``), wall time of the hyperparameter fit and of the pooled mean, the learnt
lengthscale, signal std and noise std, and the pseudo-points made. Target: a few seconds at
100 objects, well under an episode (tens of seconds).

    .venv/bin/python benchmarks/library_prior.py --library runs/lifelong/libraries/chain-0
"""

from __future__ import annotations

import argparse
import math
import time
import warnings

import numpy as np

from ocgp.experiments.plan.library import entry_object
from ocgp.gp import FitWarning
from ocgp.io.library import ModelLibrary
from ocgp.models import DEFAULT_GP
from ocgp.models.library_prior import applied_theta, meta_hyperparameters, pooled_prior
from ocgp.models.priors import physical_prior


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--library", required=True)
    parser.add_argument("--objects", type=int, nargs="*", default=[10, 30, 100])
    parser.add_argument("--max-points", type=int, default=200)
    args = parser.parse_args()
    lib = ModelLibrary(args.library, create=False)
    for key in lib.keys():
        objs = [o for o in (entry_object(e, "xy", "rest", 2) for e in lib.entries(key)) if o]
        if not objs:
            continue
        print(f"kind {key}: {len(objs)} objects in the library")
        for n in args.objects:
            chosen = [objs[i % len(objs)] for i in range(n)]
            gp = DEFAULT_GP.make_gp(2)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", FitWarning)
                start = time.perf_counter()
                fit = meta_hyperparameters(gp, chosen, prior=physical_prior(),
                                           max_points=args.max_points)
                fit_s = time.perf_counter() - start
            theta = applied_theta(fit, gp)
            kernel = gp.kernel.clone_with_theta(theta[:-1])
            start = time.perf_counter()
            points = pooled_prior(chosen, kernel, float(np.exp(theta[-1])))
            mean_s = time.perf_counter() - start
            t = fit.theta
            print(f"  {n:4d} objects, {fit.n_points:6d} points: fit {fit_s:6.2f} s "
                  f"(lengthscale {np.exp(t[1]) * 100:.2f} cm, signal std "
                  f"{math.degrees(math.sqrt(np.exp(t[0]))):.2f} deg, noise std "
                  f"{math.degrees(math.sqrt(np.exp(t[2]))):.3f} deg), pooled mean "
                  f"{mean_s:5.2f} s ({points.size} pseudo-points)")


if __name__ == "__main__":
    main()
