"""Priors on GP hyperparameters in the units they have, and the support a fit stays inside.

A :class:`HyperPrior` declares, for the three hyperparameters of a stationary kernel and the
noise, a prior density on the value in its own units (a lengthscale in the input's units,
metres for the object-centric models; a signal or noise *standard deviation* in the output's
units) and a support ``(low, high)`` in those units. Fitting with it
(:func:`ocgp.gp.fit.fit_hyperparameters` with ``prior=``) maximises
``log p(y | theta) + log p(theta)`` (the MAP estimate) within the kernel's bounds
intersected with the support, so that a fitted value never leaves either.

The optimiser works in log space (``theta = log variance, log lengthscale, log noise
variance``); the prior enters as the density of that coordinate, Jacobian included, so the
objective is a proper log posterior density of ``theta``. Each distribution gives the log
density of ``u = log x`` and its derivative, ``O(1)`` per evaluation:

* :class:`LogNormal` ``(median, sd)``: ``u ~ N(log median, sd^2)``; symmetric in ratios.
* :class:`Gamma` ``(shape, rate)`` on ``x``: ``log p(u) = shape u - rate e^u + c``; a light
  right tail, a polynomial left one.
* :class:`InverseGamma` ``(shape, scale)`` on ``x``: ``log p(u) = -shape u - scale e^-u + c``;
  a left tail that vanishes like ``exp(-scale / x)``, the usual lengthscale prior
  (Betancourt, *Robust Gaussian Processes in Stan*, 2017): values below what the data can
  resolve need strong evidence. :meth:`InverseGamma.from_tails` places a given mass below
  and above two values.

:meth:`HyperPrior.physical` builds the defaults the robot-log fit uses (``docs/gp_fitting.md``
says why): a lengthscale below the sensing resolution, or a noise below the sensor's, needs
evidence, and a signal std far from the declared prior std too.

Malformed priors raise one :class:`~ocgp.errors.InvalidInputError` naming the field
(``prior.noise_std.support``, ``LogNormal.sd``) and the value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.gp.kernels import Kernel

__all__ = [
    "Gamma",
    "HyperPrior",
    "InverseGamma",
    "LogNormal",
    "ParamPrior",
    "ThetaPrior",
    "theta_names",
]

Float = NDArray[np.float64]
_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


def _positive(value: object, name: str) -> float:
    """``value`` as a positive finite float, or an error naming ``name``."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a positive number; got {describe(value)}"
                                ) from None
    if not (math.isfinite(number) and number > 0):
        raise InvalidInputError(f"{name}={number!r} must be a positive finite number")
    return number


@dataclass(frozen=True)
class LogNormal:
    """``log x ~ N(log median, sd^2)``: ``x`` within a factor ``e^sd`` of ``median`` at one sd."""

    median: float
    sd: float

    def __post_init__(self) -> None:
        _positive(self.median, "LogNormal.median")
        _positive(self.sd, "LogNormal.sd")

    def log_density(self, u: float) -> tuple[float, float]:
        z = (u - math.log(self.median)) / self.sd
        return -0.5 * z * z - math.log(self.sd) - _HALF_LOG_2PI, -z / self.sd


@dataclass(frozen=True)
class Gamma:
    """``x ~ Gamma(shape, rate)`` (mean ``shape / rate``)."""

    shape: float
    rate: float

    def __post_init__(self) -> None:
        _positive(self.shape, "Gamma.shape")
        _positive(self.rate, "Gamma.rate")

    def log_density(self, u: float) -> tuple[float, float]:
        a, b = self.shape, self.rate
        ex = math.exp(min(u, 700.0))
        return a * math.log(b) - math.lgamma(a) + a * u - b * ex, a - b * ex


@dataclass(frozen=True)
class InverseGamma:
    """``x ~ InverseGamma(shape, scale)``: ``1 / x ~ Gamma(shape, rate=scale)``."""

    shape: float
    scale: float

    def __post_init__(self) -> None:
        _positive(self.shape, "InverseGamma.shape")
        _positive(self.scale, "InverseGamma.scale")

    def log_density(self, u: float) -> tuple[float, float]:
        a, b = self.shape, self.scale
        ex = math.exp(min(-u, 700.0))
        return a * math.log(b) - math.lgamma(a) - a * u - b * ex, -a + b * ex

    @classmethod
    def from_tails(cls, low: float, high: float, mass: float = 0.01) -> InverseGamma:
        """The inverse gamma with ``mass`` below ``low`` and ``mass`` above ``high``
        (``0 < low < high``, ``0 < mass < 0.5``), solved once with scipy."""
        from scipy.optimize import brentq
        from scipy.stats import invgamma

        low, high = _positive(low, "InverseGamma.low"), _positive(high, "InverseGamma.high")
        if not low < high:
            raise InvalidInputError(f"InverseGamma.from_tails needs low < high; got "
                                    f"({low:g}, {high:g})")
        if not 0 < float(mass) < 0.5:
            raise InvalidInputError(f"InverseGamma.mass={mass!r} must lie in (0, 0.5)")

        def scale_for(a: float) -> float:  # the scale that puts `mass` below `low`
            return float(low / invgamma.ppf(mass, a))

        def upper_gap(log_a: float) -> float:
            a = math.exp(log_a)
            return float(invgamma.sf(high, a, scale=scale_for(a)) - mass)

        # Small shapes have heavy right tails (too much above high), large ones light.
        log_a = brentq(upper_gap, math.log(1e-2), math.log(1e4), xtol=1e-10)
        a = math.exp(log_a)
        return cls(a, scale_for(a))


@dataclass(frozen=True)
class ParamPrior:
    """One hyperparameter's prior: a density (None: flat in log space) and a support
    ``(low, high)`` in the hyperparameter's units (``high`` may be ``inf``: then the
    kernel's bound)."""

    density: LogNormal | Gamma | InverseGamma | None = None
    support: tuple[float, float] = (0.0, math.inf)


def _check_param(p: object, name: str) -> ParamPrior | None:
    if p is None:
        return None
    if not isinstance(p, ParamPrior):
        raise InvalidInputError(f"{name} must be an ocgp.gp.ParamPrior or None; got "
                                f"{describe(p)}")
    if p.density is not None and not isinstance(p.density, (LogNormal, Gamma, InverseGamma)):
        raise InvalidInputError(f"{name}.density must be LogNormal, Gamma, InverseGamma or "
                                f"None; got {describe(p.density)}")
    try:
        lo, hi = (float(v) for v in p.support)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}.support must be a pair (low, high); got "
                                f"{describe(p.support)}") from None
    if math.isnan(lo) or math.isnan(hi) or not 0 <= lo < hi or lo == math.inf:
        raise InvalidInputError(f"{name}.support=({lo:g}, {hi:g}) must satisfy "
                                "0 <= low < high")
    return p


@dataclass(frozen=True)
class HyperPrior:
    """Priors on a stationary kernel's lengthscale(s) and signal std and on the noise std.

    ``lengthscale`` applies to every lengthscale (each ARD one alike), in the input's units;
    ``signal_std`` (``sqrt(variance)``) and ``noise_std`` (``sqrt(noise_variance)``) in the
    output's units. None leaves that hyperparameter as plain maximum likelihood within the
    kernel's bounds.
    """

    lengthscale: ParamPrior | None = None
    signal_std: ParamPrior | None = None
    noise_std: ParamPrior | None = None
    name: str = field(default="custom", compare=False)

    def __post_init__(self) -> None:
        for key in ("lengthscale", "signal_std", "noise_std"):
            _check_param(getattr(self, key), f"prior.{key}")

    @classmethod
    def physical(cls, *, resolution: float, signal_std: float, noise_std: float,
                 lengthscale_high: float = 0.5) -> HyperPrior:
        """The defaults of ``docs/gp_fitting.md``, from what is known of the sensing.

        * lengthscale (input units, m): inverse gamma with 1% below ``resolution`` (what the
          poses resolve: a few mm) and 1% above ``lengthscale_high``; support from
          ``resolution / 2``.
        * signal std (output units): log-normal at the declared ``signal_std``, sd 0.5 (a
          factor 1.65 at one sd, a tenth of it 4.6 sd away): the data of a few contacts
          identify the signal std poorly (it trades off against the lengthscale), and a
          small one is what makes a model confident where it has not been.
        * noise std (output units): log-normal at the sensor's ``noise_std``, sd 1, support
          from ``noise_std / 2``: a noise below the sensor's needs evidence, and half of it
          is refused (the data cannot be cleaner than the sensor by more than that).
        """
        resolution = _positive(resolution, "prior.resolution")
        signal_std = _positive(signal_std, "prior.signal_std")
        noise_std = _positive(noise_std, "prior.noise_std")
        high = _positive(lengthscale_high, "prior.lengthscale_high")
        if not resolution < high:
            raise InvalidInputError(f"prior.resolution={resolution:g} must be below "
                                    f"prior.lengthscale_high={high:g}")
        return cls(
            lengthscale=ParamPrior(InverseGamma.from_tails(resolution, high),
                                   (0.5 * resolution, math.inf)),
            signal_std=ParamPrior(LogNormal(signal_std, 0.5)),
            noise_std=ParamPrior(LogNormal(noise_std, 1.0), (0.5 * noise_std, math.inf)),
            name="physical",
        )

    def for_kernel(self, kernel: Kernel) -> ThetaPrior:
        """This prior on the log hyperparameters ``[kernel.theta..., log noise_variance]`` of
        ``kernel``: a stationary kernel (one variance, then its lengthscales); else an
        InvalidInputError (a sum or product has no one lengthscale to put it on)."""
        names, powers = theta_names(kernel)
        if kernel.n_params and names[0] != "signal_std":
            if self.lengthscale is not None or self.signal_std is not None:
                raise InvalidInputError(
                    f"prior.lengthscale and prior.signal_std apply to a stationary kernel "
                    f"(RBF, Matern); got {kernel!r}: give only prior.noise_std, or no prior")
            params: list[ParamPrior | None] = [None] * kernel.n_params
        else:
            params = [self.signal_std] + [self.lengthscale] * (kernel.n_params - 1)
        return ThetaPrior.build([*params, self.noise_std], names, powers)


def _log_edge(x: float, power: float, *, up: bool) -> float:
    """``power * log(x)``, moved by the last bit inwards until the value it stands for, read
    back either way (``exp(t / power)``, and ``sqrt(exp(t))`` for a std), lies on the inside
    of ``x``: a fitted value at the edge of a support is then inside it exactly."""
    if x == 0.0:
        return -math.inf
    if x == math.inf:
        return math.inf
    t = power * math.log(x)
    step = math.inf if up else -math.inf

    def outside(v: float) -> bool:
        back = [math.exp(v / power)] + ([math.sqrt(math.exp(v))] if power == 2.0 else [])
        return any((b < x) if up else (b > x) for b in back)

    while outside(t):
        t = math.nextafter(t, step)
    return t


def theta_names(kernel: Kernel) -> tuple[list[str], Float]:
    """Names of ``[kernel.theta..., log noise_variance]`` as a fit reports them, and the
    power ``k`` of each (``theta = k log x``: 2 for a std, 1 for a lengthscale, 1 for an
    entry of a sum or product, named ``theta[i]``)."""
    from ocgp.gp.stationary import Stationary

    p = kernel.n_params
    if isinstance(kernel, Stationary):
        ls = (["lengthscale"] if p == 2
              else [f"lengthscale[{j}]" for j in range(p - 1)])
        return ["signal_std", *ls, "noise_std"], np.array([2.0] + [1.0] * (p - 1) + [2.0])
    return [f"theta[{i}]" for i in range(p)] + ["noise_std"], np.array([1.0] * p + [2.0])


@dataclass(frozen=True)
class ThetaPrior:
    """A :class:`HyperPrior` resolved onto one theta vector: per entry a density (or None),
    its name, the power ``k`` with ``theta = k log x`` (2 for a std, whose theta is a log
    variance; 1 for a lengthscale), and the support in log space."""

    densities: tuple[LogNormal | Gamma | InverseGamma | None, ...]
    names: tuple[str, ...]
    powers: Float  # (p,)
    log_support: Float  # (p, 2), -inf / inf where open

    @classmethod
    def build(cls, params: list[ParamPrior | None], names: list[str], powers: Float
              ) -> ThetaPrior:
        support = np.tile([-np.inf, np.inf], (len(params), 1))
        for i, param in enumerate(params):
            if param is not None:
                lo, hi = (float(v) for v in param.support)
                power = float(powers[i])
                support[i] = (_log_edge(lo, power, up=True), _log_edge(hi, power, up=False))
        return cls(tuple(None if p is None else p.density for p in params), tuple(names),
                   powers, support)

    def log_density(self, theta: Float) -> tuple[float, Float]:
        """``(log p(theta), gradient (p,))``: the sum over entries of the density of
        ``theta_i = k log x_i``, ``log p_u(theta_i / k) - log k``."""
        value, grad = 0.0, np.zeros(theta.size)
        for i, density in enumerate(self.densities):
            if density is None:
                continue
            power = float(self.powers[i])
            v, d = density.log_density(float(theta[i]) / power)
            value += v - math.log(power)
            grad[i] = d / power
        return value, grad

    def bounds(self, bounds: Float) -> Float:
        """``bounds (p, 2)`` (log space) intersected with the support; an error naming the
        hyperparameter whose support misses its bounds."""
        out = bounds.copy()
        out[:, 0] = np.maximum(bounds[:, 0], self.log_support[:, 0])
        out[:, 1] = np.minimum(bounds[:, 1], self.log_support[:, 1])
        bad = np.flatnonzero(out[:, 0] > out[:, 1])
        if bad.size:
            i = int(bad[0])
            lo, hi = np.exp(self.log_support[i] / self.powers[i])
            blo, bhi = np.exp(bounds[i] / self.powers[i])
            raise InvalidInputError(
                f"prior.{self.names[i].split('[')[0]}.support=({lo:g}, {hi:g}) does not meet "
                f"the GP's bounds [{blo:g}, {bhi:g}] of {self.names[i]}; widen one of them")
        return out
