"""Kernels of the GP: the :class:`Kernel` interface, RBF (the paper's, Sec. III), Matern 3/2
and 5/2, and their sums, products and scales; :func:`make_kernel` builds one by name.

The parts live in modules of their own: :mod:`~ocgp.gp.kernel_params` (checks on values and
bounds), :mod:`~ocgp.gp.kernel_base` (the interface, :class:`Constant`, :class:`Sum`,
:class:`Product`, :func:`kernel_from_dict`) and :mod:`~ocgp.gp.stationary` (RBF and Matern).
This module is the one to import from. See ``docs/kernels.md``.
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError, describe
from ocgp.gp.kernel_base import (
    Constant,
    Kernel,
    Product,
    Sum,
    kernel_class,
    kernel_from_dict,
    kernel_kinds,
)
from ocgp.gp.kernel_params import POSITIVE_RANGE, Bounds, check_in_range
from ocgp.gp.stationary import RBF, Matern32, Matern52, Stationary

__all__ = [
    "KERNEL_NAMES",
    "POSITIVE_RANGE",
    "RBF",
    "Constant",
    "Kernel",
    "Matern32",
    "Matern52",
    "Product",
    "Stationary",
    "Sum",
    "check_in_range",
    "kernel_class",
    "kernel_from_dict",
    "kernel_kinds",
    "make_kernel",
]

_BY_NAME: dict[str, type[Stationary]] = {"rbf": RBF, "matern32": Matern32, "matern52": Matern52}

KERNEL_NAMES: tuple[str, ...] = tuple(_BY_NAME)
"""The names :func:`make_kernel` (and the config key ``gp.kernel``) accept."""


def make_kernel(
    name: str,
    lengthscale: ArrayLike = 1.0,
    variance: float = 1.0,
    *,
    lengthscale_bounds: Bounds = (1e-3, 1e3),
    variance_bounds: Bounds = (1e-6, 1e3),
) -> Stationary:
    """The kernel named ``name`` (one of :data:`KERNEL_NAMES`: ``"rbf"``, ``"matern32"``,
    ``"matern52"``) with these hyperparameters; a ``(d,)`` ``lengthscale`` is ARD.

    An unknown name raises InvalidInputError naming ``gp.kernel`` (the config key that picks
    it) and the choices.
    """
    cls = _BY_NAME.get(name) if isinstance(name, str) else None
    if cls is None:
        raise InvalidInputError(
            f"gp.kernel={describe(name)} is not a kernel; expected one of "
            f"{', '.join(map(repr, KERNEL_NAMES))}"
        )
    return cls(lengthscale, variance, lengthscale_bounds=lengthscale_bounds,
               variance_bounds=variance_bounds)
