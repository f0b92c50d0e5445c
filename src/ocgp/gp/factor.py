"""The lower Cholesky factor ``L`` of ``K_y = K(X, X) + noise I``, stored row-packed and grown
by bordering (Rasmussen & Williams, Alg. 2.1 line 2, done one block of rows at a time).

Row ``i`` of ``L`` is stored at ``packed[i (i + 1) / 2 : (i + 1) (i + 2) / 2]``. Read as a
column-packed matrix, that is the upper factor ``L^T``, so that BLAS's packed routines
(``dtpsv``, ``dtpmv``) solve and multiply with ``L`` on a contiguous slice, with no copy: a
dense ``(n, n)`` view of a larger buffer would be copied by every LAPACK call, which costs
more than the ``O(n^2)`` solve itself.

For many right-hand sides (predictions) the factor is also kept dense, in a square row-major
buffer (a quarter larger than ``n``) built once on first use and then written in place by every
:meth:`PackedCholesky.border` (``O(n b)``), so that a prediction right after an update costs
what one before it does: no dense copy is ever rebuilt. The solves on its ``(n, n)`` view are
blocked (:func:`_forward_blocked`): numpy's GEMM reads a view with a row stride without
copying it, and only the small diagonal blocks go to LAPACK's ``trsm``.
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
_BLOCK = 256  # rows per block of the blocked dense solves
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
        self._dense: Float | None = None  # (c, c) buffer, c >= n, rows < n valid

    def grow(self, capacity: int) -> None:
        """Move the rows to buffers of ``capacity`` rows (the dense buffer too, if built)."""
        n = self._n
        packed, diag = np.zeros(_packed_size(capacity)), np.zeros(capacity)
        packed[: _packed_size(n)] = self._packed[: _packed_size(n)]
        diag[:n] = self._diag[:n]
        self._packed, self._diag = packed, diag

    def truncate(self, n: int) -> None:
        """Keep only the first ``n`` rows (undo a failed :meth:`border`). Rows beyond ``n`` of
        the dense buffer are overwritten by the next border; its solves never read them."""
        self._n = n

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
        if self._dense is not None:
            self._dense_room(n + b)
            self._dense[n : n + b, :n] = W.T
            self._dense[n : n + b, n : n + b] = np.tril(L22)
        self._n = n + b

    def border_one(self, w: Float, diag: float) -> None:
        """Append one row ``[w^T, diag]`` (``w (n,)``): :meth:`border` for ``b = 1`` without
        its loops and temporaries (the hot path of an online update)."""
        n = self._n
        start = _packed_size(n)
        self._packed[start : start + n] = w
        self._packed[start + n] = diag
        self._diag[n] = diag
        if self._dense is not None:
            self._dense_room(n + 1)
            row = self._dense[n]
            row[:n] = w
            row[n] = diag
        self._n = n + 1

    def load(self, packed: Float, n: int) -> None:
        """Replace every row by the ``n`` rows of the row-packed factor ``packed``
        (``(n (n + 1) / 2,)``; the capacity must hold them)."""
        self._packed[: _packed_size(n)] = packed
        rows = np.arange(n)
        self._diag[:n] = packed[rows * (rows + 1) // 2 + rows]
        self._n = n
        self._dense = None

    def dense(self) -> Float:
        """The lower factor ``L (n, n)``: a read-only view of the dense buffer (row stride
        its capacity), which is built from the packed rows on first use and kept up to date
        in place by :meth:`border` afterwards."""
        n = self._n
        if self._dense is None:
            dense = np.zeros((_dense_capacity(n),) * 2)
            for row in range(n):
                start = _packed_size(row)
                dense[row, : row + 1] = self._packed[start : start + row + 1]
            self._dense = dense
        view = self._dense[:n, :n]
        view.flags.writeable = False
        return view

    def _dense_room(self, rows: int) -> None:
        """Grow the dense buffer (by a quarter) if it holds fewer than ``rows`` rows: its
        memory stays within about 1.6 ``n^2`` doubles, and the copy costs ``O(n)`` per row
        added, amortised."""
        dense = self._dense
        if dense is not None and dense.shape[0] < rows:
            n = self._n
            grown = np.zeros((_dense_capacity(rows),) * 2)
            grown[:n, :n] = dense[:n, :n]
            self._dense = grown

    def rows(self, start: int) -> Float:
        """Rows ``start..n-1`` of ``L`` as a dense ``(n - start, n)`` array (zeros above the
        diagonal), copied from the packed rows in ``O((n - start) n)``: what appending points
        to a fixed set of queries needs (:meth:`~ocgp.gp.online.OnlineGP.projection_rows`)."""
        n = self._n
        if not 0 <= start <= n:
            raise ValueError(f"start must be in 0..{n}; got {start}")
        out = np.zeros((n - start, n))
        for row in range(start, n):
            begin = _packed_size(row)
            out[row - start, : row + 1] = self._packed[begin : begin + row + 1]
        return out

    def solve_vector(self, b: Float) -> Float:
        """``L^{-1} b`` for one ``b (n,)``: one packed ``dtpsv`` on the contiguous rows."""
        # Row-packed lower L is column-packed upper L^T: solve (L^T)^T x = b (trans=1).
        out: Float = dtpsv(self._n, self.packed, b, lower=0, trans=1)
        return out

    def solve(self, B: Float) -> Float:
        """``L^{-1} B`` for ``B (n, k)``: packed solves for few columns, else a blocked solve
        on the dense buffer (no copy of ``L``)."""
        n = self._n
        if B.shape[1] <= _SMALL_BATCH:
            ap = self.packed
            cols = [dtpsv(n, ap, np.ascontiguousarray(B[:, j]), lower=0, trans=1)
                    for j in range(B.shape[1])]
            return np.stack(cols, axis=1)
        return _forward_blocked(self.dense(), B)

    def solve_transposed(self, v: Float) -> Float:
        """``L^{-T} v`` for ``v (n,)`` (one packed ``dtpsv``)."""
        out: Float = dtpsv(self._n, self.packed, np.ascontiguousarray(v), lower=0, trans=0)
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


def _dense_capacity(rows: int) -> int:
    """Rows of a dense buffer for ``rows`` rows and room to grow: a quarter more, at least 16."""
    return rows + max(16, rows // 4)


def _forward_blocked(L: Float, B: Float) -> Float:
    """``L^{-1} B`` for a lower ``L (n, n)`` that may be a strided view, ``B (n, k)``.

    Block forward substitution: ``X_i = L_ii^{-1} (B_i - L_{i,<i} X_{<i})``. The GEMMs read
    ``L`` in place; only each ``(_BLOCK, _BLOCK)`` diagonal block is copied for ``trsm``.
    """
    n = L.shape[0]
    X = np.array(B, dtype=np.float64, order="C", copy=True)
    for i0 in range(0, n, _BLOCK):
        i1 = min(n, i0 + _BLOCK)
        if i0 > 0:
            X[i0:i1] -= L[i0:i1, :i0] @ X[:i0]
        X[i0:i1] = solve_triangular(L[i0:i1, i0:i1], X[i0:i1], lower=True,
                                    check_finite=False)
    return X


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
