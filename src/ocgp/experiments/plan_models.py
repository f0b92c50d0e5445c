"""The tipping model and the planner of a planning episode, for each ``PlanConfig.model``.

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

from dataclasses import replace
from typing import Any

import numpy as np

from ocgp.geometry import Workspace
from ocgp.models import FullStateModel, MultiObjectModel, initial_robot_poses
from ocgp.models.composition import check_composition
from ocgp.models.full_state import GatedFullStateModel
from ocgp.planning import FullStateSafePlanner, GoalRegion, SafePlanner

__all__ = ["PLANNER_NAMES", "build_model", "build_safe_planner"]

PLANNER_NAMES = {"oc": "safe_oc", "oc_plain": "safe_oc_plain", "fs": "safe_full_state",
                 "fs_gated": "safe_fs_gated"}
"""The planner name reported (``metrics.json`` ``planner``) for each model."""

Model = MultiObjectModel | FullStateModel


def build_model(cfg: Any, radii: np.ndarray, ee_height: float, start_xy: tuple[float, float],
                object_poses: np.ndarray, rng: np.random.Generator) -> Model:
    """The model ``cfg.model`` of a :class:`~ocgp.experiments.planning.PlanConfig`, with its
    initial samples for the objects at ``object_poses (N, 7)``."""
    # The composition must pick, per query, the object with the largest bound the planner
    # checks, so it uses the planner's beta (gp.beta is the open-loop experiments').
    mc = replace(cfg.gp, beta=cfg.safe.beta)
    n = len(radii)
    model: Model
    if cfg.model in ("oc", "oc_plain"):
        plain = cfg.model == "oc_plain"
        oc = (replace(mc, interaction_radius=None) if plain else mc).build_object_centric(
            radii, ee_height)
        oc.composition = check_composition(cfg.composition)
        model = oc
    elif cfg.model == "fs":
        model = mc.build_full_state(n)
    else:
        model = _gated_full_state(cfg, mc, radii, ee_height, object_poses)
    poses = initial_robot_poses(rng, start_xy, mc.init_half_extent, mc.init_samples, ee_height)
    model.initialise(poses, object_poses)
    return model


def _gated_full_state(cfg: Any, mc: Any, radii: np.ndarray, ee_height: float,
                      object_poses: np.ndarray) -> GatedFullStateModel:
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


def build_safe_planner(cfg: Any, model: Model, workspace: Workspace | tuple[float, ...],
                       goal: GoalRegion,
                       ee_height: float) -> SafePlanner:
    """The safe planner of ``cfg.model`` on ``model``, named by :data:`PLANNER_NAMES`."""
    planner: SafePlanner
    if cfg.model in ("oc", "oc_plain"):
        planner = SafePlanner(model, workspace, goal, cfg.safe, ee_height=ee_height,
                              name=PLANNER_NAMES[cfg.model])
    else:
        planner = FullStateSafePlanner(model, workspace, goal, cfg.safe, ee_height=ee_height)
        planner.name = PLANNER_NAMES[cfg.model]
    return planner
