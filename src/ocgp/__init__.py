"""ocgp: interactive online learning of robot-object interactions with object-centric GPs.

The public API: geometry of the object-centric representation (:mod:`ocgp.geometry`), the
exact online GP (:mod:`ocgp.gp`), and, in subpackages, the models, the MuJoCo tabletop
(:mod:`ocgp.sim`), planners (:mod:`ocgp.planning`) and experiments.
"""

from __future__ import annotations

from ocgp.errors import (
    ConfigError,
    InvalidInputError,
    InvalidPoseError,
    LogFormatError,
    NumericalError,
    OcgpError,
    RenderUnavailableError,
    SimulationError,
)
from ocgp.geometry import (
    check_pose,
    feature_dim,
    features,
    from_object_frame,
    pose_from_xy_yaw,
    tip_angle,
    to_object_frame,
)
from ocgp.gp import RBF, ConstantMean, NumericalWarning, OnlineGP
from ocgp.models import (
    CompositePrediction,
    FullStateModel,
    GPDefaults,
    MultiObjectModel,
    ObjectCentricModel,
    load_model,
)

__version__ = "0.1.0"

__all__ = [
    "RBF",
    "CompositePrediction",
    "ConfigError",
    "ConstantMean",
    "FullStateModel",
    "GPDefaults",
    "MultiObjectModel",
    "ObjectCentricModel",
    "load_model",
    "InvalidInputError",
    "InvalidPoseError",
    "LogFormatError",
    "NumericalError",
    "NumericalWarning",
    "OcgpError",
    "OnlineGP",
    "RenderUnavailableError",
    "SimulationError",
    "__version__",
    "check_pose",
    "feature_dim",
    "features",
    "from_object_frame",
    "pose_from_xy_yaw",
    "tip_angle",
    "to_object_frame",
]
