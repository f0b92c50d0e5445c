"""The kernel interface, and the algebra that combines kernels: constants, sums, products.

A :class:`Kernel` keeps its hyperparameters as a log-space vector :attr:`Kernel.theta` with
:attr:`Kernel.bounds`, so optimisers work on a well-scaled vector, and gives its Gram matrix,
diagonal and ``dK/dtheta``. ``k1 + k2``, ``k1 * k2`` and ``c * k`` (``c`` a positive number)
build :class:`Sum`, :class:`Product` and ``Product(Constant(c), k)``; their ``theta`` is the
concatenation of the parts' (as in scikit-learn's kernel algebra, in the same order).

Every concrete kernel class names its ``kind``; :func:`kernel_from_dict` rebuilds any kernel
from :meth:`Kernel.to_dict` by that name, which is how saved GPs store their kernel.
"""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.gp.kernel_params import Bounds, check_bounds, check_theta, positive_scalar
from ocgp.io.npz import Prefixed

__all__ = ["Constant", "Kernel", "Product", "Sum", "kernel_class", "kernel_from_dict",
           "kernel_kinds"]

Float = NDArray[np.float64]
KernelDict = dict[str, NDArray[Any]]

_KINDS: dict[str, type[Kernel]] = {}


class Kernel(ABC):
    """What :class:`~ocgp.gp.online.OnlineGP`, fitting and saving need of a covariance function.

    Hyperparameters are a log-space vector :attr:`theta` with :attr:`bounds`; ``variance`` is
    the largest prior variance ``k(x, x)`` (it scales the factor's jitter). A subclass that
    sets ``kind`` is registered under it for :func:`kernel_from_dict`.
    """

    kind: ClassVar[str] = ""
    """The name the kernel is saved under (``"rbf"``); empty for abstract classes."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if cls.__dict__.get("kind"):
            _KINDS[cls.kind] = cls

    @property
    @abstractmethod
    def variance(self) -> float:
        """The prior variance ``max_x k(x, x)``."""

    @property
    @abstractmethod
    def n_params(self) -> int:
        """Length of :attr:`theta`."""

    @property
    @abstractmethod
    def theta(self) -> Float:
        """Log hyperparameters, ``(n_params,)``."""

    @theta.setter
    @abstractmethod
    def theta(self, value: ArrayLike) -> None: ...

    @property
    @abstractmethod
    def bounds(self) -> Float:
        """``(n_params, 2)`` bounds of :attr:`theta` (log space)."""

    @property
    def theta_key(self) -> bytes:
        """:attr:`theta` as bytes: what a GP compares to notice changed hyperparameters
        (kernels that keep it from their last change override this, to be cheap)."""
        return self.theta.tobytes()

    def clone_with_theta(self, theta: ArrayLike) -> Self:
        """A copy of this kernel, of the same class, with log hyperparameters ``theta``."""
        clone = copy.deepcopy(self)
        clone.theta = theta
        return clone

    @abstractmethod
    def to_dict(self) -> KernelDict:
        """Plain arrays (numbers and strings, no objects), ``"kind"`` among them, that
        :meth:`from_dict` and :func:`kernel_from_dict` restore."""

    @classmethod
    @abstractmethod
    def from_dict(cls, data: Mapping[str, ArrayLike]) -> Kernel:
        """The kernel :meth:`to_dict` describes."""

    @abstractmethod
    def check_input_dim(self, d: int) -> None:
        """Raise if the kernel cannot take inputs of dimension ``d``."""

    @abstractmethod
    def __call__(self, X: Float, Z: Float | None = None) -> Float:
        """Gram matrix ``(n, m)`` between ``X (n, d)`` and ``Z (m, d)`` (``Z = X`` if None)."""

    def column(self, X: Float, x: Float) -> Float:
        """``k(X, x) (n,)`` for one point ``x (d,)``, equal to ``self(X, x[None])[:, 0]`` (the
        one-point update's kernel row; kernels with a faster path override this)."""
        out: Float = self(X, x[None, :])[:, 0]
        return out

    def input_scale(self) -> float:
        """The largest factor the kernel multiplies an input coordinate by before it squares
        distances (``1 / lengthscale``, the shortest), or 0.0 if it has none; what
        :func:`ocgp.gp.inputs.check_scale` uses to refuse inputs whose squared distances
        would overflow. A kernel of its own without lengthscales keeps this 0.0."""
        return 0.0

    def point_variance(self, x: Float) -> float:
        """``k(x, x)`` for one point ``x (d,)``, equal to ``self.diag(x[None])[0]``."""
        return float(self.diag(x[None, :])[0])

    @abstractmethod
    def diag(self, X: Float) -> Float:
        """``k(x_i, x_i)`` for each row of ``X (n, d)``: ``(n,)``."""

    @abstractmethod
    def gradient(self, X: Float) -> Float:
        """``dK/dtheta`` for ``X (n, d)``: ``(n, n, n_params)``, derivatives in log space."""

    def input_gradient(self, X: Float, Z: Float) -> Float:
        """``d k(x_i, z_j) / d x_i`` for ``X (m, d)`` and ``Z (n, d)``: ``(m, n, d)``, the
        derivative in the first argument (what the posterior mean's input gradient, and so
        the input-noise term of :mod:`ocgp.gp.input_noise`, needs). A kernel of its own
        without it raises InvalidInputError naming its class."""
        raise InvalidInputError(
            f"kernel {type(self).__qualname__} has no input_gradient; the input-noise term "
            "(gp.input_noise) needs one (RBF, Matern32, Matern52, Constant, sums and products "
            "have it)")

    # ----------------------------------------------------------------- algebra
    def __add__(self, other: Kernel | float) -> Kernel:
        """``k + other``: a :class:`Sum`; a number is a :class:`Constant` part."""
        return Sum(self, _as_kernel(other, "+"))

    def __radd__(self, other: Kernel | float) -> Kernel:
        """``other + k``; ``0 + k`` is a copy of ``k``, so that ``sum(kernels)`` works."""
        if isinstance(other, int | float) and not isinstance(other, bool) and other == 0:
            return copy.deepcopy(self)
        return Sum(_as_kernel(other, "+"), self)

    def __mul__(self, other: Kernel | float) -> Product:
        """``k * other``: a :class:`Product`; a number ``c`` scales by ``Constant(c)``."""
        return Product(self, _as_kernel(other, "*"))

    def __rmul__(self, other: Kernel | float) -> Product:
        """``c * k``: ``Product(Constant(c), k)``, the scale first (as scikit-learn)."""
        return Product(_as_kernel(other, "*"), self)


def _as_kernel(value: Kernel | float, op: str) -> Kernel:
    if isinstance(value, Kernel):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InvalidInputError(
            f"a kernel can be combined by {op} with a kernel or a positive number; got "
            f"{describe(value)}")
    return Constant(float(value), variance_bounds=(min(1e-6, float(value)),
                                                    max(1e3, float(value))))


def kernel_kinds() -> tuple[str, ...]:
    """Names of every registered kernel kind (``"rbf"``, ``"sum"``, ...)."""
    return tuple(_KINDS)


def kernel_class(kind: str) -> type[Kernel] | None:
    """The class registered under ``kind``, or None."""
    return _KINDS.get(kind)


def kernel_from_dict(data: Mapping[str, ArrayLike]) -> Kernel:
    """The kernel :meth:`Kernel.to_dict` describes, of the class its ``"kind"`` names.

    A dict without ``"kind"`` is an RBF's (as saved before other kernels existed).
    """
    kind = str(np.asarray(data["kind"])) if "kind" in data else "rbf"
    if kind not in _KINDS:
        raise InvalidInputError(f"kernel kind {kind!r} is unknown; expected one of "
                                f"{', '.join(map(repr, _KINDS))}")
    return _KINDS[kind].from_dict(data)


def _pair(value: ArrayLike) -> Bounds:
    lo, hi = np.asarray(value, dtype=np.float64).reshape(2)
    return float(lo), float(hi)


class Constant(Kernel):
    """``k(x, z) = variance`` for all inputs: a constant offset of unknown size, or a scale
    (``c * k`` is ``Product(Constant(c), k)``). scikit-learn's ``ConstantKernel``."""

    kind = "constant"

    def __init__(self, variance: float = 1.0, variance_bounds: Bounds = (1e-6, 1e3)) -> None:
        value = positive_scalar(variance, "variance")
        self.variance_bounds = check_bounds(variance_bounds, "variance", np.array([value]))
        self._log_variance = float(np.log(value))

    @property
    def variance(self) -> float:
        """The constant."""
        return float(np.exp(self._log_variance))

    @property
    def n_params(self) -> int:
        """One: the constant."""
        return 1

    @property
    def theta(self) -> Float:
        """``[log variance]``."""
        return np.array([self._log_variance])

    @theta.setter
    def theta(self, value: ArrayLike) -> None:
        self._log_variance = float(check_theta(value, 1)[0])

    @property
    def bounds(self) -> Float:
        """``(1, 2)``: the log of ``variance_bounds``."""
        out: Float = np.log(np.array([self.variance_bounds]))
        return out

    def to_dict(self) -> KernelDict:
        """``kind``, ``variance`` and ``variance_bounds`` as plain arrays."""
        return {"kind": np.array(self.kind), "variance": np.array(self.variance),
                "variance_bounds": np.array(self.variance_bounds)}

    @classmethod
    def from_dict(cls, data: Mapping[str, ArrayLike]) -> Constant:
        """The constant kernel :meth:`to_dict` describes."""
        return cls(float(np.asarray(data["variance"], dtype=np.float64)),
                   variance_bounds=_pair(data["variance_bounds"]))

    def check_input_dim(self, d: int) -> None:
        """Any input dimension will do."""

    def __call__(self, X: Float, Z: Float | None = None) -> Float:
        """``(n, m)`` filled with the constant."""
        m = X.shape[0] if Z is None else Z.shape[0]
        return np.full((X.shape[0], m), self.variance)

    def diag(self, X: Float) -> Float:
        """``(n,)`` filled with the constant."""
        return np.full(X.shape[0], self.variance)

    def gradient(self, X: Float) -> Float:
        """``dK / d log variance = K``: ``(n, n, 1)``."""
        n = X.shape[0]
        return np.full((n, n, 1), self.variance)

    def input_gradient(self, X: Float, Z: Float) -> Float:
        """Zero: a constant does not depend on its inputs, ``(m, n, d)``."""
        return np.zeros((X.shape[0], Z.shape[0], X.shape[1]))

    def __repr__(self) -> str:
        return f"Constant(variance={self.variance:.4g})"


class _Combination(Kernel):
    """Kernels made of ``parts``: ``theta`` is the concatenation of theirs, in order."""

    _symbol: ClassVar[str] = ""

    def __init__(self, *parts: Kernel) -> None:
        flat: list[Kernel] = []
        for part in parts:
            if not isinstance(part, Kernel):
                raise InvalidInputError(f"{type(self).__name__} takes kernels; got "
                                        f"{describe(part)}")
            # Nested sums (products) flatten: (a + b) + c is a + b + c, same theta order.
            flat.extend(part.parts if isinstance(part, _Combination) and type(part) is type(self)
                        else [part])
        if len(flat) < 2:
            raise InvalidInputError(f"{type(self).__name__} needs at least two kernels; got "
                                    f"{len(flat)}")
        self.parts: tuple[Kernel, ...] = tuple(copy.deepcopy(p) for p in flat)

    @property
    def n_params(self) -> int:
        """The parts' parameters together."""
        return sum(p.n_params for p in self.parts)

    @property
    def theta(self) -> Float:
        """The parts' log hyperparameters, concatenated in order."""
        return np.concatenate([p.theta for p in self.parts])

    @theta.setter
    def theta(self, value: ArrayLike) -> None:
        theta = check_theta(value, self.n_params)
        start = 0
        for part in self.parts:
            part.theta = theta[start : start + part.n_params]
            start += part.n_params

    @property
    def theta_key(self) -> bytes:
        """The parts' :attr:`theta_key`, joined (each part's length is fixed)."""
        return b"".join(p.theta_key for p in self.parts)

    @property
    def bounds(self) -> Float:
        """The parts' bounds, stacked in the order of :attr:`theta`."""
        return np.vstack([p.bounds for p in self.parts])

    def to_dict(self) -> KernelDict:
        """``kind``, ``n_parts`` and each part's dict under the prefix ``"<i>/"``."""
        out: KernelDict = {"kind": np.array(self.kind), "n_parts": np.array(len(self.parts))}
        for i, part in enumerate(self.parts):
            out.update({f"{i}/{k}": v for k, v in part.to_dict().items()})
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, ArrayLike]) -> Kernel:
        """The combination :meth:`to_dict` describes, each part rebuilt by its kind."""
        n = int(np.asarray(data["n_parts"]))
        if not 2 <= n <= 64:
            raise InvalidInputError(f"n_parts={n} of a {cls.kind} kernel; expected 2 to 64")
        parts = []
        for i in range(n):
            prefix = f"{i}/"
            sub = Prefixed(data, prefix)
            if "kind" not in sub:
                raise InvalidInputError(f"part {i} of a {cls.kind} kernel has no 'kind'")
            try:
                parts.append(kernel_from_dict(sub))
            except KeyError as exc:  # name the missing key as it is in ``data``
                raise KeyError(f"{prefix}{exc.args[0]}") from exc
        return cls(*parts)

    def input_scale(self) -> float:
        """The largest :meth:`Kernel.input_scale` of the parts."""
        return max(part.input_scale() for part in self.parts)

    def check_input_dim(self, d: int) -> None:
        """Raise if any part cannot take inputs of dimension ``d``."""
        for part in self.parts:
            part.check_input_dim(d)

    def __repr__(self) -> str:
        return "(" + f" {self._symbol} ".join(map(repr, self.parts)) + ")"


class Sum(_Combination):
    """``k(x, z) = sum_i k_i(x, z)``: independent functions added (e.g. a trend and wiggles)."""

    kind = "sum"
    _symbol = "+"

    @property
    def variance(self) -> float:
        """The sum of the parts' prior variances."""
        return float(sum(p.variance for p in self.parts))

    def __call__(self, X: Float, Z: Float | None = None) -> Float:
        """The parts' Gram matrices added."""
        out: Float = sum((p(X, Z) for p in self.parts[1:]), self.parts[0](X, Z))
        return out

    def column(self, X: Float, x: Float) -> Float:
        """The parts' columns added, in the order of :meth:`__call__`."""
        out: Float = sum((p.column(X, x) for p in self.parts[1:]), self.parts[0].column(X, x))
        return out

    def diag(self, X: Float) -> Float:
        """The parts' diagonals added."""
        out: Float = sum((p.diag(X) for p in self.parts[1:]), self.parts[0].diag(X))
        return out

    def gradient(self, X: Float) -> Float:
        """The parts' gradients side by side: a sum's derivative is the part's."""
        return np.concatenate([p.gradient(X) for p in self.parts], axis=-1)

    def input_gradient(self, X: Float, Z: Float) -> Float:
        """The parts' input gradients added."""
        out: Float = sum((p.input_gradient(X, Z) for p in self.parts[1:]),
                         self.parts[0].input_gradient(X, Z))
        return out


class Product(_Combination):
    """``k(x, z) = prod_i k_i(x, z)``: e.g. ``Constant(c) * k`` scales ``k`` by ``c``."""

    kind = "product"
    _symbol = "*"

    @property
    def variance(self) -> float:
        """The product of the parts' prior variances."""
        return float(np.prod([p.variance for p in self.parts]))

    def __call__(self, X: Float, Z: Float | None = None) -> Float:
        """The parts' Gram matrices multiplied entry by entry."""
        out = self.parts[0](X, Z)
        for part in self.parts[1:]:
            out = out * part(X, Z)
        return out

    def column(self, X: Float, x: Float) -> Float:
        """The parts' columns multiplied, in the order of :meth:`__call__`."""
        out = self.parts[0].column(X, x)
        for part in self.parts[1:]:
            out = out * part.column(X, x)
        return out

    def diag(self, X: Float) -> Float:
        """The parts' diagonals multiplied."""
        out = self.parts[0].diag(X)
        for part in self.parts[1:]:
            out = out * part.diag(X)
        return out

    def gradient(self, X: Float) -> Float:
        """Product rule: ``d(prod K_j) = dK_i prod_{j != i} K_j``, block by block."""
        grams = [p(X) for p in self.parts]
        blocks = []
        for i, part in enumerate(self.parts):
            others = np.ones_like(grams[0])
            for j, gram in enumerate(grams):
                if j != i:
                    others = others * gram
            blocks.append(part.gradient(X) * others[..., None])
        return np.concatenate(blocks, axis=-1)

    def input_gradient(self, X: Float, Z: Float) -> Float:
        """Product rule: ``d(prod k_j) / dx = sum_i dk_i / dx prod_{j != i} k_j``."""
        grams = [p(X, Z) for p in self.parts]
        out = np.zeros((X.shape[0], Z.shape[0], X.shape[1]))
        for i, part in enumerate(self.parts):
            others = np.ones_like(grams[0])
            for j, gram in enumerate(grams):
                if j != i:
                    others = others * gram
            out += part.input_gradient(X, Z) * others[..., None]
        return out
