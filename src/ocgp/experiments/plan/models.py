"""The registries of a planning episode's models (:data:`MODELS`) and planners
(:data:`PLANNERS`), the pairs a sweep runs (:func:`plan_pairs`), and the built-in entries: the
tipping model and the planner for each ``PlanConfig.model`` and ``PlanConfig.planner``.

A new model is one function that builds it and one :meth:`MODELS.register
<ocgp.experiments.registry.Registry.register>` of a :class:`ModelKind`; a new planner one
:class:`PlannerKind`. The CLI's ``--model``/``--planner`` choices, the config's validation, the
help text and the sweep's pairs read these registries.

Every model is given the same things, so that a comparison isolates what differs:

- the same observations: after each move, the end-effector pose, the object poses *before*
  the move and every object's observed tip angle (``model.observe``);
- the same GP hyperparameters (``gp.lengthscale``, ``gp.signal_std_deg``,
  ``gp.noise_std_deg``; no refit) and the same ``safe.beta`` (the planner's, also the
  composition's);
- for ``oc`` and ``oc_plain``, the same ``composition`` (``max_ucb``, the paper's, or
  ``nearest``);
- the same zero-angle samples around the start (``gp.init_samples`` in
  ``gp.init_half_extent``), drawn from the same generator.

What differs is the representation and whether the interaction prior is used:

=============  ====================  =========================  ===========================
``model``      representation        interaction prior          planner
=============  ====================  =========================  ===========================
``oc``         one GP per object on  gate at                    :class:`SafePlanner`
               the robot in that     ``gp.interaction_radius``; (``safe_oc``)
               object's rest frame,  zero samples on each
               max-UCB composition   circle (``boundary_spacing``)
``oc_plain``   as ``oc``             none (no gate, no circle   :class:`SafePlanner`
                                     samples)                   (``safe_oc_plain``)
``fs``         one GP on the robot's none                       :class:`FullStateSafePlanner`
               and every object's                               (``safe_full_state``)
               world x-y
``fs_gated``   as ``fs``             the same gate (beyond the  :class:`FullStateSafePlanner`
                                     radius of every object);   (``safe_fs_gated``)
                                     the circles' zero samples
                                     in world coordinates,
                                     refreshed every
                                     ``fs_boundary_refresh`` m
=============  ====================  =========================  ===========================

With the prior, the start's zero samples that lie beyond every interaction radius are not
added (the prior already says they are zero), for ``oc`` and ``fs_gated`` alike.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ocgp.experiments.registry import Registry
from ocgp.geometry import Shape, Workspace
from ocgp.geometry.outcomes import get_outcome
from ocgp.models import FullStateModel, MultiObjectModel, initial_robot_poses
from ocgp.models.composition import check_composition
from ocgp.models.full_state import GatedFullStateModel
from ocgp.planning import (
    Constraint,
    FullStateSafePlanner,
    GoalRegion,
    SafePlanner,
    StraightLinePlanner,
    displacement_constraint,
)

__all__ = ["MODELS", "PLANNERS", "PLANNER_NAMES", "ModelKind", "PlannerKind", "build_model",
           "build_planner", "build_safe_planner", "plan_constraint", "plan_pairs"]

Model = MultiObjectModel | FullStateModel


@dataclass(frozen=True)
class ModelKind:
    """A model of a planning episode (``PlanConfig.model``).

    Attributes:
        build: ``build(cfg, mc, radii (N,), ee_height, object_poses (N, 7)) -> model``, before
            the start's samples (:func:`build_model` adds them); ``mc`` is ``cfg.gp`` with the
            planner's ``beta``. A scene with other shapes than bottles also passes
            ``shapes=`` (each object's :class:`~ocgp.geometry.Shape`, None for a bottle).
        planner: ``planner(cfg, model, workspace, goal, ee_height) -> planner``: the safe
            planner on this model.
        help: its one line in ``--help``.
        reported: the planner name reported in ``metrics.json`` (``planner``).
        baseline: a fair baseline: a sweep runs its pairs after the model-free planners'.
        check: ``check(cfg) -> str | None``: a problem of the config for this model (one line).
        outcomes: it answers each object's outcome (``predict_outcome_each``,
            :class:`~ocgp.planning.base.OutcomeModel`), so a planner can keep a constraint
            other than the tip angle on it (``displacement_bound``).
    """

    build: Callable[..., Any]
    planner: Callable[..., Any]
    help: str
    reported: str
    baseline: bool = False
    check: Callable[[Any], str | None] | None = None
    outcomes: bool = False


@dataclass(frozen=True)
class PlannerKind:
    """A planner of a planning episode (``PlanConfig.planner``).

    Attributes:
        build: ``build(cfg, model, workspace, goal, ee_height) -> planner`` (``model`` None
            when it uses none).
        help: its one line in ``--help``.
        uses_model: whether it plans on a model (then every model is paired with it).
    """

    build: Callable[..., Any]
    help: str
    uses_model: bool


MODELS: Registry[ModelKind] = Registry("model")
"""Every model of a planning episode by name (``--model``, ``model =``), in sweep order."""
PLANNERS: Registry[PlannerKind] = Registry("planner")
"""Every planner of a planning episode by name (``--planner``, ``planner =``)."""


def plan_pairs() -> tuple[str, ...]:
    """The planner/model pairs of a sweep, from the registries: every model-using planner
    with each model that is no baseline, then the model-free planners, then the model-using
    planners with each baseline (``safe/oc, safe/fs, straight, safe/fs_gated, safe/oc_plain``
    for the built-ins)."""
    using = [p for p, k in PLANNERS.items() if k.uses_model]
    main = [f"{p}/{m}" for p in using for m, k in MODELS.items() if not k.baseline]
    free = [p for p, k in PLANNERS.items() if not k.uses_model]
    base = [f"{p}/{m}" for p in using for m, k in MODELS.items() if k.baseline]
    return (*main, *free, *base)


def build_model(cfg: Any, radii: np.ndarray, ee_height: float, start_xy: tuple[float, float],
                object_poses: np.ndarray, rng: np.random.Generator,
                shapes: Sequence[Shape | None] | None = None) -> Model:
    """The model ``cfg.model`` of a :class:`~ocgp.experiments.plan.episode.PlanConfig`, with its
    initial samples for the objects at ``object_poses (N, 7)``; ``shapes``: each object's
    shape (None for a bottle), which the object-centric models' rest frames use (a box tips
    about its own edge, not about a cylinder's rim)."""
    # The composition must pick, per query, the object with the largest bound the planner
    # checks, so it uses the planner's beta (gp.beta is the open-loop experiments').
    mc = replace(cfg.gp, beta=cfg.safe.beta)
    kind = MODELS.get(cfg.model)
    shaped = shapes is not None and any(shape is not None for shape in shapes)
    model: Model = (kind.build(cfg, mc, radii, ee_height, object_poses, shapes=list(shapes))
                    if shaped and shapes is not None
                    else kind.build(cfg, mc, radii, ee_height, object_poses))
    poses = initial_robot_poses(rng, start_xy, mc.init_half_extent, mc.init_samples, ee_height)
    model.initialise(poses, object_poses)
    return model


def plan_constraint(cfg: Any) -> Constraint | None:
    """What the safe planner of ``cfg`` keeps below a bound: None (the tip angle below
    ``safe.threshold_deg``, the planner's default) unless ``displacement_bound`` is set, then
    the planar distance each object may move in one step
    (:func:`~ocgp.planning.displacement_constraint`, on the ``dx, dy`` of ``gp.outcome``)."""
    if getattr(cfg, "displacement_bound", None) is None:
        return None
    return displacement_constraint(cfg.displacement_bound, cfg.safe,
                                   outcome=get_outcome(cfg.gp.outcome))


def build_planner(cfg: Any, model: Model | None, workspace: Workspace | tuple[float, ...],
                  goal: GoalRegion, ee_height: float) -> Any:
    """The planner ``cfg.planner`` (on ``model`` when it uses one)."""
    return PLANNERS.get(cfg.planner).build(cfg, model, workspace, goal, ee_height)


def build_safe_planner(cfg: Any, model: Model, workspace: Workspace | tuple[float, ...],
                       goal: GoalRegion, ee_height: float) -> SafePlanner:
    """The safe planner of ``cfg.model`` on ``model``, named by its :class:`ModelKind`."""
    planner: SafePlanner = MODELS.get(cfg.model).planner(cfg, model, workspace, goal,
                                                          ee_height)
    return planner


# ------------------------------------------------------------------ the built-in models
def _object_centric(plain: bool) -> Callable[..., Any]:
    def build(cfg: Any, mc: Any, radii: np.ndarray, ee_height: float,
              object_poses: np.ndarray,
              shapes: Sequence[Shape | None] | None = None) -> MultiObjectModel:
        oc: MultiObjectModel = (replace(mc, interaction_radius=None) if plain
                                else mc).build_object_centric(radii, ee_height, shapes)
        oc.composition = check_composition(cfg.composition)
        return oc
    return build


def _full_state(cfg: Any, mc: Any, radii: np.ndarray, ee_height: float,
                object_poses: np.ndarray, shapes: Any = None) -> FullStateModel:
    # world-frame states: the shapes are the scene's, not the model's inputs
    model: FullStateModel = mc.build_full_state(len(radii))
    return model


def _gated_full_state(cfg: Any, mc: Any, radii: np.ndarray, ee_height: float,
                      object_poses: np.ndarray, shapes: Any = None) -> GatedFullStateModel:
    plain = mc.build_full_state(len(radii))  # the same GP and state as ``fs``
    radius = mc.interaction_radius if mc.interaction_radius is not None else 0.10
    model = GatedFullStateModel(len(radii), plain.gp, object_state=plain.object_state,
                                interaction_radius=radius,
                                object_radii=[float(r) for r in radii],
                                boundary_refresh=cfg.fs_boundary_refresh,
                                input_noise=plain.input_noise, angle_noise=plain.angle_noise)
    if mc.boundary_spacing is not None:
        model.initialise_boundary(object_poses, ee_height, mc.boundary_spacing)
    return model


def _gate_needs_radius(cfg: Any) -> str | None:
    if cfg.gp.interaction_radius is None:
        return "model = \"fs_gated\" needs gp.interaction_radius (its gate); got none"
    return None


def _safe_on(name: str) -> Callable[..., SafePlanner]:
    def planner(cfg: Any, model: Model, workspace: Workspace | tuple[float, ...],
                goal: GoalRegion, ee_height: float) -> SafePlanner:
        return SafePlanner(model, workspace, goal, cfg.safe, ee_height=ee_height, name=name,
                           constraint=plan_constraint(cfg))
    return planner


def _full_state_safe_on(name: str) -> Callable[..., SafePlanner]:
    def planner(cfg: Any, model: Model, workspace: Workspace | tuple[float, ...],
                goal: GoalRegion, ee_height: float) -> SafePlanner:
        made = FullStateSafePlanner(model, workspace, goal, cfg.safe, ee_height=ee_height,
                                    constraint=plan_constraint(cfg))
        made.name = name
        return made
    return planner


MODELS.register("oc", ModelKind(
    _object_centric(plain=False), _safe_on("safe_oc"),
    "one object-centric GP per bottle, with the interaction prior (the paper's)", "safe_oc",
    outcomes=True))
MODELS.register("fs", ModelKind(
    _full_state, _full_state_safe_on("safe_full_state"),
    "the full-state GP baseline (robot and every object's x-y)", "safe_full_state"))
MODELS.register("fs_gated", ModelKind(
    _gated_full_state, _full_state_safe_on("safe_fs_gated"),
    "fs with oc's interaction prior (a fair baseline)", "safe_fs_gated", baseline=True,
    check=_gate_needs_radius))
MODELS.register("oc_plain", ModelKind(
    _object_centric(plain=True), _safe_on("safe_oc_plain"),
    "oc without the interaction prior (a fair baseline)", "safe_oc_plain", baseline=True,
    outcomes=True))


# ------------------------------------------------------------------ the built-in planners
def _safe(cfg: Any, model: Model | None, workspace: Workspace | tuple[float, ...],
          goal: GoalRegion, ee_height: float) -> SafePlanner:
    if model is None:
        raise ValueError("the safe planner needs a model")
    return build_safe_planner(cfg, model, workspace, goal, ee_height)


def _straight(cfg: Any, model: Model | None, workspace: Workspace | tuple[float, ...],
              goal: GoalRegion, ee_height: float) -> StraightLinePlanner:
    return StraightLinePlanner(workspace, goal, cfg.safe.step_size, ee_height=ee_height)


PLANNERS.register("safe", PlannerKind(
    _safe, "explore/exploit on the model: never where its bound may pass the threshold", True))
PLANNERS.register("straight", PlannerKind(
    _straight, "straight at the goal, ignoring the objects (a baseline)", False))

PLANNER_NAMES = {name: kind.reported for name, kind in MODELS.items()}
"""The planner name reported (``metrics.json`` ``planner``) for each built-in model (the
registry's :attr:`ModelKind.reported` is the live list)."""
