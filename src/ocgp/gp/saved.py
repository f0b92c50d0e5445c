"""The saved-GP format (``"ocgp.OnlineGP/4"``): the arrays a GP is written as, and the checks
a record passes before a GP is rebuilt from it.

A record is plain arrays (no pickle): data, hyperparameters, the row-packed factor and
``z = L^{-1} (y - m(X))``. The kernel is stored as ``kernel_`` + the keys of
:meth:`~ocgp.gp.kernels.Kernel.to_dict`. Version 1 (a plain RBF: ``kernel_lengthscale``,
``kernel_variance`` and their bounds) is still written for plain RBF kernels, so that such
files stay as they were and older ocgp reads them; version 2 adds ``kernel_kind`` (and, for
sums and products, each part's arrays under ``kernel_<i>/``) and holds any registered kernel.
Version 3 adds ``extra_noise (n,)``, each point's own noise variance on top of
``noise_variance`` (heteroscedastic noise, the NIGP input-noise term); it is written only for
a GP that has some, so that every other GP's file stays as it was and older ocgp, which could
not use it, refuses it by its version rather than by a factor that does not match.
Version 4 adds ``n_outputs`` (``k``) and ``output_scale (k,)``, with ``y``, ``resid`` and ``z``
of shape ``(n, k)`` (and always ``extra_noise``); it is written only for a GP of ``k > 1``
outputs, so a single-output GP's file is what it was, and a file without them is ``k = 1``.

:func:`read_saved` checks every array's dtype, shape and finiteness, the format version, the
hyperparameters' ranges and the size limit; :func:`check_factor` then checks, in ``O(n^2)``,
that the stored factor, ``z`` and residuals are those of the stored data, so that nothing
loads that would later predict NaN.
:meth:`ocgp.gp.OnlineGP.from_arrays` runs both.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.gp.factor import PackedCholesky
from ocgp.gp.inputs import check_n_outputs
from ocgp.gp.kernels import (
    RBF,
    Kernel,
    check_in_range,
    kernel_class,
    kernel_from_dict,
    kernel_kinds,
)
from ocgp.gp.means import ConstantMean, PriorMean, ZeroMean
from ocgp.gp.noise import check_noise_bounds, check_noise_variance
from ocgp.io.npz import Record

__all__ = ["FORMAT", "FORMAT_VERSION", "SavedGP", "check_factor", "read_saved"]

Float = NDArray[np.float64]

FORMAT_NAME = "ocgp.OnlineGP"
FORMAT_VERSION = 4
"""Newest version of the saved-GP format this ocgp reads and writes (the ``format`` array,
``"ocgp.OnlineGP/4"``, for several outputs); a single-output GP with per-point noise is written
as version 3, one with none as version 2, a plain RBF one with none as version 1, which they
fit."""
FORMAT = f"{FORMAT_NAME}/{FORMAT_VERSION}"
_RBF_VERSION = 1
_KINDS_VERSION = 2
_EXTRA_VERSION = 3
_OUTPUTS_VERSION = 4
_EXTRA_KEY = "extra_noise"
_OUTPUT_KEYS = ("n_outputs", "output_scale")

_FACTOR_RTOL = 1e-6  # relative mismatch of a loaded factor beyond which it is refused
_CHUNK_ELEMENTS = 4_000_000  # bound on the (chunk, n) kernel blocks of the check

RECORD_KEYS = (
    "X", "y", "resid", "z", "jitter", "packed", "noise_variance", "noise_variance_bounds",
    "input_dim", "prior_mean_kind", "prior_mean_value", "jitter_events",
)
"""Arrays of a saved OnlineGP besides ``format`` and the kernel's."""
RBF_KEYS = ("kernel_lengthscale", "kernel_variance", "kernel_lengthscale_bounds",
            "kernel_variance_bounds")
"""The kernel's arrays in a version-1 record (a plain RBF)."""
_KERNEL_PREFIX = "kernel_"


@dataclass(frozen=True)
class SavedGP:
    """What a saved GP holds: settings, data ``(n, d)`` and ``(n,)``, and its factor.

    ``prior_mean`` is None for the zero mean; ``input_dim`` None for a GP that has seen no
    data; ``packed`` the row-packed factor, ``(n (n + 1) / 2,)``; ``extra_noise`` each point's
    own noise variance ``(n,)`` (zeros: none; None counts as zeros); ``n_outputs`` the GP's
    ``k`` (``y``, ``resid``, ``z`` are ``(n, k)`` when it is above 1) and ``output_scale`` its
    ``(k,)`` scales (None: ones).
    """

    kernel: Kernel
    noise_variance: float
    noise_variance_bounds: tuple[float, float]
    prior_mean: PriorMean | None
    input_dim: int | None
    X: Float
    y: Float
    resid: Float
    z: Float
    jitter: Float
    packed: Float
    jitter_events: int
    extra_noise: Float | None = None
    n_outputs: int = 1
    output_scale: Float | None = None

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """The record as plain arrays, for ``.npz`` files (the keys in a fixed order)."""
        if self.prior_mean is None or isinstance(self.prior_mean, ZeroMean):
            mean_kind, mean_value = "zero", 0.0
        elif isinstance(self.prior_mean, ConstantMean):
            mean_kind, mean_value = "constant", float(self.prior_mean.value)
        else:
            mean_kind, mean_value = "custom", 0.0
        _check_saveable(self.kernel)
        spec = self.kernel.to_dict()
        extra = self.extra_noise
        has_extra = extra is not None and bool(np.any(extra))
        multi = self.n_outputs != 1
        version = _EXTRA_VERSION if has_extra else _KINDS_VERSION
        if multi:
            version = _OUTPUTS_VERSION
            has_extra = True
            if extra is None:
                extra = np.zeros(self.X.shape[0])
        elif type(self.kernel) is RBF and not has_extra:  # version 1 holds it: written as
            version = _RBF_VERSION                          # before kinds existed
            del spec["kind"]
        outputs: dict[str, NDArray[np.generic]] = {}
        if multi:
            scale = (np.ones(self.n_outputs) if self.output_scale is None
                     else np.asarray(self.output_scale, dtype=np.float64))
            outputs = {"n_outputs": np.array(self.n_outputs), "output_scale": scale}
        kernel = {f"{_KERNEL_PREFIX}{k}": v for k, v in spec.items()}
        return dict(
            format=np.array(f"{FORMAT_NAME}/{version}"),
            X=self.X,
            y=self.y,
            resid=self.resid,
            z=self.z,
            jitter=self.jitter,
            packed=self.packed,
            noise_variance=np.array(self.noise_variance),
            noise_variance_bounds=np.array(self.noise_variance_bounds),
            input_dim=np.array(-1 if self.input_dim is None else self.input_dim),
            prior_mean_kind=np.array(mean_kind),
            prior_mean_value=np.array(mean_value),
            jitter_events=np.array(self.jitter_events),
            **kernel,
            **({_EXTRA_KEY: np.asarray(extra, dtype=np.float64)} if has_extra else {}),
            **outputs,
        )


def _pair(values: Float) -> tuple[float, float]:
    return float(values[0]), float(values[1])


def _check_saveable(kernel: Kernel) -> None:
    """Raise unless ``kernel`` (and each part of a sum or product) is of the class registered
    for its ``kind``, so that loading rebuilds the same kernel, not a base class of it."""
    cls = type(kernel)
    if kernel_class(kernel.kind) is not cls:
        raise InvalidInputError(
            f"kernel {kernel!r} of class {cls.__qualname__} cannot be saved: its kind "
            f"{kernel.kind!r} loads as another class; give the class a kind of its own "
            "(class attribute kind = '...') and a from_dict")
    for part in getattr(kernel, "parts", ()):
        _check_saveable(part)


def _read_kernel(rec: Record, version: int) -> Kernel:
    """The kernel of a record: a plain RBF in version 1, any registered kind in version 2."""
    if version == _RBF_VERSION:
        rec.require(RBF_KEYS, "an OnlineGP record of format version 1")
        with rec.checking():
            return RBF(
                rec.array("kernel_lengthscale", ("p",)),
                rec.number("kernel_variance"),
                lengthscale_bounds=_pair(rec.array("kernel_lengthscale_bounds", (2,))),
                variance_bounds=_pair(rec.array("kernel_variance_bounds", (2,))),
            )
    rec.require([f"{_KERNEL_PREFIX}kind"], "an OnlineGP record")
    spec: dict[str, NDArray[np.generic]] = {}
    for key in rec.data:
        if not key.startswith(_KERNEL_PREFIX):
            continue
        sub = key[len(_KERNEL_PREFIX):]
        if sub == "kind" or sub.endswith("/kind"):
            spec[sub] = np.array(rec.text(key, kernel_kinds()))
        else:
            arr = rec.get(key)
            if arr.dtype.kind not in "fiu":
                rec.fail(f"array {rec.name(key)} has dtype {arr.dtype}; expected numbers")
            spec[sub] = rec.array(key, tuple(f"{key}_{i}" for i in range(arr.ndim)))
    with rec.checking():
        try:
            return kernel_from_dict(spec)
        except KeyError as exc:
            rec.fail(f"missing array {rec.name(_KERNEL_PREFIX + str(exc.args[0]))} of the "
                     f"{spec['kind']} kernel")
        except (TypeError, ValueError) as exc:
            if isinstance(exc, InvalidInputError):
                raise
            rec.fail(f"the kernel's arrays ({', '.join(map(rec.name, sorted(spec)))}) do "
                     f"not describe a {spec['kind']} kernel: {exc}")


def read_saved(data: Mapping[str, ArrayLike], source: str, prefix: str = "",
               prior_mean: PriorMean | None = None,
               max_points: int | None = None) -> tuple[Record, SavedGP]:
    """The checked contents of the GP record ``data`` and the :class:`Record` that read it.

    Checks the format and its version, every array's dtype, shape and finiteness, the
    hyperparameters' ranges and at most ``max_points`` points; each failure is one
    InvalidInputError naming ``source`` and the key (``prefix + key`` in the file). A GP
    saved with a custom prior mean needs it passed again as ``prior_mean``.
    """
    rec = Record(data, source, prefix)
    if "format" not in rec:
        rec.fail(f"no array {rec.name('format')}; not an OnlineGP record "
                 f"(expected format {FORMAT!r})")
    fmt = rec.text("format")
    name, _, version = fmt.partition("/")
    if name != FORMAT_NAME or not version.isdigit() or int(version) < 1:
        rec.fail(f"array {rec.name('format')} is {fmt!r}; expected {FORMAT!r}")
    if int(version) > FORMAT_VERSION:
        rec.fail(f"format {fmt} is newer than this ocgp reads ({FORMAT}); upgrade ocgp")
    rec.require(RECORD_KEYS, "an OnlineGP record")
    kernel = _read_kernel(rec, int(version))
    kind = rec.text("prior_mean_kind", ("zero", "constant", "custom"))
    mean_value = rec.number("prior_mean_value")
    if kind == "custom" and prior_mean is None:
        rec.fail("was saved with a custom prior_mean; pass prior_mean=... to load()")
    if prior_mean is None and kind == "constant":
        prior_mean = ConstantMean(mean_value)
    d = int(rec.number("input_dim", integer=True, low=-1))
    if d == 0:
        rec.fail(f"array {rec.name('input_dim')} is 0; expected -1 (no data yet) or >= 1")
    with rec.checking():
        noise = check_noise_variance(rec.number("noise_variance"))
        noise_bounds = check_noise_bounds(_pair(rec.array("noise_variance_bounds", (2,))))
        if d > 0:
            kernel.check_input_dim(d)
    rows = rec.shape("X")  # from the header of a lazy file: nothing decompressed yet
    if max_points is not None and rows and rows[0] > max_points:
        rec.fail(f"holds a GP of {rows[0]:,} points, over the limit of {max_points:,} per GP")
    X = rec.array("X", ("n", max(d, 1)))
    n = X.shape[0]
    if d < 0 and n:
        rec.fail(f"array {rec.name('X')} has {n} rows but {rec.name('input_dim')} is -1 "
                 "(a GP with no data)")
    if max_points is not None and n > max_points:
        rec.fail(f"holds a GP of {n:,} points, over the limit of {max_points:,} per GP")
    k, scale = 1, None
    if int(version) >= _OUTPUTS_VERSION:
        rec.require(_OUTPUT_KEYS, f"an OnlineGP record of format version {_OUTPUTS_VERSION}")
        k = int(rec.number("n_outputs", integer=True, low=2))
        with rec.checking():
            k = check_n_outputs(k)
        scale = rec.array("output_scale", (k,),
                          why=f"(one scale per output: {rec.name('n_outputs')} is {k})")
        if not np.all(scale > 0):
            rec.fail(f"array {rec.name('output_scale')} holds a scale <= 0; expected "
                     "positive scales")
        with rec.checking():
            check_in_range(scale, "output_scale")
    target_shape: tuple[str | int, ...] = ("n",) if k == 1 else ("n", k)
    arrays = {key: rec.array(key, target_shape) for key in ("y", "resid", "z")}
    jitter = rec.array("jitter", ("n",), low=0.0)
    packed = rec.array("packed", (n * (n + 1) // 2,),
                       why=f"(n (n + 1) / 2 for the n = {n} rows of {rec.name('X')})")
    jitter_events = int(rec.number("jitter_events", integer=True, low=0))
    extra = np.zeros(n)
    if int(version) >= _EXTRA_VERSION:
        rec.require([_EXTRA_KEY], f"an OnlineGP record of format version {version}")
        extra = rec.array(_EXTRA_KEY, ("n",), low=0.0)
    return rec, SavedGP(kernel, noise, noise_bounds, prior_mean, None if d < 0 else d, X,
                        arrays["y"], arrays["resid"], arrays["z"], jitter, packed,
                        jitter_events, extra, k, scale)


def check_factor(rec: Record, saved: SavedGP, kernel: Kernel, factor: PackedCholesky,
                 prior: Float) -> None:
    """Refuse a record whose factor would not predict what was saved, in ``O(n^2)``.

    ``factor`` holds ``saved.packed``; ``kernel`` is the GP's; ``prior`` is the prior mean
    at ``saved.X``, ``(n,)``. The factor must be the Cholesky factor ``L`` of ``K_y = K(X, X)
    + noise_variance I + diag(jitter + extra_noise)``: every diagonal entry at least ``1e-3
    sqrt(noise_variance)`` (the exact factor's are at least ``sqrt(noise_variance)``), every
    row's squared norm equal to ``K_y``'s diagonal, and ``L L^T v = K_y v`` for a random sign
    vector ``v``, all within a relative :data:`_FACTOR_RTOL`. ``L z`` must equal ``resid``,
    and ``resid`` must equal ``y - prior``.
    """
    n = factor.n
    if n == 0:
        return
    diag = factor.diag
    noise, jitter = saved.noise_variance, saved.jitter
    if saved.extra_noise is not None:
        jitter = jitter + saved.extra_noise
    low = diag < 1e-3 * math.sqrt(noise)
    if low.any():
        i = int(np.argmax(low))
        rec.fail(f"array {rec.name('packed')} is not a Cholesky factor of this GP: "
                 f"diagonal entry {i} is {diag[i]:.3g}, below sqrt(noise_variance) = "
                 f"{math.sqrt(noise):.3g}")
    expected = kernel.diag(saved.X) + noise + jitter
    off = np.abs(factor.row_norms_squared() - expected) / expected
    if off.max() > _FACTOR_RTOL:
        i = int(np.argmax(off))
        rec.fail(f"array {rec.name('packed')} does not match the kernel: row {i} of the "
                 f"factor is off by a relative {off[i]:.2g} (its squared norm must be "
                 "k(x, x) + noise_variance + jitter)")
    v = np.random.default_rng(0).choice([-1.0, 1.0], n)
    Kv, scale = _kernel_times(kernel, saved.X, noise + jitter, v)
    off = np.abs(factor.matvec(factor.rmatvec(v)) - Kv) / scale
    if off.max() > _FACTOR_RTOL:
        i = int(np.argmax(off))
        rec.fail(f"array {rec.name('packed')} is not the Cholesky factor of "
                 f"K({rec.name('X')}) + noise_variance I (row {i} of L L^T is off by a "
                 f"relative {off[i]:.2g})")
    Z = saved.z if saved.z.ndim == 2 else saved.z[:, None]  # (n, k): each output's column
    R = saved.resid if saved.resid.ndim == 2 else saved.resid[:, None]
    for j in range(Z.shape[1]):
        z, resid = Z[:, j], R[:, j]
        scale = np.sqrt(expected) * np.linalg.norm(z) + np.abs(resid) + 1e-300
        off = np.abs(factor.matvec(np.ascontiguousarray(z)) - resid) / scale
        if off.max() > _FACTOR_RTOL:
            i = int(np.argmax(off))
            where = f"row {i}" if Z.shape[1] == 1 else f"row {i}, output {j}"
            rec.fail(f"array {rec.name('z')} does not solve L z = resid ({where} is off by a "
                     f"relative {off[i]:.2g})")
    Y = saved.y if saved.y.ndim == 2 else saved.y[:, None]
    P = prior if prior.ndim == 2 else prior[:, None]
    off = np.abs(R - (Y - P)) / (np.abs(Y) + np.abs(P) + 1e-300)
    if off.max() > 1e-9:
        i, j = (int(v) for v in np.unravel_index(int(np.argmax(off)), off.shape))
        where = f"row {i}" if Y.shape[1] == 1 else f"row {i}, output {j}"
        rec.fail(f"array {rec.name('resid')} is not y - prior_mean(X) ({where}: "
                 f"{R[i, j]:.6g}, but y - prior_mean = {Y[i, j] - P[i, j]:.6g}); pass the "
                 "prior_mean the GP was saved with")


def _kernel_times(kernel: Kernel, X: Float, extra: Float, v: Float) -> tuple[Float, Float]:
    """``K_y v`` for ``K_y = K(X, X) + diag(extra)`` and the row sums of ``|K_y|`` (the scale
    of each entry's rounding error), computed in row chunks: no ``(n, n)`` matrix."""
    n = X.shape[0]
    Kv, sums = np.empty(n), np.empty(n)
    chunk = max(1, _CHUNK_ELEMENTS // n)
    for start in range(0, n, chunk):
        K = kernel(X[start : start + chunk], X)
        Kv[start : start + chunk] = K @ v
        sums[start : start + chunk] = np.abs(K).sum(axis=1)
    return Kv + extra * v, sums + extra
