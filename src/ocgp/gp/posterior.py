"""Batched posterior mean and variance of the exact GP from its factor: the dense form and the
local one that :meth:`~ocgp.gp.online.OnlineGP.predict` uses for many queries.

Both add to ``mean`` and subtract from ``var`` (which hold the prior) at the query rows
``at``, given the cross-covariance ``Ks = K(X, Xq) (n, m)`` of the queries with the ``n``
training points, the factor ``L`` of ``K_y = K(X, X) + noise I`` and ``z = L^{-1} r``:

* dense: ``V = L^{-1} Ks``, ``mean += V^T z``, ``var -= |V|^2`` column-wise (R&W Alg. 2.1);
* local (:func:`add_local`): a query whose kernel row is small needs no triangular solve.
  Since every eigenvalue of ``K_y`` is at least the noise variance (jitter only adds to it),
  the variance the data explain at a query is ``0 <= k^T K_y^{-1} k <= |k|^2 / noise``. A
  query with ``|k|^2 <= drop * noise`` keeps its prior variance, wrong by at most ``drop``,
  and gets its mean as ``k^T alpha`` (``alpha = K_y^{-1} r``, ``O(n)`` a query). Only the
  others are solved (``O(n^2)`` a query). The test needs ``|k|^2``, which the
  cross-covariance already gives, so it is a bound checked per query, not a guess.

Why a bound on ``|k|`` and not a smaller cut-off radius: the variance is quadratic in ``k``,
so a query whose row is below ``sqrt(drop * noise)`` in norm is as good as prior, while the
mean, linear in ``k`` and weighted by ``alpha`` (large when the noise is small), needs the
training points out to the kernel's full cut-off (:mod:`~ocgp.gp.local`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ocgp.gp.factor import PackedCholesky

__all__ = ["VARIANCE_DROP", "add_dense", "add_local"]

Float = NDArray[np.float64]
Index = NDArray[np.intp]

VARIANCE_DROP = 1e-10
"""What :func:`add_local` may leave out of a variance, relative to the kernel's variance (so
a mean and variance equal the dense ones to far better than 1e-9 at the project's scales)."""


def add_dense(factor: PackedCholesky, z: Float, Ks: Float, at: slice | Index,
              mean: Float, var: Float) -> None:
    """``mean[at] += V^T z``, ``var[at] -= |V|^2`` with ``V = L^{-1} Ks``."""
    V = factor.solve(Ks)
    mean[at] += V.T @ z
    var[at] -= np.einsum("ij,ij->j", V, V)


def add_local(factor: PackedCholesky, z: Float, alpha: Float, Ks: Float, at: Index,
              mean: Float, var: Float, drop: float) -> int:
    """:func:`add_dense` for the queries whose ``|k|^2 > drop * noise`` (``drop`` here already
    multiplied by the noise variance), the mean ``k^T alpha`` alone for the others (module
    docstring). Returns how many queries were solved."""
    norms = np.einsum("ij,ij->j", Ks, Ks)
    solved = np.flatnonzero(norms > drop)
    if solved.size == Ks.shape[1]:
        add_dense(factor, z, Ks, at, mean, var)
        return int(solved.size)
    kept = np.flatnonzero(~(norms > drop))  # NaN here too: the mean then says so
    if kept.size:
        mean[at[kept]] += Ks[:, kept].T @ alpha
    if solved.size:
        add_dense(factor, z, Ks[:, solved], at[solved], mean, var)
    return int(solved.size)
