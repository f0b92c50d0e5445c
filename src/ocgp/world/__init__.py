"""Worlds: what a learner pushes objects in, behind one interface (:mod:`ocgp.world.base`).

* :mod:`~ocgp.world.base`: :class:`World`, :class:`Observation` (what the robot perceives),
  :class:`Truth` (what only the evaluation may know), :class:`WorldDescription`.
* :mod:`~ocgp.world.sim_world`: :class:`SimWorld`, ocgp's MuJoCo tabletop.
* :mod:`~ocgp.world.replay`: :class:`ReplayWorld`, a recorded run or robot log played back.

Models and planners never import this layer: experiments hand them observations.
"""

from __future__ import annotations

from ocgp.world.base import Evaluation, Observation, Truth, World, WorldDescription

__all__ = ["Evaluation", "Observation", "Truth", "World", "WorldDescription"]
