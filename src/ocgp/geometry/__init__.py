"""Geometry of the object-centric representation: poses and frame transforms
(:mod:`ocgp.geometry.poses`), the table's rectangle (:mod:`ocgp.geometry.workspace`), object
shapes (:mod:`ocgp.geometry.shapes`) with their symmetry (:mod:`ocgp.geometry.symmetry`), mass
properties (:mod:`ocgp.geometry.inertia`) and rest frames (:mod:`ocgp.geometry.pivots`), and
what a model learns per object and step (:mod:`ocgp.geometry.outcomes`: tip, displacement).

This layer sits just above :mod:`ocgp.errors` and :mod:`ocgp.io`; the simulator and the
planners both build on it, and neither knows the other.
"""

from __future__ import annotations

from ocgp.geometry.inertia import MassProperties
from ocgp.geometry.outcomes import (
    OUTCOME_NAMES,
    Outcome,
    displacement,
    get_outcome,
    planar_yaw,
)
from ocgp.geometry.pivots import shape_rest_pose
from ocgp.geometry.poses import (
    FEATURE_DIMS,
    check_pose,
    feature_dim,
    features,
    from_object_frame,
    pose_from_xy_yaw,
    rest_pose,
    tip_angle,
    to_object_frame,
    yaw_of,
)
from ocgp.geometry.shape_io import shape_from_dict, shape_to_dict
from ocgp.geometry.shapes import SHAPE_KINDS, Box, Compound, Cylinder, Part, Shape
from ocgp.geometry.symmetry import SYMMETRY_KINDS, Symmetry, wrap_angle
from ocgp.geometry.workspace import Workspace, check_xy

__all__ = [
    "FEATURE_DIMS",
    "OUTCOME_NAMES",
    "Outcome",
    "Workspace",
    "check_pose",
    "check_xy",
    "displacement",
    "feature_dim",
    "features",
    "from_object_frame",
    "get_outcome",
    "planar_yaw",
    "pose_from_xy_yaw",
    "rest_pose",
    "tip_angle",
    "to_object_frame",
    "yaw_of",
    "Box",
    "Compound",
    "Cylinder",
    "MassProperties",
    "Part",
    "SHAPE_KINDS",
    "SYMMETRY_KINDS",
    "Shape",
    "Symmetry",
    "shape_from_dict",
    "shape_rest_pose",
    "shape_to_dict",
    "wrap_angle",
]
