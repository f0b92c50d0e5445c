"""Configs of the open-loop experiments (paper Figs. 2 and 3): the two models' hyperparameters
and options (:class:`ModelConfig`, shared with the planning episodes) and the run's own
settings (:class:`OpenLoopConfig`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Literal, Self

import numpy as np
from pydantic import model_validator

from ocgp.geometry.shapes import Shape
from ocgp.gp import MAX_POINTS
from ocgp.io.config import config_class, setting
from ocgp.models import DEFAULT_GP, FullStateModel, GPDefaults, MultiObjectModel
from ocgp.models.actions import ACTION_DIM, DEFAULT_ACTION_SCALE
from ocgp.models.defaults import GPKind, KernelName
from ocgp.models.outcome_map import SYMMETRIC_FEATURES, outcome_names
from ocgp.world.perception import PerceptionConfig

__all__ = ["Features", "ModelConfig", "OpenLoopConfig", "OutcomeName"]

Features = Literal["xy", "xyz", "pose", "axisymmetric"]
OutcomeName = Literal["tip", "displacement", "tip+displacement"]
"""The values of ``gp.outcome`` (:data:`ocgp.geometry.outcomes.OUTCOME_NAMES`)."""


@config_class
class ModelConfig:
    """Hyperparameters and options of both models (object-centric and full-state).

    Every number has an upper bound, so that an absurd value is a one-line error naming its
    key rather than an overflow deep in a run: angle std below 90 deg (a bottle lies flat at
    90), lengths at most 1 m (more than the whole table, 0.9 m x 0.7 m), beta at most 10,
    counts at most 100,000 (init_samples 1,000: each is a GP point). The lengthscale and
    signal std bounds are the GP's own (lengthscale 1 mm to 1 m, signal std >= 0.01 rad).
    """

    lengthscale: float = setting(default=DEFAULT_GP.lengthscale, ge=0.001, le=1.0, unit="m",
                                 help="kernel lengthscale of every input dimension")
    signal_std_deg: float = setting(default=math.degrees(DEFAULT_GP.signal_std), ge=0.573,
                                    lt=90, unit="deg",
                                    help="prior standard deviation of an unseen tip angle")
    noise_std_deg: float = setting(default=math.degrees(DEFAULT_GP.noise_std), gt=0, lt=90,
                                   unit="deg", help="observation noise the GPs assume")
    beta: float = setting(default=2.0, ge=0, le=10,
                          help="upper-bound multiplier in the composition mu + beta * sigma "
                               "(planning episodes use safe.beta instead)")
    features: Features = setting(
        default="xy", help="object-centric feature map: xy | xyz | pose | axisymmetric")
    frame: Literal["rest", "pose"] = setting(
        default="rest",
        help="object frame: rest (tilt undone about the base pivot) or pose (paper literal)")
    interaction_radius: float | None = setting(
        default=0.10, gt=0, le=1.0, unit="m",
        help="beyond it an object is taken as unaffected (none: off)")
    boundary_spacing: float | None = setting(
        default=0.01, ge=0.002, le=0.1, unit="m",
        help="spacing of known-zero samples on the interaction circle (none: no such samples)")
    update_radius: float | None = setting(
        default=None, gt=0, le=1.0, unit="m",
        help="only objects this close to the end effector learn a new point (none: every "
             "object)")
    far_keep_every: int = setting(
        default=0, ge=0, le=100_000,
        help="farther objects still learn 1 in this many zero-angle samples")
    full_state_objects: Literal["xy", "xyz", "pose"] = setting(
        default="xy", help="object state in the full-state GP's input")
    init_samples: int = setting(default=30, ge=0, le=1000,
                                help="zero-angle samples in the empty region around the start")
    init_half_extent: tuple[float, float] = setting(
        default=(0.03, 0.08), gt=0, le=0.5, unit="m", help="half size (x, y) of that empty region")
    fit_hyperparameters: bool = setting(
        default=False, help="refit GP hyperparameters by maximum likelihood after the probe")
    kind: GPKind = setting(
        default=DEFAULT_GP.kind,
        help="exact (the paper's GP) | sparse (bounded cost: exact up to budget points, then "
             "a posterior on at most budget support points)")
    budget: int = setting(default=DEFAULT_GP.budget, ge=2, le=MAX_POINTS,
                          help="points of a sparse GP: exact up to this many, then support points")
    kernel: KernelName = setting(default=DEFAULT_GP.kernel,
                                 help="covariance function: rbf | matern32 | matern52")
    input_noise: bool = setting(
        default=False,
        help="turn the object poses' covariance into output noise through the GP mean's "
             "slope (NIGP), per observation and per query (docs/uncertainty.md)")
    angle_noise_deg: float = setting(
        default=0.0, ge=0, le=10, unit="deg",
        help="contact-regime noise: extra observation variance of angle_noise_deg * |angle| "
             "(deg^2), the angle the larger of the object's tilt before the step and the "
             "outcome (docs/uncertainty.md; 0: off)")
    outcome: OutcomeName = setting(
        default="tip",
        help="what the GPs learn per object and step: tip (the tip angle) | displacement "
             "(dx, dy, dyaw in the object's frame before the step) | tip+displacement (one "
             "GP of 4 outputs on one factor; docs/outcomes.md)")
    symmetry: bool = setting(
        default=False,
        help="reduce the object-centric input to the fundamental domain of each object's "
             "rotation symmetry (axial for a cylinder, C2 rectangle, C4 square, none for an "
             "L) and turn the displacement outputs with it (needs features xy or xyz)")
    displacement_std: float = setting(
        default=DEFAULT_GP.displacement_std, ge=1e-4, le=1.0, unit="m",
        help="prior std of an object's slide (dx, dy) over one step")
    turn_std_deg: float = setting(
        default=math.degrees(DEFAULT_GP.turn_std), ge=0.01, le=180.0, unit="deg",
        help="prior std of an object's turn (dyaw) over one step")

    action_inputs: bool = setting(
        default=False,
        help="add the commanded push direction to the GP inputs: in each object's frame for "
             "the object-centric model (turned with its symmetry reduction), in the world "
             "frame for the full-state one (docs/outcomes.md; open-loop experiments only)")
    action_scale: float = setting(
        default=DEFAULT_ACTION_SCALE, ge=0.001, le=1.0, unit="m",
        help="weight of the push direction in the input: a unit direction times this "
             "(against the lengthscale, as a position)")

    @model_validator(mode="after")
    def _actions_without_input_noise(self) -> Self:
        if self.action_inputs and self.input_noise:
            raise ValueError("action_inputs = true does not combine with input_noise = true "
                             "(the input-noise slope has no action part); turn one off")
        return self

    @model_validator(mode="after")
    def _symmetry_needs_planar_features(self) -> Self:
        if self.symmetry and self.features not in SYMMETRIC_FEATURES:
            raise ValueError(f"symmetry = true needs features xy or xyz (a planar position "
                             f"to reduce); got features = {self.features!r}")
        return self

    def build_object_centric(self, radii: np.ndarray, ee_height: float,
                             shapes: Sequence[Shape | None] | None = None) -> MultiObjectModel:
        """One object-centric GP per object, composed by the largest upper bound, with the
        known-zero samples on each interaction circle when a radius is set; ``shapes``: each
        object's shape (None: a bottle; None for all: every object a bottle)."""
        extra: dict[str, Any] = {}
        if self.outcome != "tip" or self.symmetry or (
                shapes is not None and any(s is not None for s in shapes)):
            extra = {"outcome": self.outcome, "shapes": shapes, "symmetry": self.symmetry}
        if self.action_inputs:
            extra.update(action_inputs=True, action_scale=self.action_scale)
        model = MultiObjectModel.build(
            len(radii), [float(r) for r in radii], self.gp_defaults(), features=self.features,
            frame=self.frame,
            interaction_radius=self.interaction_radius, beta=self.beta,
            update_radius=self.update_radius, far_keep_every=self.far_keep_every,
            input_noise=self.input_noise, angle_noise=self.angle_noise, **extra)
        if self.interaction_radius is not None and self.boundary_spacing is not None:
            model.initialise_boundary(ee_height, self.boundary_spacing)
        return model

    def build_full_state(self, n_objects: int) -> FullStateModel:
        """The full-state baseline on the robot's and every object's world state."""
        dims = {"xy": 2, "xyz": 3, "pose": 7}[self.full_state_objects]
        names = outcome_names(self.outcome, n_objects)
        actions: dict[str, Any] = {}
        if self.action_inputs:  # like for like: the world-frame push direction
            actions = {"action_inputs": True, "action_scale": self.action_scale}
        dim = 2 + n_objects * dims + (ACTION_DIM if self.action_inputs else 0)
        return FullStateModel(n_objects, self.gp_defaults().make_gp(dim, names),
                              object_state=self.full_state_objects,
                              input_noise=self.input_noise, angle_noise=self.angle_noise,
                              outcome=self.outcome, **actions)

    @property
    def angle_noise(self) -> float:
        """``angle_noise_deg`` in the models' unit: rad^2 of variance per rad of angle."""
        return math.radians(self.angle_noise_deg)

    def gp_defaults(self) -> GPDefaults:
        return GPDefaults(lengthscale=self.lengthscale,
                          signal_std=math.radians(self.signal_std_deg),
                          noise_std=math.radians(self.noise_std_deg),
                          kind=self.kind, budget=self.budget, kernel=self.kernel,
                          displacement_std=self.displacement_std,
                          turn_std=math.radians(self.turn_std_deg))


@config_class(aliases={"gp": "model"})
class OpenLoopConfig:
    """Options shared by ``ocgp experiment single`` and ``ocgp experiment multi``.

    ``gp`` is another name of the ``model`` section (``--set gp.kind=sparse``, a ``[gp]``
    table), as the planning and long experiments call theirs; ``config.toml`` says ``model``.

    Upper bounds as in :class:`ModelConfig`: seeds fit 32 bits, noise std below 90 deg,
    radii at most 1 m.
    """

    seed: int = setting(default=0, ge=0, le=2**32 - 1, help="seed of every random draw")
    relocate: bool = setting(
        default=True, help="move the objects by a random rigid motion between probe and re-probe")
    obs_noise_deg: float = setting(default=0.57, ge=0, lt=90, unit="deg",
                                   help="std of the simulated tip-angle sensor noise")
    step: float = setting(default=0.01, gt=0, le=0.02, unit="m",
                          help="spacing of the probe path's waypoints")
    near_radius: float = setting(default=0.12, gt=0, le=1.0, unit="m",
                                 help="probe points this close to an object are re-probed")
    moments: int = setting(default=4, ge=1, le=12,
                           help="moments of the probe shown in the map figure")
    grid_step: float = setting(default=0.01, ge=0.002, le=0.1, unit="m",
                               help="resolution of the map figures' end-effector grid")
    render: bool = setting(
        default=True, help="render MuJoCo frames at the moments (skipped with a note without GL)")
    model: ModelConfig = setting(default_factory=ModelConfig)
    perception: PerceptionConfig = setting(default_factory=PerceptionConfig)
