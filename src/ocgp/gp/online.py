"""Exact Gaussian process regression whose factor grows by bordered Cholesky updates.

The posterior is the paper's Eqs. for mu* and sigma* (Rasmussen & Williams, Alg. 2.1), kept
in the form ``K_y = L L^T`` and ``z = L^{-1} (y - m(X))``. Appending b points borders ``L``
with one triangular solve, ``O(n^2 b)``, and never refactorises. ``L`` is stored row-packed,
so that the solve in ``add`` runs on a contiguous slice with no copy; a dense copy for
multi-right-hand-side solves in ``predict`` is built on demand and extended, not rebuilt,
after each ``add``.

The GP keeps its own copy of the kernel. Changing ``kernel`` hyperparameters,
``noise_variance`` or ``prior_mean`` afterwards is noticed at the next call, which
refactorises once, so the factor never goes stale.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.linalg import LinAlgError, cholesky, solve_triangular
from scipy.linalg.blas import dtpsv

from ocgp.errors import InvalidInputError, NumericalError, describe
from ocgp.gp.kernels import RBF

__all__ = ["ConstantMean", "NumericalWarning", "OnlineGP", "ZeroMean"]

PriorMean = Callable[[np.ndarray], np.ndarray]

_LOG_2PI = float(np.log(2.0 * np.pi))
_JITTER_START = 1e-10  # relative to the kernel variance
_JITTER_MAX = 1e-4
_PREDICT_CHUNK_ELEMENTS = 4_000_000  # n * chunk bound for the (n, chunk) cross-covariance
_SMALL_BATCH = 4  # up to this many right-hand sides, solve with the packed factor
_FORMAT = "ocgp.OnlineGP/1"


class NumericalWarning(RuntimeWarning):
    """A numerical safeguard (jitter) was needed; results are still valid but less exact."""


@dataclass(frozen=True)
class ZeroMean:
    """The paper's naive prior ``mu_p(x) = 0``: the robot moves without affecting the object."""

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return np.zeros(X.shape[0])


@dataclass(frozen=True)
class ConstantMean:
    """A constant prior mean ``mu_p(x) = value``; serialisable, unlike an arbitrary callable."""

    value: float

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return np.full(X.shape[0], float(self.value))


def _check_noise(noise_variance: object) -> float:
    try:
        value = float(noise_variance)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"noise_variance must be a positive number; got {describe(noise_variance)}"
        ) from exc
    if not np.isfinite(value) or value <= 0:
        raise InvalidInputError(f"noise_variance must be positive and finite; got {value!r}")
    return value


class OnlineGP:
    """Exact GP with an RBF kernel, updated point by point in ``O(n^2)``.

    Args:
        kernel: the covariance function (:class:`RBF`).
        noise_variance: observation noise variance ``sigma_n^2`` (output units squared).
        prior_mean: callable ``(n, d) -> (n,)``, or None for zero (the paper's naive prior).
        noise_variance_bounds: bounds used when the noise is fitted.
        input_dim: input dimension d; inferred from the first :meth:`add` when None.
    """

    def __init__(
        self,
        kernel: RBF,
        noise_variance: float = 1e-4,
        prior_mean: PriorMean | None = None,
        noise_variance_bounds: tuple[float, float] = (1e-8, 1.0),
        input_dim: int | None = None,
    ) -> None:
        if not isinstance(kernel, RBF):
            raise InvalidInputError(f"kernel must be an RBF; got {describe(kernel)}")
        kernel = kernel.clone_with_theta(kernel.theta)  # our own copy: no shared state
        self.noise_variance = _check_noise(noise_variance)
        lo, hi = (float(b) for b in noise_variance_bounds)
        if not 0 < lo <= hi:
            raise InvalidInputError(
                f"noise_variance_bounds must satisfy 0 < low <= high; got {noise_variance_bounds}"
            )
        self.noise_variance_bounds = (lo, hi)
        if prior_mean is not None and not callable(prior_mean):
            raise InvalidInputError(
                f"prior_mean must be callable (n, d) -> (n,) or None; got {describe(prior_mean)}"
            )
        self.prior_mean: PriorMean = ZeroMean() if prior_mean is None else prior_mean
        self.kernel = kernel
        self.jitter_events = 0
        self._d = input_dim
        if input_dim is not None:
            kernel.check_input_dim(input_dim)
        self._allocate(0, 16)

    # ----------------------------------------------------------------- storage
    def _allocate(self, n: int, capacity: int) -> None:
        """(Re)allocate buffers of ``capacity`` points, keeping the first ``n``."""
        d = self._d or 1
        old = getattr(self, "_X", None)
        X = np.zeros((capacity, d))
        y = np.zeros(capacity)
        resid = np.zeros(capacity)
        z = np.zeros(capacity)
        jitter = np.zeros(capacity)
        diag = np.zeros(capacity)
        packed = np.zeros(capacity * (capacity + 1) // 2)
        if old is not None and n > 0:
            X[:n] = self._X[:n]
            y[:n] = self._y[:n]
            resid[:n] = self._resid[:n]
            z[:n] = self._z[:n]
            jitter[:n] = self._jitter[:n]
            diag[:n] = self._diag[:n]
            packed[: n * (n + 1) // 2] = self._packed[: n * (n + 1) // 2]
        else:
            self._dense_cache: np.ndarray | None = None
            self._key = self._factor_key()
        self._X, self._y, self._resid, self._z, self._jitter = X, y, resid, z, jitter
        self._diag, self._packed = diag, packed
        self._n = n
        self._alpha_cache: np.ndarray | None = None

    def _factor_key(self) -> tuple[bytes, float, int]:
        """What the factor depends on besides the data: hyperparameters and prior mean."""
        return (self.kernel.theta.tobytes(), float(self.noise_variance), id(self.prior_mean))

    def _sync(self) -> None:
        """Refactorise once if hyperparameters or the prior mean changed since the factor."""
        if self._key != self._factor_key():
            self.refactor()

    def _reserve(self, extra: int) -> None:
        need = self._n + extra
        capacity = self._X.shape[0]
        if need > capacity:
            self._allocate(self._n, max(need, 2 * capacity))

    @property
    def n(self) -> int:
        """Number of training points."""
        return self._n

    @property
    def input_dim(self) -> int | None:
        return self._d

    @property
    def X(self) -> np.ndarray:
        """Training inputs ``(n, d)`` (a copy)."""
        return self._X[: self._n].copy()

    @property
    def y(self) -> np.ndarray:
        """Training targets ``(n,)`` (a copy)."""
        return self._y[: self._n].copy()

    @property
    def jitter(self) -> np.ndarray:
        """Extra diagonal added per point by the jitter safeguard ``(n,)``; zeros normally."""
        return self._jitter[: self._n].copy()

    def _dense_factor(self) -> np.ndarray:
        """Contiguous lower Cholesky factor ``L (n, n)`` of ``K + noise I``.

        Cached; after ``add`` the cached block is kept and only the new rows are unpacked.
        """
        n = self._n
        cache = self._dense_cache
        if cache is not None and cache.shape[0] == n:
            return cache
        L = np.zeros((n, n))
        first = 0
        if cache is not None and cache.shape[0] < n:
            first = cache.shape[0]
            L[:first, :first] = cache
        for row in range(first, n):
            start = row * (row + 1) // 2
            L[row, : row + 1] = self._packed[start : start + row + 1]
        self._dense_cache = L
        return L

    def _solve_lower(self, B: np.ndarray) -> np.ndarray:
        """``L^{-1} B`` for ``B (n, k)``: packed solves for few columns, else a dense trsm."""
        n = self._n
        if B.shape[1] <= _SMALL_BATCH:
            ap = self._packed[: n * (n + 1) // 2]
            # Row-packed lower L is column-packed upper L^T: solve L^T^T x = b (trans=1).
            cols = [dtpsv(n, ap, np.ascontiguousarray(B[:, j]), lower=0, trans=1)
                    for j in range(B.shape[1])]
            return np.stack(cols, axis=1)
        return solve_triangular(self._dense_factor(), B, lower=True, check_finite=False)

    # ----------------------------------------------------------------- checks
    def _check_X(self, X: object, name: str = "X") -> np.ndarray:
        try:
            arr = np.asarray(X, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{name} is not numeric: {describe(X)}") from exc
        if arr.ndim == 1:
            if self._d is None or arr.shape[0] == self._d:
                arr = arr[None, :]
            elif self._d == 1:
                arr = arr[:, None]
        if arr.ndim != 2 or arr.shape[1] == 0:
            expected = "(n, d)" if self._d is None else f"(n, {self._d})"
            raise InvalidInputError(f"{name} has shape {arr.shape}; expected {expected}")
        if self._d is not None and arr.shape[1] != self._d:
            raise InvalidInputError(
                f"{name} has shape {arr.shape}; expected (n, {self._d}) like the training inputs"
            )
        if not np.all(np.isfinite(arr)):
            row = int(np.argwhere(~np.isfinite(arr))[0][0])
            raise InvalidInputError(f"{name} row {row} is not finite: {arr[row]}")
        return arr

    def _prior(self, X: np.ndarray) -> np.ndarray:
        m = np.asarray(self.prior_mean(X), dtype=np.float64).reshape(-1)
        if m.shape != (X.shape[0],) or not np.all(np.isfinite(m)):
            raise InvalidInputError(
                f"prior_mean returned {describe(m)}; expected a finite array of shape "
                f"({X.shape[0]},)"
            )
        return m

    # ----------------------------------------------------------------- update
    def add(self, X: object, y: object) -> None:
        """Append one point (``X (d,)``, ``y`` scalar) or a batch (``X (b, d)``, ``y (b,)``).

        Borders the factor (R&W Alg. 2.1 line 2, done blockwise):
        ``W = L^{-1} K(X_old, X_new)``, ``L22 = chol(K_new + noise I - W^T W)``,
        ``z_new = L22^{-1} (r_new - W^T z_old)``. Cost ``O(n^2 b)``.
        """
        Xb = self._check_X(X)
        yb = np.atleast_1d(np.asarray(y, dtype=np.float64)).reshape(-1)
        if yb.shape[0] != Xb.shape[0]:
            raise InvalidInputError(
                f"y has {yb.shape[0]} values but X has {Xb.shape[0]} rows; they must match"
            )
        if not np.all(np.isfinite(yb)):
            row = int(np.argwhere(~np.isfinite(yb))[0][0])
            raise InvalidInputError(f"y[{row}] is not finite: {yb[row]!r}")
        if Xb.shape[0] == 0:
            return
        self._sync()
        self._append(Xb, yb)

    def _append(self, Xb: np.ndarray, yb: np.ndarray) -> None:
        """The bordered update of :meth:`add` on checked, non-empty inputs."""
        if self._d is None:
            self.kernel.check_input_dim(Xb.shape[1])
            self._d = Xb.shape[1]
            self._allocate(0, max(16, Xb.shape[0]))
        b = Xb.shape[0]
        n = self._n
        resid_b = yb - self._prior(Xb)
        K22 = self.kernel(Xb) + self.noise_variance * np.eye(b)
        if n > 0:
            W = self._solve_lower(self.kernel(self._X[:n], Xb))
            S = K22 - W.T @ W
            rhs = resid_b - W.T @ self._z[:n]
        else:
            W = np.zeros((0, b))
            S = K22
            rhs = resid_b
        L22, jitter = self._safe_cholesky(S, n)
        z_b = solve_triangular(L22, rhs, lower=True, check_finite=False)

        self._reserve(b)
        rows = slice(n, n + b)
        self._X[rows] = Xb
        self._y[rows] = yb
        self._resid[rows] = resid_b
        self._z[rows] = z_b
        self._jitter[rows] = jitter
        self._diag[rows] = np.diag(L22)
        for i in range(b):
            row = n + i
            start = row * (row + 1) // 2
            self._packed[start : start + n] = W[:, i]
            self._packed[start + n : start + row + 1] = L22[i, : i + 1]
        self._n = n + b
        self._alpha_cache = None

    def _safe_cholesky(self, S: np.ndarray, n: int) -> tuple[np.ndarray, float]:
        """Lower Cholesky of the Schur complement ``S``, escalating a diagonal jitter if needed."""
        try:
            L = cholesky(S, lower=True, check_finite=False)
            if np.all(np.diag(L) > 0):
                return L, 0.0
        except LinAlgError:
            pass
        scale = max(self.kernel.variance, self.noise_variance)
        jitter = _JITTER_START * scale
        while jitter <= _JITTER_MAX * scale:
            try:
                L = cholesky(S + jitter * np.eye(S.shape[0]), lower=True, check_finite=False)
                if np.all(np.diag(L) > 0):
                    self.jitter_events += 1
                    warnings.warn(
                        f"OnlineGP: near-singular update at n={n}; added jitter {jitter:.1e} "
                        f"(noise_variance={self.noise_variance:.1e}). Consider a larger "
                        "noise_variance or thinning near-duplicate inputs.",
                        NumericalWarning,
                        stacklevel=4,
                    )
                    return L, jitter
            except LinAlgError:
                pass
            jitter *= 10.0
        raise NumericalError(
            f"Cholesky update failed at n={n} even with jitter {jitter / 10:.1e}; raise "
            f"noise_variance (now {self.noise_variance:.1e}) or thin near-duplicate inputs"
        )

    def refactor(self) -> None:
        """Rebuild the factor from the stored data with the current hyperparameters, ``O(n^3)``."""
        n = self._n
        if n == 0:
            return
        X, y = self._X[:n].copy(), self._y[:n].copy()
        self._allocate(0, self._X.shape[0])
        self.add(X, y)

    def remove(self, indices: object) -> None:
        """Drop the training points at ``indices`` and refactorise (``O(n^3)``)."""
        idx = np.atleast_1d(np.asarray(indices, dtype=np.int64))
        if idx.size and (idx.min() < -self._n or idx.max() >= self._n):
            raise InvalidInputError(f"indices {describe(idx)} out of range for n={self._n}")
        keep = np.ones(self._n, dtype=bool)
        keep[idx] = False
        X, y = self._X[: self._n][keep].copy(), self._y[: self._n][keep].copy()
        self._allocate(0, self._X.shape[0])
        if X.shape[0]:
            self.add(X, y)

    # ----------------------------------------------------------------- prediction
    def predict(
        self,
        X: object,
        return_cov: bool = False,
        observation_noise: bool = False,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean and variance at ``X (m, d)`` (the paper's mu* and sigma*).

        Returns ``(mean (m,), var (m,))`` with the latent variance of f clipped at zero, or
        ``(mean, cov (m, m))`` when ``return_cov``. ``observation_noise`` adds ``noise_variance``
        (the predictive variance of a new y).
        """
        Xs = self._check_X(X)
        if self._d is None:
            self.kernel.check_input_dim(Xs.shape[1])
        self._sync()
        prior = self._prior(Xs)
        noise = self.noise_variance if observation_noise else 0.0
        n = self._n
        if return_cov:
            prior_cov = self.kernel(Xs)
            if n == 0:
                return prior, prior_cov + noise * np.eye(Xs.shape[0])
            V = self._solve_lower(self.kernel(self._X[:n], Xs))
            cov = prior_cov - V.T @ V + noise * np.eye(Xs.shape[0])
            return prior + V.T @ self._z[:n], cov
        mean = prior.copy()
        var = self.kernel.diag(Xs).astype(np.float64)
        if n > 0:
            chunk = max(1, _PREDICT_CHUNK_ELEMENTS // n)
            for start in range(0, Xs.shape[0], chunk):
                sl = slice(start, start + chunk)
                V = self._solve_lower(self.kernel(self._X[:n], Xs[sl]))
                mean[sl] += V.T @ self._z[:n]  # mu* = m(x*) + K(X, x*)^T K_y^{-1} r
                var[sl] -= np.einsum("ij,ij->j", V, V)  # sigma* = k** - |L^{-1} k*|^2
        return mean, np.maximum(var, 0.0) + noise

    def predict_mean(self, X: object) -> np.ndarray:
        """Posterior mean only, ``O(n m)`` after a cached ``alpha = K_y^{-1} r``."""
        Xs = self._check_X(X)
        self._sync()
        prior = self._prior(Xs)
        if self._n == 0:
            return prior
        if self._alpha_cache is None:
            n = self._n
            L = self._dense_factor()
            self._alpha_cache = solve_triangular(L, self._z[:n], lower=True, trans="T",
                                                 check_finite=False)
        return prior + self.kernel(Xs, self._X[: self._n]) @ self._alpha_cache

    # ----------------------------------------------------------------- likelihood
    def log_marginal_likelihood(
        self, theta: np.ndarray | None = None, eval_gradient: bool = False
    ) -> float | tuple[float, np.ndarray]:
        """Log marginal likelihood of the data (R&W Eq. 2.30).

        With no arguments, the value for the current hyperparameters, read off the factor in
        ``O(n)``. With ``theta = [kernel.theta..., log noise_variance]`` and/or
        ``eval_gradient``, a full ``O(n^3)`` evaluation (see :mod:`ocgp.gp.fit`).
        """
        self._sync()
        if theta is None and not eval_gradient:
            n = self._n
            if n == 0:
                return 0.0
            z = self._z[:n]
            log_det_half = float(np.sum(np.log(self._diag[:n])))
            return float(-0.5 * z @ z - log_det_half - 0.5 * n * _LOG_2PI)
        from ocgp.gp.fit import log_marginal_likelihood

        if theta is None:
            theta = self.theta
        value, grad = log_marginal_likelihood(
            self.kernel, self._X[: self._n], self._resid[: self._n], theta,
            jitter=self._jitter[: self._n],
        )
        return (value, grad) if eval_gradient else value

    @property
    def theta(self) -> np.ndarray:
        """All log hyperparameters ``[log variance, log lengthscale..., log noise_variance]``."""
        return np.concatenate([self.kernel.theta, [np.log(self.noise_variance)]])

    @property
    def bounds(self) -> np.ndarray:
        return np.vstack([self.kernel.bounds, np.log(self.noise_variance_bounds)])

    def set_theta(self, theta: np.ndarray) -> None:
        """Set all log hyperparameters and refactorise once."""
        theta = np.asarray(theta, dtype=np.float64)
        self.kernel.theta = theta[:-1]
        self.noise_variance = float(np.exp(theta[-1]))
        self.refactor()

    def fit_hyperparameters(
        self,
        n_restarts: int = 0,
        rng: np.random.Generator | int | None = None,
        fit_noise: bool = True,
    ):
        """Maximise the log marginal likelihood (L-BFGS-B in log space, within bounds).

        Starts from the current hyperparameters plus ``n_restarts`` uniform draws in the
        bounds, keeps the best, and rebuilds the factor once. Returns a
        :class:`ocgp.gp.fit.FitResult`.
        """
        from ocgp.gp.fit import fit_hyperparameters

        return fit_hyperparameters(self, n_restarts=n_restarts, rng=rng, fit_noise=fit_noise)

    # ----------------------------------------------------------------- persistence
    def to_arrays(self) -> dict[str, np.ndarray]:
        """Data, hyperparameters and factor as plain arrays (no objects), for ``.npz`` files."""
        self._sync()
        n = self._n
        if isinstance(self.prior_mean, ZeroMean):
            mean_kind, mean_value = "zero", 0.0
        elif isinstance(self.prior_mean, ConstantMean):
            mean_kind, mean_value = "constant", float(self.prior_mean.value)
        else:
            mean_kind, mean_value = "custom", 0.0
        kernel = {f"kernel_{k}": v for k, v in self.kernel.to_dict().items()}
        return dict(
            format=np.array(_FORMAT),
            X=self._X[:n].copy(),
            y=self._y[:n].copy(),
            resid=self._resid[:n].copy(),
            z=self._z[:n].copy(),
            jitter=self._jitter[:n].copy(),
            packed=self._packed[: n * (n + 1) // 2].copy(),
            noise_variance=np.array(self.noise_variance),
            noise_variance_bounds=np.array(self.noise_variance_bounds),
            input_dim=np.array(-1 if self._d is None else self._d),
            prior_mean_kind=np.array(mean_kind),
            prior_mean_value=np.array(mean_value),
            jitter_events=np.array(self.jitter_events),
            **kernel,
        )

    @classmethod
    def from_arrays(
        cls,
        data: Mapping[str, np.ndarray],
        prior_mean: PriorMean | None = None,
        source: str = "arrays",
    ) -> OnlineGP:
        """Rebuild a GP from :meth:`to_arrays`; a custom prior mean must be passed again."""
        if "format" not in data or str(data["format"]) != _FORMAT:
            raise InvalidInputError(f"{source} is not an OnlineGP record (no '{_FORMAT}' format)")
        kind = str(data["prior_mean_kind"])
        if kind == "custom" and prior_mean is None:
            raise InvalidInputError(
                f"{source} was saved with a custom prior_mean; pass prior_mean=... to load()"
            )
        if prior_mean is None and kind == "constant":
            prior_mean = ConstantMean(float(data["prior_mean_value"]))
        kernel = RBF.from_dict(
            {k[len("kernel_"):]: data[k] for k in data if k.startswith("kernel_")}
        )
        d = int(data["input_dim"])
        gp = cls(
            kernel,
            float(data["noise_variance"]),
            prior_mean,
            noise_variance_bounds=tuple(data["noise_variance_bounds"]),
            input_dim=None if d < 0 else d,
        )
        packed = np.asarray(data["packed"])
        n = np.asarray(data["X"]).shape[0]
        gp._allocate(0, max(16, n))
        gp._X[:n] = data["X"]
        gp._y[:n] = data["y"]
        gp._resid[:n] = data["resid"]
        gp._z[:n] = data["z"]
        gp._jitter[:n] = data["jitter"]
        gp._packed[: n * (n + 1) // 2] = packed
        rows = np.arange(n)
        gp._diag[:n] = packed[rows * (rows + 1) // 2 + rows]
        gp._n = n
        gp.jitter_events = int(data["jitter_events"])
        return gp

    def save(self, path: str | Path) -> None:
        """Write data, hyperparameters and factor to an ``.npz`` file (no pickle)."""
        np.savez_compressed(path, **self.to_arrays())

    @classmethod
    def load(cls, path: str | Path, prior_mean: PriorMean | None = None) -> OnlineGP:
        """Restore a GP written by :meth:`save`; a custom prior mean must be passed again."""
        with np.load(path, allow_pickle=False) as data:
            return cls.from_arrays(data, prior_mean, source=str(path))

    def __repr__(self) -> str:
        return (
            f"OnlineGP({self.kernel!r}, noise_variance={self.noise_variance:.3g}, n={self._n})"
        )

