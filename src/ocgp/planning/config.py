"""The safe planner's settings: :class:`SafePlannerConfig`, every field bounded and checked.

The bounds live in each field's ``metadata`` (``min``, ``gt``, ``max``, ``lt``, ``unit``), so the
config engine and ``ocgp experiment plan --help`` read the same numbers this module checks.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from ocgp.errors import ConfigError, InvalidInputError, describe

__all__ = ["SafePlannerConfig"]


@dataclass(frozen=True)
class SafePlannerConfig:
    """Configuration of :class:`SafePlanner`; every field is checked on construction.

    Attributes:
        beta: confidence multiplier of the upper bound ``u = mu + beta * sigma``.
        threshold_deg: tip angle (degrees) the upper bound must stay below.
        step_size: largest move per decision (m), through known space.
        probe_step: largest move (m) on a segment that is not known, i.e. that reaches where
            ``beta * sigma >= known_sigma_fraction * threshold``: how far the planner steps into
            uncertain space before observing again.
        known_sigma_fraction: share of the threshold the uncertainty term may use for a
            segment to count as known.
        grid_resolution: requested grid spacing (m); coarsened if the grid would exceed
            ``max_grid_points``.
        max_grid_points: cap on grid nodes queried per decision (bounds the predict cost).
        segment_spacing: spacing (m) of the upper-bound checks along every moved segment.
        retreat_margin_deg: retreat when an observed tip angle exceeds
            ``threshold_deg - retreat_margin_deg``.
        caution_tip_deg: while any observed tip angle exceeds this (the end effector is pushing
            something), every move is limited to ``probe_step``. Raised to three observation
            noise std (``model.noise_variance``) so that noise alone does not trigger it.
        retreat_distance: how far back along the recent path a retreat goes (m);
            ``None`` means ``step_size``.
        max_retreat_steps: consecutive retreats before a persisting tilt is accepted as the
            object's new rest state (it triggers again only if it grows by the margin).
        max_steps: decision budget per episode; beyond it the planner reports ``stuck``.
        max_stall_steps: consecutive decisions without movement before reporting ``stuck``.
        patience_steps: decisions without the reachable safe set getting closer to the goal
            before reporting ``stuck``.
        explore_min_sigma_deg: uncertainty (degrees) below which learning is not expected to
            change a cell; frontier cells need more, and ``mu + beta * this`` below threshold.
        explore_risk_weight: weight of the risk ``-log P(f < threshold)`` per metre of an
            optimistic route through uncertain cells.
        explore_sigma_weight: metres of route cost traded per radian of frontier sigma
            (SafeOpt-style preference for the most uncertain expander).
        max_probes_per_cell: probes at one frontier cell before it counts as exhausted (counts
            are cleared whenever the safe set gets closer to the goal or the reachable safe set
            changes by more than 2 % from one decision to the next or grows past its record).

    Every number is bounded (field metadata, checked here and by the config engine, listed in
    ``ocgp experiment plan --help``): angles below 90 deg, beta at most 10, lengths at most
    0.5 m (more than half the table), step and point counts at most 100,000, weights at most
    1000, and segment_spacing at least 0.1 mm (finer checks would only cost time).
    """

    # beta > 0 is left to __post_init__ (its message, "SafePlannerConfig.beta must be > 0",
    # is what tests/test_experiments_planning.py expects), the upper bound is metadata.
    beta: float = field(default=2.0, metadata={"max": 10})
    threshold_deg: float = field(default=10.0, metadata={"gt": 0, "lt": 90, "unit": "deg"})
    step_size: float = field(default=0.02, metadata={"gt": 0, "max": 0.5, "unit": "m"})
    probe_step: float = field(default=0.005, metadata={"gt": 0, "max": 0.5, "unit": "m"})
    known_sigma_fraction: float = field(default=0.3, metadata={"gt": 0, "max": 1})
    grid_resolution: float = field(default=0.015, metadata={"gt": 0, "max": 0.5, "unit": "m"})
    max_grid_points: int = field(default=3000, metadata={"min": 4, "max": 100_000})
    segment_spacing: float = field(default=0.003, metadata={
        "min": 0.0001, "max": 0.5, "unit": "m"})
    retreat_margin_deg: float = field(default=2.0, metadata={"min": 0, "lt": 90, "unit": "deg"})
    caution_tip_deg: float = field(default=1.0, metadata={"min": 0, "lt": 90, "unit": "deg"})
    retreat_distance: float | None = field(default=None, metadata={
        "gt": 0, "max": 0.5, "unit": "m"})
    max_retreat_steps: int = field(default=5, metadata={"min": 0, "max": 100_000})
    max_steps: int = field(default=2000, metadata={"min": 1, "max": 100_000})
    max_stall_steps: int = field(default=10, metadata={"min": 1, "max": 100_000})
    patience_steps: int = field(default=400, metadata={"min": 1, "max": 100_000})
    explore_min_sigma_deg: float = field(default=0.5, metadata={
        "min": 0, "lt": 90, "unit": "deg"})
    explore_risk_weight: float = field(default=2.0, metadata={"min": 0, "max": 1000})
    explore_sigma_weight: float = field(default=0.1, metadata={"min": 0, "max": 1000})
    max_probes_per_cell: int = field(default=5, metadata={"min": 1, "max": 100_000})

    def __post_init__(self) -> None:
        _positive(self, "beta")
        _positive(self, "threshold_deg")
        _positive(self, "step_size")
        _positive(self, "probe_step")
        _positive(self, "known_sigma_fraction")
        _positive(self, "grid_resolution")
        _positive(self, "segment_spacing")
        _nonnegative(self, "retreat_margin_deg")
        _nonnegative(self, "caution_tip_deg")
        _nonnegative(self, "explore_min_sigma_deg")
        _nonnegative(self, "explore_risk_weight")
        _nonnegative(self, "explore_sigma_weight")
        if self.retreat_distance is not None:
            _positive(self, "retreat_distance")
        for name, low in (
            ("max_grid_points", 4),
            ("max_retreat_steps", 0),
            ("max_steps", 1),
            ("max_stall_steps", 1),
            ("patience_steps", 1),
            ("max_probes_per_cell", 1),
        ):
            _integer(self, name, low)
        if self.retreat_margin_deg >= self.threshold_deg:
            raise InvalidInputError(
                f"SafePlannerConfig.retreat_margin_deg must be below threshold_deg "
                f"({self.threshold_deg}); got {self.retreat_margin_deg}"
            )
        if self.known_sigma_fraction > 1.0:
            raise InvalidInputError(
                f"SafePlannerConfig.known_sigma_fraction must be in (0, 1]; "
                f"got {self.known_sigma_fraction}"
            )
        if self.probe_step > self.step_size:
            raise InvalidInputError(
                f"SafePlannerConfig.probe_step must not exceed step_size ({self.step_size}); "
                f"got {self.probe_step}"
            )
        if self.segment_spacing > self.step_size:
            raise InvalidInputError(
                f"SafePlannerConfig.segment_spacing must not exceed step_size "
                f"({self.step_size}); got {self.segment_spacing}"
            )
        tests: tuple[tuple[str, str, Callable[[Any, Any], bool]], ...] = (
            ("min", ">=", operator.ge), ("gt", ">", operator.gt),
            ("max", "<=", operator.le), ("lt", "<", operator.lt))
        for f in fields(self):  # the metadata bounds, the upper ones above all
            value = getattr(self, f.name)
            for name, symbol, ok in tests:
                if value is not None and name in f.metadata and not ok(value, f.metadata[name]):
                    raise InvalidInputError(
                        f"SafePlannerConfig.{f.name} must be {symbol} {f.metadata[name]:g}; "
                        f"got {value}"
                    )

    @classmethod
    def from_dict(cls, values: dict[str, Any], source: str = "config") -> SafePlannerConfig:
        """Build from a mapping (e.g. a TOML table); unknown keys raise :class:`ConfigError`."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(
                f"{source}: unknown planner key(s) {unknown}; expected some of {sorted(known)}"
            )
        try:
            return cls(**values)
        except InvalidInputError as exc:
            raise ConfigError(f"{source}: {exc}") from exc

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (``retreat_distance=None`` is left out, for TOML)."""
        return {k: v for k, v in asdict(self).items() if v is not None}

    @property
    def threshold(self) -> float:
        """Threshold on the upper bound, radians."""
        return math.radians(self.threshold_deg)

    @property
    def retreat_level(self) -> float:
        """Observed tip angle (radians) above which the planner retreats."""
        return math.radians(self.threshold_deg - self.retreat_margin_deg)

    @property
    def explore_min_sigma(self) -> float:
        """``explore_min_sigma_deg`` in radians."""
        return math.radians(self.explore_min_sigma_deg)


def _number(cfg: SafePlannerConfig, name: str) -> float:
    value = getattr(cfg, name)
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise InvalidInputError(f"SafePlannerConfig.{name} must be a number; got {describe(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise InvalidInputError(f"SafePlannerConfig.{name} must be finite; got {value}")
    return value


def _positive(cfg: SafePlannerConfig, name: str) -> None:
    if _number(cfg, name) <= 0.0:
        raise InvalidInputError(f"SafePlannerConfig.{name} must be > 0; got {getattr(cfg, name)}")


def _nonnegative(cfg: SafePlannerConfig, name: str) -> None:
    if _number(cfg, name) < 0.0:
        raise InvalidInputError(f"SafePlannerConfig.{name} must be >= 0; got {getattr(cfg, name)}")


def _integer(cfg: SafePlannerConfig, name: str, low: int) -> None:
    value = getattr(cfg, name)
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InvalidInputError(
            f"SafePlannerConfig.{name} must be an integer >= {low}; got {describe(value)}"
        )
    if value < low:
        raise InvalidInputError(f"SafePlannerConfig.{name} must be >= {low}; got {value}")
