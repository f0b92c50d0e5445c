"""Input noise as output noise: the posterior mean's input gradient and the NIGP term.

When a GP's input ``x`` is known only up to an error ``e ~ N(0, Sigma_x)`` (an object-centric
input computed from a tracked, noisy object pose), a first-order expansion of the latent
function around the estimate gives ``f(x + e) ~ f(x) + g^T e`` with ``g = d mu / d x``, so the
input error adds ``g^T Sigma_x g`` to the output variance. This is the NIGP construction of
McHutchon & Rasmussen ("Gaussian Process Training with Input Noise", NIPS 2011, Eq. 5): the
slope of the *posterior mean* stands for the slope of ``f``.

* Per query (:meth:`~ocgp.gp.OnlineGP.predict` with ``input_cov``): the term is added to the
  predicted latent variance.
* Per observation (:meth:`~ocgp.gp.OnlineGP.add` with ``input_cov``): the term is that
  point's own extra observation noise. McHutchon & Rasmussen take ``g`` from the posterior of
  all the data and iterate; online, ``g`` comes from the posterior *before* the point joins
  (it never changes afterwards, so the factor stays a bordered one, with no refit).

The mean's gradient is ``d mu / d x = d m_p / d x + sum_j alpha_j d k(x, x_j) / d x`` (the
exact GP's ``alpha = K_y^{-1} r`` over its data, the bounded GP's over its support), with the
kernel's analytic :meth:`~ocgp.gp.kernels.Kernel.input_gradient`. A zero or constant prior
mean has no gradient; any other callable is differentiated by central differences.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry.covariance import check_symmetric
from ocgp.gp.inputs import prior_values
from ocgp.gp.kernels import Kernel
from ocgp.gp.means import ConstantMean, PriorMean, ZeroMean

__all__ = ["check_extra_noise", "mean_gradient", "nigp_variance", "prior_gradient"]

Float = NDArray[np.float64]

_CHUNK_ELEMENTS = 4_000_000  # bound on the (chunk, n, d) input-gradient blocks
_PRIOR_STEP = 1e-6  # relative step of the prior mean's central differences


def check_extra_noise(value: ArrayLike | None, b: int, name: str = "noise_variance") -> Float:
    """Per-point extra noise variance as ``(b,)`` finite values >= 0 (a scalar is broadcast;
    None is zeros); else one InvalidInputError naming ``name``."""
    if value is None:
        return np.zeros(b)
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be numbers >= 0; got {describe(value)}") from None
    if arr.ndim == 0:
        arr = np.full(b, float(arr))
    arr = arr.reshape(-1) if arr.size == b else arr
    if arr.shape != (b,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InvalidInputError(
            f"{name} must be a number or {b} finite variance(s) >= 0, one per point; got "
            f"{describe(arr)}")
    return arr.astype(np.float64, copy=True)


def prior_gradient(prior_mean: PriorMean, X: Float, k: int = 1) -> Float:
    """``d m_p / d x`` at ``X (m, d)``: zero for :class:`ZeroMean` and :class:`ConstantMean`,
    central differences for any other callable, ``(m, d)``; ``(m, k, d)`` for a prior mean of
    ``k > 1`` outputs."""
    m, d = X.shape
    if isinstance(prior_mean, (ZeroMean, ConstantMean)):
        return np.zeros_like(X) if k == 1 else np.zeros((m, k, d))
    grad = np.zeros_like(X) if k == 1 else np.zeros((m, k, d))
    for j in range(d):
        h = _PRIOR_STEP * np.maximum(1.0, np.abs(X[:, j]))
        up, down = X.copy(), X.copy()
        up[:, j] += h
        down[:, j] -= h
        diff = prior_values(prior_mean, up, k) - prior_values(prior_mean, down, k)
        if k == 1:
            grad[:, j] = diff / (2 * h)
        else:
            grad[:, :, j] = diff / (2 * h)[:, None]
    return grad


def mean_gradient(kernel: Kernel, prior_mean: PriorMean, X: Float, points: Float,
                  weights: Float) -> Float:
    """``d mu / d x`` at ``X (m, d)`` for ``mu(x) = m_p(x) + sum_j weights_j k(x, points_j)``
    (``points (n, d)``, ``weights (n,)``): ``(m, d)``, in blocks of queries so that the
    ``(chunk, n, d)`` kernel gradient stays bounded. For ``k > 1`` outputs, ``weights (n, k)``
    give ``(m, k, d)``, one gradient per output."""
    m, d = X.shape
    k = 1 if weights.ndim == 1 else weights.shape[1]
    grad = prior_gradient(prior_mean, X, k)
    n = points.shape[0]
    if n == 0 or m == 0:
        return grad
    chunk = max(1, _CHUNK_ELEMENTS // (n * d))
    spec = "mnd,n->md" if weights.ndim == 1 else "mnd,nk->mkd"
    for start in range(0, m, chunk):
        sl = slice(start, start + chunk)
        grad[sl] += np.einsum(spec, kernel.input_gradient(X[sl], points), weights)
    return grad


def nigp_variance(gradients: Float, input_cov: ArrayLike, name: str = "input_cov") -> Float:
    """``g_i^T Sigma_i g_i`` for gradients ``(m, d)`` and ``input_cov`` ``(d, d)`` (every
    point) or ``(m, d, d)`` (one each), symmetric and finite; ``(m,)``, clipped at 0 (a
    covariance with a tiny negative eigenvalue from rounding gives no negative variance)."""
    m, d = gradients.shape
    try:
        cov = np.asarray(input_cov, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a ({d}, {d}) or ({m}, {d}, {d}) covariance; "
                                f"got {describe(input_cov)}") from None
    if cov.shape not in ((d, d), (m, d, d)) or not np.all(np.isfinite(cov)):
        raise InvalidInputError(f"{name} must be a finite ({d}, {d}) or ({m}, {d}, {d}) "
                                f"covariance of the inputs; got {describe(cov)}")
    check_symmetric(cov, name)
    if cov.ndim == 2:
        out = np.einsum("md,de,me->m", gradients, cov, gradients)
    else:
        out = np.einsum("md,mde,me->m", gradients, cov, gradients)
    clipped: Float = np.maximum(out, 0.0)
    return clipped
