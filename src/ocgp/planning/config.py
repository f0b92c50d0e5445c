"""The safe planner's settings: :class:`SafePlannerConfig`, a declarative config class.

Every field's default, bounds and unit are declared once with :func:`ocgp.io.config.setting`;
the config engine checks them on every construction (``SafePlannerConfig(...)``,
``dataclasses.replace``, a TOML file, ``--set``) and ``ocgp experiment plan --help`` lists
them. Only the checks that relate several fields are written out here.
"""

from __future__ import annotations

import math
from typing import Self

from pydantic import model_validator

from ocgp.io.config import config_class, setting

__all__ = ["SafePlannerConfig"]


@config_class(frozen=True)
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
        pose_margin: robust bound over the objects' pose uncertainty (``decide(...,
            pose_cov=...)``): the upper bound is the worst over the estimated poses and the
            points of each pose's ``pose_margin``-sigma error ellipse
            (:mod:`~ocgp.planning.robust`); 0: the estimate only (the paper's planner).
        pose_margin_radius: the robust bound moves only the objects within this distance
            (m) of the end effector: those the moves of this decision can reach (the
            interaction radius and a step); the others keep their estimate.

    Every number is bounded (listed in ``ocgp experiment plan --help``): angles below 90 deg,
    beta at most 10, lengths at most 0.5 m (more than half the table), step and point counts
    at most 100,000, weights at most 1000, and segment_spacing at least 0.1 mm (finer checks
    would only cost time). Across fields: ``retreat_margin_deg < threshold_deg``, and
    ``probe_step`` and ``segment_spacing`` at most ``step_size``.
    """

    beta: float = setting(default=2.0, gt=0, le=10)
    threshold_deg: float = setting(default=10.0, gt=0, lt=90, unit="deg")
    step_size: float = setting(default=0.02, gt=0, le=0.5, unit="m")
    probe_step: float = setting(default=0.005, gt=0, le=0.5, unit="m")
    known_sigma_fraction: float = setting(default=0.3, gt=0, le=1)
    grid_resolution: float = setting(default=0.015, gt=0, le=0.5, unit="m")
    max_grid_points: int = setting(default=3000, ge=4, le=100_000)
    segment_spacing: float = setting(default=0.003, ge=0.0001, le=0.5, unit="m")
    retreat_margin_deg: float = setting(default=2.0, ge=0, lt=90, unit="deg")
    caution_tip_deg: float = setting(default=1.0, ge=0, lt=90, unit="deg")
    retreat_distance: float | None = setting(default=None, gt=0, le=0.5, unit="m")
    max_retreat_steps: int = setting(default=5, ge=0, le=100_000)
    max_steps: int = setting(default=2000, ge=1, le=100_000)
    max_stall_steps: int = setting(default=10, ge=1, le=100_000)
    patience_steps: int = setting(default=400, ge=1, le=100_000)
    explore_min_sigma_deg: float = setting(default=0.5, ge=0, lt=90, unit="deg")
    explore_risk_weight: float = setting(default=2.0, ge=0, le=1000)
    explore_sigma_weight: float = setting(default=0.1, ge=0, le=1000)
    max_probes_per_cell: int = setting(default=5, ge=1, le=100_000)
    pose_margin: float = setting(default=0.0, ge=0, le=10)
    pose_margin_radius: float = setting(default=0.15, gt=0, le=0.5, unit="m")

    @model_validator(mode="after")
    def _check_fields_together(self) -> Self:
        """The bounds that relate two fields (each field's own bounds are declared above)."""
        if self.retreat_margin_deg >= self.threshold_deg:
            raise ValueError(
                f"retreat_margin_deg = {self.retreat_margin_deg:g} must be below "
                f"threshold_deg = {self.threshold_deg:g}")
        for name in ("probe_step", "segment_spacing"):
            value = getattr(self, name)
            if value > self.step_size:
                raise ValueError(f"{name} = {value:g} must not exceed step_size = "
                                 f"{self.step_size:g}")
        return self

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
