"""Exact Gaussian process regression whose factor grows by bordered Cholesky updates.

The posterior is the paper's Eqs. for mu* and sigma* (Rasmussen & Williams, Alg. 2.1), kept
in the form ``K_y = L L^T`` and ``z = L^{-1} (y - m(X))``. Appending b points borders ``L``
with one triangular solve, ``O(n^2 b)``, and never refactorises; ``L`` itself is a
:class:`~ocgp.gp.factor.PackedCholesky`. Since ``z`` is kept, ``add`` never solves twice and
the log marginal likelihood is ``O(n)``.

The GP keeps its own copy of the kernel. Changing ``kernel`` hyperparameters,
``noise_variance`` or ``prior_mean`` afterwards is noticed at the next call, which
refactorises once, so the factor never goes stale.

A GP holds at most :data:`MAX_POINTS` points; :meth:`OnlineGP.add` refuses more before
allocating anything. Saved GPs are checked when loaded (:mod:`ocgp.gp.saved`), so that
nothing loads that would later predict NaN.

Why this file is near 900 lines: :class:`OnlineGP` is one class whose state (data buffers,
factor, ``z`` of one output or several, caches, each point's own extra noise) its update,
prediction, fitting and persistence all share, and each method here reads or writes that
state. Each part with a job of its own lives beside it: the factor and its dense buffer
(:mod:`~ocgp.gp.factor`), input checks and the one-point fast check (:mod:`~ocgp.gp.inputs`),
the one-point kernel row (:meth:`~ocgp.gp.kernels.Kernel.column`), fitting on arrays
(:mod:`~ocgp.gp.fit`), the saved format and its load checks (:mod:`~ocgp.gp.saved`), locality
(:mod:`~ocgp.gp.local`), the batched posterior that uses it (:mod:`~ocgp.gp.posterior`), the
mean's input gradient and the NIGP term (:mod:`~ocgp.gp.input_noise`), and the algebra of
several outputs (:mod:`~ocgp.gp.outputs`).

Per-point noise: :meth:`OnlineGP.add` takes each point's own extra noise variance (and the
NIGP term of an input covariance), kept with the point (:attr:`OnlineGP.extra_noise`) through
refactor, remove and save; without it every number is what it was.

Several outputs (``n_outputs = k > 1``): targets ``(n, k)`` learnt with one kernel and one
shared factor, output ``j`` with kernel ``c_j k`` and noise ``c_j noise_variance``
(:mod:`~ocgp.gp.outputs`: the model, why, and the algebra it shares with the bounded GP). With
``n_outputs = 1`` (the default) every shape and number is what it always was.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import solve_triangular

from ocgp.errors import InvalidInputError, NumericalError, describe
from ocgp.gp.factor import NumericalWarning, PackedCholesky, safe_cholesky
from ocgp.gp.fit import FitResult, fit_hyperparameters, log_marginal_likelihood
from ocgp.gp.hyperprior import HyperPrior
from ocgp.gp.input_noise import check_extra_noise, mean_gradient, nigp_variance
from ocgp.gp.inputs import (
    SCALED_INPUT_LIMIT,
    check_inputs,
    check_n_outputs,
    check_scale,
    check_targets,
    one_point,
    one_point_multi,
    prior_values,
)
from ocgp.gp.kernels import Kernel
from ocgp.gp.local import NeighbourIndex, cached_cutoff_radius, kernel_tolerance
from ocgp.gp.means import ConstantMean, PriorMean, ZeroMean
from ocgp.gp.noise import check_noise_bounds, check_noise_variance
from ocgp.gp.outputs import (
    check_output_scale,
    nigp_terms,
    outputs_lml,
    scaled_covariance,
    scaled_variance,
    solve_transposed_columns,
)
from ocgp.gp.posterior import VARIANCE_DROP, add_dense, add_local
from ocgp.gp.saved import FORMAT_VERSION, SavedGP, check_factor, read_saved
from ocgp.io.npz import open_npz, write_npz

__all__ = [
    "FORMAT_VERSION",
    "MAX_POINTS",
    "ConstantMean",
    "NumericalWarning",
    "OnlineGP",
    "ZeroMean",
    "register_reader",
]

Float = NDArray[np.float64]

_LOG_2PI = float(np.log(2.0 * np.pi))
_PREDICT_CHUNK_ELEMENTS = 4_000_000  # n * chunk bound for the (n, chunk) cross-covariance
_CHECK_POINTS = 4  # training inputs predicted at when a GP is loaded
_LOCAL_MIN_QUERIES = 256  # predictions of at least this many points use the locality index
_ADD_BLOCK = 2048  # add() borders the factor this many points at a time (bounded temporaries)

MAX_POINTS = 20_000
"""Most training points one :class:`OnlineGP` holds. At this size its row-packed factor takes
1.6 GB (``8 n (n + 1) / 2`` bytes) and a prediction of more than a few points at once a dense
copy of twice that: about 5 GB in all. For more data, thin it (``ocgp fit --stride N``) or
use the bounded-cost :class:`~ocgp.gp.sparse.SparseOnlineGP` (``gp.kind = "sparse"``)."""


_READERS: dict[str, Callable[..., OnlineGP]] = {}


def register_reader(format_name: str, reader: Callable[..., OnlineGP]) -> None:
    """Let :meth:`OnlineGP.from_arrays` (and :meth:`OnlineGP.load`) read records whose
    ``format`` is ``format_name + "/<version>"`` with ``reader(data, prior_mean, source,
    prefix=...)``: how a subclass with a file format of its own (the bounded GP) stays
    loadable wherever an OnlineGP is, without this module importing it."""
    _READERS[format_name] = reader


def _finite(values: Float, what: str) -> Float:
    """``values`` if all finite; else a NumericalError (a prediction must never be NaN)."""
    if not np.all(np.isfinite(values)):
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(values))[0])
        raise NumericalError(
            f"OnlineGP: the predicted {what} is not finite at {list(where)}; the GP's data or "
            "factor is damaged (rebuild it with refactor())"
        )
    return values


class OnlineGP:
    """Exact GP on a :class:`~ocgp.gp.kernels.Kernel` (the paper's RBF), updated in ``O(n^2)``.

    Args:
        kernel: the covariance function (a :class:`~ocgp.gp.kernels.Kernel`).
        noise_variance: observation noise variance ``sigma_n^2`` (output units squared).
        prior_mean: callable ``(n, d) -> (n,)``, or None for zero (the paper's naive prior).
        noise_variance_bounds: bounds used when the noise is fitted.
        input_dim: input dimension d; inferred from the first :meth:`add` when None.
        n_outputs: ``k``, the outputs learnt with the one kernel and factor (module
            docstring); 1 (the default) keeps targets ``(n,)`` and predictions ``(m,)``, ``k >
            1`` makes them ``(n, k)`` and ``(m, k)``.
        output_scale: ``c (k,)``, each output's scale of the kernel and noise (positive; ones
            when None): output ``j`` has kernel ``c_j kernel`` and noise ``c_j
            noise_variance``.
    """

    def __init__(
        self,
        kernel: Kernel,
        noise_variance: float = 1e-4,
        prior_mean: PriorMean | None = None,
        noise_variance_bounds: tuple[float, float] = (1e-8, 1.0),
        input_dim: int | None = None,
        n_outputs: int = 1,
        output_scale: ArrayLike | None = None,
    ) -> None:
        if not isinstance(kernel, Kernel):
            raise InvalidInputError(f"kernel must be an ocgp.gp.kernels.Kernel; got "
                                    f"{describe(kernel)}")
        kernel = kernel.clone_with_theta(kernel.theta)  # our own copy: no shared state
        self.noise_variance = check_noise_variance(noise_variance)
        self.noise_variance_bounds = check_noise_bounds(noise_variance_bounds)
        if prior_mean is not None and not callable(prior_mean):
            raise InvalidInputError(
                f"prior_mean must be callable (n, d) -> (n,) or None; got {describe(prior_mean)}"
            )
        self.prior_mean: PriorMean = ZeroMean() if prior_mean is None else prior_mean
        self.kernel = kernel
        self.jitter_events = 0
        self._k = check_n_outputs(n_outputs)
        self._scale = check_output_scale(output_scale, self._k)
        self._d = input_dim
        if input_dim is not None:
            kernel.check_input_dim(input_dim)
        self._factor = PackedCholesky(16)
        self._allocate(0, 16)

    # ----------------------------------------------------------------- storage
    def _allocate(self, n: int, capacity: int) -> None:
        """(Re)allocate buffers of ``capacity`` points, keeping the first ``n`` (``n`` is 0 or
        the current count)."""
        d = self._d or 1
        X = np.zeros((capacity, d))
        rows = (capacity,) if self._k == 1 else (capacity, self._k)
        y, resid, z = (np.zeros(rows) for _ in range(3))
        jitter, extra = (np.zeros(capacity) for _ in range(2))
        if n > 0:
            X[:n] = self._X[:n]
            y[:n] = self._y[:n]
            resid[:n] = self._resid[:n]
            z[:n] = self._z[:n]
            jitter[:n] = self._jitter[:n]
            extra[:n] = self._extra[:n]
            self._factor.grow(capacity)
        else:
            self._factor.reset(capacity)
            self._key: tuple[bytes, float, int] = self._factor_key()
            self._generation = getattr(self, "_generation", -1) + 1  # the factor starts over
        self._X: Float = X
        self._y: Float = y
        self._resid: Float = resid
        self._z: Float = z
        self._jitter: Float = jitter
        self._extra: Float = extra
        self._alpha_cache: Float | None = None
        self._index_cache: tuple[tuple[object, int], NeighbourIndex | None] | None = None

    def _factor_key(self) -> tuple[bytes, float, int]:
        """What the factor depends on besides the data: hyperparameters and prior mean (the
        kernel keeps its :attr:`~ocgp.gp.kernels.Kernel.theta_key` from its last change, so
        this check, made by every call, costs no array)."""
        return (self.kernel.theta_key, float(self.noise_variance), id(self.prior_mean))

    def _need_data(self, what: str) -> None:
        """Raise if ``what`` cannot be done on this GP's state; the exact GP can always (a
        bounded GP beyond its budget has summarised its data and overrides this)."""

    def _sync(self) -> None:
        """Refactorise once if hyperparameters or the prior mean changed since the factor."""
        if self._key != self._factor_key():
            self.refactor()

    def _reserve(self, extra: int) -> None:
        need = self.n + extra
        capacity = self._X.shape[0]
        if need > capacity:  # doubling, but never beyond MAX_POINTS (the dense buffer is cap^2)
            self._allocate(self.n, max(need, min(2 * capacity, MAX_POINTS)))

    @property
    def n(self) -> int:
        """Number of training points."""
        return self._factor.n

    @property
    def input_dim(self) -> int | None:
        return self._d

    @property
    def n_outputs(self) -> int:
        """``k``, the outputs learnt (1: targets ``(n,)``; else ``(n, k)``)."""
        return self._k

    @property
    def output_scale(self) -> Float:
        """Each output's scale ``c (k,)`` of the kernel and the noise (a copy)."""
        return self._scale.copy()

    @property
    def output_noise_variance(self) -> Float:
        """Each output's observation noise variance ``c_j noise_variance``, ``(k,)``."""
        out: Float = self._scale * self.noise_variance
        return out

    @property
    def X(self) -> Float:
        """Training inputs ``(n, d)`` (a copy)."""
        return self._X[: self.n].copy()

    @property
    def y(self) -> Float:
        """Training targets ``(n,)``, ``(n, k)`` for ``k > 1`` outputs (a copy)."""
        return self._y[: self.n].copy()

    @property
    def jitter(self) -> Float:
        """Extra diagonal added per point by the jitter safeguard ``(n,)``; zeros normally."""
        return self._jitter[: self.n].copy()

    @property
    def extra_noise(self) -> Float:
        """Per-point noise variance added to :attr:`noise_variance` on each point's diagonal
        ``(n,)`` (:meth:`add`'s ``noise_variance`` and ``input_cov``); zeros normally."""
        return self._extra[: self.n].copy()

    # ----------------------------------------------------------------- update
    def add(self, X: ArrayLike, y: ArrayLike, noise_variance: ArrayLike | None = None,
            input_cov: ArrayLike | None = None) -> None:
        """Append one point (``X (d,)``, ``y`` scalar) or a batch (``X (b, d)``, ``y (b,)``);
        with ``k > 1`` outputs ``y`` is ``(k,)`` for one point, ``(b, k)`` for a batch.

        Borders the factor (R&W Alg. 2.1 line 2, done blockwise):
        ``W = L^{-1} K(X_old, X_new)``, ``L22 = chol(K_new + noise I + E - W^T W)``,
        ``z_new = L22^{-1} (r_new - W^T z_old)``. Cost ``O(n^2 b)``; a large batch is added
        in blocks of a few thousand points, so that temporaries stay ``O(n)`` per point. A
        batch is added whole or not at all, and never beyond :data:`MAX_POINTS` points.

        ``E = diag(e)`` is each point's own extra noise variance (heteroscedastic noise,
        output units squared): ``noise_variance`` (a scalar or ``(b,)``, >= 0) plus, with
        ``input_cov`` (``(d, d)`` for every point or ``(b, d, d)``, the covariance of the
        input's error), the NIGP term ``g^T input_cov g`` with ``g`` the posterior mean's
        input gradient at the point *before* the batch joins (:mod:`ocgp.gp.input_noise`,
        McHutchon & Rasmussen's construction, online). Without either, ``E = 0``. With ``k >
        1`` outputs ``E`` is in the reference units (output ``j`` gets ``c_j E``), and the
        NIGP term is the largest over the outputs, ``max_j g_j^T input_cov g_j / c_j``, so that
        the factor stays shared and no output is told a point is less noisy than it is
        (:mod:`~ocgp.gp.outputs`).
        """
        if noise_variance is not None or input_cov is not None:
            self._add_noisy(X, y, noise_variance, input_cov)
            return
        one = (one_point(X, y, self._d) if self._k == 1
               else one_point_multi(X, y, self._d, self._k))
        if one is not None:  # the online hot path: checks in a few microseconds
            x, value = one
            self._check_room(1)
            self._sync()
            if max(map(abs, x.tolist())) * self._input_scale() > SCALED_INPUT_LIMIT:
                check_scale(x[None, :], self._input_scale())
            self._reserve(1)
            if isinstance(value, float):  # changes nothing unless it succeeds
                self._append_one(x, value)
            else:
                self._append_one_multi(x, value)
            return
        Xb = check_inputs(X, self._d)
        yb = check_targets(y, Xb.shape[0], self._k)
        if Xb.shape[0] == 0:
            return
        self._check_room(Xb.shape[0])
        self._sync()
        check_scale(Xb, self._input_scale())
        self._add_checked(Xb, yb, None)

    def _add_checked(self, Xb: Float, yb: Float, extra: Float | None) -> None:
        """:meth:`add` of checked, non-empty inputs (room checked, factor in sync, scale
        checked), with per-point extra noise ``extra (b,)`` or None (none)."""
        if self._d is None:
            self.kernel.check_input_dim(Xb.shape[1])
            self._d = Xb.shape[1]
            self._allocate(0, max(16, Xb.shape[0]))
        else:
            self._reserve(Xb.shape[0])
        n0 = self._factor.n
        try:
            for start in range(0, Xb.shape[0], _ADD_BLOCK):
                block = slice(start, start + _ADD_BLOCK)
                if extra is None:
                    self._append(Xb[block], yb[block])
                else:
                    self._append(Xb[block], yb[block], extra[block])
        except BaseException:
            self._factor.truncate(n0)  # all or nothing
            self._alpha_cache = None
            raise

    def _add_noisy(self, X: ArrayLike, y: ArrayLike, noise_variance: ArrayLike | None,
                   input_cov: ArrayLike | None) -> None:
        """:meth:`add` with per-point extra noise (its docstring)."""
        Xb = check_inputs(X, self._d)
        yb = check_targets(y, Xb.shape[0], self._k)
        if Xb.shape[0] == 0:
            return
        extra = self._extra_noise(Xb, noise_variance, input_cov)
        self._check_room(Xb.shape[0])
        self._sync()
        check_scale(Xb, self._input_scale())
        self._add_checked(Xb, yb, extra)

    def _extra_noise(self, Xb: Float, noise_variance: ArrayLike | None,
                     input_cov: ArrayLike | None) -> Float:
        """Each point's extra noise variance ``(b,)``: ``noise_variance`` checked (>= 0,
        finite) plus the NIGP term of ``input_cov`` under the current posterior (with ``k >
        1`` outputs the largest of ``g_j^T input_cov g_j / c_j``: :meth:`add`)."""
        b = Xb.shape[0]
        extra = check_extra_noise(noise_variance, b)
        if input_cov is not None:
            if self._d is None:
                self.kernel.check_input_dim(Xb.shape[1])
            grad = self.mean_gradient(Xb)
            if self._k == 1:
                extra = extra + nigp_variance(grad, input_cov, "input_cov")
            else:
                extra = extra + (nigp_terms(grad, input_cov) / self._scale).max(axis=1)
        return extra

    def _input_scale(self) -> float:
        """The kernel's :meth:`~ocgp.gp.kernels.Kernel.input_scale`, kept until its
        hyperparameters change (the hot path asks for it on every point)."""
        key = self.kernel.theta_key
        cached = getattr(self, "_scale_cache", None)
        if cached is None or cached[0] != key:
            cached = self._scale_cache = (key, self.kernel.input_scale())
        return float(cached[1])

    def _check_room(self, b: int) -> None:
        """Raise before allocating anything if ``b`` more points exceed :data:`MAX_POINTS`."""
        total = self.n + b
        if total > MAX_POINTS:
            gb = 12 * total * total / 1e9  # packed factor + dense copy for predictions
            raise InvalidInputError(
                f"adding {b:,} point(s) to a GP of {self.n:,} would give {total:,}, over its "
                f"limit of {MAX_POINTS:,} (the factor would need about {gb:.0f} GB); use fewer "
                "points (e.g. every k-th: ocgp fit --stride) or the bounded-cost GP "
                "(gp.kind=sparse, ocgp.gp.SparseOnlineGP)"
            )

    def _append(self, Xb: Float, yb: Float, extra: Float | None = None) -> None:
        """The bordered update of :meth:`add` on checked, non-empty inputs, room reserved;
        ``extra (b,)`` per-point noise variance or None."""
        b = Xb.shape[0]
        if b == 1:
            e = 0.0 if extra is None else float(extra[0])
            if self._k == 1:
                self._append_one(Xb[0], float(yb[0]), e)
            else:
                self._append_one_multi(Xb[0], yb[0], e)
            return
        n = self.n
        resid_b = yb - prior_values(self.prior_mean, Xb, self._k)
        K22 = self.kernel(Xb) + self.noise_variance * np.eye(b)
        if extra is not None:
            K22[np.diag_indices(b)] += extra
        if n > 0:
            W = self._factor.solve(self.kernel(self._X[:n], Xb))
            S = K22 - W.T @ W
            rhs = resid_b - W.T @ self._z[:n]
        else:
            W = np.zeros((0, b))
            S = K22
            rhs = resid_b
        L22, jitter = safe_cholesky(S, n, self.kernel.variance, self.noise_variance)
        if jitter > 0:
            self.jitter_events += 1
        z_b = solve_triangular(L22, rhs, lower=True, check_finite=False)
        if not (np.all(np.isfinite(z_b)) and np.all(np.isfinite(W))):
            raise self._non_finite(b, n, float(np.max(np.abs(yb))))

        rows = slice(n, n + b)
        self._X[rows] = Xb
        self._y[rows] = yb
        self._resid[rows] = resid_b
        self._z[rows] = z_b
        self._jitter[rows] = jitter
        self._extra[rows] = 0.0 if extra is None else extra
        self._factor.border(W, L22)
        self._alpha_cache = None

    def _append_one(self, x: Float, y: float, extra: float = 0.0) -> None:
        """:meth:`_append` for one point ``x (d,)``: the same algebra on scalars, with one
        packed triangular solve (``dtpsv``) and no LAPACK call for the ``1 x 1`` block, so that
        an update costs little more than that solve (R&W Alg. 2.1 line 2, ``b = 1``). The
        kernel row comes from :meth:`~ocgp.gp.kernels.Kernel.column` (the same values as the
        kernel call, without its overhead). Nothing is changed unless it succeeds."""
        n = self._factor.n
        if type(self.prior_mean) is ZeroMean:
            resid = y
        else:
            resid = y - float(prior_values(self.prior_mean, x[None, :])[0])
        w, ww, diag, jitter = self._new_row(x, extra)
        rhs = resid
        if n > 0:
            rhs -= float(w.dot(self._z[:n]))
        z = rhs / diag
        if not (math.isfinite(z) and math.isfinite(ww)):
            raise self._non_finite(1, n, abs(y))
        self._store_row(n, x, y, resid, z, jitter, extra, w, diag)

    def _new_row(self, x: Float, extra: float) -> tuple[Float, float, float, float]:
        """The factor's new row for one point ``x (d,)`` with extra noise ``extra``:
        ``(w = L^{-1} k(X, x) (n,), w^T w, its diagonal entry, the jitter it needed)``
        (counting a jitter event; nothing else is changed)."""
        n = self._factor.n
        kernel = self.kernel
        s = kernel.point_variance(x) + self.noise_variance
        if extra:
            s += extra
        ww = 0.0
        if n > 0:
            w = self._factor.solve_vector(kernel.column(self._X[:n], x))
            ww = float(w.dot(w))  # finite iff every entry of w is (barring overflow: refused)
            s -= ww
        else:
            w = np.zeros(0)
        jitter = 0.0
        if s > 0.0 and math.isfinite(s):
            diag = math.sqrt(s)
        else:
            L22, jitter = safe_cholesky(np.array([[s]]), n, kernel.variance,
                                        self.noise_variance)
            diag = float(L22[0, 0])
        if jitter > 0:
            self.jitter_events += 1
        return w, ww, diag, jitter

    def _append_one_multi(self, x: Float, y: Float, extra: float = 0.0) -> None:
        """:meth:`_append_one` for ``k > 1`` outputs, ``y (k,)``: the same new row of the
        factor, and ``z_new = (r - W^T Z) / diag`` for all outputs at once."""
        n = self._factor.n
        if type(self.prior_mean) is ZeroMean:
            resid = np.array(y, dtype=np.float64)
        else:
            resid = y - prior_values(self.prior_mean, x[None, :], self._k)[0]
        w, ww, diag, jitter = self._new_row(x, extra)
        rhs = resid - w @ self._z[:n] if n > 0 else resid
        z = rhs / diag
        if not (bool(np.all(np.isfinite(z))) and math.isfinite(ww)):
            raise self._non_finite(1, n, float(np.max(np.abs(y))))
        self._store_row(n, x, y, resid, z, jitter, extra, w, diag)

    def _store_row(self, n: int, x: Float, y: Any, resid: Any, z: Any, jitter: float,
                   extra: float, w: Float, diag: float) -> None:
        """Write point ``n``'s row (input, target, residual, ``z``, jitter, extra noise) and
        border the factor with it: the last step of :meth:`_append_one` and its multi-output
        twin, once every check has passed."""
        self._X[n] = x
        self._y[n] = y
        self._resid[n] = resid
        self._z[n] = z
        self._jitter[n] = jitter
        self._extra[n] = extra
        self._factor.border_one(w, diag)
        self._alpha_cache = None

    def _non_finite(self, b: int, n: int, largest_target: float) -> NumericalError:
        """The error of an update whose factor came out non-finite."""
        return NumericalError(
            f"adding {b} point(s) at n={n} gave a non-finite factor (targets up to "
            f"{largest_target:.3g}, noise_variance {self.noise_variance:.3g}); "
            "rescale the targets or raise noise_variance")

    def refactor(self) -> None:
        """Rebuild the factor from the stored data with the current hyperparameters, ``O(n^3)``."""
        self._need_data("refactor()")
        n = self.n
        if n == 0:
            return
        self._rebuild(self._X[:n].copy(), self._y[:n].copy(), self._extra[:n].copy())

    def _rebuild(self, X: Float, y: Float, extra: Float) -> None:
        """Factorise ``X``, ``y`` afresh (refactor, remove), all or nothing: the new factor and
        buffers are built beside the old ones, which come back, with everything else, if it
        fails (non-numeric, overflowing or ill-conditioned data: the GP keeps its points)."""
        kept = (self._factor, self._X, self._y, self._resid, self._z, self._jitter, self._extra,
                self._key, self._generation, self._alpha_cache, self._index_cache,
                self.jitter_events)
        self._factor = PackedCholesky(16)
        self._allocate(0, self._X.shape[0])
        try:
            if X.shape[0]:
                self.add(X, y, noise_variance=extra if np.any(extra) else None)
        except BaseException:
            (self._factor, self._X, self._y, self._resid, self._z, self._jitter, self._extra,
             self._key, self._generation, self._alpha_cache, self._index_cache,
             self.jitter_events) = kept
            raise

    def remove(self, indices: ArrayLike) -> None:
        """Drop the training points at ``indices`` and refactorise (``O(n^3)``)."""
        self._need_data("remove()")
        n = self.n
        idx = np.atleast_1d(np.asarray(indices, dtype=np.int64))
        if idx.size and (idx.min() < -n or idx.max() >= n):
            raise InvalidInputError(f"indices {describe(idx)} out of range for n={n}")
        keep = np.ones(n, dtype=bool)
        keep[idx] = False
        self._rebuild(self._X[:n][keep].copy(), self._y[:n][keep].copy(),
                      self._extra[:n][keep].copy())

    # ----------------------------------------------------------------- prediction
    def predict(
        self,
        X: ArrayLike,
        return_cov: bool = False,
        observation_noise: bool = False,
        input_cov: ArrayLike | None = None,
    ) -> tuple[Float, Float]:
        """Posterior mean and variance at ``X (m, d)`` (the paper's mu* and sigma*).

        Returns ``(mean (m,), var (m,))`` with the latent variance of f clipped at zero, or
        ``(mean, cov (m, m))`` when ``return_cov``. ``observation_noise`` adds ``noise_variance``
        (the predictive variance of a new y). ``input_cov`` (``(d, d)`` for every query or
        ``(m, d, d)``), the covariance of the queries' input error, adds the NIGP term
        ``g^T input_cov g`` to each variance (to the diagonal with ``return_cov``;
        :mod:`ocgp.gp.input_noise`).

        With ``k > 1`` outputs: ``mean (m, k)`` and ``var (m, k)`` (output ``j``'s latent
        variance is ``c_j`` times the shared one; its noise ``c_j noise_variance``), or
        ``cov (m, m, k)`` (scikit-learn's layout), and the NIGP term of each output's own
        mean gradient.
        """
        if input_cov is not None:
            return self._with_input_noise(X, return_cov, observation_noise, input_cov)
        Xs = check_inputs(X, self._d)
        if self._d is None:
            self.kernel.check_input_dim(Xs.shape[1])
        self._sync()
        if self._k != 1:
            return self._predict_multi(Xs, return_cov, observation_noise)
        noise = self.noise_variance if observation_noise else 0.0
        mean, shared = self._posterior(Xs, return_cov)
        if return_cov:
            return _finite(mean, "mean"), _finite(shared + noise * np.eye(Xs.shape[0]),
                                                  "covariance")
        return _finite(mean, "mean"), _finite(np.maximum(shared, 0.0) + noise, "variance")

    def _predict_multi(self, Xs: Float, return_cov: bool,
                       observation_noise: bool) -> tuple[Float, Float]:
        """:meth:`predict` of checked queries for ``k > 1`` outputs: the shared latent
        variance (or covariance) scaled by each output's ``c_j``, plus ``c_j noise``."""
        mean, shared = self._posterior(Xs, return_cov)
        noise = self.noise_variance if observation_noise else 0.0
        if return_cov:
            return _finite(mean, "mean"), _finite(scaled_covariance(shared, self._scale, noise),
                                                  "covariance")
        return _finite(mean, "mean"), _finite(scaled_variance(shared, self._scale, noise),
                                              "variance")

    def _posterior(self, Xs: Float, return_cov: bool) -> tuple[Float, Float]:
        """The mean at checked queries ``Xs (m, d)`` (``(m,)`` or ``(m, k)``) and the shared
        latent variance ``(m,)`` (unclipped), or covariance ``(m, m)`` when ``return_cov``, in
        the reference units (``c_j = 1``); the factor is in sync. What :meth:`predict`
        computes, for the multi-output path and the bounded GP's summary."""
        prior = prior_values(self.prior_mean, Xs, self._k)
        n = self.n
        if return_cov:
            prior_cov = self.kernel(Xs)
            if n == 0:
                return prior, prior_cov
            V = self._factor.solve(self.kernel(self._X[:n], Xs))
            return prior + V.T @ self._z[:n], prior_cov - V.T @ V
        mean = prior.copy()
        var = self.kernel.diag(Xs).astype(np.float64)
        if n > 0:
            # Locality: queries with no training point within the kernel's cut-off keep the
            # prior (to ~1e-11); of the others, those whose kernel row is small keep the
            # prior variance (to VARIANCE_DROP) and need no solve (ocgp.gp.local, .posterior).
            index = self._neighbours() if Xs.shape[0] >= _LOCAL_MIN_QUERIES else None
            rows = np.flatnonzero(index.near(Xs)) if index is not None else None
            Xq = Xs if rows is None else Xs[rows]
            z = self._z[:n]
            chunk = max(1, _PREDICT_CHUNK_ELEMENTS // n)
            for start in range(0, Xq.shape[0], chunk):
                sl = slice(start, start + chunk)
                Ks = self.kernel(self._X[:n], Xq[sl])
                if rows is None:
                    add_dense(self._factor, z, Ks, sl, mean, var)
                else:
                    add_local(self._factor, z, self._alpha(), Ks, rows[sl], mean, var,
                              VARIANCE_DROP * self.kernel.variance * self.noise_variance)
        return mean, var

    def _with_input_noise(self, X: ArrayLike, return_cov: bool, observation_noise: bool,
                          input_cov: ArrayLike) -> tuple[Float, Float]:
        """:meth:`predict` plus the NIGP term of ``input_cov`` on the variance (each output's
        own, with ``k > 1`` outputs)."""
        mean, var = self.predict(X, return_cov, observation_noise)
        grad = self.mean_gradient(X)
        if self._k == 1:
            extra = nigp_variance(grad, input_cov, "input_cov")
            if return_cov:
                return mean, var + np.diag(extra)
            return mean, var + extra
        terms = nigp_terms(grad, input_cov)  # (m, k)
        if return_cov:
            idx = np.arange(terms.shape[0])
            var = var.copy()
            var[idx, idx, :] += terms
            return mean, var
        return mean, var + terms

    def mean_gradient(self, X: ArrayLike) -> Float:
        """The posterior mean's input gradient ``d mu / d x`` at ``X (m, d)``: ``(m, d)``,
        ``(m, k, d)`` for ``k > 1`` outputs (analytic,
        :func:`ocgp.gp.input_noise.mean_gradient`)."""
        Xs = check_inputs(X, self._d)
        if self._d is None:
            self.kernel.check_input_dim(Xs.shape[1])
        self._sync()
        points, weights = self._mean_weights()
        return _finite(mean_gradient(self.kernel, self.prior_mean, Xs, points, weights),
                       "mean gradient")

    def _mean_weights(self) -> tuple[Float, Float]:
        """``(points (n, d), weights (n,))`` with ``mu(x) = m_p(x) + k(x, points) weights``:
        the training inputs and ``alpha = K_y^{-1} r`` (``(n, k)`` for ``k > 1`` outputs)."""
        n = self.n
        if n == 0:
            shape = (0,) if self._k == 1 else (0, self._k)
            return np.zeros((0, self._d or 1)), np.zeros(shape)
        return self._X[:n], self._alpha()

    def _alpha(self) -> Float:
        """``alpha = K_y^{-1} r = L^{-T} z``, kept until the data change (one packed solve per
        output)."""
        if self._alpha_cache is None:
            z = self._z[: self.n]
            if self._k == 1:
                self._alpha_cache = self._factor.solve_transposed(z)
            else:
                self._alpha_cache = solve_transposed_columns(self._factor, z)
        return self._alpha_cache

    @property
    def lineage(self) -> tuple[object, ...]:
        """Stays equal while points are only appended; changes when the factor starts over
        (refactor, remove, a bounded GP summarising) or the hyperparameters or prior mean
        change. Rows from :meth:`projection_rows` extend each other only within one lineage."""
        return (self._generation, self._factor_key(), self.holds_data)

    @property
    def holds_data(self) -> bool:
        """Whether the GP's factor is over its own training points (always for the exact GP),
        so that :meth:`projection_rows` applies."""
        return True

    def projection_rows(self, Xq: Float, V: Float) -> tuple[Float, Float]:
        """Extend ``V = L^{-1} K(X, Xq)`` for fixed checked queries ``Xq (m, d)`` by the points
        appended since it was computed.

        ``V (s, m)`` holds the rows of the first ``s`` points (``s = 0`` to start). Returns the
        rows ``s..n-1`` ``(n - s, m)`` and the whitened residuals ``z[s:n]`` of those points
        (``(n - s, k)`` for ``k > 1`` outputs, whose variance is then ``c_j`` times this one):
        the posterior at ``Xq`` is then ``mean = m(Xq) + V^T z`` and
        ``var = k(Xq, Xq) - |V|^2`` column-wise, the same algebra as :meth:`predict`, so that a
        caller can keep a fixed set of queries current in ``O((n - s) n m)`` per update instead
        of ``O(n^2 m)``. Valid only within one :attr:`lineage`.
        """
        self._need_data("projection_rows()")
        self._sync()
        s, n = V.shape[0], self.n
        if not 0 <= s <= n:
            raise InvalidInputError(f"V has {s} rows but the GP has {n} points")
        if s == 0:
            if n == 0:
                return np.zeros((0, Xq.shape[0])), np.zeros((0,) if self._k == 1
                                                            else (0, self._k))
            return self._factor.solve(self.kernel(self._X[:n], Xq)), self._z[:n].copy()
        L = self._factor.rows(s)  # (n - s, n)
        B = self.kernel(self._X[s:n], Xq) - L[:, :s] @ V
        if n - s == 1:  # the online case: a 1 x 1 block, no LAPACK call
            return B / L[0, s], self._z[s:n].copy()
        rows = solve_triangular(L[:, s:], B, lower=True, check_finite=False)
        return rows, self._z[s:n].copy()

    def _neighbours(self) -> NeighbourIndex | None:
        """The locality index over the training inputs with the kernel's cut-off radius (None
        when the kernel does not decay), rebuilt when the data or hyperparameters changed.
        The radius comes from :func:`~ocgp.gp.local.cached_cutoff_radius` (the kernel is
        probed once, not again for each n's tolerance) and the index builds no KD-tree in
        many dimensions (:class:`~ocgp.gp.local.NeighbourIndex`); both give what the direct
        search and a fresh tree give, bit for bit."""
        key = (self._key, self.n)
        if self._index_cache is None or self._index_cache[0] != key:
            tol = kernel_tolerance(self.kernel, self.noise_variance, self.n)
            radius = cached_cutoff_radius(self.kernel, self._X.shape[1], tol)
            index = None if radius is None else NeighbourIndex(self._X[: self.n], radius)
            self._index_cache = (key, index)
        return self._index_cache[1]

    def predict_mean(self, X: ArrayLike) -> Float:
        """Posterior mean only, ``O(n m)`` after a cached ``alpha = K_y^{-1} r``."""
        Xs = check_inputs(X, self._d)
        self._sync()
        prior = prior_values(self.prior_mean, Xs, self._k)
        n = self.n
        if n == 0:
            return prior
        return _finite(prior + self.kernel(Xs, self._X[:n]) @ self._alpha(), "mean")

    # ----------------------------------------------------------------- likelihood
    @overload
    def log_marginal_likelihood(self, theta: ArrayLike | None = None,
                                eval_gradient: Literal[False] = False) -> float: ...

    @overload
    def log_marginal_likelihood(self, theta: ArrayLike | None,
                                eval_gradient: Literal[True]) -> tuple[float, Float]: ...

    @overload
    def log_marginal_likelihood(self, theta: ArrayLike | None = None, *,
                                eval_gradient: Literal[True]) -> tuple[float, Float]: ...

    def log_marginal_likelihood(
        self, theta: ArrayLike | None = None, eval_gradient: bool = False
    ) -> float | tuple[float, Float]:
        """Log marginal likelihood of the data (R&W Eq. 2.30).

        With no arguments, the value for the current hyperparameters, read off the factor in
        ``O(n)``. With ``theta = [kernel.theta..., log noise_variance]`` and/or
        ``eval_gradient``, a full ``O(n^3)`` evaluation
        (:func:`ocgp.gp.fit.log_marginal_likelihood`) that returns ``(value, gradient)`` when
        ``eval_gradient``.
        """
        self._need_data("the log marginal likelihood")
        self._sync()
        n = self.n
        if theta is None and not eval_gradient:
            if n == 0:
                return 0.0
            z = self._z[:n]
            log_det_half = float(np.sum(np.log(self._factor.diag)))
            if self._k != 1:  # the sum over outputs (ocgp.gp.outputs)
                return outputs_lml(z, log_det_half, self._scale)
            return float(-0.5 * z @ z - log_det_half - 0.5 * n * _LOG_2PI)
        value, grad = log_marginal_likelihood(
            self.kernel, self._X[:n], self._resid[:n],
            self.theta if theta is None else np.asarray(theta, dtype=np.float64),
            jitter=self._jitter[:n] + self._extra[:n],  # per-point noise: fixed, not fitted
            output_scale=None if self._k == 1 else self._scale,
        )
        return (value, grad) if eval_gradient else value

    @property
    def theta(self) -> Float:
        """All log hyperparameters ``[log variance, log lengthscale..., log noise_variance]``."""
        return np.concatenate([self.kernel.theta, [np.log(self.noise_variance)]])

    @property
    def bounds(self) -> Float:
        """``(len(theta), 2)`` bounds of :attr:`theta` (log space)."""
        return np.vstack([self.kernel.bounds, np.log(self.noise_variance_bounds)])

    def set_theta(self, theta: ArrayLike) -> None:
        """Set all log hyperparameters and refactorise once."""
        theta = np.asarray(theta, dtype=np.float64).reshape(-1)
        if theta.size != self.kernel.n_params + 1 or not np.all(np.isfinite(theta)):
            raise InvalidInputError(f"theta must be a finite array of shape "
                                    f"({self.kernel.n_params + 1},); got {describe(theta)}")
        with np.errstate(over="ignore", under="ignore"):
            noise = check_noise_variance(float(np.exp(theta[-1])))
        before = (self.kernel.theta, self.noise_variance)
        self.kernel.theta = theta[:-1]
        self.noise_variance = noise
        try:
            self.refactor()
        except BaseException:  # the GP as it was: hyperparameters and factor
            self.kernel.theta, self.noise_variance = before
            raise

    def fit_hyperparameters(
        self,
        n_restarts: int = 0,
        rng: np.random.Generator | int | None = None,
        fit_noise: bool = True,
        prior: HyperPrior | None = None,
    ) -> FitResult:
        """Maximise the log marginal likelihood, plus ``log p(theta)`` of ``prior`` if given
        (MAP: :class:`~ocgp.gp.hyperprior.HyperPrior`, in the GP's own units), with L-BFGS-B
        in log space, within the bounds and the prior's supports.

        Starts from the current hyperparameters plus ``n_restarts`` uniform draws in that
        space, keeps the best (:func:`ocgp.gp.fit.fit_hyperparameters`), and rebuilds the
        factor once. Warns (:class:`~ocgp.gp.fit_check.FitWarning`) when a hyperparameter
        ends at a bound or the fit is over-confident where its data contradict it. Returns
        a :class:`ocgp.gp.fit.FitResult`.
        """
        self._need_data("fitting hyperparameters")
        self._sync()
        n = self.n
        result = fit_hyperparameters(
            self.kernel, self._X[:n], self._resid[:n], self.noise_variance,
            self.noise_variance_bounds, jitter=self._jitter[:n] + self._extra[:n],
            n_restarts=n_restarts, rng=rng, fit_noise=fit_noise, prior=prior,
            output_scale=None if self._k == 1 else self._scale)
        self.set_theta(result.theta)
        return result

    # ----------------------------------------------------------------- persistence
    def to_saved(self) -> SavedGP:
        """Data, hyperparameters and factor (copies), as :mod:`ocgp.gp.saved` writes them."""
        self._sync()
        n = self.n
        return SavedGP(
            kernel=copy.deepcopy(self.kernel),
            noise_variance=self.noise_variance,
            noise_variance_bounds=self.noise_variance_bounds,
            prior_mean=self.prior_mean,
            input_dim=self._d,
            X=self._X[:n].copy(),
            y=self._y[:n].copy(),
            resid=self._resid[:n].copy(),
            z=self._z[:n].copy(),
            jitter=self._jitter[:n].copy(),
            packed=self._factor.packed.copy(),
            extra_noise=self._extra[:n].copy(),
            jitter_events=self.jitter_events,
            n_outputs=self._k,
            output_scale=self._scale.copy(),
        )

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """Data, hyperparameters and factor as plain arrays (no objects), for ``.npz`` files."""
        return self.to_saved().to_arrays()

    @classmethod
    def from_arrays(
        cls,
        data: Mapping[str, ArrayLike],
        prior_mean: PriorMean | None = None,
        source: str = "arrays",
        *,
        prefix: str = "",
    ) -> OnlineGP:
        """Rebuild a GP from :meth:`to_arrays`; a custom prior mean must be passed again.

        Everything is checked first (InvalidInputError naming ``source`` and the key, which
        in the file is ``prefix + key``): the format and its version, every array's dtype,
        shape and finiteness, the hyperparameters' ranges, at most :data:`MAX_POINTS` points
        (:func:`~ocgp.gp.saved.read_saved`), that the factor, ``z`` and the residuals are those
        of the stored data (:func:`~ocgp.gp.saved.check_factor`), and that predictions at
        training inputs are finite, so that a damaged record is refused, not used.

        ``OnlineGP.from_arrays`` also reads the records of registered subclasses by their
        ``format`` (:func:`register_reader`: the bounded :class:`~ocgp.gp.sparse.SparseOnlineGP`),
        so that a model file's loader reads either kind of GP.
        """
        if cls is OnlineGP and "format" in data:
            reader = _READERS.get(str(np.asarray(data["format"])).partition("/")[0])
            if reader is not None:
                return reader(data, prior_mean, source, prefix=prefix)
        rec, saved = read_saved(data, source, prefix, prior_mean, max_points=MAX_POINTS)
        with rec.checking():
            gp = cls(saved.kernel, saved.noise_variance, saved.prior_mean,
                     noise_variance_bounds=saved.noise_variance_bounds,
                     input_dim=saved.input_dim, n_outputs=saved.n_outputs,
                     output_scale=saved.output_scale)
        n = saved.X.shape[0]
        gp._allocate(0, max(16, n))
        gp._X[:n] = saved.X
        gp._y[:n], gp._resid[:n], gp._z[:n] = saved.y, saved.resid, saved.z
        gp._jitter[:n] = saved.jitter
        gp._extra[:n] = saved.extra_noise
        gp._factor.load(saved.packed, n)
        gp.jitter_events = saved.jitter_events
        if n == 0:
            return gp
        check_factor(rec, saved, gp.kernel, gp._factor,
                     prior_values(gp.prior_mean, saved.X, saved.n_outputs))
        try:
            gp.predict(saved.X[np.unique(np.linspace(0, n - 1, _CHECK_POINTS).astype(int))])
        except NumericalError as exc:
            rec.fail(f"predictions at the training inputs are not finite ({exc})")
        return gp

    def save(self, path: str | Path) -> None:
        """Write data, hyperparameters and factor to an ``.npz`` file (no pickle)."""
        write_npz(path, self.to_arrays())

    @classmethod
    def load(cls, path: str | Path, prior_mean: PriorMean | None = None) -> OnlineGP:
        """Restore a GP written by :meth:`save`; a custom prior mean must be passed again.

        A damaged or altered file raises one InvalidInputError naming it and what is wrong
        (:func:`~ocgp.io.npz.open_npz`, :meth:`from_arrays`).
        """
        data = open_npz(path, "an OnlineGP file", "re-create it with OnlineGP.save")
        return cls.from_arrays(data, prior_mean, source=str(path))

    def __repr__(self) -> str:
        outputs = "" if self._k == 1 else f", n_outputs={self._k}"
        return (
            f"OnlineGP({self.kernel!r}, noise_variance={self.noise_variance:.3g}, "
            f"n={self.n}{outputs})"
        )

