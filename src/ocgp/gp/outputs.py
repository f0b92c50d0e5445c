"""Several outputs on one kernel and one shared factor: the model, and the pieces of algebra the
exact (:class:`~ocgp.gp.online.OnlineGP`) and bounded (:class:`~ocgp.gp.sparse.SparseOnlineGP`)
GPs share for it.

The model. With ``n_outputs = k > 1`` the targets are ``(n, k)``. Output ``j`` is the GP
``f_j ~ GP(m_j, c_j k)`` observed with noise ``c_j noise_variance`` (``c = output_scale``,
``(k,)``, ones by default), so the covariance of its targets is ``c_j (K + noise_variance I)``:
every output has the same noise-to-signal ratio and its own scale (its own units: the tip
angle in rad^2, a displacement in m^2), and the one factor ``L`` of ``K + noise_variance I``
serves all of them.

Why that model, and not a noise variance of each output's own: the factors of ``K + s_j I``
for different ratios ``s_j`` differ in more than a scale; sharing one for them needs an
eigendecomposition, ``O(n^3)``, which has no bordered update. With a scale per output every
solve is shared: ``z = L^{-1} R`` takes the ``(n, k)`` residuals as one right-hand side, the
mean of output ``j`` is ``k*^T (K + noise I)^{-1} r_j`` (independent of ``c_j``), its latent
variance ``c_j`` times the shared one, ``k** - |L^{-1} k*|^2``. Each output thus equals the
single-output GP with kernel ``c_j k`` and noise ``c_j noise_variance``
(``tests/gp/test_multi_output.py``: to 1e-10). An update costs the single-output GP's one
triangular solve plus ``O(n k)``. The kernel, ``noise_variance`` and per-point extra noise are
in the reference units that ``c_j`` scales. Per-point extra noise is shared too (it enters the
factor); the NIGP term of an input covariance, which differs per output (each output's mean
has its own slope), joins the factor as the largest over the outputs in reference units,
``max_j g_j^T Sigma g_j / c_j``, so that no output is told a point is less noisy than it is,
and is added to each output's own predicted variance exactly.

The likelihood is the sum over outputs, ``sum_j log N(r_j; 0, c_j (K + noise I))``; fitting
(:mod:`~ocgp.gp.fit`) maximises it over the shared hyperparameters with ``c`` fixed.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.gp.factor import PackedCholesky
from ocgp.gp.input_noise import nigp_variance
from ocgp.gp.kernels import check_in_range

__all__ = ["check_output_scale", "nigp_terms", "outputs_lml", "scaled_covariance",
           "scaled_variance", "solve_transposed_columns"]

Float = NDArray[np.float64]

_LOG_2PI = float(np.log(2.0 * np.pi))


def check_output_scale(output_scale: ArrayLike | None, k: int) -> Float:
    """``output_scale`` as ``k`` positive finite floats in the GP's range (ones when None);
    else one InvalidInputError naming it and the value."""
    if output_scale is None:
        return np.ones(k)
    try:
        arr = np.asarray(output_scale, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(f"output_scale must be {k} positive number(s); got "
                                f"{describe(output_scale)}") from None
    if arr.shape != (k,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InvalidInputError(f"output_scale must be {k} positive finite number(s), one per "
                                f"output; got {describe(output_scale)}")
    check_in_range(arr, "output_scale")
    return arr.copy()


def scaled_variance(shared: Float, scale: Float, noise: float) -> Float:
    """Each output's variance ``(m, k)`` from the shared latent variance ``(m,)`` (clipped at
    zero): ``c_j (shared + noise)``, ``noise`` 0 for the latent variance."""
    out: Float = np.maximum(shared, 0.0)[:, None] * scale
    if noise:
        out += noise * scale
    return out


def scaled_covariance(shared: Float, scale: Float, noise: float) -> Float:
    """Each output's covariance ``(m, m, k)`` (scikit-learn's layout) from the shared one
    ``(m, m)``: ``c_j (shared + noise I)``."""
    out: Float = shared[:, :, None] * scale
    if noise:
        idx = np.arange(shared.shape[0])
        out[idx, idx, :] += noise * scale
    return out


def nigp_terms(gradients: Float, input_cov: ArrayLike) -> Float:
    """``g_ij^T Sigma_i g_ij`` for each point ``i`` and output ``j``, ``(m, k)``, from the
    outputs' mean gradients ``(m, k, d)`` (:func:`~ocgp.gp.input_noise.nigp_variance` per
    output, with its checks of ``input_cov``)."""
    return np.stack([nigp_variance(gradients[:, j], input_cov, "input_cov")
                     for j in range(gradients.shape[1])], axis=1)


def solve_transposed_columns(factor: PackedCholesky, Z: Float) -> Float:
    """``L^{-T} Z`` for ``Z (n, k)``: one packed solve per column (``alpha`` of each output)."""
    return np.stack([factor.solve_transposed(Z[:, j]) for j in range(Z.shape[1])], axis=1)


def outputs_lml(z: Float, log_det_half: float, scale: Float) -> float:
    """The log marginal likelihood of ``k`` outputs read off the shared factor in ``O(n k)``:
    ``sum_j [-|z_j|^2 / (2 c_j) - log|L| - n/2 log(2 pi c_j)]`` for ``z = L^{-1} R (n, k)``
    and ``log_det_half = log|L|``."""
    n, k = z.shape
    return float(-0.5 * np.sum(np.einsum("ij,ij->j", z, z) / scale) - k * log_det_half
                 - 0.5 * n * float(np.sum(np.log(scale))) - 0.5 * n * k * _LOG_2PI)
