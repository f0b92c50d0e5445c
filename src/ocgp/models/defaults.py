"""The GP hyperparameters every tipping model starts from: one declaration, one constant.

:data:`DEFAULT_GP` holds the values the experiments, ``ocgp fit`` and the robot-log fitting
use (2 cm, 17 deg, 0.6 deg); read it instead of writing the numbers again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ocgp.errors import InvalidInputError, describe
from ocgp.gp import RBF, OnlineGP
from ocgp.gp.kernels import POSITIVE_RANGE

__all__ = ["DEFAULT_GP", "GPDefaults"]

_SCALE_RANGE = tuple(math.sqrt(v) for v in POSITIVE_RANGE)
"""Range of a standard deviation or lengthscale: its square stays in the GP's range."""


@dataclass(frozen=True)
class GPDefaults:
    """Hyperparameters of a fresh object-frame GP, in metres and radians.

    ``lengthscale`` 2 cm: a bottle's tip angle goes from 0 to tens of degrees over a few
    centimetres of push. ``signal_std`` 17 deg (0.297 rad): prior uncertainty about an angle
    never seen. ``noise_std`` 0.6 deg: the tip-angle sensor noise.
    """

    lengthscale: float = 0.02
    signal_std: float = math.radians(17.0)
    noise_std: float = math.radians(0.6)

    def __post_init__(self) -> None:
        lo, hi = _SCALE_RANGE
        for name in ("lengthscale", "signal_std", "noise_std"):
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

    def make_gp(self, input_dim: int) -> OnlineGP:
        """A fresh zero-mean :class:`OnlineGP` with these hyperparameters.

        Hyperparameter fitting searches lengthscales of 1 mm to 1 m, signal variances of
        1e-4 to 4 and noise variances of 1e-8 to 0.1, each widened to include the value given.
        """
        ls, var, noise = float(self.lengthscale), self.signal_std**2, self.noise_std**2
        return OnlineGP(
            RBF(lengthscale=ls, variance=var, lengthscale_bounds=(min(1e-3, ls), max(1.0, ls)),
                variance_bounds=(min(1e-4, var), max(4.0, var))),
            noise_variance=noise,
            noise_variance_bounds=(min(1e-8, noise), max(1e-1, noise)),
            input_dim=input_dim,
        )


DEFAULT_GP = GPDefaults()
"""The hyperparameters of the experiments (``ModelConfig``), ``ocgp fit`` and
``ocgp.robotlog.fit_model``: lengthscale 0.02 m, signal std 17 deg, noise std 0.6 deg."""
