"""The posterior of a GP summarised on a bounded support set (Csato & Opper, 2002).

With support inputs ``Z (M, d)`` and ``q(f_Z) = N(m, S)``, a prediction conditions the prior on
``f_Z`` (the projected process): ``f* | f_Z ~ N(k*^T B f_Z, k** - k*^T B k*)`` with
``B = K_ZZ^{-1}``. In the parametrisation kept here,

    mean(x*) = m_p(x*) + k*^T alpha,        var(x*) = k** + k*^T C k*,

with ``alpha = B m`` and ``C = B S B - B`` (``k* = k(Z, x*)``). For ``Z = X`` and ``q`` the
exact posterior this is the exact GP (``alpha = K_y^{-1} r``, ``C = -K_y^{-1}``).

One observation ``(x, r)`` (r the residual ``y - m_p(x)``) is learnt in ``O(M^2)``:

* ``k = k(Z, x)``, ``a = B k``, ``delta = k(x, x) - k^T a``: the part of ``f(x)`` the support
  does not explain (its conditional prior variance);
* ``q = k^T alpha``, ``v = k(x, x) + k^T C k`` (posterior mean and variance of ``f(x)``,
  ``v = delta + a^T S a``), ``s = v + noise``;
* if ``x`` joins the support (:meth:`Support.append`): pad ``alpha`` and ``C`` with zeros
  (adding a point without data changes no prediction), border ``B``, and ``u = [C k; 1]``;
  else (absorbed, FITC likelihood ``y ~ N(a^T f_Z, noise + delta)``): ``u = C k + a``;
* ``alpha += u (r - q) / s``, ``C -= u u^T / s`` (a Kalman update of ``q(f_Z)``).

Several outputs (``k``, each with kernel ``c_j k`` and noise ``c_j noise``, as the exact GP's
:mod:`~ocgp.gp.online`): in the reference units, ``a``, ``delta``, ``u`` and ``s`` are the
same for every output (``c_j`` cancels in ``alpha_j`` and scales ``C_j`` and ``s_j`` alike), so
``C`` is shared and only ``alpha`` has a column per output, ``(M, k)``; ``q`` and ``r`` become
``(k,)`` and ``alpha += u (r - q)^T / s``. Output ``j``'s variance is ``c_j`` times the shared
one.

Removing support point ``j`` (:meth:`Support.remove`) marginalises it out of ``q``:
``alpha' = alpha_R - alpha_j b / B_jj``, ``C' = C_RR - (c b^T + b c^T) / B_jj +
C_jj b b^T / B_jj^2``, ``B' = B_RR - b b^T / B_jj`` (``b = B_Rj``, ``c = C_Rj``), all
``O(M^2)``. ``B`` is rebuilt from ``K_ZZ`` every so many changes of the support, so that
rounding in the rank-one updates does not accumulate.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import cho_factor, cho_solve

from ocgp.gp.kernels import Kernel

__all__ = ["Support"]

Float = NDArray[np.float64]

_REFRESH_EVERY = 256  # support changes between rebuilds of B from K_ZZ
_JITTER = 1e-10  # relative to the kernel variance, in the rebuilt K_ZZ's diagonal


class Support:
    """Support inputs ``Z``, ``alpha``, ``C``, ``K_ZZ`` and ``B = K_ZZ^{-1}`` in buffers of
    ``capacity`` points; ``m`` of them in use. Memory ``O(capacity^2)``, fixed.

    Args:
        capacity: most support points (the budget).
        d: input dimension.
        k: outputs (``alpha`` is ``(capacity,)`` for 1, ``(capacity, k)`` above).
    """

    def __init__(self, capacity: int, d: int, k: int = 1) -> None:
        self.capacity = capacity
        self.m = 0
        self.k = k
        self.Z: Float = np.zeros((capacity, d))
        self.alpha: Float = np.zeros(capacity) if k == 1 else np.zeros((capacity, k))
        self.C: Float = np.zeros((capacity, capacity))
        self.K: Float = np.zeros((capacity, capacity))
        self.B: Float = np.zeros((capacity, capacity))
        self.version = 0  # bumped whenever Z changes (the locality index follows it)
        self._changes = 0

    # ----------------------------------------------------------------- views
    @property
    def inputs(self) -> Float:
        return self.Z[: self.m]

    def views(self) -> tuple[Float, Float, Float]:
        """``(Z (m, d), alpha (m,) or (m, k), C (m, m))`` views of the support in use."""
        m = self.m
        return self.Z[:m], self.alpha[:m], self.C[:m, :m]

    # ----------------------------------------------------------------- building
    def load(self, Z: Float, alpha: Float, C: Float, kernel: Kernel) -> None:
        """Set the support to ``Z (m, d)`` with ``alpha (m,)`` and ``C (m, m)``; ``K_ZZ`` and
        ``B`` are computed from the kernel (``O(m^3)``)."""
        m = Z.shape[0]
        self.m = m
        self.Z[:m], self.alpha[:m], self.C[:m, :m] = Z, alpha, C
        self.K[:m, :m] = kernel(Z)
        self.refresh(kernel.variance)
        self.version += 1

    def refresh(self, variance: float) -> None:
        """Rebuild ``B = K_ZZ^{-1}`` from ``K_ZZ`` by Cholesky (``O(m^3)``)."""
        m = self.m
        if m == 0:
            return
        K = self.K[:m, :m] + _JITTER * variance * np.eye(m)
        self.B[:m, :m] = cho_solve(cho_factor(K, lower=True, check_finite=False),
                                   np.eye(m), check_finite=False)
        self._changes = 0

    # ----------------------------------------------------------------- updates
    def project(self, k: Float, kxx: float) -> tuple[Float, float]:
        """``a = B k`` and ``delta = k(x, x) - k^T a`` for ``k = k(Z, x) (m,)``."""
        m = self.m
        a: Float = self.B[:m, :m] @ k
        return a, max(kxx - float(k @ a), 0.0)

    def learn(self, k: Float, kxx: float, resid: float | Float, noise: float, a: Float,
              joined: bool) -> None:
        """The Kalman update of one observation with residual ``resid`` (a float, ``(k,)``
        for ``k > 1`` outputs; module docstring); ``k`` and ``a`` are of the support before
        ``x`` joined it (when ``joined``)."""
        if self.k != 1:
            self._learn_outputs(k, kxx, np.asarray(resid, dtype=np.float64), noise, a, joined)
            return
        m = self.m
        alpha, C = self.alpha[:m], self.C[:m, :m]
        if joined:  # x is now support point m - 1; k, a are over the first m - 1
            Ck = C[:, : m - 1] @ k
            q = float(k @ alpha[: m - 1])
            v = kxx + float(k @ Ck[: m - 1])
            u = Ck.copy()
            u[m - 1] = 1.0
        else:
            Ck = C @ k
            q = float(k @ alpha)
            v = kxx + float(k @ Ck)
            u = Ck + a
        s = max(v, 0.0) + noise
        alpha += u * ((resid - q) / s)
        C -= np.outer(u, u / s)

    def _learn_outputs(self, k: Float, kxx: float, resid: Float, noise: float, a: Float,
                       joined: bool) -> None:
        """:meth:`learn` for ``k > 1`` outputs: the shared ``u``, ``s`` and ``C``, ``alpha``
        per output column."""
        m = self.m
        alpha, C = self.alpha[:m], self.C[:m, :m]
        if joined:
            Ck = C[:, : m - 1] @ k
            q = k @ alpha[: m - 1]
            v = kxx + float(k @ Ck[: m - 1])
            u = Ck.copy()
            u[m - 1] = 1.0
        else:
            Ck = C @ k
            q = k @ alpha
            v = kxx + float(k @ Ck)
            u = Ck + a
        s = max(v, 0.0) + noise
        alpha += np.outer(u, (resid - q) / s)
        C -= np.outer(u, u / s)

    def append(self, x: Float, k: Float, kxx: float, a: Float, delta: float) -> None:
        """Make ``x (d,)`` support point ``m`` (``k = k(Z, x)``, ``a = B k``, ``delta`` its
        conditional variance): pad ``alpha``, ``C`` with zeros, border ``K_ZZ`` and ``B``."""
        m = self.m
        self.Z[m] = x
        self.alpha[m] = 0.0
        self.C[m, : m + 1] = 0.0
        self.C[: m + 1, m] = 0.0
        self.K[m, :m] = k
        self.K[:m, m] = k
        self.K[m, m] = kxx
        B = self.B
        B[:m, :m] += np.outer(a, a / delta)
        B[m, :m] = -a / delta
        B[:m, m] = -a / delta
        B[m, m] = 1.0 / delta
        self.m = m + 1
        self.version += 1
        self._changes += 1

    def most_redundant(self) -> tuple[int, float]:
        """The support point the others explain best and its conditional variance
        ``1 / B_jj`` (the first to drop when the support is full)."""
        m = self.m
        diag = np.diagonal(self.B)[:m]
        j = int(np.argmax(diag))
        return j, 1.0 / float(diag[j])

    def remove(self, j: int, variance: float) -> None:
        """Marginalise support point ``j`` out (module docstring), ``O(m^2)``."""
        m = self.m
        last = m - 1
        for arr in (self.C, self.K, self.B):  # move j to the last row and column
            arr[[j, last], :m] = arr[[last, j], :m]
            arr[:m, [j, last]] = arr[:m, [last, j]]
        self.Z[[j, last]] = self.Z[[last, j]]
        self.alpha[[j, last]] = self.alpha[[last, j]]
        qj = float(self.B[last, last])
        b = self.B[:last, last].copy()
        c = self.C[:last, last].copy()
        cj = float(self.C[last, last])
        if self.k == 1:
            self.alpha[:last] -= self.alpha[last] * b / qj
        else:
            self.alpha[:last] -= np.outer(b / qj, self.alpha[last])
        C = self.C[:last, :last]
        C -= (np.outer(c, b) + np.outer(b, c)) / qj
        C += np.outer(b, b * (cj / qj**2))
        self.B[:last, :last] -= np.outer(b, b / qj)
        self.m = last
        self.version += 1
        self._changes += 1
        if self._changes >= _REFRESH_EVERY:
            self.refresh(variance)

    def after_append(self, variance: float) -> None:
        """Rebuild ``B`` when enough changes have accumulated since the last rebuild."""
        if self._changes >= _REFRESH_EVERY:
            self.refresh(variance)
