"""Checks of what callers hand a GP: inputs ``X (n, d)``, targets ``y (n,)`` (``(n, k)`` for a
GP of ``k > 1`` outputs) and what a prior mean returns. Each returns float64 arrays or raises an
InvalidInputError naming the argument, what was expected and what came."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.gp.means import PriorMean

__all__ = ["MAX_OUTPUTS", "SCALED_INPUT_LIMIT", "all_finite", "check_inputs", "check_n_outputs",
           "check_scale", "check_targets", "one_point", "one_point_multi", "prior_values"]

MAX_OUTPUTS = 1000
"""Most outputs one GP learns (they share one factor, so each costs ``O(n)`` per update)."""

SCALED_INPUT_LIMIT = 1e150
"""Largest ``|x_j| / lengthscale`` of an input a GP takes: below it, the squared scaled
distance between two inputs, ``sum_j ((x_j - x'_j) / l_j)^2 <= 4 d 1e300``, stays finite for
any dimension ``d`` below ten million, so no kernel term overflows (``1e308`` in an input
would make them ``inf``, and the factor NaN once rebuilt)."""

Float = NDArray[np.float64]


def all_finite(arr: Float) -> bool:
    """Whether every entry of ``arr`` is finite. A sum is NaN or inf whenever an entry is,
    so the common case costs one reduction; only a sum that overflowed is checked per entry
    (this check runs on every online update, where numpy's ``all(isfinite)`` is the cost)."""
    if math.isfinite(float(arr.sum())):
        return True
    return bool(np.isfinite(arr).all())


def check_inputs(X: ArrayLike, d: int | None, name: str = "X") -> Float:
    """``X`` as finite float64 ``(n, d)``; ``d`` is the GP's input dimension (None before its
    first point). A 1-D ``X`` is one point, or ``n`` points when ``d`` is 1."""
    try:
        arr = np.asarray(X, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} is not numeric: {describe(X)}") from exc
    if arr.ndim == 1:
        if d is None or arr.shape[0] == d:
            arr = arr[None, :]
        elif d == 1:
            arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] == 0:
        expected = "(n, d)" if d is None else f"(n, {d})"
        raise InvalidInputError(f"{name} has shape {arr.shape}; expected {expected}")
    if d is not None and arr.shape[1] != d:
        raise InvalidInputError(
            f"{name} has shape {arr.shape}; expected (n, {d}) like the training inputs"
        )
    if not all_finite(arr):
        row = int(np.argwhere(~np.isfinite(arr))[0][0])
        raise InvalidInputError(f"{name} row {row} is not finite: {arr[row]}")
    return arr


def one_point(X: ArrayLike, y: ArrayLike, d: int | None) -> tuple[Float, float] | None:
    """``(x (d,), y)`` when ``X`` is one finite float64 point ``(d,)`` (or ``(1, d)``) of a GP
    of input dimension ``d`` and ``y`` one finite float; None for anything else (the general
    checks then say what is wrong). What :func:`check_inputs` and :func:`check_targets` do
    for the online hot path, without their cost (``x`` may be a view of ``X``)."""
    if (type(X) is not np.ndarray or X.dtype != np.float64
            or X.shape not in ((d,), (1, d))):
        return None
    if isinstance(y, (float, np.floating)):
        value = float(y)
    elif type(y) is np.ndarray and y.dtype == np.float64 and y.size == 1:
        value = float(y.reshape(-1)[0])
    else:
        return None
    x = X if X.ndim == 1 else X[0]
    if not (math.isfinite(value) and all(map(math.isfinite, x.tolist()))):
        return None
    return x, value


def one_point_multi(X: ArrayLike, y: ArrayLike, d: int | None,
                    k: int) -> tuple[Float, Float] | None:
    """:func:`one_point` for a GP of ``k > 1`` outputs: ``(x (d,), y (k,))`` when ``X`` is one
    finite float64 point and ``y`` ``k`` finite float64 values (``(k,)`` or ``(1, k)``); None
    for anything else (``x`` and ``y`` may be views)."""
    if (type(X) is not np.ndarray or X.dtype != np.float64
            or X.shape not in ((d,), (1, d))):
        return None
    if type(y) is not np.ndarray or y.dtype != np.float64 or y.shape not in ((k,), (1, k)):
        return None
    x = X if X.ndim == 1 else X[0]
    values = y if y.ndim == 1 else y[0]
    if not (all(map(math.isfinite, x.tolist())) and all(map(math.isfinite, values.tolist()))):
        return None
    return x, values


def check_n_outputs(n_outputs: object) -> int:
    """``n_outputs`` as an int in ``1..MAX_OUTPUTS``; else an InvalidInputError naming it."""
    if (isinstance(n_outputs, bool) or not isinstance(n_outputs, (int, np.integer))
            or not 1 <= int(n_outputs) <= MAX_OUTPUTS):
        raise InvalidInputError(
            f"n_outputs must be an integer from 1 to {MAX_OUTPUTS}; got {describe(n_outputs)}")
    return int(n_outputs)


def check_scale(X: Float, scale: float, name: str = "X") -> None:
    """Raise if a coordinate of the finite inputs ``X (n, d)`` times ``scale`` (the kernel's
    :meth:`~ocgp.gp.kernels.Kernel.input_scale`) exceeds :data:`SCALED_INPUT_LIMIT`: the
    kernel's squared distances would overflow."""
    if scale <= 0.0 or X.size == 0:
        return
    bound = SCALED_INPUT_LIMIT / scale
    big = np.abs(X) > bound
    if big.any():
        row, col = (int(i) for i in np.argwhere(big)[0])
        raise InvalidInputError(
            f"{name} row {row} holds {float(X[row, col])!r} in column {col}: beyond +-{bound:.3g} "
            f"(1e150 lengthscales of {1.0 / scale:.3g}) the kernel's squared distances "
            "overflow; rescale the inputs")


def check_targets(y: ArrayLike, n: int, k: int = 1) -> Float:
    """``y`` as finite float64 ``(n,)``, one target per row of the inputs; for ``k > 1``
    outputs ``(n, k)``, one row of ``k`` targets per row of the inputs (``(k,)`` for one row)."""
    if k != 1:
        return _check_target_rows(y, n, k)
    try:
        arr = np.atleast_1d(np.asarray(y, dtype=np.float64)).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"y is not numeric: {describe(y)}") from exc
    if arr.shape[0] != n:
        raise InvalidInputError(
            f"y has {arr.shape[0]} values but X has {n} rows; they must match"
        )
    if not all_finite(arr):
        row = int(np.argwhere(~np.isfinite(arr))[0][0])
        raise InvalidInputError(f"y[{row}] is not finite: {arr[row]!r}")
    return arr


def _check_target_rows(y: ArrayLike, n: int, k: int) -> Float:
    """:func:`check_targets` for ``k > 1`` outputs: ``(n, k)``."""
    try:
        arr = np.asarray(y, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"y is not numeric: {describe(y)}") from exc
    if n == 1 and arr.shape == (k,):
        arr = arr[None, :]
    if arr.shape != (n, k):
        raise InvalidInputError(
            f"y has shape {arr.shape}; expected ({n}, {k}): one row of the GP's {k} outputs "
            f"per row of X")
    if not all_finite(arr):
        row, col = (int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise InvalidInputError(f"y[{row}, {col}] is not finite: {float(arr[row, col])!r}")
    return np.array(arr, dtype=np.float64, copy=True)


def prior_values(prior_mean: PriorMean, X: Float, k: int = 1) -> Float:
    """``prior_mean(X)`` as finite float64 ``(n,)`` for ``X (n, d)``, or an error saying what
    it returned instead. For ``k > 1`` outputs ``(n, k)``: a prior mean may return ``(n, k)``,
    or ``(n,)``, the same prior for every output (:class:`~ocgp.gp.means.ZeroMean`,
    :class:`~ocgp.gp.means.ConstantMean`)."""
    if k != 1:
        out = np.asarray(prior_mean(X), dtype=np.float64)
        n = X.shape[0]
        if out.shape == (n,):
            out = np.repeat(out[:, None], k, axis=1)
        if out.shape != (n, k) or not all_finite(out):
            raise InvalidInputError(
                f"prior_mean returned {describe(out)}; expected a finite array of shape "
                f"({n},) or ({n}, {k})")
        return out
    m = np.asarray(prior_mean(X), dtype=np.float64).reshape(-1)
    if m.shape != (X.shape[0],) or not all_finite(m):
        raise InvalidInputError(
            f"prior_mean returned {describe(m)}; expected a finite array of shape "
            f"({X.shape[0]},)"
        )
    return m
