"""What a planner keeps below a bound: a :class:`Constraint` on one outcome of the objects.

A constraint names an :class:`~ocgp.geometry.outcomes.Outcome`, the output(s) it limits, how
several outputs become one number (its ``norm``), the ``bound`` that number must stay below
(in the outputs' unit: radians for the tip angle, metres for a displacement) and the ``beta``
of the upper bound ``u = mu + beta * sigma`` the planner checks. The safe planner reads every
level from it (the bound, the retreat level, the caution level, the smallest sigma learning
can still change), so the same planner limits tipping or how far the objects may be pushed:

* :func:`tip_constraint` (what every planner did before constraints existed): the tip angle
  below ``threshold_deg``, from a :class:`~ocgp.planning.config.SafePlannerConfig`; its numbers
  are the config's to the last bit.
* :func:`displacement_constraint`: the planar distance ``sqrt(dx^2 + dy^2)`` an object moves
  in one step (the ``displacement`` outcome's ``dx, dy``) below a bound in metres.

Norms (:data:`NORMS`):

* ``"value"``: one output as it is (signed). Its mean and std are the output's; the upper
  bound is ``mu + beta * sigma``.
* ``"planar"``: the Euclidean norm of the outputs (of one unit). Its "mean" is the norm of
  the outputs' means, ``|mu|``, and its "std" ``sqrt(sum of their variances)``, so the upper
  bound is ``|mu| + beta sqrt(tr Sigma)``: by the triangle inequality the true norm is at most
  ``|mu| + |d - mu|``, and for independent Gaussian outputs ``|d - mu|`` exceeds ``beta
  sqrt(tr Sigma)`` about as rarely as one output exceeds ``beta`` sigma (beta = 2, two equal
  outputs: 1.8 % against 2.3 %). It is a bound, not the norm's distribution; the planner's
  risk weighting reads it as a Gaussian, as it does the tip angle.

Several objects: a model that answers the tip angle composes its objects itself (its
``predict``, the path of :attr:`Constraint.reads_tip`); for any other constraint the planner
asks each object's outcome (:class:`~ocgp.planning.base.OutcomeModel`) and keeps, per query,
the object of largest upper bound: every object must stay within the bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, TypeAlias

import numpy as np
from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry.outcomes import DISPLACEMENT, TIP, Outcome
from ocgp.planning.base import FloatArray
from ocgp.planning.config import SafePlannerConfig

__all__ = ["NORMS", "Constraint", "Norm", "displacement_constraint", "tip_constraint"]

Norm: TypeAlias = Literal["value", "planar"]
NORMS: tuple[str, ...] = ("value", "planar")
"""How a constraint turns its outputs into one number (module docstring)."""

_DISPLAY = {"rad": (180.0 / math.pi, "deg"), "m": (1000.0, "mm")}
"""The unit a constraint's numbers are written in (reasons, diagnostics): degrees for radians
(``180 / pi``, what :func:`math.degrees` multiplies by), millimetres for metres."""


@dataclass(frozen=True)
class Constraint:
    """The limit a planner keeps: ``norm`` of ``outputs`` of ``outcome`` below ``bound``.

    Attributes:
        outcome: the outcome whose outputs are limited (:mod:`ocgp.geometry.outcomes`); the
            observed values the planner is given are rows of its outputs.
        bound: the largest value allowed, in the outputs' unit (rad, m); > 0.
        beta: confidence multiplier of the upper bound ``mu + beta * sigma``; > 0.
        outputs: the names of the limited outputs (a subset of ``outcome.output_names``);
            empty: all of them.
        norm: ``"value"`` (one output) or ``"planar"`` (the Euclidean norm of one unit's
            outputs); see the module docstring.
        retreat_margin: the planner retreats when an observed value exceeds the retreat
            level; an accepted value re-triggers when it grows by this much (unit as bound).
        retreat_level: that level; None: ``bound - retreat_margin``. (The tip constraint
            gives ``radians(threshold_deg - retreat_margin_deg)``, the config's own number.)
        caution: while an observed value exceeds this, moves are limited to ``probe_step``
            (something is being pushed).
        min_sigma: uncertainty below which learning is not expected to change a cell (the
            expander test ``mu + beta * min_sigma < bound``).
    """

    outcome: Outcome
    bound: float
    beta: float = 2.0
    outputs: tuple[str, ...] = field(default=())
    norm: Norm = "value"
    retreat_margin: float = 0.0
    retreat_level: float | None = None
    caution: float = 0.0
    min_sigma: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.outcome, Outcome):
            raise InvalidInputError(
                f"constraint outcome must be an Outcome; got {describe(self.outcome)}")
        names = tuple(self.outputs) or self.outcome.output_names
        unknown = [n for n in names if n not in self.outcome.output_names]
        if unknown:
            raise InvalidInputError(
                f"constraint outputs {list(unknown)} are not outputs of outcome "
                f"{self.outcome.name!r} ({', '.join(self.outcome.output_names)})")
        if len(set(names)) != len(names):
            raise InvalidInputError(f"constraint outputs repeat a name: {list(names)}")
        object.__setattr__(self, "outputs", names)
        if self.norm not in NORMS:
            raise InvalidInputError(
                f"constraint norm is {describe(self.norm)}; expected one of {NORMS}")
        if self.norm == "value" and len(names) != 1:
            raise InvalidInputError(
                f"constraint norm 'value' limits one output; got {list(names)} (use "
                "norm='planar' for the length of several)")
        units = {self.outcome.units[self.outcome.output_names.index(n)] for n in names}
        if len(units) != 1:
            raise InvalidInputError(
                f"constraint outputs {list(names)} have units {sorted(units)}; a norm needs "
                "one unit")
        for name in ("bound", "beta"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidInputError(
                    f"constraint {name} must be a finite number > 0; got {describe(value)}")
        for name in ("retreat_margin", "caution", "min_sigma"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InvalidInputError(
                    f"constraint {name} must be a finite number >= 0; got {describe(value)}")
        if self.retreat_level is not None and not (
                isinstance(self.retreat_level, (int, float)) and math.isfinite(self.retreat_level)
                and self.retreat_level < self.bound):
            raise InvalidInputError(
                f"constraint retreat_level must be finite and below the bound {self.bound:g}; "
                f"got {describe(self.retreat_level)}")
        if self.retreat_level is None and self.retreat_margin >= self.bound:
            raise InvalidInputError(
                f"constraint retreat_margin = {self.retreat_margin:g} must be below the bound "
                f"{self.bound:g}")

    # ------------------------------------------------------------------ what it limits
    @property
    def unit(self) -> str:
        """The SI unit of the bound and of every level (``"rad"``, ``"m"``)."""
        return self.outcome.units[self.outcome.output_names.index(self.outputs[0])]

    @property
    def reads_tip(self) -> bool:
        """The tip angle as it is: a tipping model's ``predict`` answers it directly (with the
        model's own composition of its objects and its grid cache), as before constraints."""
        return self.outputs == ("tip",) and self.norm == "value"

    @property
    def level(self) -> float:
        """The observed value above which the planner retreats (:attr:`retreat_level`)."""
        return (self.bound - self.retreat_margin if self.retreat_level is None
                else float(self.retreat_level))

    @property
    def name(self) -> str:
        """What is limited, for reasons: ``"tip"``, ``"planar dx, dy"``."""
        joined = ", ".join(self.outputs)
        return joined if self.norm == "value" else f"{self.norm} {joined}"

    def caution_level(self, noise_variance: float) -> float:
        """The caution level, raised for the tip angle to three std of the model's observation
        noise (``noise_variance``, rad^2, of the protocol: a tip angle's), so that sensor noise
        alone does not trigger it; other constraints keep :attr:`caution`."""
        if not self.reads_tip:
            return float(self.caution)
        noise = float(noise_variance or 0.0)
        noise_std = math.sqrt(noise) if math.isfinite(noise) and noise > 0 else 0.0
        return max(float(self.caution), 3.0 * noise_std)

    # ------------------------------------------------------------------ numbers
    def columns(self, output_names: tuple[str, ...], what: str = "the model") -> list[int]:
        """The indices of the limited outputs among ``output_names`` (a model's outcome);
        one InvalidInputError naming ``what`` if one is missing."""
        missing = [n for n in self.outputs if n not in output_names]
        if missing:
            raise InvalidInputError(
                f"{what} has outputs ({', '.join(output_names)}) without {missing}, which the "
                f"constraint on {self.name} limits")
        return [output_names.index(n) for n in self.outputs]

    def reduce(self, mean: FloatArray, var: FloatArray,
               columns: list[int]) -> tuple[FloatArray, FloatArray]:
        """The constrained number's mean and variance ``(...)`` from outputs' means and
        latent variances ``(..., k)`` (its ``columns`` of them; module docstring)."""
        if self.norm == "value":
            return mean[..., columns[0]], var[..., columns[0]]
        mu, v = mean[..., columns], np.maximum(var[..., columns], 0.0)
        out_mean: FloatArray = np.sqrt(np.sum(mu * mu, axis=-1))
        out_var: FloatArray = np.sum(v, axis=-1)
        return out_mean, out_var

    def observed(self, values: ArrayLike | None, n_objects: int) -> FloatArray | None:
        """The constrained number of each object's last observed outcome, ``(N,)``, from
        ``values``: ``(N,)`` for an outcome of one output, else ``(N, k)`` rows of
        :attr:`outcome`'s outputs; None passes through. One InvalidInputError otherwise."""
        if values is None:
            return None
        k = self.outcome.dim
        label = "last_tip_angles" if self.outcome == TIP else "last_outcomes"
        want = f"({n_objects},)" if k == 1 else f"({n_objects}, {k})"
        try:
            arr = np.asarray(values, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"{label} is not numeric ({describe(values)}); expected {want}") from exc
        shape = (n_objects,) if k == 1 else (n_objects, k)
        if arr.shape != shape:
            raise InvalidInputError(
                f"{label} has shape {arr.shape}; expected {want}, one per object")
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError(f"{label} is not finite: {describe(arr)}")
        if k == 1:
            return arr
        cols = self.columns(self.outcome.output_names, label)
        if self.norm == "value":
            return arr[:, cols[0]].copy()
        out: FloatArray = np.sqrt(np.sum(arr[:, cols] ** 2, axis=-1))
        return out

    # ------------------------------------------------------------------ words
    @property
    def display_unit(self) -> str:
        """The unit numbers are written in (``"deg"`` for rad, ``"mm"`` for m)."""
        return _DISPLAY.get(self.unit, (1.0, self.unit))[1]

    def display(self, value: float) -> float:
        """``value`` (SI) in :attr:`display_unit`."""
        return float(value) * _DISPLAY.get(self.unit, (1.0, self.unit))[0]

    def text(self, value: float) -> str:
        """A measured ``value`` (SI) written with two decimals: ``"9.87 deg"``."""
        return f"{self.display(value):.2f} {self.display_unit}"

    def setting_text(self, value: float) -> str:
        """A configured ``value`` (SI) written as it was set: ``"10.0 deg"``."""
        return f"{round(self.display(value), 9)} {self.display_unit}"


def tip_constraint(config: SafePlannerConfig) -> Constraint:
    """The tip angle below ``config.threshold_deg``, with the config's beta, retreat margin,
    caution and expander sigma (the numbers :class:`SafePlannerConfig` gives, bit for bit)."""
    return Constraint(TIP, config.threshold, config.beta, ("tip",), "value",
                      retreat_margin=math.radians(config.retreat_margin_deg),
                      retreat_level=config.retreat_level,
                      caution=math.radians(config.caution_tip_deg),
                      min_sigma=config.explore_min_sigma)


def displacement_constraint(bound: float, config: SafePlannerConfig | None = None,
                            outcome: Outcome = DISPLACEMENT) -> Constraint:
    """The planar distance ``sqrt(dx^2 + dy^2)`` an object may move in one step below
    ``bound`` (m), with ``config``'s beta. Its retreat margin, caution level and expander sigma
    keep the proportions the config's tip settings have to their threshold (defaults: 20 %,
    10 % and 5 % of the bound)."""
    cfg = SafePlannerConfig() if config is None else config
    share = bound / cfg.threshold_deg  # metres per configured degree
    return Constraint(outcome, bound, cfg.beta, ("dx", "dy"), "planar",
                      retreat_margin=cfg.retreat_margin_deg * share,
                      caution=cfg.caution_tip_deg * share,
                      min_sigma=cfg.explore_min_sigma_deg * share)
