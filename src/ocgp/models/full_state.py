"""The paper's baseline: one GP on the world-frame states of the robot and every object.

Its input changes whenever any object moves, so what it learnt about one arrangement says
little about another: the contrast to the object-centric model.

:class:`GatedFullStateModel` is the fair form of that baseline: the same GP with the
object-centric model's *interaction prior* (zero angle with zero variance when the robot is
beyond the interaction radius of every object, and known-zero samples on the interaction
circles), so that a comparison isolates the representation, not the prior.

Uncertain object poses (``input_noise``): the input holds every object's state, so each
object's pose covariance ``(6, 6)`` moves its block of the input by ``J_i pose_cov_i J_i^T``
(:mod:`ocgp.models.pose_noise`, the same NIGP term as the object-centric model's, per
observation and, after :meth:`FullStateModel.set_pose_covariance`, per query); ``angle_noise``
as the object-centric model's, with the scene's largest tilt and angle as the regime angle.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import features, rest_pose, tip_angle
from ocgp.geometry.outcomes import OUTCOME_NAMES, TIP, Outcome, get_outcome
from ocgp.gp import FitResult, HyperPrior, OnlineGP
from ocgp.gp import online as gp_online
from ocgp.io.npz import Record, write_npz
from ocgp.models.actions import ACTION_DIM, DEFAULT_ACTION_SCALE, action_directions
from ocgp.models.defaults import DEFAULT_GP
from ocgp.models.format import FORMAT_VERSION, OUTCOME_FORMAT_VERSION, model_record, part
from ocgp.models.inputs import check_angles, check_at_least, check_seen, object_batch, robot_batch
from ocgp.models.object_centric import boundary_count
from ocgp.models.outcome_map import outcome_names
from ocgp.models.pose_noise import (
    angle_noise_variance,
    check_noise_settings,
    check_pose_cov,
    input_covariance,
    input_jacobian,
)

__all__ = ["STATE_DIMS", "FullStateModel", "GatedFullStateModel", "ObjectState", "RobotState"]

Float = NDArray[np.float64]
ObjectState = Literal["xy", "xyz", "pose"]
RobotState = Literal["xy", "xyz"]

STATE_DIMS: dict[str, int] = {"xy": 2, "xyz": 3, "pose": 7}
"""Size of each object (or robot) state in the full-state GP's input."""


class FullStateModel:
    """The paper's baseline: one GP on world-frame robot and object states.

    The input is the robot's world position (``robot_state``) followed by every object's
    world state (``object_state``: positions ``"xy"``/``"xyz"``, or ``"pose"`` with the
    sign-canonicalised quaternion); the target is the largest tip angle in the scene.
    ``input_noise`` and ``angle_noise`` as the object-centric model's (module docstring).

    ``outcome`` (``"tip"``, ``"displacement"``, ``"tip+displacement"``): with a displacement,
    one GP of several outputs (one shared factor) learns the scene's largest tip angle (if the
    outcome has it) and every object's displacement over the step, each in that object's
    planar frame before it (:func:`~ocgp.models.outcome_map.outcome_names`: ``"tip"``,
    ``"dx[0]"``, ``"dy[0]"``, ``"dyaw[0]"``, ``"dx[1]"``, ...); :meth:`observe_step` computes
    the targets from the poses before and after the step, :meth:`predict_outcome` answers them.

    ``action_inputs``: the input ends with the commanded push direction in the world frame
    times ``action_scale`` (m), like for like with the object-centric model's
    (:mod:`ocgp.models.actions`); ``observe`` and ``predict`` then take ``actions``.
    """

    def __init__(
        self,
        n_objects: int,
        gp: OnlineGP | None = None,
        object_state: ObjectState = "xy",
        robot_state: RobotState = "xy",
        *,
        input_noise: bool = False,
        angle_noise: float = 0.0,
        outcome: Outcome | str = TIP,
        action_inputs: bool = False,
        action_scale: float = DEFAULT_ACTION_SCALE,
    ) -> None:
        if not isinstance(action_inputs, bool):
            raise InvalidInputError(
                f"action_inputs must be true or false; got {action_inputs!r}")
        check_at_least(action_scale, "action_scale", 0.0, "m", strict=True)
        self.action_inputs = action_inputs
        self.action_scale = float(action_scale)
        if n_objects < 1:
            raise InvalidInputError(f"n_objects must be >= 1; got {n_objects!r}")
        if object_state not in STATE_DIMS:
            raise InvalidInputError(
                f"object_state must be one of {sorted(STATE_DIMS)}; got {object_state!r}"
            )
        if robot_state not in ("xy", "xyz"):
            raise InvalidInputError(f"robot_state must be 'xy' or 'xyz'; got {robot_state!r}")
        self.n_objects = int(n_objects)
        self.object_state = object_state
        self.robot_state = robot_state
        dim = self.input_dim
        self.outcome = get_outcome(outcome, "outcome")
        self.output_names = outcome_names(self.outcome, self.n_objects)
        self.gp = DEFAULT_GP.make_gp(dim, self.output_names) if gp is None else gp
        if self.gp.input_dim not in (None, dim):
            raise InvalidInputError(f"gp has input_dim={self.gp.input_dim}; expected {dim}")
        if self.gp.n_outputs != len(self.output_names):
            raise InvalidInputError(
                f"gp has n_outputs={self.gp.n_outputs}; outcome {self.outcome.name!r} of "
                f"{self.n_objects} object(s) has {len(self.output_names)}")
        self.input_noise, self.angle_noise = check_noise_settings(input_noise, angle_noise)
        self.pose_cov: Float | None = None
        self.n_unseen = 0
        """Steps not learnt because some object went unseen (:meth:`observe`)."""

    @property
    def input_dim(self) -> int:
        """Size of the GP's input: the robot's state and every object's."""
        return (STATE_DIMS[self.robot_state] + self.n_objects * STATE_DIMS[self.object_state]
                + (ACTION_DIM if self.action_inputs else 0))

    @property
    def noise_variance(self) -> float:
        """Observation noise variance of the GP (rad^2)."""
        return self.gp.noise_variance

    def inputs(self, robot_poses: ArrayLike, object_poses: ArrayLike,
               actions: ArrayLike | None = None, *, known: bool = False) -> Float:
        """GP inputs ``(m, input_dim)`` for robot poses ``(m, 7)`` and one scene ``(N, 7)``;
        with action inputs, ``actions (m, 2)`` the commanded moves (world x-y, m; ``known``
        samples take the zero direction)."""
        robots = robot_batch(robot_poses)
        objects = object_batch(object_poses, self.n_objects)
        robot_part = features(robots, self.robot_state)
        object_part = features(objects, self.object_state).reshape(-1)
        parts = [robot_part, np.broadcast_to(object_part, (robots.shape[0], object_part.size))]
        if self.action_inputs:
            m = robots.shape[0]
            if known:
                parts.append(np.zeros((m, ACTION_DIM)))
            elif actions is None:
                raise InvalidInputError(
                    "this full-state model takes action inputs (gp.action_inputs = true): "
                    f"pass actions, the commanded moves ({m}, 2) of the end effector (world "
                    "x-y, m)")
            else:
                parts.append(self.action_scale * action_directions(actions, m))
        return np.hstack(parts)

    def input_cov(self, object_poses: ArrayLike, pose_cov: ArrayLike) -> Float:
        """The input's covariance ``(input_dim, input_dim)`` for the objects' pose
        covariances ``(N, 6, 6)``: block ``i`` is ``J_i pose_cov_i J_i^T`` with ``J_i`` the
        object state's Jacobian in its pose error (central differences); the robot's part is
        exact."""
        objects = object_batch(object_poses, self.n_objects)
        covs = check_pose_cov(pose_cov, self.n_objects)
        size, start = STATE_DIMS[self.object_state], STATE_DIMS[self.robot_state]
        out = np.zeros((self.input_dim, self.input_dim))
        for i in range(self.n_objects):
            J = input_jacobian(lambda pose: features(pose[None], self.object_state), objects[i])
            block = slice(start + i * size, start + (i + 1) * size)
            out[block, block] = input_covariance(J, covs[i])[0]
        return out

    def set_pose_covariance(self, pose_cov: ArrayLike | None) -> None:
        """Every object's current pose covariance ``(N, 6, 6)``, or None: predictions from
        now on add its input-noise term (with ``input_noise`` on; else it is ignored)."""
        self.pose_cov = None if pose_cov is None else check_pose_cov(pose_cov, self.n_objects)

    def observation_variance(self, means: ArrayLike, object_poses: ArrayLike) -> Float:
        """The noise variance ``(m,)`` (rad^2) an observation of predicted mean ``means (m,)``
        would carry: the GP's noise plus the angle noise (regime angle: the scene's largest
        tilt or ``|means|``)."""
        mu = np.atleast_1d(np.asarray(means, dtype=np.float64))
        base = np.full(mu.shape, self.noise_variance)
        if self.angle_noise == 0.0:
            return base
        objects = object_batch(object_poses, self.n_objects)
        worst = objects[int(np.argmax(tip_angle(objects)))]
        return base + angle_noise_variance(self.angle_noise, worst, mu)

    @property
    def n_outputs(self) -> int:
        """How many outputs the GP learns (:attr:`output_names`)."""
        return len(self.output_names)

    @property
    def output_noise_variance(self) -> Float:
        """Each output's observation noise variance ``(k,)`` (its own units squared)."""
        return self.gp.output_noise_variance

    def _zeros(self, m: int) -> Float:
        return np.zeros(m) if self.n_outputs == 1 else np.zeros((m, self.n_outputs))

    def _learn(self, X: Float, target: float | Float, object_poses: ArrayLike,
               pose_cov: ArrayLike | None) -> None:
        """``gp.add`` of one observation (a tip angle, or ``(k,)`` targets) with its angle
        noise and input noise, when on."""
        y = np.reshape(np.asarray(target, dtype=np.float64), (1, -1) if self.n_outputs > 1
                       else (1,))
        noisy_input = self.input_noise and pose_cov is not None
        if self.angle_noise == 0.0 and not noisy_input:
            self.gp.add(X, y)
            return
        objects = object_batch(object_poses, self.n_objects)
        extra = None
        if self.angle_noise > 0:
            worst = objects[int(np.argmax(tip_angle(objects)))]
            tip = y[:, 0] if "tip" in self.output_names else np.zeros(1)
            extra = angle_noise_variance(self.angle_noise, worst, np.abs(tip.reshape(1)))
        cov = None if pose_cov is None or not noisy_input else self.input_cov(objects, pose_cov)
        self.gp.add(X, y, noise_variance=extra, input_cov=cov)

    def _predict_inputs(self, X: Float, object_poses: ArrayLike) -> tuple[Float, Float]:
        """``gp.predict`` with the input-noise term of :attr:`pose_cov` when on."""
        if self.input_noise and self.pose_cov is not None:
            return self.gp.predict(X, input_cov=self.input_cov(object_poses, self.pose_cov))
        return self.gp.predict(X)

    def observe(self, robot_pose: ArrayLike, object_poses: ArrayLike,
                tip_angles: ArrayLike, pose_cov: ArrayLike | None = None, *,
                actions: ArrayLike | None = None, seen: ArrayLike | None = None) -> bool:
        """Learn the largest tip angle of the scene at this robot pose and object state;
        ``pose_cov (N, 6, 6)`` the poses' covariances (used with ``input_noise``), ``actions
        (2,)`` the step's commanded move (with action inputs). A model of several outputs
        learns with :meth:`observe_step` instead. ``seen (N,)`` (None: all): with any object
        unseen the step is not learnt (its target, the scene's largest angle, was not
        measured; counted in :attr:`n_unseen`)."""
        angles = check_angles(tip_angles, self.n_objects, "tip_angles")
        if self._unseen(seen):
            return False
        if self.n_outputs != 1:
            raise InvalidInputError(
                f"this full-state model learns {self.outcome.name!r} ({self.n_outputs} "
                "outputs); give it the poses before and after the step with observe_step")
        return self._observe_value(robot_pose, object_poses, float(np.max(angles)), pose_cov,
                                   actions)

    def observe_step(self, robot_pose: ArrayLike, before: ArrayLike, after: ArrayLike,
                     tip_angles: ArrayLike | None = None,
                     pose_cov: ArrayLike | None = None, *,
                     actions: ArrayLike | None = None, seen: ArrayLike | None = None) -> bool:
        """Learn one step: the objects' poses ``before`` and ``after`` it ``(N, 7)`` and the
        measured ``tip_angles (N,)``; the input is made with ``before``. For ``"tip"`` it is
        :meth:`observe`; ``seen`` as there."""
        objects = object_batch(before, self.n_objects)
        if self.n_outputs == 1:
            if tip_angles is None:
                raise InvalidInputError("tip_angles is None; this full-state model learns the "
                                        "tip angle, so the measured angles (rad) are needed")
            return self.observe(robot_pose, objects, tip_angles, pose_cov, actions=actions,
                                seen=seen)
        if self._unseen(seen):
            return False
        per = self.outcome.targets(objects, object_batch(after, self.n_objects), tip_angles)
        moved = per[:, [j for j, n in enumerate(self.outcome.output_names) if n != "tip"]]
        parts = ([np.max(per[:, self.outcome.output_names.index("tip")], keepdims=True)]
                 if "tip" in self.output_names else [])
        target = np.concatenate([*parts, moved.reshape(-1)])
        return self._observe_value(robot_pose, objects, target, pose_cov, actions)

    def _unseen(self, seen: ArrayLike | None) -> bool:
        """Whether some object went unseen this step (then counted in :attr:`n_unseen`)."""
        visible = check_seen(seen, self.n_objects)
        if visible is None or visible.all():
            return False
        self.n_unseen += 1
        return True

    def _observe_value(self, robot_pose: ArrayLike, object_poses: ArrayLike,
                       target: float | Float, pose_cov: ArrayLike | None,
                       actions: ArrayLike | None = None) -> bool:
        """Learn one checked target (the largest angle, or ``(k,)`` outputs)."""
        self._learn(self.inputs(robot_pose, object_poses, actions), target, object_poses,
                    pose_cov)
        return True

    def initialise(self, robot_poses: ArrayLike, object_poses: ArrayLike) -> int:
        """Zero-angle samples at robot poses ``(m, 7)`` known to leave the scene untouched;
        returns ``m``."""
        X = self.inputs(robot_poses, object_poses, known=True)
        self.gp.add(X, self._zeros(X.shape[0]))
        return int(X.shape[0])

    def predict(self, robot_poses: ArrayLike, object_poses: ArrayLike, *,
                actions: ArrayLike | None = None) -> tuple[Float, Float]:
        """Mean and latent variance ``(m,)`` of the scene's largest tip angle (with the
        input-noise term of :meth:`set_pose_covariance` when ``input_noise`` is on); the tip
        output of a model of several (one line if it has none). ``actions (m, 2)``: the
        commanded moves (with action inputs)."""
        mean, var = self._predict_all(robot_poses, object_poses, actions)
        if self.n_outputs == 1:
            return mean, var
        if "tip" not in self.output_names:
            raise InvalidInputError(f"this full-state model learns {self.outcome.name!r}, "
                                    "which has no tip output; use predict_outcome")
        return np.ascontiguousarray(mean[:, 0]), np.ascontiguousarray(var[:, 0])

    def predict_outcome(self, robot_poses: ArrayLike, object_poses: ArrayLike, *,
                        actions: ArrayLike | None = None) -> tuple[Float, Float]:
        """Mean and latent variance ``(m, k)`` of every output (:attr:`output_names`);
        ``actions`` as :meth:`predict`."""
        mean, var = self._predict_all(robot_poses, object_poses, actions)
        if self.n_outputs == 1:
            return mean[:, None], var[:, None]
        return mean, var

    def _predict_all(self, robot_poses: ArrayLike, object_poses: ArrayLike,
                     actions: ArrayLike | None = None) -> tuple[Float, Float]:
        return self._predict_inputs(self.inputs(robot_poses, object_poses, actions),
                                    object_poses)

    def fit_hyperparameters(self, n_restarts: int = 0,
                            rng: np.random.Generator | int | None = None,
                            prior: HyperPrior | None = None) -> FitResult:
        """Hyperparameters from the data gathered so far: maximum likelihood, or MAP with
        ``prior`` (e.g. :func:`ocgp.models.priors.physical_prior`); warns as
        :meth:`OnlineGP.fit_hyperparameters` does."""
        return self.gp.fit_hyperparameters(n_restarts=n_restarts, rng=rng, prior=prior)

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """The model as plain arrays (its GP under ``gp/``), for a model file."""
        arrays = {f"gp/{k}": v for k, v in self.gp.to_arrays().items()}
        arrays.update(kind=np.array("full_state"), format_version=np.array(FORMAT_VERSION),
                      n_objects=np.array(self.n_objects),
                      object_state=np.array(self.object_state),
                      robot_state=np.array(self.robot_state))
        if self.input_noise or self.angle_noise:  # written only when on: files as before
            arrays.update(input_noise=np.array(int(self.input_noise)),
                          angle_noise=np.array(self.angle_noise))
        if self.outcome.name != "tip":  # written only then, with the newer version
            arrays.update(format_version=np.array(OUTCOME_FORMAT_VERSION),
                          outcome=np.array(self.outcome.name))
        if self.action_inputs:
            arrays.update(format_version=np.array(OUTCOME_FORMAT_VERSION),
                          action_scale=np.array(self.action_scale))
        return arrays

    @classmethod
    def from_arrays(cls, data: Mapping[str, ArrayLike], source: str = "arrays", *,
                    prefix: str = "") -> FullStateModel:
        """Rebuild a model from :meth:`to_arrays`, checking every array (InvalidInputError
        naming ``source`` and the key, ``prefix + key`` in the file)."""
        rec = model_record(data, source, prefix, "full_state")
        n = int(rec.number("n_objects", integer=True, low=1))
        object_state = cast(ObjectState, rec.text("object_state", sorted(STATE_DIMS)))
        robot_state = cast(RobotState, rec.text("robot_state", ("xy", "xyz")))
        noise = _noise_settings(rec)
        if "action_scale" in rec:
            noise.update(action_inputs=True,
                         action_scale=rec.number("action_scale", positive=True))
        gp = OnlineGP.from_arrays(part(data, "gp/"), source=source, prefix=f"{prefix}gp/")
        with rec.checking():
            return cls(n, gp, object_state, robot_state, **noise)

    def save(self, path: str | Path) -> None:
        """Write the GP and the state settings to one ``.npz`` (no pickle)."""
        write_npz(path, self.to_arrays())


class GatedFullStateModel(FullStateModel):
    """The full-state GP with the object-centric model's interaction prior (a fair baseline).

    The gate is the object-centric one (:class:`~ocgp.models.object_centric.ObjectCentricModel`
    with ``interaction_radius``): the robot's horizontal distance to each object's rest-frame
    origin (:func:`~ocgp.geometry.rest_pose`). Where the robot is beyond ``interaction_radius``
    of *every* object the prediction is angle 0 with variance 0 and observations are not
    learnt (every object is taken as unaffected); elsewhere it is the full-state GP's.

    Known-zero samples (:meth:`initialise_boundary`): the object-centric model puts zero
    samples on each object's interaction circle in that object's frame. The full-state target
    is the *largest* angle of the scene, so a point on object ``i``'s circle is known to be
    zero only where it is beyond the radius of every other object too; those points are added,
    in world coordinates of the object poses given, with those poses as the object part of the
    input. The object-centric samples move with their object for free; a full-state sample
    holds for one arrangement, so with ``boundary_refresh`` (m) a fresh set is added whenever an
    object's rest origin has moved that far from where it was at the last set.

    Args:
        n_objects: as :class:`FullStateModel`.
        gp: as :class:`FullStateModel`.
        object_state: as :class:`FullStateModel`.
        robot_state: as :class:`FullStateModel`.
        interaction_radius: the gate's radius (m), as the object-centric model's.
        object_radii: base radius of each object (m), for the rest frame's pivot.
        boundary_refresh: displacement (m) that triggers a fresh set of boundary samples in
            :meth:`observe`; None: only the set of :meth:`initialise_boundary`.
    """

    def __init__(
        self,
        n_objects: int,
        gp: OnlineGP | None = None,
        object_state: ObjectState = "xy",
        robot_state: RobotState = "xy",
        *,
        interaction_radius: float,
        object_radii: Sequence[float] | float = 0.04,
        boundary_refresh: float | None = None,
        input_noise: bool = False,
        angle_noise: float = 0.0,
        outcome: Outcome | str = TIP,
    ) -> None:
        super().__init__(n_objects, gp, object_state, robot_state, input_noise=input_noise,
                         angle_noise=angle_noise, outcome=outcome)
        check_at_least(interaction_radius, "interaction_radius", 0.0, "m", strict=True)
        if boundary_refresh is not None:
            check_at_least(boundary_refresh, "boundary_refresh", 0.0, "m or None", strict=True)
        radii = np.broadcast_to(np.asarray(object_radii, dtype=np.float64), (self.n_objects,))
        if not np.all(np.isfinite(radii)) or np.any(radii <= 0):
            raise InvalidInputError(f"object_radii must be positive (m); got {radii.tolist()}")
        self.interaction_radius = float(interaction_radius)
        self.object_radii = radii.copy()
        self.boundary_refresh = None if boundary_refresh is None else float(boundary_refresh)
        self.n_skipped = 0
        self.n_boundary = 0
        self._boundary: tuple[Float, float, float] | None = None  # (centres, z, spacing)
        self._centres_memo: tuple[bytes, bytes, Float] | None = None  # (poses, radii, centres)

    def centres(self, object_poses: ArrayLike) -> Float:
        """Each object's rest-frame origin in the world's x-y, ``(N, 2)`` (the gate's centres).

        The last answer is kept for the same checked poses and radii: a planner asks the gate
        about the same object poses several times per decision, and a rest pose per object
        each time was a fifth of an fs_gated episode (the same values, bit for bit)."""
        objects = object_batch(object_poses, self.n_objects)
        key, radii_key = objects.tobytes(), self.object_radii.tobytes()
        memo = self._centres_memo
        if memo is not None and memo[0] == key and memo[1] == radii_key:
            return memo[2].copy()
        centres = np.stack([rest_pose(objects[i], float(self.object_radii[i]))[:2]
                            for i in range(self.n_objects)])
        self._centres_memo = (key, radii_key, centres.copy())
        return centres

    def inside(self, robot_poses: ArrayLike, object_poses: ArrayLike) -> NDArray[np.bool_]:
        """``(m,)``: whether each robot pose is within the interaction radius of some object."""
        robots = robot_batch(robot_poses)
        c = self.centres(object_poses)
        dist = np.hypot(robots[:, None, 0] - c[None, :, 0], robots[:, None, 1] - c[None, :, 1])
        return np.asarray(np.any(dist <= self.interaction_radius, axis=1))

    def observe(self, robot_pose: ArrayLike, object_poses: ArrayLike,
                tip_angles: ArrayLike, pose_cov: ArrayLike | None = None, *,
                actions: ArrayLike | None = None, seen: ArrayLike | None = None) -> bool:
        """Learn the largest tip angle, unless the robot is beyond every object's radius;
        then refresh the boundary samples if an object moved ``boundary_refresh`` or more.
        ``pose_cov``, ``actions`` and ``seen`` as :meth:`FullStateModel.observe`."""
        return super().observe(robot_pose, object_poses, tip_angles, pose_cov, actions=actions,
                               seen=seen)

    def _observe_value(self, robot_pose: ArrayLike, object_poses: ArrayLike,
                       target: float | Float, pose_cov: ArrayLike | None,
                       actions: ArrayLike | None = None) -> bool:
        """Learn the target unless the robot is beyond every object's radius; then refresh
        the boundary samples (:meth:`observe`)."""
        added = bool(self.inside(robot_pose, object_poses)[0])
        if added:
            self._learn(self.inputs(robot_pose, object_poses, actions), target, object_poses,
                        pose_cov)
        else:
            self.n_skipped += 1
        if self._boundary is not None and self.boundary_refresh is not None:
            centres, z, spacing = self._boundary
            moved = np.hypot(*(self.centres(object_poses) - centres).T)
            if np.any(moved >= self.boundary_refresh + self._noise_slack(pose_cov)):
                self.initialise_boundary(object_poses, z, spacing)
        return added

    def _noise_slack(self, pose_cov: ArrayLike | None) -> Float | float:
        """How far ``(N,)`` (m) two estimates of an object that has not moved may lie apart
        by their noise alone: 3 std of the difference of two draws, ``3 sqrt(2 (var_x +
        var_y))`` of one estimate's x-y covariance (0 without a covariance). A refresh needs a
        move beyond it, so that the boundary samples, and the GP's points, grow with the
        objects' moves, never with the tracker's noise alone (used whether or not
        ``input_noise`` is on)."""
        if pose_cov is None:
            return 0.0
        cov = check_pose_cov(pose_cov, self.n_objects)
        out: Float = 3.0 * np.sqrt(2.0 * np.maximum(cov[:, 0, 0] + cov[:, 1, 1], 0.0))
        return out

    def initialise(self, robot_poses: ArrayLike, object_poses: ArrayLike) -> int:
        """Zero-angle samples at the robot poses ``(m, 7)`` inside the gate (beyond it they
        carry nothing: the prediction there is zero anyway); returns how many were added."""
        robots = robot_batch(robot_poses)
        keep = self.inside(robots, object_poses)
        if np.any(keep):
            X = self.inputs(robots[keep], object_poses, known=True)
            self.gp.add(X, self._zeros(X.shape[0]))
        return int(np.sum(keep))

    def boundary_points(self, object_poses: ArrayLike, spacing: float = 0.01) -> Float:
        """World x-y ``(k, 2)`` of the known-zero points: on each object's interaction circle
        (:func:`~ocgp.models.object_centric.boundary_count` points, as the object-centric
        model's) and beyond the radius of every other object."""
        check_at_least(spacing, "spacing", 0.0, "m", strict=True)
        r = self.interaction_radius
        count = boundary_count(r, spacing)
        angle = np.arange(count) * (2 * np.pi / count)
        ring = r * np.column_stack([np.cos(angle), np.sin(angle)])
        c = self.centres(object_poses)
        points = (c[:, None, :] + ring[None, :, :]).reshape(-1, 2)
        owner = np.repeat(np.arange(self.n_objects), count)
        dist = np.hypot(points[:, None, 0] - c[None, :, 0], points[:, None, 1] - c[None, :, 1])
        dist[np.arange(points.shape[0]), owner] = math.inf
        keep: NDArray[np.bool_] = np.all(dist >= r * (1.0 - 1e-9), axis=1)
        return np.asarray(points[keep], dtype=np.float64)

    def initialise_boundary(self, object_poses: ArrayLike, ee_height: float,
                            spacing: float = 0.01) -> int:
        """Add the :meth:`boundary_points` of this arrangement as zero-angle samples at height
        ``ee_height`` (m); returns how many were added."""
        points = self.boundary_points(object_poses, spacing)
        limit = gp_online.MAX_POINTS  # read at call time: tests lower it
        if self.gp.n + points.shape[0] > limit:
            raise InvalidInputError(
                f"{points.shape[0]:,} boundary samples would take the full-state GP over its "
                f"limit of {limit:,} points; use a larger spacing or boundary_refresh")
        robots = np.zeros((points.shape[0], 7))
        robots[:, :2], robots[:, 2], robots[:, 6] = points, float(ee_height), 1.0
        if points.shape[0]:
            self.gp.add(self.inputs(robots, object_poses, known=True),
                        self._zeros(points.shape[0]))
        self._boundary = (self.centres(object_poses), float(ee_height), float(spacing))
        self.n_boundary += int(points.shape[0])
        return int(points.shape[0])

    def _predict_all(self, robot_poses: ArrayLike, object_poses: ArrayLike,
                     actions: ArrayLike | None = None) -> tuple[Float, Float]:
        """Mean and latent variance ``(m,)`` (``(m, k)``) of the largest angle (every
        output); 0 and 0 beyond the radius of every object."""
        robots = robot_batch(robot_poses)
        keep = self.inside(robots, object_poses)
        mean = self._zeros(robots.shape[0])
        var = self._zeros(robots.shape[0])
        if np.any(keep):
            acts = None if actions is None else action_directions(actions, robots.shape[0])[keep]
            mean[keep], var[keep] = self._predict_inputs(
                self.inputs(robots[keep], object_poses, acts), object_poses)
        return mean, var

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """The model as plain arrays: :meth:`FullStateModel.to_arrays` with the gate."""
        arrays = super().to_arrays()
        arrays.update(kind=np.array("full_state_gated"),
                      interaction_radius=np.array(self.interaction_radius),
                      object_radii=self.object_radii.copy(),
                      boundary_refresh=np.array(np.nan if self.boundary_refresh is None
                                                else self.boundary_refresh),
                      counts=np.array([self.n_skipped, self.n_boundary]))
        return arrays

    @classmethod
    def from_arrays(cls, data: Mapping[str, ArrayLike], source: str = "arrays", *,
                    prefix: str = "") -> GatedFullStateModel:
        """Rebuild a model from :meth:`to_arrays`, checking every array. The boundary's
        refresh state (the arrangement of the last set) is not saved: a loaded model adds
        no further sets until :meth:`initialise_boundary` is called again."""
        rec = model_record(data, source, prefix, "full_state_gated")
        n = int(rec.number("n_objects", integer=True, low=1))
        object_state = cast(ObjectState, rec.text("object_state", sorted(STATE_DIMS)))
        robot_state = cast(RobotState, rec.text("robot_state", ("xy", "xyz")))
        radius = rec.number("interaction_radius", positive=True)
        radii = rec.array("object_radii", (n,))
        refresh = rec.number("boundary_refresh", positive=True, allow_nan=True)
        counts = rec.array("counts", (2,), integer=True, low=0)
        noise = _noise_settings(rec)
        gp = OnlineGP.from_arrays(part(data, "gp/"), source=source, prefix=f"{prefix}gp/")
        with rec.checking():
            model = cls(n, gp, object_state, robot_state, interaction_radius=radius,
                        object_radii=[float(r) for r in radii],
                        boundary_refresh=None if math.isnan(refresh) else refresh, **noise)
        model.n_skipped, model.n_boundary = (int(v) for v in counts)
        return model


def _noise_settings(rec: Record) -> dict[str, Any]:
    """``input_noise``, ``angle_noise`` and ``outcome`` of a model record (off and tip where
    absent: older files and models with both off)."""
    return {"input_noise": bool(rec.number("input_noise", integer=True, low=0))
            if "input_noise" in rec else False,
            "angle_noise": rec.number("angle_noise", low=0.0) if "angle_noise" in rec else 0.0,
            "outcome": rec.text("outcome", OUTCOME_NAMES) if "outcome" in rec else "tip"}
