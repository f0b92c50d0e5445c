"""The configuration of one planning episode (``ocgp experiment plan``): :class:`PlanConfig`.

Its own module, beneath the episode loop (:mod:`ocgp.experiments.planning`) and the readers
of a finished run (:mod:`ocgp.experiments.rerun_export`, :mod:`ocgp.experiments.run_report`,
``ocgp fit``), so that a reader loads a run's ``config.toml`` without importing the loop that
wrote it (the loop writes its recording with :mod:`~ocgp.experiments.rerun_export`).
"""

from __future__ import annotations

from typing import Literal, Self

from pydantic import model_validator

from ocgp.experiments.open_loop_config import ModelConfig
from ocgp.io.config import config_class, setting
from ocgp.planning import SafePlannerConfig
from ocgp.world.perception import PerceptionConfig

__all__ = ["CompositionName", "ModelName", "PlanConfig", "RobotName", "SceneName"]

SceneName = Literal["paper", "random", "crowded", "clutter"]
ModelName = Literal["oc", "fs", "fs_gated", "oc_plain"]
RobotName = Literal["floating", "panda"]
CompositionName = Literal["max_ucb", "nearest"]


@config_class
class PlanConfig:
    """``ocgp experiment plan``: one planning episode."""

    scene: SceneName = setting(
        default="paper",
        help="planning scene: paper (five bottles in a row), random, crowded (no passage "
             "without pushing a bottle ahead) or clutter (8-12 bottles)")
    seed: int = setting(default=0, ge=0, le=2**32 - 1, help="seed of the scene, noise, init")
    planner: Literal["safe", "straight"] = setting(
        default="safe",
        help="safe (explore/exploit on the model) or straight (ignores the objects)")
    model: ModelName = setting(
        default="oc",
        help="oc: one object-centric GP per bottle; fs: the full-state GP baseline; "
             "fs_gated: fs with oc's interaction prior; oc_plain: oc without it")
    composition: CompositionName = setting(
        default="max_ucb",
        help="oc/oc_plain: which object answers a query: max_ucb (the largest upper bound, "
             "the paper's) or nearest (the nearest object's model)")
    fs_boundary_refresh: float | None = setting(
        default=0.02, gt=0, le=1.0, unit="m",
        help="fs_gated: a fresh set of known-zero circle samples when a bottle has moved "
             "this far (none: only the initial set)")
    robot: RobotName = setting(
        default="floating",
        help="floating (a floating end effector) or panda (a Franka arm driven by inverse "
             "kinematics; its reachable workspace bounds the planner)")
    rerun: bool = setting(default=False,
                          help="also write episode.rrd from the run directory (rerun viewer)")
    fall_angle_deg: float = setting(default=30.0, gt=0, lt=90, unit="deg",
                                    help="tip angle past which a bottle has fallen")
    obs_noise_deg: float = setting(default=0.57, ge=0, le=30, unit="deg",
                                   help="std of the simulated tip-angle sensor noise")
    figures: bool = setting(
        default=True, help="write figures, rendered frames, the animation and report.html")
    moments: int = setting(default=4, ge=1, le=12,
                           help="moments of the episode shown in the path figure")
    gp: ModelConfig = setting(default_factory=lambda: ModelConfig(
        interaction_radius=0.10, init_half_extent=(0.04, 0.1)))
    perception: PerceptionConfig = setting(default_factory=PerceptionConfig)
    safe: SafePlannerConfig = setting(default_factory=lambda: SafePlannerConfig(
        threshold_deg=10.0, max_steps=1500))

    @model_validator(mode="after")
    def _check_fields_together(self) -> Self:
        """The checks that relate the sections: the threshold below the fall angle, and the
        GP's defaults (no refit) in an episode."""
        if self.safe.threshold_deg >= self.fall_angle_deg:
            raise ValueError(
                f"safe.threshold_deg={self.safe.threshold_deg:g} must be below "
                f"fall_angle_deg={self.fall_angle_deg:g}: a bottle past the fall angle has "
                "fallen, so a threshold above it would let a fallen bottle count as safe")
        if self.model == "fs_gated" and self.gp.interaction_radius is None:
            raise ValueError("model = \"fs_gated\" needs gp.interaction_radius (its gate); "
                             "got none")
        if self.gp.fit_hyperparameters:
            raise ValueError("gp.fit_hyperparameters = true is not supported in planning "
                             "episodes (the defaults are used); fit a logged episode offline "
                             "with: ocgp fit LOG --fit-hyperparameters")
        return self
