"""The RBF kernel of the paper (Sec. III), with one or per-dimension (ARD) lengthscales.

Hyperparameters live in log space, ``theta = log([variance, lengthscale_1, ..., lengthscale_p])``,
each with bounds, so that optimisers work on an unconstrained-looking, well-scaled vector.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.distance import cdist

from ocgp.errors import InvalidInputError, describe

__all__ = ["POSITIVE_RANGE", "RBF", "Kernel", "check_in_range"]

Bounds = tuple[float, float]
Float = NDArray[np.float64]

POSITIVE_RANGE = (1e-30, 1e30)
"""Range of every kernel variance and lengthscale and of the noise variance (and of their
bounds). Far beyond any physical scale, yet the product or square of two such numbers stays
finite and normal, so that no kernel or factor entry overflows to inf or underflows to 0."""


_BOUNDS_RTOL = 1e-12


def check_in_range(values: Float, name: str) -> None:
    """Raise naming ``name`` unless every value lies in :data:`POSITIVE_RANGE`."""
    lo, hi = POSITIVE_RANGE
    if np.any(values < lo) or np.any(values > hi):
        raise InvalidInputError(
            f"{name}={describe(values if values.size > 1 else float(values[0]))} is out of "
            f"range; expected {lo:g} to {hi:g}"
        )


def _positive_array(value: ArrayLike, name: str) -> Float:
    """``value`` as a 1-D float64 array of finite positive numbers in :data:`POSITIVE_RANGE`,
    or an error naming it."""
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a positive number; got {describe(value)}") from exc
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InvalidInputError(
            f"{name} must be a positive finite number or 1-D array of them; got {describe(value)}"
        )
    check_in_range(arr, name)
    return arr


def _check_bounds(bounds: Bounds, name: str, value: Float) -> Bounds:
    lo, hi = (float(b) for b in bounds)
    if not (0 < lo <= hi and np.isfinite(hi)):
        raise InvalidInputError(f"{name} bounds must satisfy 0 < low <= high; got {bounds}")
    check_in_range(np.array([lo, hi]), f"{name} bounds")
    # A relative slack for values that went through log and exp (theta at a bound).
    if np.any(value < lo * (1 - _BOUNDS_RTOL)) or np.any(value > hi * (1 + _BOUNDS_RTOL)):
        raise InvalidInputError(
            f"{name}={describe(value)} lies outside its bounds [{lo:g}, {hi:g}]"
        )
    return lo, hi


class Kernel(ABC):
    """What :class:`~ocgp.gp.online.OnlineGP`, fitting and saving need of a covariance function.

    Hyperparameters are a log-space vector :attr:`theta` with :attr:`bounds`; ``variance`` is
    the largest prior variance ``k(x, x)`` (it scales the factor's jitter and load checks).
    """

    @property
    @abstractmethod
    def variance(self) -> float:
        """The prior variance ``max_x k(x, x)``."""

    @property
    @abstractmethod
    def n_params(self) -> int:
        """Length of :attr:`theta`."""

    @property
    @abstractmethod
    def theta(self) -> Float:
        """Log hyperparameters, ``(n_params,)``."""

    @theta.setter
    @abstractmethod
    def theta(self, value: ArrayLike) -> None: ...

    @property
    @abstractmethod
    def bounds(self) -> Float:
        """``(n_params, 2)`` bounds of :attr:`theta` (log space)."""

    @abstractmethod
    def clone_with_theta(self, theta: ArrayLike) -> Kernel:
        """A copy with log hyperparameters ``theta``."""

    @abstractmethod
    def to_dict(self) -> dict[str, Float]:
        """Plain arrays that :meth:`from_dict` restores."""

    @classmethod
    @abstractmethod
    def from_dict(cls, data: Mapping[str, ArrayLike]) -> Kernel:
        """The kernel :meth:`to_dict` describes."""

    @abstractmethod
    def check_input_dim(self, d: int) -> None:
        """Raise if the kernel cannot take inputs of dimension ``d``."""

    @abstractmethod
    def __call__(self, X: Float, Z: Float | None = None) -> Float:
        """Gram matrix ``(n, m)`` between ``X (n, d)`` and ``Z (m, d)`` (``Z = X`` if None)."""

    @abstractmethod
    def diag(self, X: Float) -> Float:
        """``k(x_i, x_i)`` for each row of ``X (n, d)``: ``(n,)``."""

    @abstractmethod
    def gradient(self, X: Float) -> Float:
        """``dK/dtheta`` for ``X (n, d)``: ``(n, n, n_params)``, derivatives in log space."""


class RBF(Kernel):
    """Squared-exponential kernel ``k(x, z) = variance * exp(-0.5 |(x - z) / lengthscale|^2)``.

    This is the paper's kernel (alpha = variance, l = lengthscale). A 1-D ``lengthscale`` of
    length d gives automatic relevance determination over d input dimensions.

    Args:
        lengthscale: positive scalar or ``(d,)`` array, in the input's units.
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
        ls = _positive_array(lengthscale, "lengthscale")
        var = _positive_array(variance, "variance")
        if var.size != 1:
            raise InvalidInputError(f"variance must be a scalar; got {describe(variance)}")
        self.lengthscale_bounds = _check_bounds(lengthscale_bounds, "lengthscale", ls)
        self.variance_bounds = _check_bounds(variance_bounds, "variance", var)
        self._log_variance = float(np.log(var[0]))
        self._log_lengthscale: Float = np.log(ls)

    # ----------------------------------------------------------------- parameters
    @property
    def lengthscale(self) -> Float:
        """``(p,)`` lengthscales, p = 1 (isotropic) or d (ARD)."""
        out: Float = np.exp(self._log_lengthscale)
        return out

    @property
    def variance(self) -> float:
        """The signal variance."""
        return float(np.exp(self._log_variance))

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
        value = np.asarray(value, dtype=np.float64)
        if value.shape != (self.n_params,) or not np.all(np.isfinite(value)):
            raise InvalidInputError(
                f"theta must be a finite array of shape ({self.n_params},); got {describe(value)}"
            )
        lo, hi = np.log(POSITIVE_RANGE)
        if np.any(value < lo) or np.any(value > hi):
            raise InvalidInputError(
                f"theta={describe(value)} is out of range; expected log values in "
                f"[{lo:.4g}, {hi:.4g}]"
            )
        self._log_variance = float(value[0])
        self._log_lengthscale = value[1:].copy()

    @property
    def bounds(self) -> Float:
        """``(n_params, 2)`` bounds of :attr:`theta` (log space)."""
        rows = [np.log(self.variance_bounds)] + [np.log(self.lengthscale_bounds)] * (
            self.n_params - 1
        )
        return np.array(rows)

    def clone_with_theta(self, theta: ArrayLike) -> RBF:
        """A copy of this kernel with log hyperparameters ``theta``."""
        theta = np.asarray(theta, dtype=np.float64)
        return RBF(
            np.exp(theta[1:]),
            float(np.exp(theta[0])),
            lengthscale_bounds=self.lengthscale_bounds,
            variance_bounds=self.variance_bounds,
        )

    def to_dict(self) -> dict[str, Float]:
        """Plain arrays that :meth:`from_dict` restores (used by ``OnlineGP.save``)."""
        return {
            "lengthscale": self.lengthscale,
            "variance": np.array(self.variance),
            "lengthscale_bounds": np.array(self.lengthscale_bounds),
            "variance_bounds": np.array(self.variance_bounds),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, ArrayLike]) -> RBF:
        """The kernel :meth:`to_dict` describes."""
        ls_lo, ls_hi = np.asarray(data["lengthscale_bounds"], dtype=np.float64)
        var_lo, var_hi = np.asarray(data["variance_bounds"], dtype=np.float64)
        return cls(
            data["lengthscale"],
            float(np.asarray(data["variance"], dtype=np.float64)),
            lengthscale_bounds=(float(ls_lo), float(ls_hi)),
            variance_bounds=(float(var_lo), float(var_hi)),
        )

    def __repr__(self) -> str:
        ls = self.lengthscale
        ls_text = f"{ls[0]:.4g}" if ls.size == 1 else np.array2string(ls, precision=4)
        return f"RBF(lengthscale={ls_text}, variance={self.variance:.4g})"

    # ----------------------------------------------------------------- evaluation
    def check_input_dim(self, d: int) -> None:
        """Raise if ARD lengthscales do not match an input dimension of ``d``."""
        if self.ard and self._log_lengthscale.size != d:
            raise InvalidInputError(
                f"inputs have {d} dimensions but the kernel has "
                f"{self._log_lengthscale.size} ARD lengthscales"
            )

    def _scaled(self, X: Float) -> Float:
        return X / self.lengthscale

    def __call__(self, X: Float, Z: Float | None = None) -> Float:
        """Gram matrix ``(n, m)`` between ``X (n, d)`` and ``Z (m, d)`` (``Z = X`` if None)."""
        Xs = self._scaled(X)
        Zs = Xs if Z is None else self._scaled(Z)
        sq = cdist(Xs, Zs, "sqeuclidean")
        out: Float = self.variance * np.exp(-0.5 * sq)
        return out

    def diag(self, X: Float) -> Float:
        """``k(x_i, x_i)`` for each row of ``X (n, d)``: ``(n,)``."""
        return np.full(X.shape[0], self.variance)

    def gradient(self, X: Float) -> Float:
        """``dK/dtheta`` for ``X (n, d)``: ``(n, n, n_params)``, derivatives in log space."""
        K = self(X)
        grads = [K]  # d/d log variance
        ls = self.lengthscale
        if self.ard:
            for j in range(ls.size):
                diff = (X[:, j, None] - X[None, :, j]) / ls[j]
                grads.append(K * diff**2)
        else:
            sq = cdist(X / ls[0], X / ls[0], "sqeuclidean")
            grads.append(K * sq)
        return np.stack(grads, axis=-1)
