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

A GP holds at most :data:`MAX_POINTS` points; :meth:`OnlineGP.add` refuses more before
allocating anything. Saved GPs are checked when loaded (:meth:`OnlineGP.from_arrays`): every
array's dtype, shape and finiteness, the format version, and that the stored factor is the
Cholesky factor of the stored data, so that nothing loads that would later predict NaN.
:func:`read_npz` and :class:`Record` do the same checks for every ``.npz`` loader of ocgp.
"""

from __future__ import annotations

import math
import struct
import warnings
import zipfile
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

import numpy as np
from scipy.linalg import LinAlgError, cholesky, solve_triangular
from scipy.linalg.blas import dtpmv, dtpsv

from ocgp.errors import InvalidInputError, NumericalError, describe
from ocgp.gp.kernels import RBF, check_in_range

__all__ = [
    "MAX_ARRAY_BYTES",
    "MAX_POINTS",
    "ConstantMean",
    "NumericalWarning",
    "OnlineGP",
    "Record",
    "ZeroMean",
    "npz_shapes",
    "read_npz",
]

PriorMean = Callable[[np.ndarray], np.ndarray]

_LOG_2PI = float(np.log(2.0 * np.pi))
_JITTER_START = 1e-10  # relative to the kernel variance
_JITTER_MAX = 1e-4
_PREDICT_CHUNK_ELEMENTS = 4_000_000  # n * chunk bound for the (n, chunk) cross-covariance
_SMALL_BATCH = 4  # up to this many right-hand sides, solve with the packed factor
_ADD_BLOCK = 2048  # add() borders the factor this many points at a time (bounded temporaries)
_FORMAT_NAME = "ocgp.OnlineGP"
FORMAT_VERSION = 1
"""Version of the saved-GP format (the ``format`` array, ``"ocgp.OnlineGP/1"``)."""
_FORMAT = f"{_FORMAT_NAME}/{FORMAT_VERSION}"
_FACTOR_RTOL = 1e-6  # relative mismatch of a loaded factor beyond which it is refused

MAX_POINTS = 20_000
"""Most training points one :class:`OnlineGP` holds. At this size its row-packed factor takes
1.6 GB (``8 n (n + 1) / 2`` bytes) and a prediction of more than a few points at once a dense
copy of twice that: about 5 GB in all. For more data, thin it (``ocgp fit --stride N``) or
use a bounded-cost GP."""

MAX_ARRAY_BYTES = 8 * MAX_POINTS * (MAX_POINTS + 1) // 2
"""Largest array :func:`read_npz` decompresses: the packed factor of a GP of
:data:`MAX_POINTS` points (1.6 GB). Anything larger is refused before it is allocated."""


def _finite(values: np.ndarray, what: str) -> np.ndarray:
    """``values`` if all finite; else a NumericalError (a prediction must never be NaN)."""
    if not np.all(np.isfinite(values)):
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(values))[0])
        raise NumericalError(
            f"OnlineGP: the predicted {what} is not finite at {list(where)}; the GP's data or "
            "factor is damaged (rebuild it with refactor())"
        )
    return values


def _row_norms_squared(packed: np.ndarray, n: int) -> np.ndarray:
    """``|L_i|^2`` for each row of the row-packed lower factor ``L (n, n)``, in row blocks
    (no temporary as large as ``packed``)."""
    starts = np.arange(n + 1) * np.arange(1, n + 2) // 2  # start of row i; starts[n] = size
    out = np.empty(n)
    block = max(1, _PREDICT_CHUNK_ELEMENTS // max(n, 1))
    for r0 in range(0, n, block):
        r1 = min(n, r0 + block)
        seg = packed[starts[r0] : starts[r1]]
        out[r0:r1] = np.add.reduceat(seg * seg, starts[r0:r1] - starts[r0])
    return out


_RECORD_KEYS = (
    "X", "y", "resid", "z", "jitter", "packed", "noise_variance", "noise_variance_bounds",
    "input_dim", "prior_mean_kind", "prior_mean_value", "jitter_events", "kernel_lengthscale",
    "kernel_variance", "kernel_lengthscale_bounds", "kernel_variance_bounds",
)
"""Arrays of a saved OnlineGP besides ``format`` (:meth:`OnlineGP.to_arrays`)."""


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
    check_in_range(np.array([value]), "noise_variance")
    return value


# ----------------------------------------------------------------- reading saved records
_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")
_NPY_MAGIC = b"\x93NUMPY"
_READ_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, struct.error,
                NotImplementedError, OverflowError)
"""What reading a damaged archive raises: zipfile, zlib and numpy each have their own."""


def read_npz(
    path: str | Path,
    kind: str,
    remedy: str,
    error: type[InvalidInputError] = InvalidInputError,
) -> dict[str, np.ndarray]:
    """Every array of the ``.npz`` archive at ``path``, each checked as it is read.

    ``kind`` says what the file should be, with its article (``"an ocgp model file"``), and
    ``remedy`` how to get a good one (``"re-create it with ocgp fit"``). A missing or empty
    file, one that is not an archive, a truncated or corrupt archive (cut short, a failed CRC
    check, bad compressed data), an array of pickled Python objects and an array larger than
    :data:`MAX_ARRAY_BYTES` each raise one ``error`` naming the file and what is wrong.
    numpy's ``.npy`` reader reads the arrays; each array's header is first checked against the
    size the archive records, so that a damaged header cannot ask for a huge allocation.
    """
    path = Path(path)
    noun = kind.split(" ", 1)[-1]
    if not path.exists():
        raise error(f"{noun} {path} does not exist")
    if path.is_dir():
        raise error(f"{path} is a directory; expected {kind} (.npz)")
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError as exc:
        raise error(f"{path} cannot be read ({exc.strerror or exc})") from exc
    if not head:
        raise error(f"{path} is empty; expected {kind} (.npz); {remedy}")
    if head.startswith(_NPY_MAGIC):
        raise error(f"{path} is a single .npy array, not {kind} (an .npz archive)")
    if not head.startswith(_ZIP_MAGIC):
        raise error(f"{path} is not {kind} (not an .npz archive; it starts with {head!r})")
    member = None
    try:
        with zipfile.ZipFile(path) as archive:
            arrays = {}
            for info in archive.infolist():
                member = info.filename
                key = _key(member)
                arrays[key] = _read_member(archive, info, path, key, remedy, error)
    except InvalidInputError:  # already says what is wrong (and is a ValueError)
        raise
    except _READ_ERRORS as exc:
        raise error(f"{path} is truncated or corrupt ({_damage(exc, member)}); {remedy}") from exc
    return arrays


def npz_shapes(path: str | Path) -> dict[str, tuple[int, ...]]:
    """The shape of every array in the ``.npz`` archive at ``path``, read from the arrays'
    headers only (cheap for any size). Raises what zipfile and numpy raise on a damaged file;
    :func:`read_npz` is the checked reader."""
    with zipfile.ZipFile(path) as archive:
        shapes = {}
        for info in archive.infolist():
            with archive.open(info) as fh:
                shapes[_key(info.filename)] = _npy_header(fh)[0]
    return shapes


def _key(member: str) -> str:
    """The array name of archive entry ``member`` (``"X.npy"`` holds ``"X"``, as np.load)."""
    return member[: -len(".npy")] if member.endswith(".npy") else member


def _npy_header(fh: object) -> tuple[tuple[int, ...], np.dtype, int]:
    """Shape, dtype and header length of the ``.npy`` stream ``fh``, read up to its data."""
    fmt = np.lib.format
    version = fmt.read_magic(fh)
    if version == (1, 0):
        shape, _, dtype = fmt.read_array_header_1_0(fh)
    elif version == (2, 0):
        shape, _, dtype = fmt.read_array_header_2_0(fh)
    else:
        raise ValueError(f"unsupported .npy version {version}")
    return shape, dtype, fh.tell()  # type: ignore[attr-defined]


def _read_member(archive: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path, key: str,
                 remedy: str, error: type[InvalidInputError]) -> np.ndarray:
    """One ``.npy`` member of ``archive``, its header checked before its data is allocated."""
    with archive.open(info) as fh:
        shape, dtype, header_bytes = _npy_header(fh)
    if dtype.hasobject:
        raise error(f"{path}: array '{key}' holds pickled Python objects ({dtype}), which ocgp "
                    f"never loads; {remedy}")
    nbytes = math.prod(shape) * dtype.itemsize
    if nbytes > MAX_ARRAY_BYTES:
        raise error(f"{path}: array '{key}' of shape {shape} would take {_size(nbytes)}; ocgp "
                    f"reads at most {_size(MAX_ARRAY_BYTES)} per array (the factor of a GP of "
                    f"{MAX_POINTS:,} points)")
    if header_bytes + nbytes != info.file_size:
        raise ValueError(f"'{info.filename}' declares {shape} {dtype} but holds "
                         f"{info.file_size - header_bytes} bytes of data")
    with archive.open(info) as fh:
        arr = np.lib.format.read_array(fh, allow_pickle=False)
        if fh.read(1):  # also reads to the end, where zipfile checks the CRC
            raise ValueError(f"'{info.filename}' has data after its array")
    return arr


def _size(nbytes: int) -> str:
    """``nbytes`` for people: ``"1.6 GB"``, ``"6.6 kB"``."""
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= scale:
            return f"{nbytes / scale:.1f} {unit}"
    return f"{nbytes} bytes"


def _damage(exc: BaseException, member: str | None) -> str:
    """What ``exc``, raised while reading an archive (``member``: the entry), says is wrong."""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    where = f" in '{member}'" if member else ""
    if isinstance(exc, zipfile.BadZipFile) and "CRC" in text:
        return f"CRC check failed{where}"
    if isinstance(exc, zlib.error):
        return f"bad compressed data{where}"
    if isinstance(exc, EOFError):
        return f"data ends early{where}"
    if member is None and text == "File is not a zip file":
        return "no archive directory at its end: it was cut short"
    return f"{text}{where}"


class Record:
    """Checked access to the arrays of one saved record: an ``.npz`` archive, or the part of
    one under a key ``prefix``. Every loader reports a bad entry the same way, in one line
    naming the source and the key, what was expected and what came.

    A shape is a tuple of sizes and names: ``("n", 2)``. The first array that uses a name
    binds it, and later arrays must agree (``y`` must have as many rows as ``X``).
    """

    def __init__(self, data: Mapping[str, object], source: str, prefix: str = "",
                 error: type[InvalidInputError] = InvalidInputError) -> None:
        self.data, self.source, self.prefix, self.error = data, source, prefix, error
        self.sizes: dict[str, tuple[int, str]] = {}

    def fail(self, message: str) -> NoReturn:
        """Raise the record's error: ``"<source>: <message>"``."""
        raise self.error(f"{self.source}: {message}")

    def name(self, key: str) -> str:
        """``key`` as it is named in the file, quoted."""
        return f"'{self.prefix}{key}'"

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def require(self, keys: Sequence[str], what: str) -> None:
        """Raise naming every key of ``keys`` that is missing from a record of ``what``."""
        missing = [self.name(k) for k in keys if k not in self.data]
        if missing:
            self.fail(f"missing array(s) {', '.join(missing)} of {what}")

    def get(self, key: str) -> np.ndarray:
        if key not in self.data:
            self.fail(f"missing array {self.name(key)}")
        return np.asarray(self.data[key])

    @contextmanager
    def checking(self) -> Iterator[None]:
        """Re-raise an InvalidInputError of a constructor fed this record's values with the
        source named (constructors name the argument, not the file)."""
        try:
            yield
        except InvalidInputError as exc:
            if str(exc).startswith(self.source):
                raise
            raise self.error(f"{self.source}: {exc}") from exc

    def text(self, key: str, choices: Sequence[str] | None = None) -> str:
        """A string scalar, optionally one of ``choices``."""
        arr = self.get(key)
        if arr.dtype.kind != "U" or arr.shape != ():
            self.fail(f"array {self.name(key)} is {describe(arr)}; expected one string")
        value = str(arr)
        if choices is not None and value not in choices:
            self.fail(f"array {self.name(key)} is {value!r}; expected one of "
                      f"{', '.join(map(repr, choices))}")
        return value

    def texts(self, key: str, shape: tuple[int | str, ...]) -> list[str]:
        """A 1-D array of strings of ``shape``."""
        arr = self.get(key)
        if arr.dtype.kind != "U":
            self.fail(f"array {self.name(key)} has dtype {arr.dtype}; expected strings")
        self._check_shape(key, arr, shape, "")
        return [str(v) for v in arr]

    def array(self, key: str, shape: tuple[int | str, ...], *, integer: bool = False,
              low: float | None = None, why: str = "") -> np.ndarray:
        """A numeric array of ``shape`` as float64 (int64 if ``integer``), all finite and at
        least ``low`` if given; ``why`` explains an unusual expected shape."""
        arr = self.get(key)
        if arr.dtype.kind not in ("iu" if integer else "fiu"):
            self.fail(f"array {self.name(key)} has dtype {arr.dtype}; expected "
                      f"{'integers' if integer else 'numbers'}")
        self._check_shape(key, arr, shape, why)
        out = arr.astype(np.int64 if integer else np.float64)
        bad = ~np.isfinite(out)
        if bad.any():
            self.fail(f"array {self.name(key)} holds {self._first(out, bad)}; expected finite "
                      "numbers")
        if low is not None and np.any(out < low):
            self.fail(f"array {self.name(key)} holds {self._first(out, out < low)}; expected "
                      f"values >= {low:g}")
        return out

    def numeric(self, key: str) -> np.ndarray:
        """A numeric array of any shape as float64, its values unchecked: for callers that
        check shapes and values themselves, with better names (a log's rows and columns)."""
        arr = self.get(key)
        if arr.dtype.kind not in "fiu":
            self.fail(f"array {self.name(key)} has dtype {arr.dtype}; expected numbers")
        return arr.astype(np.float64)

    def number(self, key: str, *, integer: bool = False, low: float | None = None,
               positive: bool = False, allow_nan: bool = False) -> float:
        """A numeric scalar: finite (or NaN where ``allow_nan``: how a saved None is written),
        ``> 0`` if ``positive``, ``>= low`` if given. Returns an int if ``integer``."""
        arr = self.get(key)
        if arr.dtype.kind not in ("iu" if integer else "fiu") or arr.shape != ():
            self.fail(f"array {self.name(key)} is {describe(arr)}; expected one "
                      f"{'integer' if integer else 'number'}")
        value = arr.item()
        if allow_nan and math.isnan(value):
            return value
        if not math.isfinite(value):
            self.fail(f"array {self.name(key)} is {value!r}; expected a finite number")
        if positive and not value > 0:
            self.fail(f"array {self.name(key)} is {value!r}; expected a number > 0")
        if low is not None and value < low:
            self.fail(f"array {self.name(key)} is {value!r}; expected a number >= {low:g}")
        return int(value) if integer else float(value)

    def version(self, current: int, key: str = "format_version") -> int:
        """The record's integer format version; files from before versions existed have
        none and read as ``current``. A newer version than ``current`` is refused by name."""
        if key not in self.data:
            return current
        value = int(self.number(key, integer=True))
        if value > current:
            self.fail(f"{self.name(key)} is {value}, newer than this ocgp reads (up to "
                      f"{current}); upgrade ocgp")
        if value < 1:
            self.fail(f"{self.name(key)} is {value}; expected 1 to {current}")
        return value

    def _check_shape(self, key: str, arr: np.ndarray, shape: tuple[int | str, ...],
                     why: str) -> None:
        ok = arr.ndim == len(shape)
        bound: dict[str, int] = {}
        for size, want in zip(arr.shape, shape, strict=False):
            if isinstance(want, str):
                known = self.sizes[want][0] if want in self.sizes else bound.get(want)
                ok = ok and (known is None or size == known)
                bound.setdefault(want, size)
            else:
                ok = ok and size == want
        if not ok:
            text = "(" + ", ".join(map(str, shape)) + ("," if len(shape) == 1 else "") + ")"
            names = [f"{w} = {self.sizes[w][0]} like {self.name(self.sizes[w][1])}"
                     for w in dict.fromkeys(shape) if isinstance(w, str) and w in self.sizes]
            detail = why or (f"with {', '.join(names)}" if names else "")
            self.fail(f"array {self.name(key)} has shape {arr.shape}; expected {text}"
                      + (f" {detail}" if detail else ""))
        for want, size in bound.items():
            self.sizes.setdefault(want, (size, key))

    @staticmethod
    def _first(arr: np.ndarray, mask: np.ndarray) -> str:
        """The first value of ``arr`` where ``mask`` holds, with its index."""
        idx = tuple(int(i) for i in np.argwhere(mask)[0])
        where = f" at {list(idx)}" if idx else ""
        return f"{arr[idx].item()!r}{where}"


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
        if not (0 < lo <= hi and np.isfinite(hi)):
            raise InvalidInputError(
                f"noise_variance_bounds must satisfy 0 < low <= high; got {noise_variance_bounds}"
            )
        check_in_range(np.array([lo, hi]), "noise_variance_bounds")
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
        ``z_new = L22^{-1} (r_new - W^T z_old)``. Cost ``O(n^2 b)``; a large batch is added
        in blocks of a few thousand points, so that temporaries stay ``O(n)`` per point. A
        batch is added whole or not at all, and never beyond :data:`MAX_POINTS` points.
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
        self._check_room(Xb.shape[0])
        self._sync()
        if self._d is None:
            self.kernel.check_input_dim(Xb.shape[1])
            self._d = Xb.shape[1]
            self._allocate(0, max(16, Xb.shape[0]))
        else:
            self._reserve(Xb.shape[0])
        n0 = self._n
        try:
            for start in range(0, Xb.shape[0], _ADD_BLOCK):
                block = slice(start, start + _ADD_BLOCK)
                self._append(Xb[block], yb[block])
        except BaseException:
            self._n, self._dense_cache, self._alpha_cache = n0, None, None  # all or nothing
            raise

    def _check_room(self, b: int) -> None:
        """Raise before allocating anything if ``b`` more points exceed :data:`MAX_POINTS`."""
        total = self._n + b
        if total > MAX_POINTS:
            gb = 12 * total * total / 1e9  # packed factor + dense copy for predictions
            raise InvalidInputError(
                f"adding {b:,} point(s) to a GP of {self._n:,} would give {total:,}, over its "
                f"limit of {MAX_POINTS:,} (the factor would need about {gb:.0f} GB); use fewer "
                "points (e.g. every k-th: ocgp fit --stride) or the bounded-cost GP once it "
                "exists"
            )

    def _append(self, Xb: np.ndarray, yb: np.ndarray) -> None:
        """The bordered update of :meth:`add` on checked, non-empty inputs, room reserved."""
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
        if not (np.all(np.isfinite(z_b)) and np.all(np.isfinite(W))):
            raise NumericalError(
                f"adding {b} point(s) at n={n} gave a non-finite factor (targets up to "
                f"{float(np.max(np.abs(yb))):.3g}, noise_variance {self.noise_variance:.3g}); "
                "rescale the targets or raise noise_variance"
            )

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
            return _finite(prior + V.T @ self._z[:n], "mean"), _finite(cov, "covariance")
        mean = prior.copy()
        var = self.kernel.diag(Xs).astype(np.float64)
        if n > 0:
            chunk = max(1, _PREDICT_CHUNK_ELEMENTS // n)
            for start in range(0, Xs.shape[0], chunk):
                sl = slice(start, start + chunk)
                V = self._solve_lower(self.kernel(self._X[:n], Xs[sl]))
                mean[sl] += V.T @ self._z[:n]  # mu* = m(x*) + K(X, x*)^T K_y^{-1} r
                var[sl] -= np.einsum("ij,ij->j", V, V)  # sigma* = k** - |L^{-1} k*|^2
        return _finite(mean, "mean"), _finite(np.maximum(var, 0.0) + noise, "variance")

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
        return _finite(prior + self.kernel(Xs, self._X[: self._n]) @ self._alpha_cache, "mean")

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
        theta = np.asarray(theta, dtype=np.float64).reshape(-1)
        if theta.size != self.kernel.n_params + 1 or not np.all(np.isfinite(theta)):
            raise InvalidInputError(f"theta must be a finite array of shape "
                                    f"({self.kernel.n_params + 1},); got {describe(theta)}")
        with np.errstate(over="ignore", under="ignore"):
            noise = _check_noise(np.exp(theta[-1]))
        self.kernel.theta = theta[:-1]
        self.noise_variance = noise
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
        *,
        prefix: str = "",
    ) -> OnlineGP:
        """Rebuild a GP from :meth:`to_arrays`; a custom prior mean must be passed again.

        Everything is checked first (InvalidInputError naming ``source`` and the key, which
        in the file is ``prefix + key``): the format and its version, every array's dtype,
        shape and finiteness, the hyperparameters' ranges, at most :data:`MAX_POINTS` points,
        and that the factor, ``z`` and the residuals are those of the stored data
        (:meth:`_check_loaded`), so that a damaged record is refused, not used.
        """
        rec = Record(data, source, prefix)
        if "format" not in rec:
            rec.fail(f"no array {rec.name('format')}; not an OnlineGP record "
                     f"(expected format {_FORMAT!r})")
        fmt = rec.text("format")
        name, _, version = fmt.partition("/")
        if name != _FORMAT_NAME or not version.isdigit() or int(version) < 1:
            rec.fail(f"array {rec.name('format')} is {fmt!r}; expected {_FORMAT!r}")
        if int(version) > FORMAT_VERSION:
            rec.fail(f"format {fmt} is newer than this ocgp reads ({_FORMAT}); upgrade ocgp")
        rec.require(_RECORD_KEYS, "an OnlineGP record")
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
            kernel = RBF(
                rec.array("kernel_lengthscale", ("p",)),
                rec.number("kernel_variance"),
                lengthscale_bounds=tuple(rec.array("kernel_lengthscale_bounds", (2,))),
                variance_bounds=tuple(rec.array("kernel_variance_bounds", (2,))),
            )
            gp = cls(
                kernel,
                rec.number("noise_variance"),
                prior_mean,
                noise_variance_bounds=tuple(rec.array("noise_variance_bounds", (2,))),
                input_dim=None if d < 0 else d,
            )
        X = rec.array("X", ("n", max(d, 1)))
        n = X.shape[0]
        if d < 0 and n:
            rec.fail(f"array {rec.name('X')} has {n} rows but {rec.name('input_dim')} is -1 "
                     "(a GP with no data)")
        if n > MAX_POINTS:
            rec.fail(f"holds a GP of {n:,} points, over the limit of {MAX_POINTS:,} per GP")
        arrays = {key: rec.array(key, ("n",)) for key in ("y", "resid", "z")}
        arrays["jitter"] = rec.array("jitter", ("n",), low=0.0)
        packed = rec.array("packed", (n * (n + 1) // 2,),
                           why=f"(n (n + 1) / 2 for the n = {n} rows of {rec.name('X')})")
        jitter_events = int(rec.number("jitter_events", integer=True, low=0))
        gp._allocate(0, max(16, n))
        gp._X[:n] = X
        gp._y[:n], gp._resid[:n], gp._z[:n] = arrays["y"], arrays["resid"], arrays["z"]
        gp._jitter[:n] = arrays["jitter"]
        gp._packed[: n * (n + 1) // 2] = packed
        rows = np.arange(n)
        gp._diag[:n] = packed[rows * (rows + 1) // 2 + rows]
        gp._n = n
        gp.jitter_events = jitter_events
        gp._check_loaded(rec)
        return gp

    def _check_loaded(self, rec: Record) -> None:
        """Refuse a loaded record that would not predict what was saved, in ``O(n^2)``.

        The factor must be the Cholesky factor ``L`` of ``K_y = K(X, X) + noise_variance I +
        diag(jitter)``: every diagonal entry at least ``1e-3 sqrt(noise_variance)`` (the exact
        factor's are at least ``sqrt(noise_variance)``), every row's squared norm equal to
        ``K_y``'s diagonal, and ``L L^T v = K_y v`` for a random sign vector ``v``, all within
        a relative :data:`_FACTOR_RTOL`. ``L z`` must equal ``resid``, ``resid`` must equal
        ``y - prior_mean(X)``, and predictions at training inputs must be finite.
        """
        n = self._n
        if n == 0:
            return
        packed, diag = self._packed[: n * (n + 1) // 2], self._diag[:n]
        noise, jitter = self.noise_variance, self._jitter[:n]
        low = diag < 1e-3 * math.sqrt(noise)
        if low.any():
            i = int(np.argmax(low))
            rec.fail(f"array {rec.name('packed')} is not a Cholesky factor of this GP: "
                     f"diagonal entry {i} is {diag[i]:.3g}, below sqrt(noise_variance) = "
                     f"{math.sqrt(noise):.3g}")
        expected = self.kernel.variance + noise + jitter
        off = np.abs(_row_norms_squared(packed, n) - expected) / expected
        if off.max() > _FACTOR_RTOL:
            i = int(np.argmax(off))
            rec.fail(f"array {rec.name('packed')} does not match the kernel: row {i} of the "
                     f"factor is off by a relative {off[i]:.2g} (its squared norm must be "
                     "variance + noise_variance + jitter)")
        v = np.random.default_rng(0).choice([-1.0, 1.0], n)
        Kv, scale = self._kernel_times(v)
        LLv = dtpmv(n, packed, dtpmv(n, packed, v, lower=0, trans=0), lower=0, trans=1)
        off = np.abs(LLv - Kv) / scale
        if off.max() > _FACTOR_RTOL:
            i = int(np.argmax(off))
            rec.fail(f"array {rec.name('packed')} is not the Cholesky factor of "
                     f"K({rec.name('X')}) + noise_variance I (row {i} of L L^T is off by a "
                     f"relative {off[i]:.2g})")
        z, resid = self._z[:n], self._resid[:n]
        scale = np.sqrt(expected) * np.linalg.norm(z) + np.abs(resid) + 1e-300
        off = np.abs(dtpmv(n, packed, z, lower=0, trans=1) - resid) / scale
        if off.max() > _FACTOR_RTOL:
            i = int(np.argmax(off))
            rec.fail(f"array {rec.name('z')} does not solve L z = resid (row {i} is off by a "
                     f"relative {off[i]:.2g})")
        y, prior = self._y[:n], self._prior(self._X[:n])
        off = np.abs(resid - (y - prior)) / (np.abs(y) + np.abs(prior) + 1e-300)
        if off.max() > 1e-9:
            i = int(np.argmax(off))
            rec.fail(f"array {rec.name('resid')} is not y - prior_mean(X) (row {i}: "
                     f"{resid[i]:.6g}, but y - prior_mean = {y[i] - prior[i]:.6g}); pass the "
                     "prior_mean the GP was saved with")
        try:
            self.predict(self._X[np.unique(np.linspace(0, n - 1, _SMALL_BATCH).astype(int))])
        except NumericalError as exc:
            rec.fail(f"predictions at the training inputs are not finite ({exc})")

    def _kernel_times(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``K_y v`` for the training inputs and the row sums of ``|K_y|`` (the scale of
        each entry's rounding error), computed in row chunks: no ``(n, n)`` matrix."""
        n = self._n
        X = self._X[:n]
        Kv, sums = np.empty(n), np.empty(n)
        chunk = max(1, _PREDICT_CHUNK_ELEMENTS // n)
        for start in range(0, n, chunk):
            K = self.kernel(X[start : start + chunk], X)
            Kv[start : start + chunk] = K @ v
            sums[start : start + chunk] = K.sum(axis=1)  # RBF entries are positive
        extra = self.noise_variance + self._jitter[:n]
        return Kv + extra * v, sums + extra

    def save(self, path: str | Path) -> None:
        """Write data, hyperparameters and factor to an ``.npz`` file (no pickle)."""
        np.savez_compressed(path, **self.to_arrays())

    @classmethod
    def load(cls, path: str | Path, prior_mean: PriorMean | None = None) -> OnlineGP:
        """Restore a GP written by :meth:`save`; a custom prior mean must be passed again.

        A damaged or altered file raises one InvalidInputError naming it and what is wrong
        (:func:`read_npz`, :meth:`from_arrays`).
        """
        data = read_npz(path, "an OnlineGP file", "re-create it with OnlineGP.save")
        return cls.from_arrays(data, prior_mean, source=str(path))

    def __repr__(self) -> str:
        return (
            f"OnlineGP({self.kernel!r}, noise_variance={self.noise_variance:.3g}, n={self._n})"
        )

