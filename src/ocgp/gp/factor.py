"""The lower Cholesky factor ``L`` of ``K_y = K(X, X) + noise I``, stored row-packed and grown
by bordering (Rasmussen & Williams, Alg. 2.1 line 2, done one block of rows at a time).

Row ``i`` of ``L`` is stored at ``packed[i (i + 1) / 2 : (i + 1) (i + 2) / 2]``. Read as a
column-packed matrix, that is the upper factor ``L^T``, so that BLAS's packed routines
(``dtpsv``, ``dtpmv``) solve and multiply with ``L`` on a contiguous slice, with no copy: a
dense ``(n, n)`` view of a larger buffer would be copied by every LAPACK call, which costs
more than the ``O(n^2)`` solve itself. A dense copy for multi-right-hand-side solves is built
on demand and, after :meth:`PackedCholesky.border`, extended rather than rebuilt.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import LinAlgError, cholesky, solve_triangular
from scipy.linalg.blas import dtpmv, dtpsv

from ocgp.errors import NumericalError

__all__ = ["NumericalWarning", "PackedCholesky", "safe_cholesky"]

Float = NDArray[np.float64]

_JITTER_START = 1e-10  # relative to max(kernel variance, noise variance)
_JITTER_MAX = 1e-4
_SMALL_BATCH = 4  # up to this many right-hand sides, solve with the packed factor
_ROW_BLOCK_ELEMENTS = 4_000_000  # bound on the temporaries of row_norms_squared


class NumericalWarning(RuntimeWarning):
    """A numerical safeguard (jitter) was needed; results are still valid but less exact."""


def _packed_size(n: int) -> int:
    return n * (n + 1) // 2


class PackedCholesky:
    """A lower Cholesky factor ``L (n, n)`` that grows by rows, stored row-packed.

    Args:
        capacity: rows the buffers hold before :meth:`grow` must be called.
    """

    def __init__(self, capacity: int = 16) -> None:
        self.reset(capacity)

    def reset(self, capacity: int) -> None:
        """Forget every row and start from fresh buffers of ``capacity`` rows."""
        self._packed: Float = np.zeros(_packed_size(capacity))
        self._diag: Float = np.zeros(capacity)
        self._n = 0
        self._dense: Float | None = None

    def grow(self, capacity: int) -> None:
        """Move the rows to buffers of ``capacity`` rows (the dense copy stays valid)."""
        n = self._n
        packed, diag = np.zeros(_packed_size(capacity)), np.zeros(capacity)
        packed[: _packed_size(n)] = self._packed[: _packed_size(n)]
        diag[:n] = self._diag[:n]
        self._packed, self._diag = packed, diag

    def truncate(self, n: int) -> None:
        """Keep only the first ``n`` rows (undo a failed :meth:`border`)."""
        self._n = n
        self._dense = None

    @property
    def n(self) -> int:
        """Rows (and columns) of ``L``."""
        return self._n

    @property
    def capacity(self) -> int:
        return int(self._diag.shape[0])

    @property
    def packed(self) -> Float:
        """The row-packed ``L``, ``(n (n + 1) / 2,)`` (a view: do not write)."""
        return self._packed[: _packed_size(self._n)]

    @property
    def diag(self) -> Float:
        """The diagonal of ``L``, ``(n,)`` (a view: do not write)."""
        return self._diag[: self._n]

    def border(self, W: Float, L22: Float) -> None:
        """Append ``b`` rows ``[W^T, L22]``: ``L <- [[L, 0], [W^T, L22]]`` for ``W (n, b)`` and
        a lower triangular ``L22 (b, b)``; the capacity must hold them."""
        n, b = self._n, L22.shape[0]
        self._diag[n : n + b] = np.diag(L22)
        for i in range(b):
            row = n + i
            start = _packed_size(row)
            self._packed[start : start + n] = W[:, i]
            self._packed[start + n : start + row + 1] = L22[i, : i + 1]
        self._n = n + b

    def load(self, packed: Float, n: int) -> None:
        """Replace every row by the ``n`` rows of the row-packed factor ``packed``
        (``(n (n + 1) / 2,)``; the capacity must hold them)."""
        self._packed[: _packed_size(n)] = packed
        rows = np.arange(n)
        self._diag[:n] = packed[rows * (rows + 1) // 2 + rows]
        self._n = n
        self._dense = None

    def dense(self) -> Float:
        """Contiguous lower factor ``L (n, n)``.

        Cached; after :meth:`border` the cached block is kept and only the new rows are
        unpacked.
        """
        n = self._n
        cache = self._dense
        if cache is not None and cache.shape[0] == n:
            return cache
        L = np.zeros((n, n))
        first = 0
        if cache is not None and cache.shape[0] < n:
            first = cache.shape[0]
            L[:first, :first] = cache
        for row in range(first, n):
            start = _packed_size(row)
            L[row, : row + 1] = self._packed[start : start + row + 1]
        self._dense = L
        return L

    def solve(self, B: Float) -> Float:
        """``L^{-1} B`` for ``B (n, k)``: packed solves for few columns, else a dense trsm."""
        n = self._n
        if B.shape[1] <= _SMALL_BATCH:
            ap = self.packed
            # Row-packed lower L is column-packed upper L^T: solve L^T^T x = b (trans=1).
            cols = [dtpsv(n, ap, np.ascontiguousarray(B[:, j]), lower=0, trans=1)
                    for j in range(B.shape[1])]
            return np.stack(cols, axis=1)
        out: Float = solve_triangular(self.dense(), B, lower=True, check_finite=False)
        return out

    def solve_transposed(self, v: Float) -> Float:
        """``L^{-T} v`` for ``v (n,)``."""
        out: Float = solve_triangular(self.dense(), v, lower=True, trans="T", check_finite=False)
        return out

    def matvec(self, v: Float) -> Float:
        """``L v`` for ``v (n,)``."""
        out: Float = dtpmv(self._n, self.packed, v, lower=0, trans=1)
        return out

    def rmatvec(self, v: Float) -> Float:
        """``L^T v`` for ``v (n,)``."""
        out: Float = dtpmv(self._n, self.packed, v, lower=0, trans=0)
        return out

    def row_norms_squared(self) -> Float:
        """``|L_i|^2`` for each row ``i``, in row blocks (no temporary as large as ``L``)."""
        n = self._n
        packed = self.packed
        starts = np.arange(n + 1) * np.arange(1, n + 2) // 2  # start of row i; starts[n] = size
        out = np.empty(n)
        block = max(1, _ROW_BLOCK_ELEMENTS // max(n, 1))
        for r0 in range(0, n, block):
            r1 = min(n, r0 + block)
            seg = packed[starts[r0] : starts[r1]]
            out[r0:r1] = np.add.reduceat(seg * seg, starts[r0:r1] - starts[r0])
        return out


def safe_cholesky(S: Float, n: int, signal_variance: float,
                  noise_variance: float) -> tuple[Float, float]:
    """Lower Cholesky factor of the Schur complement ``S (b, b)`` of a GP of ``n`` points,
    and the diagonal jitter that was needed (0.0 normally).

    The jitter escalates tenfold from ``1e-10`` to ``1e-4`` times ``max(signal_variance,
    noise_variance)``; using one warns with a :class:`NumericalWarning`, and a failure even at
    the largest raises a :class:`~ocgp.errors.NumericalError` that says what to change.
    """
    try:
        L: Float = cholesky(S, lower=True, check_finite=False)
        if np.all(np.diag(L) > 0):
            return L, 0.0
    except LinAlgError:
        pass
    scale = max(signal_variance, noise_variance)
    jitter = _JITTER_START * scale
    while jitter <= _JITTER_MAX * scale:
        try:
            L = cholesky(S + jitter * np.eye(S.shape[0]), lower=True, check_finite=False)
            if np.all(np.diag(L) > 0):
                warnings.warn(
                    f"OnlineGP: near-singular update at n={n}; added jitter {jitter:.1e} "
                    f"(noise_variance={noise_variance:.1e}). Consider a larger "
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
        f"noise_variance (now {noise_variance:.1e}) or thin near-duplicate inputs"
    )
