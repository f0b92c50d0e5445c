"""The saved format of a :class:`~ocgp.gp.sparse.SparseOnlineGP` (``"ocgp.SparseOnlineGP/1"``)
and its checks.

A record holds the GP's settings (``budget``, ``novelty``, ``sparse``, ``count``), an exact
OnlineGP record under ``exact/`` (the data while under budget; beyond it, a record with no data
that still carries the kernel, noise and prior mean), and the support ``Z (M, d)``,
``alpha (M,)`` (``(M, k)`` for a GP of ``k > 1`` outputs, whose exact record carries ``k``),
``C (M, M)`` (empty while exact). The exact part is checked by
:meth:`ocgp.gp.OnlineGP.from_arrays`; the support must be finite, of matching shapes, at most
``budget`` points, ``C`` symmetric, and give a finite, non-negative variance at the support.
:func:`ocgp.gp.sparse.gp_from_arrays` reads either kind of GP record by its ``format``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.gp.means import PriorMean
from ocgp.gp.online import MAX_POINTS, OnlineGP
from ocgp.io.npz import Prefixed, Record

__all__ = ["SPARSE_FORMAT", "SPARSE_NAME", "SparseSettings", "read_sparse"]

Float = NDArray[np.float64]

SPARSE_NAME = "ocgp.SparseOnlineGP"
SPARSE_VERSION = 1
SPARSE_FORMAT = f"{SPARSE_NAME}/{SPARSE_VERSION}"
_SYMMETRY_RTOL = 1e-8
_KEYS = ("budget", "novelty", "sparse", "count", "Z", "alpha", "C")


@dataclass(frozen=True)
class SparseSettings:
    """The checked sparse part of a record (``Z``, ``alpha``, ``C`` empty while exact)."""

    budget: int
    novelty: float
    sparse: bool
    count: int
    Z: Float
    alpha: Float
    C: Float


def _part(data: Mapping[str, ArrayLike], prefix: str) -> Mapping[str, ArrayLike]:
    return Prefixed(data, prefix)


def read_sparse(data: Mapping[str, ArrayLike], source: str, prefix: str = "",
                prior_mean: PriorMean | None = None
                ) -> tuple[OnlineGP, Record, SparseSettings]:
    """The exact GP of the record (checked by OnlineGP.from_arrays), the :class:`Record` and
    the checked :class:`SparseSettings`; any failure is one InvalidInputError naming
    ``source`` and the key (``prefix + key`` in the file)."""
    rec = Record(data, source, prefix)
    fmt = rec.text("format") if "format" in rec else ""
    if fmt != SPARSE_FORMAT:
        name, _, version = fmt.partition("/")
        if name == SPARSE_NAME and version.isdigit() and int(version) > SPARSE_VERSION:
            rec.fail(f"format {fmt} is newer than this ocgp reads ({SPARSE_FORMAT}); "
                     "upgrade ocgp")
        rec.fail(f"array {rec.name('format')} is {fmt!r}; expected {SPARSE_FORMAT!r}")
    rec.require(_KEYS, "a SparseOnlineGP record")
    budget = int(rec.number("budget", integer=True, low=2))
    if budget > MAX_POINTS:
        rec.fail(f"array {rec.name('budget')} is {budget:,}; expected at most {MAX_POINTS:,}")
    novelty = rec.number("novelty", positive=True)
    sparse_arr = rec.get("sparse")
    if sparse_arr.dtype != np.bool_ or sparse_arr.shape != ():
        rec.fail(f"array {rec.name('sparse')} is not one boolean")
    sparse = bool(sparse_arr)
    count = int(rec.number("count", integer=True, low=0))
    exact = OnlineGP.from_arrays(_part(data, "exact/"), prior_mean, source,
                                 prefix=f"{prefix}exact/")
    if exact.n > budget:
        rec.fail(f"holds {exact.n:,} exact points, over its budget of {budget:,}")
    d = exact.input_dim or 1
    Z = rec.array("Z", ("m", d))
    alpha = rec.array("alpha", ("m",) if exact.n_outputs == 1 else ("m", exact.n_outputs))
    C = rec.array("C", ("m", "m"))
    m = Z.shape[0]
    if sparse:
        if exact.n:
            rec.fail(f"is summarised ({rec.name('sparse')} true) yet holds {exact.n} exact "
                     "points")
        if not 1 <= m <= budget:
            rec.fail(f"array {rec.name('Z')} has {m} support points; expected 1 to {budget:,}")
        if count < m:
            rec.fail(f"array {rec.name('count')} is {count}, fewer than the {m} support points")
        scale = np.abs(C).max() + 1e-300
        if np.abs(C - C.T).max() > _SYMMETRY_RTOL * scale:
            rec.fail(f"array {rec.name('C')} is not symmetric")
        var = exact.kernel.diag(Z) + np.einsum("ij,jk,ik->i", exact.kernel(Z), C,
                                               exact.kernel(Z))
        if np.any(var < -1e-6 * exact.kernel.variance):
            i = int(np.argmin(var))
            rec.fail(f"arrays {rec.name('Z')} and {rec.name('C')} give a negative variance "
                     f"({var[i]:.3g}) at support point {i}; the record is damaged")
    elif m:
        rec.fail(f"is exact ({rec.name('sparse')} false) yet holds {m} support points")
    return exact, rec, SparseSettings(budget, novelty, sparse, count, Z, alpha, C)

