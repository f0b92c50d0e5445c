"""Stationary kernels of a scaled distance: RBF (the paper's, Sec. III), Matern 3/2 and 5/2.

Each is ``k(x, z) = variance * g(r)`` with ``r = |(x - z) / lengthscale|``, one lengthscale or
one per input dimension (ARD). Hyperparameters live in log space,
``theta = log([variance, lengthscale_1, ..., lengthscale_p])``, each with bounds.

The gradient in a log lengthscale needs no division by ``r``: with ``D_j = (x_j - z_j) /
l_j``, ``dk / d log l_j = variance * w(r) * D_j^2`` where ``w = -g'(r) / r`` (Rasmussen &
Williams, Eqs. 4.9 and 4.17; scikit-learn's ``RBF`` and ``Matern`` use the same forms).
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.distance import cdist

from ocgp.errors import InvalidInputError
from ocgp.gp.kernel_base import Float, Kernel, KernelDict
from ocgp.gp.kernel_params import Bounds, check_bounds, check_theta, positive_array, positive_scalar

__all__ = ["RBF", "Matern32", "Matern52", "Stationary"]

_SQRT3 = float(np.sqrt(3.0))
_SQRT5 = float(np.sqrt(5.0))
_COLUMNWISE_MAX_DIM = 8  # Stationary.column works one coordinate at a time up to this d


class Stationary(Kernel):
    """``variance * g(|(x - z) / lengthscale|)``; subclasses give ``g`` and ``w``.

    Args:
        lengthscale: positive scalar or ``(d,)`` array (ARD), in the input's units.
        variance: positive signal variance (output units squared).
        lengthscale_bounds, variance_bounds: ``(low, high)`` used by hyperparameter fitting.
    """

    def __init__(
        self,
        lengthscale: ArrayLike = 1.0,
        variance: float = 1.0,
        lengthscale_bounds: Bounds = (1e-3, 1e3),
        variance_bounds: Bounds = (1e-6, 1e3),
    ) -> None:
        ls = positive_array(lengthscale, "lengthscale")
        var = positive_scalar(variance, "variance")
        self.lengthscale_bounds = check_bounds(lengthscale_bounds, "lengthscale", ls)
        self.variance_bounds = check_bounds(variance_bounds, "variance", np.array([var]))
        self._set_logs(float(np.log(var)), np.log(ls))

    def _set_logs(self, log_variance: float, log_lengthscale: Float) -> None:
        """Set the log hyperparameters and what is derived from them once per change (the
        variance, the lengthscales, :attr:`theta_key`), so that evaluating the kernel on the
        online hot path does not recompute them."""
        self._log_variance = log_variance
        self._log_lengthscale: Float = log_lengthscale
        self._variance = float(np.exp(log_variance))
        self._ls: Float = np.exp(log_lengthscale)
        self._ls_list: list[float] = self._ls.tolist()
        self._theta_key = np.concatenate([[log_variance], log_lengthscale]).tobytes()

    @abstractmethod
    def _profile(self, sq: Float) -> Float:
        """``g(r)`` for squared scaled distances ``sq = r^2``; ``g(0) = 1``."""

    def _profile_inplace(self, sq: Float) -> Float:
        """:meth:`_profile` that may overwrite ``sq`` (the same values; fewer temporaries)."""
        return self._profile(sq)

    @abstractmethod
    def _weight(self, sq: Float) -> Float:
        """``w(r) = -g'(r) / r`` for ``sq = r^2``, finite at 0."""

    # ----------------------------------------------------------------- parameters
    @property
    def lengthscale(self) -> Float:
        """``(p,)`` lengthscales, p = 1 (isotropic) or d (ARD) (a copy)."""
        return self._ls.copy()

    @property
    def variance(self) -> float:
        """The signal variance ``k(x, x)``."""
        return self._variance

    @property
    def ard(self) -> bool:
        """Whether there is one lengthscale per input dimension."""
        return bool(self._log_lengthscale.size > 1)

    @property
    def n_params(self) -> int:
        """Length of :attr:`theta`: the variance and every lengthscale."""
        return 1 + int(self._log_lengthscale.size)

    @property
    def theta(self) -> Float:
        """Log hyperparameters ``[log variance, log lengthscale...]``, ``(n_params,)``."""
        return np.concatenate([[self._log_variance], self._log_lengthscale])

    @theta.setter
    def theta(self, value: ArrayLike) -> None:
        theta = check_theta(value, self.n_params)
        self._set_logs(float(theta[0]), theta[1:])

    @property
    def theta_key(self) -> bytes:
        """:attr:`theta` as bytes, kept from the last change (no array built per call)."""
        return self._theta_key

    @property
    def bounds(self) -> Float:
        """``(n_params, 2)`` bounds of :attr:`theta` (log space)."""
        rows = [np.log(self.variance_bounds)] + [np.log(self.lengthscale_bounds)] * (
            self.n_params - 1
        )
        return np.array(rows)

    def to_dict(self) -> KernelDict:
        """``kind``, ``lengthscale``, ``variance`` and both bounds as plain arrays."""
        return {
            "kind": np.array(self.kind),
            "lengthscale": self.lengthscale,
            "variance": np.array(self.variance),
            "lengthscale_bounds": np.array(self.lengthscale_bounds),
            "variance_bounds": np.array(self.variance_bounds),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, ArrayLike]) -> Stationary:
        """The kernel :meth:`to_dict` describes (``kind`` is not read: ``cls`` is the kind)."""
        ls_lo, ls_hi = np.asarray(data["lengthscale_bounds"], dtype=np.float64).reshape(2)
        var_lo, var_hi = np.asarray(data["variance_bounds"], dtype=np.float64).reshape(2)
        return cls(
            data["lengthscale"],
            float(np.asarray(data["variance"], dtype=np.float64)),
            lengthscale_bounds=(float(ls_lo), float(ls_hi)),
            variance_bounds=(float(var_lo), float(var_hi)),
        )

    def __repr__(self) -> str:
        ls = self.lengthscale
        ls_text = f"{ls[0]:.4g}" if ls.size == 1 else np.array2string(ls, precision=4)
        return f"{type(self).__name__}(lengthscale={ls_text}, variance={self.variance:.4g})"

    # ----------------------------------------------------------------- evaluation
    def input_scale(self) -> float:
        """``1 / lengthscale`` of the shortest lengthscale."""
        return float(1.0 / min(self._ls_list))

    def check_input_dim(self, d: int) -> None:
        """Raise if ARD lengthscales do not match an input dimension of ``d``."""
        if self.ard and self._log_lengthscale.size != d:
            raise InvalidInputError(
                f"inputs have {d} dimensions but the kernel has "
                f"{self._log_lengthscale.size} ARD lengthscales"
            )

    def _sq(self, X: Float, Z: Float | None) -> Float:
        ls = self._ls
        Xs = X / ls
        out: Float = cdist(Xs, Xs if Z is None else Z / ls, "sqeuclidean")
        return out

    def __call__(self, X: Float, Z: Float | None = None) -> Float:
        """Gram matrix ``(n, m)`` between ``X (n, d)`` and ``Z (m, d)`` (``Z = X`` if None)."""
        out: Float = self._variance * self._profile(self._sq(X, Z))
        return out

    def column(self, X: Float, x: Float) -> Float:
        """``k(X, x) (n,)`` for one point ``x (d,)``: the kernel call's arithmetic, in the
        same order (scaled coordinates, squared differences summed over the dimensions in
        turn, as ``cdist`` sums them), so the values are the same to the last bit, without
        ``cdist``'s per-call cost (the one-point update's largest part). For a few
        dimensions it works one coordinate at a time: numpy's broadcasting over a short
        last axis costs more than the arithmetic."""
        d = X.shape[1]
        if d > _COLUMNWISE_MAX_DIM:
            ls = self._ls
            diff = X / ls
            diff -= x / ls
            diff *= diff
            sq = np.add(diff[:, 0], diff[:, 1])
            for j in range(2, d):
                sq += diff[:, j]
        else:
            scales = self._ls_list if self.ard else self._ls_list * d
            coords = x.tolist()
            sq = X[:, 0] / scales[0]
            sq -= coords[0] / scales[0]
            sq *= sq
            for j in range(1, d):
                part = X[:, j] / scales[j]
                part -= coords[j] / scales[j]
                part *= part
                sq += part
        out = self._profile_inplace(sq)
        out *= self._variance
        return out

    def point_variance(self, x: Float) -> float:
        """``k(x, x) = variance``."""
        return self._variance

    def diag(self, X: Float) -> Float:
        """``k(x_i, x_i) = variance`` for each row of ``X (n, d)``: ``(n,)``."""
        return np.full(X.shape[0], self._variance)

    def gradient(self, X: Float) -> Float:
        """``dK/dtheta`` for ``X (n, d)``: ``(n, n, n_params)``, derivatives in log space."""
        sq = self._sq(X, None)
        var = self._variance
        grads = [var * self._profile(sq)]  # d/d log variance is K itself
        scaled_w = var * self._weight(sq)
        if self.ard:
            Xs = X / self.lengthscale
            for j in range(Xs.shape[1]):
                diff = Xs[:, j, None] - Xs[None, :, j]
                grads.append(scaled_w * diff**2)
        else:
            grads.append(scaled_w * sq)
        return np.stack(grads, axis=-1)


    def input_gradient(self, X: Float, Z: Float) -> Float:
        """``d k(x_i, z_j) / d x_i = -variance w(r) (x_i - z_j) / l^2``, ``(m, n, d)`` (from
        ``dr / dx = (x - z) / (r l^2)`` and ``w = -g'(r) / r``, finite at ``r = 0``, where the
        derivative is 0)."""
        ls2 = self._ls**2
        diff = X[:, None, :] - Z[None, :, :]
        weight = self._variance * self._weight(self._sq(X, Z))
        out: Float = -(weight[..., None] * diff) / ls2
        return out


class RBF(Stationary):
    """Squared exponential ``k = variance * exp(-r^2 / 2)``: the paper's kernel (alpha =
    variance, l = lengthscale). Infinitely smooth sample paths."""

    kind = "rbf"

    def _profile(self, sq: Float) -> Float:
        out: Float = np.exp(-0.5 * sq)
        return out

    def _profile_inplace(self, sq: Float) -> Float:
        sq *= -0.5
        out: Float = np.exp(sq, out=sq)
        return out

    def _weight(self, sq: Float) -> Float:
        return self._profile(sq)


class Matern32(Stationary):
    """Matern nu = 3/2: ``k = variance (1 + sqrt(3) r) exp(-sqrt(3) r)``. Once-differentiable
    sample paths: for responses with kinks (contact that starts and stops)."""

    kind = "matern32"

    def _profile(self, sq: Float) -> Float:
        s = _SQRT3 * np.sqrt(sq)
        out: Float = (1.0 + s) * np.exp(-s)
        return out

    def _weight(self, sq: Float) -> Float:
        out: Float = 3.0 * np.exp(-_SQRT3 * np.sqrt(sq))
        return out


class Matern52(Stationary):
    """Matern nu = 5/2: ``k = variance (1 + sqrt(5) r + 5 r^2 / 3) exp(-sqrt(5) r)``. Twice-
    differentiable sample paths: smooth but less so than RBF (a common default in BO)."""

    kind = "matern52"

    def _profile(self, sq: Float) -> Float:
        s = _SQRT5 * np.sqrt(sq)
        out: Float = (1.0 + s + s * s / 3.0) * np.exp(-s)
        return out

    def _weight(self, sq: Float) -> Float:
        s = _SQRT5 * np.sqrt(sq)
        out: Float = (5.0 / 3.0) * (1.0 + s) * np.exp(-s)
        return out
