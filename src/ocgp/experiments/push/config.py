"""The configuration of one push-to-pose episode (``ocgp experiment push``): :class:`PushConfig`
with its task section ``push.*`` (:class:`PushTaskConfig`) and the planner's ``mpc.*``
(:class:`~ocgp.planning.push_mpc.PushMPCConfig`)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal, Self

from pydantic import model_validator

from ocgp.io.config import config_class, setting
from ocgp.planning.push_mpc import PushMPCConfig
from ocgp.world.external.options import ExternalOptions

__all__ = ["PUSH_MODELS", "PUSH_OBJECTS", "PUSH_WORLDS", "PushConfig", "PushTaskConfig"]

PushObject = Literal["box", "lshape", "bottle"]
PushModelName = Literal["oc", "fs", "analytic", "scripted"]
PushScene = Literal["none", "bottles", "file"]
PUSH_OBJECTS: tuple[str, ...] = ("box", "lshape", "bottle")
PUSH_MODELS: tuple[str, ...] = ("oc", "fs", "analytic", "scripted")
PushWorld = Literal["table", "metaworld-push", "fetch-push", "fetch-tallbox"]
PUSH_WORLDS: tuple[str, ...] = ("table", "metaworld-push", "fetch-push", "fetch-tallbox")


@config_class
class PushTaskConfig:
    """The task: the goal, its tolerances, the budget and the strokes (``push.*``)."""

    goal_tol_m: float = setting(default=0.02, gt=0, le=0.2, unit="m",
                                help="success: the object's position within this of the goal")
    goal_tol_deg: float = setting(default=10.0, gt=0, le=180, unit="deg",
                                  help="success: its yaw within this of the goal's")
    max_pushes: int = setting(default=40, ge=1, le=1000, help="the budget of pushes")
    goal_distance_m: tuple[float, float] = setting(
        default=(0.10, 0.20), gt=0, le=0.5, unit="m",
        help="the goal's distance from the start, drawn uniformly in this range")
    goal_turn_deg: float = setting(default=45.0, ge=0, le=180, unit="deg",
                                   help="the goal's yaw from the start's, drawn in +/- this")
    standoff_m: float = setting(default=0.02, gt=0, le=0.1, unit="m",
                                help="a stroke starts this far before contact")
    threshold_deg: float = setting(default=10.0, gt=0, lt=30, unit="deg",
                                   help="no object's true tip angle may exceed it")
    retreat_margin_deg: float = setting(
        default=3.0, ge=0, lt=30, unit="deg",
        help="a stroke stops when an observed tip angle exceeds threshold - this")
    beta: float = setting(default=2.0, ge=0, le=10,
                          help="the tip bound's mu + beta * sigma (bottles)")
    bottles: int = setting(default=4, ge=1, le=12, help="scene bottles: how many bottles")
    max_steps: int = setting(default=4000, ge=10, le=100000,
                             help="a cap on world steps (moves of the end effector)")
    symmetry: bool = setting(
        default=False,
        help="oc: reduce pushes by the shape's rotation group (half turns of a box, every "
             "turn of a bottle)")
    per_depth: bool = setting(
        default=True,
        help="oc, fs: learn the displacement per unit of stroke depth (quasi-static: a short "
             "push moves the object in proportion to the pusher's travel past contact)")
    fit_after: int = setting(
        default=5, ge=0, le=1000,
        help="oc, fs: fit the push GP's hyperparameters (ARD, MAP) after every push once it "
             "has seen this many (0: fixed)")
    mean_gain: float = setting(
        default=0.0, ge=0, le=2,
        help="oc, fs: the push GP's prior mean: a push moves the object this fraction of its "
             "depth along its direction (0: zero mean; the GP still learns from the "
             "episode's pushes alone)")
    analytic_friction_scale: float = setting(
        default=1.0, gt=0, le=10,
        help="analytic: the factor on the nominal pusher friction (0.5, 1.5: wrong by 50 %)")
    analytic_pressure_scale: float = setting(
        default=1.0, gt=0, le=10,
        help="analytic: the factor on the uniform pressure's mean radius")


@config_class
class PushConfig:
    """``ocgp experiment push``: push one object to a goal pose."""

    object: PushObject = setting(default="box",
                                 help="the object to move: box, lshape or bottle (slides)")
    model: PushModelName = setting(
        default="oc",
        help="oc (object-centric GP) | fs (full-state GP) | analytic (pusher-slider) | "
             "scripted (through the centre towards the goal)")
    scene: PushScene = setting(
        default="none",
        help="none, bottles (tipping bottles around it, push.bottles) or file (the scene of "
             "scene_file)")
    scene_file: Path | None = setting(
        default=None,
        help="a scene file (TOML, docs/scenes.md) whose [push] table names the object to move "
             "and its goal; its other objects stand around it; setting it sets scene = "
             "\"file\"; a relative path in a config file is taken from its folder")
    world: PushWorld = setting(
        default="table",
        help="table (ocgp's own) | metaworld-push | fetch-push | fetch-tallbox (another "
             "package's environment, its object and goal, run from .venv-external; "
             "docs/external.md)")
    seed: int = setting(default=0, ge=0, le=2**32 - 1,
                        help="seed of the object, goal, scene and sampler")
    vary_object: bool = setting(default=True,
                                help="draw the object's mass and friction per seed (+/-15 %)")
    figures: bool = setting(default=True, help="write the figures and report.html")
    push: PushTaskConfig = setting(default_factory=PushTaskConfig)
    mpc: PushMPCConfig = setting(default_factory=PushMPCConfig)
    external: ExternalOptions = setting(default_factory=ExternalOptions)

    @model_validator(mode="after")
    def _check_fields_together(self) -> Self:
        if self.push.retreat_margin_deg >= self.push.threshold_deg:
            raise ValueError(f"push.retreat_margin_deg={self.push.retreat_margin_deg:g} must "
                             f"be below push.threshold_deg={self.push.threshold_deg:g}")
        lo, hi = self.push.goal_distance_m
        if lo > hi:
            raise ValueError(f"push.goal_distance_m=({lo:g}, {hi:g}): the first must not "
                             "exceed the second")
        if self.scene_file is not None and self.scene == "bottles":
            raise ValueError(f"scene = 'bottles' and scene_file = {str(self.scene_file)!r}: "
                             "give one of them (--scene or --scene-file)")
        if self.scene_file is not None:  # the default scene gives way to the file's
            self.scene = "file"
        if self.scene == "file" and self.scene_file is None:
            raise ValueError('scene = "file" needs scene_file = PATH (--scene-file PATH)')
        if self.world != "table" and (self.scene != "none" or self.model == "analytic"):
            raise ValueError(f"world={self.world!r} brings its own object and goal: scene must "
                             f"be 'none' (got {self.scene!r}) and model oc, fs or scripted "
                             f"(got {self.model!r})")
        self.external.check_world(self.world)
        if self.mpc.depth_min_m > self.mpc.depth_max_m:
            raise ValueError(f"mpc.depth_min_m={self.mpc.depth_min_m:g} exceeds "
                             f"mpc.depth_max_m={self.mpc.depth_max_m:g}")
        return self
