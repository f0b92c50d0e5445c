"""Planners that read a tipping model through ``predict`` and return the next end-effector target.

:class:`SafePlanner` keeps to the model's safe set (upper bound below a threshold along every
moved segment), exploits a safe path to the goal when one exists and otherwise explores the
safe set's frontier; :class:`StraightLinePlanner` and :class:`FullStateSafePlanner` are the
baselines of the planning experiment. What a safe planner keeps below its bound is a
:class:`Constraint`: the tip angle (:func:`tip_constraint`, the default, from
``threshold_deg``) or how far an object moves in a step (:func:`displacement_constraint`).
``Workspace`` is :class:`ocgp.geometry.Workspace`, the one rectangle type of the package.
For the push-to-pose task (``docs/push.md``), :class:`PushMPC` (settings
:class:`PushMPCConfig`) plans pushes by the cross-entropy method through a displacement model
(:class:`PushModel`), under a :class:`PushTipConstraint` (the other objects' tip bound), and
:class:`ScriptedPusher` is its scripted baseline.
See ``docs/planning.md`` for the algorithm and the layout of this package.
"""

from __future__ import annotations

from ocgp.geometry import Workspace
from ocgp.planning.base import MODES, Decision, Planner, TippingModel
from ocgp.planning.baselines import FullStateSafePlanner, StraightLinePlanner
from ocgp.planning.config import SafePlannerConfig
from ocgp.planning.constraint import Constraint, displacement_constraint, tip_constraint
from ocgp.planning.grid import PlanningGrid
from ocgp.planning.push_mpc import PushDecision, PushModel, PushMPC, PushMPCConfig
from ocgp.planning.push_mpc import TipConstraint as PushTipConstraint
from ocgp.planning.push_scripted import ScriptedPusher
from ocgp.planning.query import GridMaps
from ocgp.planning.regions import DiscGoal, GoalRegion, HalfPlaneGoal
from ocgp.planning.safe import SafePlanner

__all__ = [
    "MODES",
    "Constraint",
    "Decision",
    "DiscGoal",
    "FullStateSafePlanner",
    "GoalRegion",
    "GridMaps",
    "HalfPlaneGoal",
    "Planner",
    "PlanningGrid",
    "PushDecision",
    "PushMPC",
    "PushMPCConfig",
    "PushModel",
    "PushTipConstraint",
    "SafePlanner",
    "SafePlannerConfig",
    "ScriptedPusher",
    "StraightLinePlanner",
    "TippingModel",
    "Workspace",
    "displacement_constraint",
    "tip_constraint",
]
