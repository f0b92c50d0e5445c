"""The configuration of one planning episode (``ocgp experiment plan``): :class:`PlanConfig`.

Its own module, beneath the episode loop (:mod:`ocgp.experiments.plan.episode`) and the readers
of a finished run (:mod:`ocgp.experiments.plan.rerun_export`, :mod:`ocgp.experiments.plan.report`,
``ocgp fit``), so that a reader loads a run's ``config.toml`` without importing the loop that
wrote it (the loop writes its recording with :mod:`~ocgp.experiments.plan.rerun_export`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Self

from pydantic import AfterValidator, model_validator

from ocgp.experiments.open_loop.config import ModelConfig
from ocgp.experiments.plan.models import MODELS, PLANNERS
from ocgp.experiments.plan.prior_config import PriorConfig
from ocgp.experiments.scene.catalog import FILE_SCENE, SCENE_FAMILIES, scene_names
from ocgp.io.config import config_class, setting
from ocgp.planning import SafePlannerConfig
from ocgp.world.perception import PerceptionConfig

__all__ = ["LIBRARY_MODELS", "CompositionName", "PlanConfig", "RobotName"]

RobotName = Literal["floating", "panda"]
LIBRARY_MODELS = ("oc", "oc_plain")
"""The models whose objects the model library keeps (one GP per object, in its frame)."""
CompositionName = Literal["max_ucb", "nearest"]


def _one_of(names: tuple[str, ...], value: str, what: str) -> str:
    if value not in names:
        quoted = ", ".join(f'"{n}"' for n in names)
        raise ValueError(f"is not one of {quoted} ({what})")
    return value


def _scene(value: str) -> str:
    return _one_of(scene_names(), value, 'the registered scene families, or "file" for '
                                         "scene_file")


def _planner(value: str) -> str:
    return _one_of(PLANNERS.names(), value, "the registered planners")


def _model(value: str) -> str:
    return _one_of(MODELS.names(), value, "the registered models")


# The names are checked against the registries when a config is made, not when this class is
# defined: a family, model or planner registered later is valid at once.
SceneName = Annotated[str, AfterValidator(_scene)]
PlannerName = Annotated[str, AfterValidator(_planner)]
ModelName = Annotated[str, AfterValidator(_model)]


@config_class
class PlanConfig:
    """``ocgp experiment plan``: one planning episode."""

    scene: SceneName = setting(
        default="paper",
        help="planning scene: a registered family (" + ", ".join(SCENE_FAMILIES)
             + "; see --help) or file (the scene of scene_file)")
    scene_file: Path | None = setting(
        default=None,
        help="a scene file (TOML: objects, goal, workspace; docs/scenes.md); setting it sets "
             "scene = \"file\"; a relative path in a config file is taken from its folder")
    seed: int = setting(default=0, ge=0, le=2**32 - 1, help="seed of the scene, noise, init")
    planner: PlannerName = setting(
        default="safe", help="planner: " + ", ".join(PLANNERS) + " (see --help)")
    model: ModelName = setting(
        default="oc",
        help="model of a planner that uses one: " + ", ".join(MODELS) + " (see --help)")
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
    prior: PriorConfig = setting(default_factory=PriorConfig)
    displacement_bound: float | None = setting(
        default=None, gt=0, le=0.5, unit="m",
        help="the safe planner keeps how far each object moves in one step (the planar dx, "
             "dy the models learn; needs gp.outcome = \"tip+displacement\" and model oc or "
             "oc_plain) below this, instead of the tip angle (none: the tip angle below "
             "safe.threshold_deg; docs/planning.md); a planner without a model (straight) is "
             "judged by it")

    @model_validator(mode="after")
    def _check_fields_together(self) -> Self:
        """The checks that relate the sections: the threshold below the fall angle, the
        model's own check (:attr:`ModelKind.check`), a scene or a scene file, and the GP's
        defaults (no refit, no action inputs) in an episode."""
        if self.safe.threshold_deg >= self.fall_angle_deg:
            raise ValueError(
                f"safe.threshold_deg={self.safe.threshold_deg:g} must be below "
                f"fall_angle_deg={self.fall_angle_deg:g}: a bottle past the fall angle has "
                "fallen, so a threshold above it would let a fallen bottle count as safe")
        check = MODELS[self.model].check
        problem = check(self) if check is not None else None
        if problem:
            raise ValueError(problem)
        if self.scene_file is not None and self.scene not in ("paper", FILE_SCENE):
            raise ValueError(f"scene = {self.scene!r} and scene_file = "
                             f"{str(self.scene_file)!r}: give one of them (--scene or "
                             "--scene-file)")
        if self.scene_file is not None:  # the default scene gives way to the file's
            self.scene = FILE_SCENE
        if self.scene == FILE_SCENE and self.scene_file is None:
            raise ValueError('scene = "file" needs scene_file = PATH (--scene-file PATH)')
        problem = self._displacement_problem()
        if problem:
            raise ValueError(problem)
        if self.gp.action_inputs:
            raise ValueError("gp.action_inputs = true is for the open-loop experiments "
                             "(single, multi): a planner's candidate moves carry no "
                             "commanded push to give the models")
        problem = self._prior_problem()
        if problem:
            raise ValueError(problem)
        if self.gp.fit_hyperparameters:
            raise ValueError("gp.fit_hyperparameters = true is not supported in planning "
                             "episodes (the defaults are used); fit a logged episode offline "
                             "with: ocgp fit LOG --fit-hyperparameters")
        return self

    def _prior_problem(self) -> str | None:
        """What keeps ``prior.library`` from running (one line), or None."""
        if not self.prior.library:
            return None
        if self.model not in LIBRARY_MODELS or not PLANNERS[self.planner].uses_model:
            return (f"prior.library = true needs an object-centric model "
                    f"({', '.join(LIBRARY_MODELS)}) and a planner that uses it; got "
                    f"planner = {self.planner!r}, model = {self.model!r}")
        if self.gp.kind != "exact":
            return (f"prior.library = true needs gp.kind = \"exact\" (a bounded GP summarises "
                    f"its data); got gp.kind = {self.gp.kind!r}")
        if self.gp.outcome != "tip":
            return (f"prior.library = true learns the tip angle (gp.outcome = \"tip\"); got "
                    f"gp.outcome = {self.gp.outcome!r}")
        return None

    def _displacement_problem(self) -> str | None:
        """What keeps ``displacement_bound`` from running (one line), or None."""
        if self.displacement_bound is None:
            return None
        bound = f"displacement_bound = {self.displacement_bound:g}"
        if not PLANNERS[self.planner].uses_model:
            return None  # a planner without a model is only judged by the bound
        if not MODELS[self.model].outcomes:
            usable = ", ".join(n for n, k in MODELS.items() if k.outcomes)
            return (f"{bound} needs a model of each object's outcome ({usable}); got "
                    f"model = {self.model!r}")
        if self.gp.outcome != "tip+displacement":
            return (f"{bound} needs gp.outcome = \"tip+displacement\" (the planner limits the "
                    "displacement; the records, calibration and maps read the tip angle); got "
                    f"gp.outcome = {self.gp.outcome!r}")
        return None
