"""Tipping models: the object-centric GP per object, the full-state baseline, and their
composition, each in its own module.

- :mod:`~ocgp.models.defaults`: :class:`GPDefaults` and :data:`DEFAULT_GP`, the one source
  of the GP hyperparameters every model starts from.
- :mod:`~ocgp.models.object_centric`: :class:`ObjectCentricModel`, one object's GP on the
  robot pose in that object's frame (the paper's method).
- :mod:`~ocgp.models.full_state`: :class:`FullStateModel`, the paper's world-frame baseline, and
  :class:`GatedFullStateModel`, the same with the object-centric model's interaction prior.
- :mod:`~ocgp.models.composite`: :class:`MultiObjectModel` and :class:`CompositePrediction`,
  the composition by largest upper bound.
- :mod:`~ocgp.models.format` and :mod:`~ocgp.models.files`: model files (save, load,
  :data:`FORMAT_VERSION`).
- :mod:`~ocgp.models.inputs` and :mod:`~ocgp.models.initial`: shared input checks and the
  known-empty initial samples.
- :mod:`~ocgp.models.pose_noise`: object-pose covariances as input noise (the inputs'
  Jacobian in the pose error) and the contact-regime angle noise (``docs/uncertainty.md``).
- :mod:`~ocgp.models.outcome_map`: what a model's GP outputs are (``outcome``: the tip angle,
  the displacement, or both on one factor) and the symmetry reduction of inputs and outputs
  (``docs/outcomes.md``).

Models of several outputs also speak ``observe_step(robot_pose, before, after, tip_angles)``
and ``predict_outcome(robot_poses, object_pose(s)) -> (mean (m, k), var (m, k))``; their
``predict`` answers the tip output, so a planner sees them as a tipping model.

Every model speaks ``observe(robot_pose, object_poses, tip_angles, pose_cov=None)`` and
``predict(robot_poses, object_poses) -> (mean, var, ...)`` (with ``set_pose_covariance`` for
the query side's pose noise); models know the GP and geometry, nothing of the simulator or
planners.
"""

from ocgp.models.composite import CompositePrediction, MultiObjectModel
from ocgp.models.defaults import DEFAULT_GP, GPDefaults
from ocgp.models.files import Model, load_model, model_from_arrays, read_model_file
from ocgp.models.format import FORMAT_VERSION
from ocgp.models.full_state import FullStateModel, GatedFullStateModel
from ocgp.models.initial import initial_robot_poses
from ocgp.models.object_centric import ObjectCentricModel, boundary_count

__all__ = [
    "DEFAULT_GP",
    "FORMAT_VERSION",
    "CompositePrediction",
    "FullStateModel",
    "GatedFullStateModel",
    "GPDefaults",
    "Model",
    "MultiObjectModel",
    "ObjectCentricModel",
    "boundary_count",
    "initial_robot_poses",
    "load_model",
    "model_from_arrays",
    "read_model_file",
]
