"""A bounded-cost online GP: exact while under budget, then a posterior summarised on at most
``budget`` support points (Csato & Opper's sparse online GP, with a FITC likelihood for points
that do not join the support). See ``docs/bounded_gp.md`` for the method and why.

* While ``n <= budget`` it *is* the exact :class:`~ocgp.gp.online.OnlineGP` (same factor, same
  numbers): update ``O(n^2)``, memory ``O(n^2)``, both bounded by the budget.
* When the budget is full, the support is chosen from the stored inputs by greedy pivoted
  Cholesky (points the others explain least first, until each remaining point's conditional
  prior variance is below ``novelty * noise_variance`` or ``budget`` points are chosen), the
  exact posterior at the support becomes ``q(f_Z)``, and the raw data are dropped.
* After that, each observation costs ``O(M^2)`` and memory stays ``O(budget^2)``
  (:mod:`~ocgp.gp.support`): a point the support explains poorly (conditional variance above
  ``novelty * noise_variance``) joins it, displacing the most redundant support point once
  the support is full and that one is more redundant; any other point is absorbed with the
  FITC likelihood ``y ~ N(a^T f_Z, noise + delta)``.

The variance returned is that of the projected-process posterior, ``k** + k*^T C k*``: the
posterior variance of ``f_Z`` carried to ``x*`` plus the prior variance the support does not
explain there, ``k** - k*^T K_ZZ^{-1} k*``. It never falls below the exact GP's variance given
the data the summary kept, and it returns to the prior away from the support. Predictions of
many points use locality (:mod:`~ocgp.gp.local`): a query only sees the support points within
the kernel's cut-off radius, and its variance is the quadratic form over those alone.

A point's own extra noise (``add(..., noise_variance=..., input_cov=...)``) is kept with it
while exact and joins its likelihood beyond the budget (``noise + extra`` in the update).

Several outputs (``n_outputs = k > 1``, targets ``(n, k)``, as :class:`~ocgp.gp.online.OnlineGP`):
while exact they share the one factor; beyond the budget they share the support, ``C`` and
each update's gain, with one column of ``alpha`` per output (:mod:`~ocgp.gp.support`), so the
support choice and the budget are the same as for one output.

Beyond the budget, the hyperparameters are fixed (the data they would be fitted to are gone):
fitting, refactorising and removing points raise there; fit before the budget fills.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.gp.inputs import check_inputs, check_scale, check_targets, prior_values
from ocgp.gp.kernels import Kernel
from ocgp.gp.local import NeighbourIndex, cached_cutoff_radius, kernel_tolerance
from ocgp.gp.means import PriorMean
from ocgp.gp.online import OnlineGP, register_reader
from ocgp.gp.outputs import scaled_covariance, scaled_variance
from ocgp.gp.sparse_saved import SPARSE_FORMAT, SPARSE_NAME, read_sparse
from ocgp.gp.support import Support
from ocgp.io.npz import open_npz, write_npz

__all__ = ["DEFAULT_BUDGET", "SparseOnlineGP", "gp_from_arrays"]

Float = NDArray[np.float64]

DEFAULT_BUDGET = 1000
"""Support points (and exact points before that) of a :class:`SparseOnlineGP` by default."""
_LOCAL_MIN_QUERIES = 64  # predictions of at least this many points use the locality index,
_LOCAL_MIN_SUPPORT = 256  # if the support is this large (below it, dense is as fast)
_CHUNK = 2048  # queries per block of the dense prediction


class SparseOnlineGP(OnlineGP):
    """An :class:`OnlineGP` whose cost per update and prediction, and memory, stay bounded.

    Args:
        kernel: as OnlineGP.
        noise_variance: as OnlineGP.
        prior_mean: as OnlineGP.
        noise_variance_bounds: as OnlineGP.
        input_dim: as OnlineGP.
        n_outputs: as OnlineGP.
        output_scale: as OnlineGP.
        budget: most points held exactly, then most support points (>= 2).
        novelty: a point joins the support when its conditional prior variance given the
            support exceeds ``novelty * noise_variance`` (> 0).
    """

    def __init__(self, kernel: Kernel, noise_variance: float = 1e-4,
                 prior_mean: PriorMean | None = None,
                 noise_variance_bounds: tuple[float, float] = (1e-8, 1.0),
                 input_dim: int | None = None, budget: int = DEFAULT_BUDGET,
                 novelty: float = 1.0, n_outputs: int = 1,
                 output_scale: ArrayLike | None = None) -> None:
        if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 2:
            raise InvalidInputError(f"gp.budget must be an integer >= 2; got {describe(budget)}")
        if not (isinstance(novelty, (int, float)) and 0 < float(novelty) < float("inf")):
            raise InvalidInputError(f"novelty must be a positive number; got {describe(novelty)}")
        super().__init__(kernel, noise_variance, prior_mean, noise_variance_bounds, input_dim,
                         n_outputs=n_outputs, output_scale=output_scale)
        self.budget = int(budget)
        self.novelty = float(novelty)
        self.support: Support | None = None  # None while exact
        self._count = 0  # observations learnt in the sparse phase
        self._sparse_key: tuple[bytes, float, int] | None = None
        self._local: tuple[object, NeighbourIndex | None] | None = None

    # ----------------------------------------------------------------- state
    @property
    def sparse(self) -> bool:
        """Whether the budget has filled and the posterior is summarised on the support."""
        return self.support is not None

    @property
    def n(self) -> int:
        """Observations learnt (all of them, also those summarised)."""
        return self._count if self.support is not None else self._factor.n

    @property
    def holds_data(self) -> bool:
        """False once the data are summarised (beyond the budget): no exact factor is left."""
        return self.support is None

    @property
    def n_support(self) -> int:
        """Points the posterior is held on: the data while exact, else the support."""
        return self.support.m if self.support is not None else self._factor.n

    @property
    def X(self) -> Float:
        """Training inputs while exact; the support inputs ``(M, d)`` beyond the budget."""
        if self.support is not None:
            return self.support.inputs.copy()
        return super().X

    def _check_room(self, b: int) -> None:
        """No size limit: beyond the budget the memory is fixed."""

    def _need_data(self, what: str) -> None:
        if self.support is not None:
            raise InvalidInputError(
                f"SparseOnlineGP: {what} needs the raw data, which were summarised when the "
                f"budget of {self.budget:,} points filled; do it before (e.g. a larger gp.budget)")

    def _sync(self) -> None:
        if self.support is not None:
            if self._factor_key() != self._sparse_key:
                raise InvalidInputError(
                    "SparseOnlineGP: hyperparameters or prior mean changed after the budget "
                    f"filled ({self.budget:,} points); they are fixed from then on")
            return
        super()._sync()

    # ----------------------------------------------------------------- update
    def add(self, X: ArrayLike, y: ArrayLike, noise_variance: ArrayLike | None = None,
            input_cov: ArrayLike | None = None) -> None:
        """Learn one point or a batch: exactly while under budget, then in ``O(M^2)`` each.

        ``noise_variance`` and ``input_cov`` as :meth:`OnlineGP.add`: each point's own extra
        noise variance, the NIGP term taken from the posterior before the batch; beyond the
        budget a point's extra noise joins its FITC likelihood, ``noise + extra + delta``."""
        extra: Float | None = None
        if noise_variance is not None or input_cov is not None:
            Xb = check_inputs(X, self._d)
            X, y = Xb, check_targets(y, Xb.shape[0], self._k)
            if self._d is None and Xb.shape[0]:
                self.kernel.check_input_dim(Xb.shape[1])
            self._sync()
            extra = self._extra_noise(Xb, noise_variance, input_cov)
        if self.support is None:
            Xb = check_inputs(X, self._d)
            yb = check_targets(y, Xb.shape[0], self._k)
            check_scale(Xb, self._input_scale())  # the whole batch, before any of it is added
            room = self.budget - self._factor.n
            if Xb.shape[0] <= room:
                super().add(Xb, yb, noise_variance=extra)
                return
            super().add(Xb[:room], yb[:room], noise_variance=None if extra is None
                        else extra[:room])
            self._summarise()
            X, y = Xb[room:], yb[room:]
            extra = None if extra is None else extra[room:]
        Xb = check_inputs(X, self._d)
        yb = check_targets(y, Xb.shape[0], self._k)
        self._sync()
        check_scale(Xb, self._input_scale())
        resid = yb - prior_values(self.prior_mean, Xb, self._k)
        for i in range(Xb.shape[0]):
            r: float | Float = float(resid[i]) if self._k == 1 else resid[i]
            self._learn(Xb[i], r, 0.0 if extra is None else float(extra[i]))

    def _summarise(self) -> None:
        """Leave the exact phase: choose the support, set ``q(f_Z)`` to the exact posterior
        there (``O(n^2 M)``, once), and drop the raw data and the factor."""
        n = self._factor.n
        X = self._X[:n].copy()
        chosen = _pivoted_support(self.kernel, X, self.novelty * self.noise_variance,
                                  self.budget)
        Z = X[chosen]
        if self._k == 1:
            mean, cov = OnlineGP.predict(self, Z, return_cov=True)
        else:  # the shared covariance, in the reference units
            mean, cov = self._posterior(Z, return_cov=True)
        support = Support(self.budget, X.shape[1], self._k)
        support.load(Z, np.zeros_like(mean), np.zeros((Z.shape[0], Z.shape[0])), self.kernel)
        B = support.B[: support.m, : support.m]
        resid = mean - prior_values(self.prior_mean, Z, self._k)
        support.alpha[: support.m] = B @ resid  # alpha = B m, C = B S B - B
        support.C[: support.m, : support.m] = B @ cov @ B - B
        self._sparse_key = self._factor_key()
        self._count = n
        self.support = support
        self._allocate(0, 1)  # the raw data and the factor go

    def _learn(self, x: Float, resid: float | Float, extra: float = 0.0) -> None:
        """One observation of the sparse phase (:mod:`ocgp.gp.support`), ``O(M^2)``."""
        sup = self.support
        assert sup is not None
        kxx = self.kernel.point_variance(x)
        k = self.kernel.column(sup.inputs, x)
        a, delta = sup.project(k, kxx)
        threshold = self.novelty * self.noise_variance
        joined = False
        if delta > threshold:
            if sup.m >= sup.capacity:
                j, delta_j = sup.most_redundant()
                if delta_j < delta:
                    sup.remove(j, self.kernel.variance)
                    k = self.kernel.column(sup.inputs, x)
                    a, delta = sup.project(k, kxx)
            if sup.m < sup.capacity and delta > 0.0:
                sup.append(x, k, kxx, a, delta)
                joined = True
        noise = self.noise_variance + extra if extra else self.noise_variance
        sup.learn(k, kxx, resid, noise, a, joined)
        if joined:
            sup.after_append(self.kernel.variance)
        self._count += 1

    # ----------------------------------------------------------------- prediction
    def predict(self, X: ArrayLike, return_cov: bool = False,
                observation_noise: bool = False,
                input_cov: ArrayLike | None = None) -> tuple[Float, Float]:
        """Posterior mean and latent variance (module docstring); as OnlineGP's while exact.
        ``input_cov`` adds the NIGP term as :meth:`OnlineGP.predict` does; ``k > 1`` outputs
        give its shapes (``(m, k)``; ``cov (m, m, k)``)."""
        if input_cov is not None:
            return self._with_input_noise(X, return_cov, observation_noise, input_cov)
        if self.support is None:
            return super().predict(X, return_cov, observation_noise)
        Xs = check_inputs(X, self._d)
        self._sync()
        noise = self.noise_variance if observation_noise else 0.0
        mean = prior_values(self.prior_mean, Xs, self._k)
        Z, alpha, C = self.support.views()
        if return_cov:
            Ks = self.kernel(Z, Xs)
            if self._k != 1:
                shared = self.kernel(Xs) + Ks.T @ C @ Ks
                return mean + Ks.T @ alpha, scaled_covariance(shared, self._scale, noise)
            cov = self.kernel(Xs) + Ks.T @ C @ Ks + noise * np.eye(Xs.shape[0])
            return mean + Ks.T @ alpha, cov
        var = self.kernel.diag(Xs).astype(np.float64)
        big = Xs.shape[0] >= _LOCAL_MIN_QUERIES and Z.shape[0] >= _LOCAL_MIN_SUPPORT
        index = self._index() if big else None
        if index is None:
            for start in range(0, Xs.shape[0], _CHUNK):
                sl = slice(start, start + _CHUNK)
                self._quadratic(Xs[sl], Z, alpha, C, mean, var, sl)
        else:
            for queries, points in index.cells(Xs):
                self._quadratic(Xs[queries], Z[points], alpha[points],
                                C[np.ix_(points, points)], mean, var, queries)
        if self._k != 1:
            return mean, scaled_variance(var, self._scale, noise)
        return mean, np.maximum(var, 0.0) + noise

    def _quadratic(self, Xq: Float, Z: Float, alpha: Float, C: Float, mean: Float,
                   var: Float, at: Any) -> None:
        """``mean[at] += K*Z alpha`` and ``var[at] += diag(K*Z C KZ*)`` for queries ``Xq``."""
        Ks = self.kernel(Xq, Z)
        mean[at] += Ks @ alpha
        var[at] += np.einsum("ij,ij->i", Ks @ C, Ks)

    def _index(self) -> NeighbourIndex | None:
        """Locality index over the support with the kernel's cut-off (None: the kernel does
        not decay), rebuilt when the support changed; the radius from the kept decay
        profile (:func:`~ocgp.gp.local.cached_cutoff_radius`, equal to the direct search)."""
        sup = self.support
        assert sup is not None
        key = (sup.version, self._factor_key())
        if self._local is None or self._local[0] != key:
            tol = kernel_tolerance(self.kernel, self.noise_variance, sup.m)
            radius = cached_cutoff_radius(self.kernel, sup.Z.shape[1], tol)
            index = None if radius is None else NeighbourIndex(sup.inputs, radius)
            self._local = (key, index)
        return self._local[1]

    def _mean_weights(self) -> tuple[Float, Float]:
        """The support inputs and ``alpha`` beyond the budget (``mu = m_p + k*^T alpha``)."""
        if self.support is None:
            return super()._mean_weights()
        Z, alpha, _ = self.support.views()
        return Z, alpha

    def predict_mean(self, X: ArrayLike) -> Float:
        if self.support is None:
            return super().predict_mean(X)
        return self.predict(X)[0]

    # ----------------------------------------------------------------- persistence
    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """The GP as plain arrays: its settings, the exact record under ``exact/`` (beyond the
        budget one with no data, which still holds the kernel, noise and prior mean) and the
        support ``Z``, ``alpha``, ``C`` (empty while exact)."""
        sup = self.support
        if sup is None:
            exact = OnlineGP.to_arrays(self)
            Z, C = np.zeros((0, self._d or 1)), np.zeros((0, 0))
            alpha = np.zeros(0) if self._k == 1 else np.zeros((0, self._k))
        else:
            exact = OnlineGP(self.kernel, self.noise_variance, self.prior_mean,
                             self.noise_variance_bounds, self._d, n_outputs=self._k,
                             output_scale=self._scale).to_arrays()
            Z, alpha, C = (v.copy() for v in sup.views())
        arrays: dict[str, NDArray[np.generic]] = {f"exact/{k}": v for k, v in exact.items()}
        arrays.update(format=np.array(SPARSE_FORMAT), budget=np.array(self.budget),
                      novelty=np.array(self.novelty), sparse=np.array(sup is not None),
                      count=np.array(self._count), Z=Z, alpha=alpha, C=C)
        return arrays

    @classmethod
    def from_arrays(cls, data: Mapping[str, ArrayLike], prior_mean: PriorMean | None = None,
                    source: str = "arrays", *, prefix: str = "") -> SparseOnlineGP:
        """Rebuild a GP from :meth:`to_arrays`, every array checked first
        (:func:`~ocgp.gp.sparse_saved.read_sparse`: one InvalidInputError naming ``source``
        and the key)."""
        exact, rec, settings = read_sparse(data, source, prefix, prior_mean)
        with rec.checking():
            gp = cls(exact.kernel, exact.noise_variance, exact.prior_mean,
                     noise_variance_bounds=exact.noise_variance_bounds,
                     input_dim=exact.input_dim, budget=settings.budget,
                     novelty=settings.novelty, n_outputs=exact.n_outputs,
                     output_scale=exact.output_scale)
        sparse_state = {k: gp.__dict__[k] for k in ("budget", "novelty", "support", "_count",
                                                     "_sparse_key", "_local")}
        gp.__dict__.update(exact.__dict__)  # the checked exact state: data, factor, caches
        gp.__dict__.update(sparse_state)
        if settings.sparse:
            support = Support(settings.budget, settings.Z.shape[1], exact.n_outputs)
            support.load(settings.Z, settings.alpha, settings.C, gp.kernel)
            gp.support = support
            gp._count = settings.count
            gp._sparse_key = gp._factor_key()
        return gp

    def save(self, path: str | Path) -> None:
        """Write the GP to an ``.npz`` file (no pickle)."""
        write_npz(path, self.to_arrays())

    @classmethod
    def load(cls, path: str | Path, prior_mean: PriorMean | None = None) -> SparseOnlineGP:
        """Restore a GP written by :meth:`save` (a damaged file: one InvalidInputError)."""
        data = open_npz(path, "a SparseOnlineGP file", "re-create it with SparseOnlineGP.save")
        return cls.from_arrays(data, prior_mean, source=str(path))

    def __repr__(self) -> str:
        phase = f"support={self.n_support}" if self.sparse else "exact"
        outputs = "" if self._k == 1 else f", n_outputs={self._k}"
        return (f"SparseOnlineGP({self.kernel!r}, noise_variance={self.noise_variance:.3g}, "
                f"n={self.n}, budget={self.budget}, {phase}{outputs})")


def _pivoted_support(kernel: Kernel, X: Float, threshold: float,
                     budget: int) -> NDArray[np.intp]:
    """Indices of a support chosen from ``X (n, d)`` by greedy pivoted Cholesky of ``K(X, X)``:
    next the point of largest conditional prior variance given those chosen, until it is at
    most ``threshold`` or ``budget`` points are chosen (``O(n M^2)``)."""
    n = X.shape[0]
    resid = kernel.diag(X).astype(np.float64).copy()
    L = np.zeros((n, min(budget, n)))
    chosen: list[int] = []
    for k in range(min(budget, n)):
        p = int(np.argmax(resid))
        if resid[p] <= threshold:
            break
        chosen.append(p)
        col = kernel(X, X[p : p + 1])[:, 0] - L[:, :k] @ L[p, :k]
        L[:, k] = col / np.sqrt(resid[p])
        resid -= L[:, k] ** 2
        resid[chosen] = -np.inf
    return np.asarray(chosen, dtype=np.intp)


def gp_from_arrays(data: Mapping[str, ArrayLike], prior_mean: PriorMean | None = None,
                   source: str = "arrays", *, prefix: str = "") -> OnlineGP:
    """The exact or the bounded GP a record describes, by its ``format`` array (what
    ``OnlineGP.from_arrays`` does too, once this module is imported)."""
    return OnlineGP.from_arrays(data, prior_mean, source, prefix=prefix)


register_reader(SPARSE_NAME, SparseOnlineGP.from_arrays)
