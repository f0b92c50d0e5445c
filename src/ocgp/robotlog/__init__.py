"""Own-robot data: a log of end-effector poses, object poses and measured attribute values.

A :class:`RobotLog` holds ``T`` time-stamped rows: the end-effector pose, one pose per object and
one measured value per object (the tipping angle, or any scalar interaction attribute). It reads
and writes CSV and NPZ (:func:`read_log`, :func:`write_log`; the format is in
``docs/robot_logs.md``), and rejects malformed logs with the row and column named, repairing only
what is unambiguous (non-unit quaternions are normalised, with a :class:`LogRepairWarning`).

Data convention: each row is a snapshot at time ``t[k]``: the end-effector pose, the object
poses and the values measured then. The models pair the end-effector pose at the end of a move
with the value it produced and the object poses *before* that move (what the robot saw when it
chose the move), so the training pairs are ``(ee_poses[k], object_poses[k - 1], values[k])`` for
``k >= 1`` (:meth:`RobotLog.pairs`). For logs whose rows already hold the pre-move object poses,
``same_row=True`` pairs each row with its own object poses instead; a log can say so itself
(its ``pairing``, ``# pairing: same-row`` in CSV).

Size: each object's GP holds at most :data:`ocgp.gp.online.MAX_POINTS` points.
:func:`check_fit_size` refuses a log that would give it more, from the row count alone, before
anything is allocated; :func:`peek_rows` gives that count without parsing the file.

One job per module:

* :mod:`~ocgp.robotlog.schema`: :class:`RobotLog`, its columns, checks and training pairs;
* :mod:`~ocgp.robotlog.files`: :func:`read_log` / :func:`write_log` by suffix, over
  :mod:`~ocgp.robotlog.csvlog` and :mod:`~ocgp.robotlog.npzlog`;
* :mod:`~ocgp.robotlog.size`: :func:`peek_rows`, :func:`check_fit_size`;
* :mod:`~ocgp.robotlog.fit`: :func:`fit_model`, :func:`fit_full_state`, :func:`observe_log`;
* :mod:`~ocgp.robotlog.modelfile`: model files with the log's metadata (:func:`save_model`,
  :func:`load_model_file`);
* :mod:`~ocgp.robotlog.scene`: a scene to ask a fitted model about, and its predictions there;
* :mod:`~ocgp.robotlog.units`: :func:`check_units`, :func:`convert_units` (degrees,
  millimetres);
* :mod:`~ocgp.robotlog.offset`: :func:`apply_object_offset`, the object frame's offset from
  the logged pose;
* :mod:`~ocgp.robotlog.export`: :func:`log_from_run`, a simulated run directory as a log;
* :mod:`~ocgp.robotlog.resample`, :mod:`~ocgp.robotlog.rosbag`: :func:`read_bag`, ROS bags
  onto one clock (``rosbags`` is imported only when a bag is read).

This layer sits beside :mod:`ocgp.planning`, above :mod:`ocgp.models`: it imports no
simulator, planner, figure or experiment.

Example::

    log = read_log("episode.csv")
    model = fit_model(log, interaction_radius=0.10)
    mean, var, source = model.predict(robot_poses, log.object_poses[-1])
"""

from __future__ import annotations

from ocgp.robotlog.export import log_from_run
from ocgp.robotlog.files import read_log, write_log
from ocgp.robotlog.fit import (
    DEFAULT_BOUNDARY_SPACING,
    DEFAULT_GP,
    DEFAULT_INTERACTION_RADIUS,
    DEFAULT_OBJECT_RADIUS,
    MIN_FIT_POINTS,
    fit_full_state,
    fit_model,
    object_radii_of,
    observe_log,
)
from ocgp.robotlog.modelfile import META, load_model_file, model_metadata, save_model
from ocgp.robotlog.offset import apply_object_offset
from ocgp.robotlog.rosbag import BagImport, read_bag
from ocgp.robotlog.scene import Scene, ScenePrediction, predict_scene
from ocgp.robotlog.schema import (
    DEFAULT_ATTRIBUTE,
    EE_COLUMNS,
    FORMAT_VERSION,
    PAIRINGS,
    POSE_SUFFIXES,
    RADIUS_SUFFIX,
    UNIT_TOLERANCE,
    ZERO_NORM,
    LogRepairWarning,
    RobotLog,
    log_columns,
)
from ocgp.robotlog.size import check_fit_size, peek_rows
from ocgp.robotlog.units import check_units, convert_units

__all__ = [
    "DEFAULT_ATTRIBUTE",
    "DEFAULT_BOUNDARY_SPACING",
    "DEFAULT_GP",
    "DEFAULT_INTERACTION_RADIUS",
    "DEFAULT_OBJECT_RADIUS",
    "EE_COLUMNS",
    "FORMAT_VERSION",
    "META",
    "MIN_FIT_POINTS",
    "PAIRINGS",
    "POSE_SUFFIXES",
    "RADIUS_SUFFIX",
    "UNIT_TOLERANCE",
    "ZERO_NORM",
    "BagImport",
    "LogRepairWarning",
    "RobotLog",
    "Scene",
    "ScenePrediction",
    "apply_object_offset",
    "check_fit_size",
    "check_units",
    "convert_units",
    "fit_full_state",
    "fit_model",
    "load_model_file",
    "log_columns",
    "log_from_run",
    "model_metadata",
    "object_radii_of",
    "observe_log",
    "peek_rows",
    "predict_scene",
    "read_bag",
    "read_log",
    "save_model",
    "write_log",
]
