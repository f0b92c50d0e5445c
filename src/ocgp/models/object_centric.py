"""One object's tipping model: its GP on the robot pose in the object's own frame (the
paper's object-centric representation).

Data convention (quasi-static, paper Sec. IV): an observation pairs the end-effector pose at the
end of a move with the tip angle it produced, and the object's pose *before* that move (the
frame the move was made in). Predictions ask "if the end effector goes to x, given the object's
current pose, what angle results?", so both sides use the same frame.

Object-centric frame: by default the object's *rest frame* (:func:`ocgp.geometry.rest_pose`):
its pose with any tilt undone about the base pivot. The paper's literal choice, the object's
full current pose, is ``frame="pose"``; for a bottle held tipped it maps every angle to the same
contact point on the bottle's side, so the rest frame is what keeps the input a function.

Interaction radius: when set, the object is taken as unaffected by the robot beyond that
distance of its axis (the paper's assumption that the robot, not other objects, causes what is
measured): points beyond it are not learnt, and predictions there are angle 0 with zero
variance. ``interaction_radius=None`` keeps the paper's plain behaviour.

Uncertain object poses (``input_noise``, :mod:`ocgp.models.pose_noise`): the object pose
comes from a tracker with a covariance ``pose_cov``; with ``input_noise`` on, an observation
made with it gets the extra noise ``g^T J pose_cov J^T g`` (``g`` the GP mean's slope before
it learns the point, ``J`` the input's Jacobian in the pose error), and predictions made after
:meth:`ObjectCentricModel.set_pose_covariance` add the same term at each query. With
``angle_noise`` > 0 every learnt observation's noise grows with the regime angle
(:func:`~ocgp.models.pose_noise.angle_noise_variance`). Both off: the paper's model, unchanged.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import (
    FEATURE_DIMS,
    check_pose,
    feature_dim,
    features,
    to_object_frame,
)
from ocgp.geometry.outcomes import OUTCOME_NAMES, TIP, Outcome
from ocgp.geometry.pivots import shape_rest_pose_checked
from ocgp.geometry.poses import position_features, position_in_frame, rest_pose_checked
from ocgp.geometry.shape_io import shape_from_dict, shape_to_dict
from ocgp.geometry.shapes import Shape
from ocgp.gp import FitResult, HyperPrior, OnlineGP
from ocgp.gp import online as gp_online
from ocgp.io.npz import write_npz
from ocgp.models.actions import (
    ACTION_DIM,
    DEFAULT_ACTION_SCALE,
    action_directions,
    directions_in_frame,
    radial_directions,
)
from ocgp.models.defaults import DEFAULT_GP
from ocgp.models.format import FORMAT_VERSION, OUTCOME_FORMAT_VERSION, model_record, part
from ocgp.models.inputs import check_at_least, robot_batch
from ocgp.models.outcome_map import OutcomeMap
from ocgp.models.pose_noise import (
    angle_noise_variance,
    check_noise_settings,
    check_pose_cov,
    input_covariance,
    input_jacobian,
)

__all__ = ["Frame", "ObjectCentricModel", "boundary_count", "prepare_frames"]

Float = NDArray[np.float64]
Int = NDArray[np.intp]
Frame = Literal["rest", "pose"]


def boundary_count(interaction_radius: float, spacing: float) -> int:
    """How many known-zero samples :meth:`ObjectCentricModel.initialise_boundary` puts on an
    interaction circle of this radius (m) at this spacing (m): at least 8."""
    return max(8, int(np.ceil(2 * np.pi * interaction_radius / spacing)))


def prepare_frames(models: Sequence[ObjectCentricModel], poses: Float) -> None:
    """Work out the rest frames of several objects' checked poses ``(N, 7)`` in one batch and
    leave each in its model's single-pose cache, so that :meth:`ObjectCentricModel.frame_of`
    finds it: the composite asks for every object's frame at every query, and one batch of
    array operations costs what one object's did."""
    todo = [i for i, m in enumerate(models)
            if m.frame == "rest" and m._frame_cache_key(poses[i]) != m._frame_key]
    for i in [i for i in todo if models[i].shape is not None]:  # each shape its own pivot
        models[i].frame_of(poses[i])
    todo = [i for i in todo if models[i].shape is None]
    if not todo:
        return
    frames = rest_pose_checked(poses[todo], [models[i].object_radius for i in todo],
                               [models[i].base_offset for i in todo])
    for k, i in enumerate(todo):
        model = models[i]
        model._frame_key, model._frame_value = model._frame_cache_key(poses[i]), frames[k]


class ObjectCentricModel:
    """One object's GP on the robot pose expressed in that object's frame (the paper's method).

    Args:
        gp: the GP to learn into; a fresh one with :data:`DEFAULT_GP` when None.
        features: the feature map of :func:`ocgp.geometry.features`.
        frame: ``"rest"`` (tilt undone about the base pivot) or ``"pose"`` (the paper's
            literal current pose).
        object_radius: base radius (m), for the rest frame's pivot.
        base_offset: body origin height above its base along its axis (m).
        interaction_radius: beyond this horizontal distance from the object's axis (m) the
            object is taken as unaffected; None for no radius.
        input_noise: turn the object pose's covariance (``observe(..., pose_cov=...)``,
            :meth:`set_pose_covariance`) into output noise (NIGP); off: it is ignored.
        angle_noise: rad^2 of extra observation variance per rad of regime angle (0: off;
            :func:`~ocgp.models.pose_noise.angle_noise_variance`).
        outcome: what the GP learns (:mod:`ocgp.geometry.outcomes`): ``"tip"`` (one output,
            as always), ``"displacement"`` or ``"tip+displacement"`` (one GP of ``k``
            outputs sharing one factor; targets ``(k,)`` per observation,
            :meth:`observe_step` computes them from the poses before and after a step).
        shape: the object's shape (:mod:`ocgp.geometry.shapes`); None is the bottle cylinder
            of ``object_radius``. A shape's rest frame turns about its own pivot
            (:func:`~ocgp.geometry.pivots.shape_rest_pose`); the frame keeps the object's yaw,
            so the robot's position in it is the yaw-dependent one a box responds to.
        symmetry: reduce the input to the fundamental domain of the shape's rotation group
            and turn the displacement outputs with it (:mod:`ocgp.models.outcome_map`).
        action_inputs: the input also holds the commanded push direction in the object's
            frame, times ``action_scale`` (m) (:mod:`ocgp.models.actions`); every
            ``observe`` and ``predict`` then takes ``actions``, the commanded moves ``(m, 2)``
            (world x-y). Not with ``input_noise``.
    """

    def __init__(
        self,
        gp: OnlineGP | None = None,
        features: str = "xy",
        frame: Frame = "rest",
        object_radius: float = 0.04,
        base_offset: float = 0.0,
        interaction_radius: float | None = None,
        input_noise: bool = False,
        angle_noise: float = 0.0,
        *,
        outcome: Outcome | str = TIP,
        shape: Shape | None = None,
        symmetry: bool = False,
        action_inputs: bool = False,
        action_scale: float = DEFAULT_ACTION_SCALE,
    ) -> None:
        if not isinstance(action_inputs, bool):
            raise InvalidInputError(
                f"action_inputs must be true or false; got {action_inputs!r}")
        check_at_least(action_scale, "action_scale", 0.0, "m", strict=True)
        if action_inputs and input_noise:
            raise InvalidInputError("action_inputs = true does not combine with input_noise = "
                                    "true (the input-noise slope has no action part); turn one "
                                    "off")
        self.action_inputs = action_inputs
        self.action_scale = float(action_scale)
        dim = feature_dim(features) + (ACTION_DIM if action_inputs else 0)
        if frame not in ("rest", "pose"):
            raise InvalidInputError(f"frame must be 'rest' or 'pose'; got {frame!r}")
        check_at_least(object_radius, "object_radius", 0.0, "m", strict=True)
        check_at_least(base_offset, "base_offset", -math.inf, "m")
        if interaction_radius is not None:
            check_at_least(interaction_radius, "interaction_radius", 0.0, "m or None",
                           strict=True)
        if shape is not None and not isinstance(shape, Shape):
            raise InvalidInputError(f"shape must be a Cylinder, Box or Compound or None; got "
                                    f"{type(shape).__name__}")
        self.outputs = OutcomeMap(outcome, features, shape, symmetry, action_inputs)
        self.shape = shape
        self.gp = (DEFAULT_GP.make_gp(dim, self.outputs.names) if gp is None else gp)
        if self.gp.input_dim not in (None, dim):
            raise InvalidInputError(
                f"gp has input_dim={self.gp.input_dim} but features={features!r}"
                f"{' with action inputs' if action_inputs else ''} gives {dim}"
            )
        if self.gp.n_outputs != self.outputs.k:
            raise InvalidInputError(
                f"gp has n_outputs={self.gp.n_outputs} but outcome "
                f"{self.outputs.outcome.name!r} has {self.outputs.k}")
        self.features = features
        self.frame = frame
        self.object_radius = float(object_radius)
        self.base_offset = float(base_offset)
        self.interaction_radius = None if interaction_radius is None else float(interaction_radius)
        self.input_noise, self.angle_noise = check_noise_settings(input_noise, angle_noise)
        self.pose_cov: Float | None = None
        self.n_skipped = 0
        self.n_observed = 0
        self._frame_key: tuple[bytes, str, float, float] | None = None
        self._frame_value: Float = np.zeros(7)
        self._version = 0

    @property
    def noise_variance(self) -> float:
        """Observation noise variance of the GP (rad^2)."""
        return self.gp.noise_variance

    @property
    def outcome(self) -> Outcome:
        """What this model learns (its ``k`` outputs' names, units and frames)."""
        return self.outputs.outcome

    @property
    def output_noise_variance(self) -> Float:
        """Each output's observation noise variance ``(k,)`` (its own units squared)."""
        return self.gp.output_noise_variance

    def _rest(self, poses: Float) -> Float:
        """The rest frames of checked poses ``(..., 7)``: about the cylinder's rim pivot, or
        the shape's own (:func:`~ocgp.geometry.pivots.shape_rest_pose`)."""
        if self.shape is not None:
            return shape_rest_pose_checked(poses, self.shape, self.base_offset)
        n = poses.reshape(-1, 7).shape[0]
        if poses.ndim == 1:
            return rest_pose_checked(poses, self.object_radius, self.base_offset)
        return rest_pose_checked(poses, np.full(n, self.object_radius),
                                 np.full(n, self.base_offset))

    def object_frame(self, object_pose: ArrayLike) -> Float:
        """The frame (``(..., 7)`` pose) the robot is expressed in for ``object_pose``.

        The last single-pose answer is cached: a planner asks about the same object pose many
        times per decision.
        """
        return self.frame_of(check_pose(object_pose, "object_pose")).copy()

    def frame_of(self, pose: Float) -> Float:
        """:meth:`object_frame` of a pose already checked by :func:`~ocgp.geometry.check_pose`
        (``(7,)`` or ``(m, 7)``); the returned single-pose frame must not be modified."""
        key = None
        if pose.ndim == 1:
            key = self._frame_cache_key(pose)
            if key == self._frame_key:
                return self._frame_value
        if self.frame == "rest":
            frame = (rest_pose_checked(pose, self.object_radius, self.base_offset)
                     if self.shape is None else self._rest(pose))
        else:
            frame = pose
        if key is not None:
            self._frame_key, self._frame_value = key, frame.copy()
        return frame

    def _frame_cache_key(self, pose: Float) -> tuple[bytes, str, float, float]:
        return (pose.tobytes(), self.frame, self.object_radius, self.base_offset)

    def data_key(self) -> tuple[object, ...]:
        """What this model's predictions depend on besides the object's pose: its GP (which
        one, how many points it has learnt, hyperparameters, prior mean) and a count of this
        model's own updates. Equal keys mean equal predictions for an equal frame; the
        planning-grid cache (:mod:`ocgp.models.grid_cache`) compares them. Changing the GP's
        data in place behind the model's back, keeping its count, is not seen."""
        gp = self.gp
        key = (id(gp), gp.n, gp.kernel.theta.tobytes(), float(gp.noise_variance),
               id(gp.prior_mean), self._version)
        if self.queries_noisy:  # the query-side input noise changes every answer
            assert self.pose_cov is not None
            return (*key, self.pose_cov.tobytes())
        return key

    def touch(self) -> None:
        """Note that the GP was changed from outside the model (a library prior installed or
        dropped, :mod:`ocgp.models.library_prior`), so that :meth:`data_key` changes and
        cached answers are recomputed."""
        self._version += 1

    @property
    def queries_noisy(self) -> bool:
        """Whether predictions add the input-noise term (``input_noise`` on and a pose
        covariance set by :meth:`set_pose_covariance`)."""
        return self.input_noise and self.pose_cov is not None

    def set_pose_covariance(self, pose_cov: ArrayLike | None) -> None:
        """The covariance ``(6, 6)`` of the object's current pose estimate (world-frame
        ``[dx, dy, dz, rx, ry, rz]``, m and rad), or None: predictions from now on add its
        input-noise term (only with ``input_noise`` on; else it is kept and ignored)."""
        self.pose_cov = None if pose_cov is None else check_pose_cov(pose_cov, 1)[0]

    def inputs_at(self, robots: Float, object_pose: Float) -> Float:
        """The GP inputs ``(m, d)`` of checked robot poses ``(m, 7)`` for a checked object
        pose ``(7,)``, with no interaction radius and no cache: the map
        :meth:`input_jacobian` differentiates (the same values as :meth:`query_inputs`)."""
        frame = (rest_pose_checked(object_pose, self.object_radius, self.base_offset)
                 if self.frame == "rest" and self.shape is None
                 else self._rest(object_pose) if self.frame == "rest" else object_pose)
        return self.outputs.reduce(features(to_object_frame(robots, frame, checked=True),
                                            self.features, checked=True))[0]

    def input_jacobian(self, robots: Float, object_pose: Float) -> Float:
        """``d inputs / d e (m, d, 6)``: how the GP inputs of robot poses ``(m, 7)`` move with
        the object pose's world-frame error ``e = [dx, dy, dz, rx, ry, rz]`` (central
        differences of :meth:`inputs_at`; :mod:`ocgp.models.pose_noise`)."""
        return input_jacobian(lambda poses: self.inputs_at_many(robots, poses), object_pose,
                              batched=True)

    def inputs_at_many(self, robots: Float, object_poses: Float) -> Float:
        """:meth:`inputs_at` for ``k`` object poses at once: ``(k, m, d)``."""
        frames = self._rest(object_poses) if self.frame == "rest" else object_poses
        local = to_object_frame(robots[None, :, :], frames[:, None, :], checked=True)
        out = features(local, self.features, checked=True)
        if not self.outputs.active:
            return out
        return self.outputs.reduce(out.reshape(-1, out.shape[-1]))[0].reshape(out.shape)

    def input_cov(self, robots: Float, object_pose: Float, pose_cov: Float) -> Float:
        """The GP inputs' covariance ``(m, d, d)`` for a pose covariance ``(6, 6)``."""
        return input_covariance(self.input_jacobian(robots, object_pose), pose_cov)

    def observation_variance(self, means: ArrayLike, object_pose: ArrayLike) -> Float:
        """The noise variance ``(m,)`` (rad^2) an observation of predicted mean ``means (m,)``
        at this object pose would carry: the GP's noise plus the angle noise (regime angle:
        the larger of the pose's tilt and ``|means|``). What a prequential score adds to the
        latent variance."""
        mu = np.atleast_1d(np.asarray(means, dtype=np.float64))
        base = np.full(mu.shape, self.noise_variance)
        if self.angle_noise == 0.0:
            return base
        pose = check_pose(object_pose, "object_pose")
        return base + angle_noise_variance(self.angle_noise, pose, mu)

    def local_poses(self, robot_poses: ArrayLike, object_pose: ArrayLike) -> Float:
        """Robot poses ``(m, 7)`` in the object's frame (object pose broadcast or ``(m, 7)``)."""
        frame = self.frame_of(check_pose(object_pose, "object_pose"))
        return to_object_frame(robot_batch(robot_poses), frame, checked=True)

    def _in_range(self, local: Float) -> NDArray[np.bool_]:
        if self.interaction_radius is None:
            return np.ones(local.shape[0], dtype=bool)
        return np.hypot(local[:, 0], local[:, 1]) <= self.interaction_radius

    def observe(self, robot_pose: ArrayLike, object_pose: ArrayLike, y: ArrayLike,
                pose_cov: ArrayLike | None = None, *, actions: ArrayLike | None = None) -> bool:
        """Learn that the robot at ``robot_pose`` made this object tip by ``y`` (rad; for an
        outcome of ``k > 1`` outputs, ``y (k,)`` in their units, in the object's frame);
        ``object_pose`` is the (estimated) pose before the move and ``pose_cov (6, 6)`` its
        covariance (used with ``input_noise``); ``actions (2,)`` the step's commanded move
        (world x-y, m; needed with ``action_inputs``).

        Returns whether the point was added (False beyond the interaction radius).
        """
        return bool(self.observe_many(robot_pose, object_pose, y, pose_cov, actions=actions)[0])

    def observe_step(self, robot_pose: ArrayLike, before: ArrayLike, after: ArrayLike,
                     tip_angle: float | None = None, pose_cov: ArrayLike | None = None,
                     *, actions: ArrayLike | None = None) -> bool:
        """Learn one step's outcome: the robot at ``robot_pose`` after the step, the object's
        (estimated) poses ``before`` and ``after`` it, the measured ``tip_angle`` (rad; needed
        when the outcome has a tip output). The targets are
        :meth:`~ocgp.geometry.outcomes.Outcome.targets` (the displacement in the object's
        planar frame before the step); the input is made in ``before``'s frame, as
        :meth:`observe`."""
        tips = None if tip_angle is None else [tip_angle]
        targets = self.outcome.targets(before, after, tips).reshape(-1, self.outputs.k)
        y = targets[0, 0] if self.outputs.k == 1 else targets[0]
        return self.observe(robot_pose, before, y, pose_cov, actions=actions)

    def observe_many(self, robot_poses: ArrayLike, object_poses: ArrayLike,
                     ys: ArrayLike, pose_cov: ArrayLike | None = None,
                     *, known: bool = False,
                     actions: ArrayLike | None = None) -> NDArray[np.bool_]:
        """Batch of :meth:`observe`; ``object_poses`` is one pose or one per robot pose, and
        ``pose_cov`` one ``(6, 6)`` or one per robot pose ``(m, 6, 6)``. ``known``: samples
        known to be exact (zero-angle priors), which get no extra noise. Returns which of the
        ``(m,)`` points were added. ``actions (m, 2)``: the commanded moves (with
        ``action_inputs``; known samples take the zero direction, :mod:`ocgp.models.actions`)."""
        local = self.local_poses(robot_poses, object_poses)
        dirs = self._directions(actions, local.shape[0], known)
        angles = self.outputs.targets(ys, local.shape[0], "y")
        covs = None
        if pose_cov is not None:
            covs = check_pose_cov(pose_cov, local.shape[0])
        keep = self._in_range(local)
        self.n_skipped += int(np.sum(~keep))
        self.n_observed += int(np.sum(keep))
        if np.any(keep):
            self._version += 1
            X = features(local[keep], self.features)
            if dirs is not None:
                frames = self.frame_of(check_pose(object_poses, "object_poses"))
                frames = frames if frames.ndim == 1 else frames[keep]
                X = self._with_actions(X, local[keep, :2], frames, dirs[keep])
            X, theta = self.outputs.reduce(X)
            if theta is not None and self.outputs.k > 1:
                angles = angles.copy()
                angles[keep] = self.outputs.to_reduced(angles[keep], theta)
            if known or (self.angle_noise == 0.0 and (covs is None or not self.input_noise)):
                self.gp.add(X, angles[keep])
            else:
                robots = robot_batch(robot_poses)
                poses = check_pose(object_poses, "object_poses").reshape(-1, 7)
                each = np.broadcast_to(poses, (local.shape[0], 7))[keep]
                self._add_noisy(X, angles[keep], robots[keep], each,
                                None if covs is None else covs[keep])
        return keep

    def _add_noisy(self, X: Float, angles: Float, robots: Float, poses: Float,
                   covs: Float | None) -> None:
        """``gp.add`` with each point's angle noise and, with ``input_noise``, the input
        covariance of its pose covariance."""
        extra = (angle_noise_variance(self.angle_noise, poses,
                                      np.abs(self.outputs.tip_column(angles)))
                 if self.angle_noise > 0 else None)
        input_cov = None
        if covs is not None and self.input_noise:
            input_cov = np.concatenate([self.input_cov(robots[j : j + 1], poses[j], covs[j])
                                        for j in range(X.shape[0])])
        self.gp.add(X, angles, noise_variance=extra, input_cov=input_cov)

    def initialise(self, robot_poses: ArrayLike, object_pose: ArrayLike) -> int:
        """Add zero-angle samples at robot poses known to leave the object untouched."""
        local = self.local_poses(robot_poses, object_pose)
        return int(np.sum(self.observe_many(robot_poses, object_pose,
                                            self.outputs.zeros(local.shape[0]), known=True)))

    def initialise_boundary(self, ee_height: float, spacing: float = 0.01) -> int:
        """Zero-angle samples on the interaction-radius circle, in the object's own frame.

        Beyond the radius the object is known to be unaffected; these samples carry that
        knowledge into the GP, so that its uncertainty shrinks smoothly towards the boundary
        and a safe explorer can enter the circle from outside (otherwise the known region ends
        in a wall of prior uncertainty). They move with the object. Returns how many were added.
        """
        if self.interaction_radius is None:
            raise InvalidInputError("initialise_boundary needs an interaction_radius")
        check_at_least(spacing, "spacing", 0.0, "m", strict=True)
        r = self.interaction_radius
        count = boundary_count(r, spacing)
        limit = gp_online.MAX_POINTS  # read at call time: tests lower it
        if self.gp.n + count > limit:  # before allocating the samples
            raise InvalidInputError(
                f"{count:,} boundary samples (interaction radius {r:g} m, spacing {spacing:g} m) "
                f"would take the GP over its limit of {limit:,} points; use a larger spacing"
            )
        angle = np.arange(count) * (2 * np.pi / count)
        local = np.zeros((count, 7))
        local[:, 0], local[:, 1], local[:, 2], local[:, 6] = (r * np.cos(angle),
                                                              r * np.sin(angle), ee_height, 1.0)
        self._version += 1
        X = features(local, self.features)
        if self.action_inputs:  # known zero for any push: the zero direction
            X = np.hstack([X, np.zeros((count, ACTION_DIM))])
        self.gp.add(self.outputs.reduce(X)[0], self.outputs.zeros(count))
        return count

    def predict(self, robot_poses: ArrayLike, object_pose: ArrayLike, *,
                actions: ArrayLike | None = None) -> tuple[Float, Float]:
        """Mean and latent variance ``(m,)`` of the tip angle for robot poses ``(m, 7)`` (the
        tip output of a model of several; one line if its outcome has none); ``actions
        (m, 2)`` the commanded moves that bring the robot there (with ``action_inputs``).

        Beyond the interaction radius the answer is angle 0 with variance 0 (unaffected).
        """
        return self.predict_checked(robot_batch(robot_poses),
                                    check_pose(object_pose, "object_pose"), actions)

    def predict_outcome(self, robot_poses: ArrayLike, object_pose: ArrayLike, *,
                        actions: ArrayLike | None = None) -> tuple[Float, Float]:
        """Mean and latent variance ``(m, k)`` of every output (``outcome.output_names``, in
        their units) for robot poses ``(m, 7)``; zeros beyond the interaction radius.
        ``actions`` as :meth:`predict`."""
        mean, var = self._predict_all(robot_batch(robot_poses),
                                      check_pose(object_pose, "object_pose"), actions)
        if self.outputs.k == 1:
            return mean[:, None], var[:, None]
        return mean, var

    def predict_checked(self, robots: Float, object_pose: Float,
                        actions: ArrayLike | None = None) -> tuple[Float, Float]:
        """:meth:`predict` for robot poses ``(m, 7)`` and an object pose already validated by
        :func:`~ocgp.geometry.check_pose` (by the composite, which asks every object about
        the same batch)."""
        if self.outputs.k == 1:
            return self._predict_all(robots, object_pose, actions)
        return self.outputs.tip(*self._predict_all(robots, object_pose, actions),
                                "this object model")

    def _predict_all(self, robots: Float, object_pose: Float,
                     actions: ArrayLike | None = None) -> tuple[Float, Float]:
        """Every output's mean and variance, ``(m,)`` or ``(m, k)``, in the object's frame
        (turned back from the fundamental domain)."""
        inside, inputs, theta = self._query(robots, object_pose, actions)
        if self.queries_noisy:
            mean, var = self._predict_noisy(robots, object_pose, inside, inputs)
        elif inside is None:
            mean, var = self.gp.predict(inputs)
        else:
            mean, var = self.outputs.zeros(robots.shape[0]), self.outputs.zeros(robots.shape[0])
            if inputs.shape[0]:
                mean[inside], var[inside] = self.gp.predict(inputs)
        if theta is None or self.outputs.k == 1:
            return mean, var
        full = np.zeros(robots.shape[0])
        full[slice(None) if inside is None else inside] = theta
        return self.outputs.from_reduced(mean, var, full)

    def _predict_noisy(self, robots: Float, object_pose: Float, inside: Int | None,
                       inputs: Float) -> tuple[Float, Float]:
        """:meth:`predict_checked` with the input-noise term of :attr:`pose_cov`."""
        assert self.pose_cov is not None
        mean = self.outputs.zeros(robots.shape[0])
        var = self.outputs.zeros(robots.shape[0])
        if inputs.shape[0]:
            near = robots if inside is None else robots[inside]
            cov = self.input_cov(near, object_pose, self.pose_cov)
            at = slice(None) if inside is None else inside
            mean[at], var[at] = self.gp.predict(inputs, input_cov=cov)
        return mean, var

    def query_inputs(self, robots: Float, object_pose: Float,
                     actions: ArrayLike | None = None) -> tuple[Int | None, Float]:
        """The GP inputs ``(k, d)`` of checked robot poses ``(m, 7)`` for a checked object pose,
        and which of the poses they are (indices ``(k,)``; None: all of them, in order). The
        others lie beyond the interaction radius: angle 0 with variance 0."""
        inside, inputs, _ = self._query(robots, object_pose, actions)
        return inside, inputs

    def _query(self, robots: Float, object_pose: Float, actions: ArrayLike | None = None,
               ) -> tuple[Int | None, Float, Float | None]:
        """:meth:`query_inputs` and the turn ``(k,)`` of each input's symmetry reduction
        (None: not reduced)."""
        dirs = self._directions(actions, robots.shape[0])
        frame = self.frame_of(object_pose)
        # Every feature map but "pose" reads only the position: the frame's quaternion
        # product is skipped for them (the same values, bit for bit).
        full = self.features == "pose"
        local_of = (partial(to_object_frame, object_pose=frame, checked=True) if full
                    else partial(position_in_frame, object_pose=frame))
        if self.interaction_radius is not None and self.frame == "rest" and frame.ndim == 1:
            # The rest frame's z axis is the world's: local and world horizontal distances
            # agree, so only the points near the object need transforming.
            near = (np.hypot(robots[:, 0] - frame[0], robots[:, 1] - frame[1])
                    <= self.interaction_radius)
            inside = np.flatnonzero(near)
            local = local_of(robots[inside])
        else:
            local = local_of(robots)
            near = self._in_range(local)
            inside = np.flatnonzero(near)
            local = local[inside]
        inputs = (features(local, self.features, checked=True) if full
                  else position_features(local, self.features))
        if dirs is not None:
            frames = frame if frame.ndim == 1 else frame[inside]
            inputs = self._with_actions(inputs, local[:, :2], frames, dirs[inside])
        inputs, theta = self.outputs.reduce(inputs)
        return (None if inside.size == robots.shape[0] else inside), inputs, theta

    def _directions(self, actions: ArrayLike | None, m: int,
                    known: bool = False) -> Float | None:
        """The unit push directions ``(m, 2)`` (world) of ``actions`` with action inputs
        (zeros for known samples), None without; one line when they are missing."""
        if not self.action_inputs:
            return None
        if known:
            return np.zeros((m, ACTION_DIM))
        if actions is None:
            raise InvalidInputError(
                "this model takes action inputs (gp.action_inputs = true): pass actions, the "
                f"commanded moves ({m}, 2) of the end effector (world x-y, m)")
        return action_directions(actions, m)

    def _with_actions(self, X: Float, planar: Float, frames: Float, dirs: Float) -> Float:
        """Inputs ``(m, d)`` followed by ``action_scale`` times the push directions
        ``(m, 2)`` in the object frames ``(7,)``/``(m, 7)`` (the radial frame of the planar
        positions ``(m, 2)`` for the ``"axisymmetric"`` features)."""
        local = directions_in_frame(dirs, frames)
        if self.features == "axisymmetric":
            local = radial_directions(local, planar)
        return np.hstack([X, self.action_scale * local])

    def fit_hyperparameters(self, n_restarts: int = 0,
                            rng: np.random.Generator | int | None = None,
                            prior: HyperPrior | None = None) -> FitResult:
        """Hyperparameters from the data gathered so far: maximum likelihood, or MAP with
        ``prior`` (e.g. :func:`ocgp.models.priors.physical_prior`); warns as
        :meth:`OnlineGP.fit_hyperparameters` does."""
        self._version += 1
        return self.gp.fit_hyperparameters(n_restarts=n_restarts, rng=rng, prior=prior)

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """The model as plain arrays (its GP under ``gp/``), for a model file."""
        arrays = {f"gp/{k}": v for k, v in self.gp.to_arrays().items()}
        arrays.update(
            kind=np.array("object_centric"),
            format_version=np.array(FORMAT_VERSION),
            features=np.array(self.features),
            frame=np.array(self.frame),
            object_radius=np.array(self.object_radius),
            base_offset=np.array(self.base_offset),
            interaction_radius=np.array(
                np.nan if self.interaction_radius is None else self.interaction_radius
            ),
            counts=np.array([self.n_observed, self.n_skipped]),
        )
        if self.input_noise or self.angle_noise:  # written only when on: files as before
            arrays.update(input_noise=np.array(int(self.input_noise)),
                          angle_noise=np.array(self.angle_noise))
        if self.outcome.name != "tip" or self.shape is not None or self.outputs.symmetry:
            # written only then, with the newer version an older ocgp refuses by name
            arrays.update(format_version=np.array(OUTCOME_FORMAT_VERSION),
                          outcome=np.array(self.outcome.name),
                          symmetry=np.array(int(self.outputs.symmetry)))
            if self.shape is not None:
                arrays["shape"] = np.array(json.dumps(shape_to_dict(self.shape)))
        if self.action_inputs:
            arrays.update(format_version=np.array(OUTCOME_FORMAT_VERSION),
                          action_scale=np.array(self.action_scale))
        return arrays

    @classmethod
    def from_arrays(cls, data: Mapping[str, ArrayLike], source: str = "arrays", *,
                    prefix: str = "") -> ObjectCentricModel:
        """Rebuild a model from :meth:`to_arrays`, checking every array (InvalidInputError
        naming ``source`` and the key, ``prefix + key`` in the file)."""
        rec = model_record(data, source, prefix, "object_centric")
        feats = rec.text("features", sorted(FEATURE_DIMS))
        frame = cast(Frame, rec.text("frame", ("rest", "pose")))
        object_radius = rec.number("object_radius", positive=True)
        base_offset = rec.number("base_offset")
        radius = rec.number("interaction_radius", positive=True, allow_nan=True)
        counts = rec.array("counts", (2,), integer=True, low=0) if "counts" in rec else None
        input_noise = bool(rec.number("input_noise", integer=True, low=0)) \
            if "input_noise" in rec else False
        angle_noise = rec.number("angle_noise", low=0.0) if "angle_noise" in rec else 0.0
        outcome = rec.text("outcome", OUTCOME_NAMES) if "outcome" in rec else "tip"
        symmetry = (bool(rec.number("symmetry", integer=True, low=0)) if "symmetry" in rec
                    else False)
        action_scale = (rec.number("action_scale", positive=True) if "action_scale" in rec
                        else None)
        shape = None
        if "shape" in rec:
            text = rec.text("shape")
            try:
                shape = shape_from_dict(json.loads(text), rec.name("shape"))
            except ValueError:
                rec.fail(f"{rec.name('shape')} is not a shape's JSON: {text[:60]!r}")
        gp = OnlineGP.from_arrays(part(data, "gp/"), source=source, prefix=f"{prefix}gp/")
        with rec.checking():
            model = cls(gp, feats, frame, object_radius, base_offset,
                        None if math.isnan(radius) else radius, input_noise=input_noise,
                        angle_noise=angle_noise, outcome=outcome, shape=shape,
                        symmetry=symmetry, action_inputs=action_scale is not None,
                        action_scale=(DEFAULT_ACTION_SCALE if action_scale is None
                                      else action_scale))
        if counts is not None:
            model.n_observed, model.n_skipped = (int(v) for v in counts)
        return model

    def save(self, path: str | Path) -> None:
        """Write the GP and the frame settings to one ``.npz`` (no pickle)."""
        write_npz(path, self.to_arrays())
