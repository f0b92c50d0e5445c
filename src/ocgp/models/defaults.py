"""The GP every tipping model starts from: one declaration, one constant.

:data:`DEFAULT_GP` holds the values the experiments, ``ocgp fit`` and the robot-log fitting
use (2 cm, 17 deg, 0.6 deg, the exact GP with the RBF kernel); read it instead of writing the
numbers again. ``kind`` picks the exact GP or the bounded-cost one (config ``gp.kind``, with
``gp.budget``), ``kernel`` the covariance function (``gp.kernel``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.gp import DEFAULT_BUDGET, MAX_POINTS, OnlineGP, SparseOnlineGP
from ocgp.gp.kernels import KERNEL_NAMES, POSITIVE_RANGE, make_kernel

__all__ = ["DEFAULT_GP", "GP_KINDS", "GPDefaults", "GPKind", "KernelName"]

Float = NDArray[np.float64]

GPKind = Literal["exact", "sparse"]
KernelName = Literal["rbf", "matern32", "matern52"]
GP_KINDS: tuple[str, ...] = ("exact", "sparse")
"""The values of ``gp.kind``: the exact GP, or the bounded-cost one (:class:`SparseOnlineGP`)."""

_SCALE_RANGE = tuple(math.sqrt(v) for v in POSITIVE_RANGE)
"""Range of a standard deviation or lengthscale: its square stays in the GP's range."""


@dataclass(frozen=True)
class GPDefaults:
    """Hyperparameters of a fresh object-frame GP, in metres and radians.

    ``lengthscale`` 2 cm: a bottle's tip angle goes from 0 to tens of degrees over a few
    centimetres of push. ``signal_std`` 17 deg (0.297 rad): prior uncertainty about an angle
    never seen. ``noise_std`` 0.6 deg: the tip-angle sensor noise. ``displacement_std`` 1 cm
    and ``turn_std`` 5 deg: the prior std of an object's slide and turn over one step (a step
    moves the end effector 1 cm), for models that learn the displacement. ``kind`` ``"exact"`` (the
    paper's GP) or ``"sparse"`` (bounded cost: exact up to ``budget`` points, then a posterior
    on at most ``budget`` support points, ``docs/bounded_gp.md``). ``kernel``: ``"rbf"`` (the
    paper's), ``"matern32"`` or ``"matern52"``.
    """

    lengthscale: float = 0.02
    signal_std: float = math.radians(17.0)
    noise_std: float = math.radians(0.6)
    kind: GPKind = "exact"
    budget: int = DEFAULT_BUDGET
    kernel: KernelName = "rbf"
    displacement_std: float = 0.01
    turn_std: float = math.radians(5.0)

    def __post_init__(self) -> None:
        lo, hi = _SCALE_RANGE
        for name in ("lengthscale", "signal_std", "noise_std", "displacement_std", "turn_std"):
            value = getattr(self, name)
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise InvalidInputError(
                    f"GPDefaults.{name} must be a number; got {describe(value)}") from None
            if not lo <= number <= hi:  # also refuses NaN
                raise InvalidInputError(
                    f"GPDefaults.{name}={number!r} is out of range; expected {lo:g} to {hi:g} "
                    "(so that its square stays finite)")
        if self.kind not in GP_KINDS:
            raise InvalidInputError(f"gp.kind={describe(self.kind)} is not a GP kind; expected "
                                    f"one of {', '.join(map(repr, GP_KINDS))}")
        if self.kernel not in KERNEL_NAMES:
            raise InvalidInputError(f"gp.kernel={describe(self.kernel)} is not a kernel; "
                                    f"expected one of {', '.join(map(repr, KERNEL_NAMES))}")
        budget = self.budget
        if (isinstance(budget, bool) or not isinstance(budget, int)
                or not 2 <= budget <= MAX_POINTS):
            raise InvalidInputError(f"gp.budget={describe(budget)} is out of range; expected "
                                    f"an integer from 2 to {MAX_POINTS:,}")

    def output_scale(self, names: Sequence[str]) -> Float:
        """Each output's scale ``c (k,)`` of the kernel and noise (:mod:`ocgp.gp.outputs`), by
        output name: 1 for ``"tip"`` (the reference, ``signal_std``), ``(displacement_std /
        signal_std)^2`` for ``"dx"``, ``"dy"`` and ``(turn_std / signal_std)^2`` for
        ``"dyaw"`` (a suffix ``[i]``, the full-state model's object index, is ignored), so
        that each output's prior std is its own and all share the noise-to-signal ratio."""
        stds = {"tip": self.signal_std, "dx": self.displacement_std,
                "dy": self.displacement_std, "dyaw": self.turn_std}
        out = []
        for name in names:
            base = name.split("[", 1)[0]
            if base not in stds:
                raise InvalidInputError(f"output {name!r} has no prior std; expected one of "
                                        f"{', '.join(map(repr, stds))}")
            out.append((float(stds[base]) / float(self.signal_std)) ** 2)
        return np.array(out)

    def make_gp(self, input_dim: int, outputs: Sequence[str] | None = None) -> OnlineGP:
        """A fresh zero-mean GP of this ``kind`` and ``kernel`` with these hyperparameters: an
        :class:`OnlineGP`, or a :class:`SparseOnlineGP` of this ``budget`` (also an OnlineGP:
        the models take either). ``outputs``: the names of its outputs when there are several
        (one GP of ``len(outputs)`` outputs with :meth:`output_scale`); None or one name: the
        single-output GP, exactly as before.

        Hyperparameter fitting searches lengthscales of 1 mm to 1 m, signal variances of
        1e-4 to 4 and noise variances of 1e-8 to 0.1, each widened to include the value given.
        """
        ls, var, noise = float(self.lengthscale), self.signal_std**2, self.noise_std**2
        kernel = make_kernel(self.kernel, lengthscale=ls, variance=var,
                             lengthscale_bounds=(min(1e-3, ls), max(1.0, ls)),
                             variance_bounds=(min(1e-4, var), max(4.0, var)))
        bounds = (min(1e-8, noise), max(1e-1, noise))
        multi: dict[str, Any] = {}
        if outputs is not None and len(outputs) > 1:
            multi = {"n_outputs": len(outputs), "output_scale": self.output_scale(outputs)}
        if self.kind == "sparse":
            return SparseOnlineGP(kernel, noise_variance=noise, noise_variance_bounds=bounds,
                                  input_dim=input_dim, budget=self.budget, **multi)
        return OnlineGP(kernel, noise_variance=noise, noise_variance_bounds=bounds,
                        input_dim=input_dim, **multi)


DEFAULT_GP = GPDefaults()
"""The hyperparameters of the experiments (``ModelConfig``), ``ocgp fit`` and
``ocgp.robotlog.fit_model``: lengthscale 0.02 m, signal std 17 deg, noise std 0.6 deg, the
exact GP, the RBF kernel."""
