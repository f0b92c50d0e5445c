"""Tipping models: the object-centric GP per object, the full-state baseline, and their composition.

Data convention (quasi-static, paper Sec. IV): an observation pairs the end-effector pose at the
end of a move with the tip angle it produced, and the object's pose *before* that move (the
frame the move was made in). Predictions ask "if the end effector goes to x, given the objects'
current poses, what angle results?", so both sides use the same frame.

Object-centric frame: by default the object's *rest frame* (:func:`ocgp.geometry.rest_pose`):
its pose with any tilt undone about the base pivot. The paper's literal choice, the object's
full current pose, is ``frame="pose"``; for a bottle held tipped it maps every angle to the same
contact point on the bottle's side, so the rest frame is what keeps the input a function.

Interaction radius: when set, the object is taken as unaffected by the robot beyond that
distance of its axis (the paper's assumption that the robot, not other objects, causes what is
measured): points beyond it are not learnt, and predictions there are angle 0 with zero
variance. ``interaction_radius=None`` keeps the paper's plain behaviour.

Files: each model's ``save`` writes one ``.npz`` of plain arrays (no pickle) with a
``format_version`` (:data:`FORMAT_VERSION`); :func:`load_model` checks everything it reads
and refuses a damaged or altered file with one line naming it and what is wrong.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import (
    FEATURE_DIMS,
    check_pose,
    feature_dim,
    features,
    rest_pose,
    to_object_frame,
)
from ocgp.gp import RBF, OnlineGP
from ocgp.gp import online as gp_online
from ocgp.gp.kernels import POSITIVE_RANGE
from ocgp.gp.online import Record, read_npz

__all__ = [
    "FORMAT_VERSION",
    "CompositePrediction",
    "FullStateModel",
    "GPDefaults",
    "MultiObjectModel",
    "ObjectCentricModel",
    "boundary_count",
    "initial_robot_poses",
    "load_model",
    "model_from_arrays",
    "read_model_file",
]

Frame = Literal["rest", "pose"]
ObjectState = Literal["xy", "xyz", "pose"]

FORMAT_VERSION = 1
"""Version of the model file format, saved as ``format_version``. Files written before it
existed have none; they load if they are otherwise valid. A newer version is refused."""

_SCALE_RANGE = tuple(math.sqrt(v) for v in POSITIVE_RANGE)
"""Range of a standard deviation or lengthscale: its square stays in the GP's range."""


@dataclass(frozen=True)
class GPDefaults:
    """Default hyperparameters in object-frame units (metres, radians).

    ``lengthscale`` 2 cm: a bottle's tip angle goes from 0 to tens of degrees over a few
    centimetres of push. ``signal_std`` 0.3 rad (17 deg): prior uncertainty about an angle never
    seen. ``noise_std`` 0.5 deg: the tip-angle sensor noise.
    """

    lengthscale: float = 0.02
    signal_std: float = 0.3
    noise_std: float = float(np.deg2rad(0.5))

    def __post_init__(self) -> None:
        lo, hi = _SCALE_RANGE
        for name in ("lengthscale", "signal_std", "noise_std"):
            value = getattr(self, name)
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise InvalidInputError(
                    f"GPDefaults.{name} must be a number; got {describe(value)}") from None
            if not lo <= number <= hi:  # also refuses NaN
                raise InvalidInputError(
                    f"GPDefaults.{name}={number!r} is out of range; expected {lo:g} to {hi:g} "
                    "(so that its square stays finite)")

    def make_gp(self, input_dim: int) -> OnlineGP:
        """A fresh zero-mean :class:`OnlineGP` with these hyperparameters.

        Hyperparameter fitting searches lengthscales of 1 mm to 1 m, signal variances of
        1e-4 to 4 and noise variances of 1e-8 to 0.1, each widened to include the value given.
        """
        ls, var, noise = float(self.lengthscale), self.signal_std**2, self.noise_std**2
        return OnlineGP(
            RBF(lengthscale=ls, variance=var, lengthscale_bounds=(min(1e-3, ls), max(1.0, ls)),
                variance_bounds=(min(1e-4, var), max(4.0, var))),
            noise_variance=noise,
            noise_variance_bounds=(min(1e-8, noise), max(1e-1, noise)),
            input_dim=input_dim,
        )


def boundary_count(interaction_radius: float, spacing: float) -> int:
    """How many known-zero samples :meth:`ObjectCentricModel.initialise_boundary` puts on an
    interaction circle of this radius (m) at this spacing (m): at least 8."""
    return max(8, int(np.ceil(2 * np.pi * interaction_radius / spacing)))


def _finite_at_least(value: object, name: str, low: float, unit: str = "",
                     strict: bool = False) -> None:
    """Raise naming ``name`` unless ``value`` is a finite number ``>= low`` (``> low`` if
    ``strict``): an inf radius or beta would turn into inf or NaN further on."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and (number > low if strict else number >= low)):
        bound = "" if low == -math.inf else f" {'>' if strict else '>='} {low:g}"
        raise InvalidInputError(
            f"{name} must be a finite number{bound} {unit}".rstrip() + f"; got {describe(value)}")


def _angles(value: object, n: int, name: str) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64)).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(
            f"{name} must be {n} finite angle(s) in radians; got {describe(arr)}"
        )
    return arr


def _robot_batch(robot_poses: object) -> np.ndarray:
    poses = check_pose(robot_poses, "robot_poses")
    return poses.reshape(-1, 7)


def _object_batch(object_poses: object, n_objects: int | None = None) -> np.ndarray:
    poses = check_pose(object_poses, "object_poses").reshape(-1, 7)
    if n_objects is not None and poses.shape[0] != n_objects:
        raise InvalidInputError(
            f"object_poses has {poses.shape[0]} poses; this model was built for {n_objects}"
        )
    return poses


def initial_robot_poses(
    rng: np.random.Generator,
    centre_xy: Sequence[float],
    half_extent: Sequence[float],
    count: int,
    ee_height: float,
) -> np.ndarray:
    """``count`` end-effector poses drawn uniformly in a known empty box around the start.

    The paper initialises every GP with zero-angle samples there; returns ``(count, 7)``.
    """
    if count < 0:
        raise InvalidInputError(f"init count must be >= 0; got {count}")
    cx, cy = (float(v) for v in centre_xy)
    hx, hy = (float(v) for v in half_extent)
    xy = rng.uniform([cx - hx, cy - hy], [cx + hx, cy + hy], size=(count, 2))
    poses = np.zeros((count, 7))
    poses[:, :2] = xy
    poses[:, 2] = ee_height
    poses[:, 6] = 1.0
    return poses


class ObjectCentricModel:
    """One object's GP on the robot pose expressed in that object's frame (the paper's method).

    Args:
        gp: the GP to learn into; a fresh one with :class:`GPDefaults` when None.
        features: the feature map of :func:`ocgp.geometry.features`.
        frame: ``"rest"`` (tilt undone about the base pivot) or ``"pose"`` (the paper's
            literal current pose).
        object_radius: base radius (m), for the rest frame's pivot.
        base_offset: body origin height above its base along its axis (m).
        interaction_radius: beyond this horizontal distance from the object's axis (m) the
            object is taken as unaffected; None for no radius.
    """

    def __init__(
        self,
        gp: OnlineGP | None = None,
        features: str = "xy",
        frame: Frame = "rest",
        object_radius: float = 0.04,
        base_offset: float = 0.0,
        interaction_radius: float | None = None,
    ) -> None:
        dim = feature_dim(features)
        if frame not in ("rest", "pose"):
            raise InvalidInputError(f"frame must be 'rest' or 'pose'; got {frame!r}")
        _finite_at_least(object_radius, "object_radius", 0.0, "m", strict=True)
        _finite_at_least(base_offset, "base_offset", -math.inf, "m")
        if interaction_radius is not None:
            _finite_at_least(interaction_radius, "interaction_radius", 0.0, "m or None",
                             strict=True)
        self.gp = GPDefaults().make_gp(dim) if gp is None else gp
        if self.gp.input_dim not in (None, dim):
            raise InvalidInputError(
                f"gp has input_dim={self.gp.input_dim} but features={features!r} gives {dim}"
            )
        self.features = features
        self.frame = frame
        self.object_radius = float(object_radius)
        self.base_offset = float(base_offset)
        self.interaction_radius = None if interaction_radius is None else float(interaction_radius)
        self.n_skipped = 0
        self.n_observed = 0
        self._frame_key: tuple | None = None
        self._frame_value = np.zeros(7)

    @property
    def noise_variance(self) -> float:
        return self.gp.noise_variance

    def object_frame(self, object_pose: object) -> np.ndarray:
        """The frame (``(..., 7)`` pose) the robot is expressed in for ``object_pose``.

        The last single-pose answer is cached: a planner asks about the same object pose many
        times per decision.
        """
        pose = check_pose(object_pose, "object_pose")
        key = None
        if pose.ndim == 1:
            key = (pose.tobytes(), self.frame, self.object_radius, self.base_offset)
            if key == self._frame_key:
                return self._frame_value.copy()
        if self.frame == "rest":
            frame = rest_pose(pose, self.object_radius, self.base_offset)
        else:
            frame = pose
        if key is not None:
            self._frame_key, self._frame_value = key, frame.copy()
        return frame

    def local_poses(self, robot_poses: object, object_pose: object) -> np.ndarray:
        """Robot poses ``(m, 7)`` in the object's frame (object pose broadcast or ``(m, 7)``)."""
        return to_object_frame(_robot_batch(robot_poses), self.object_frame(object_pose))

    def _in_range(self, local: np.ndarray) -> np.ndarray:
        if self.interaction_radius is None:
            return np.ones(local.shape[0], dtype=bool)
        return np.hypot(local[:, 0], local[:, 1]) <= self.interaction_radius

    def observe(self, robot_pose: object, object_pose: object, y: object) -> bool:
        """Learn that the robot at ``robot_pose`` made this object tip by ``y`` (rad).

        Returns whether the point was added (False beyond the interaction radius).
        """
        return bool(self.observe_many(robot_pose, object_pose, y)[0])

    def observe_many(self, robot_poses: object, object_poses: object, ys: object) -> np.ndarray:
        """Batch of :meth:`observe`; ``object_poses`` is one pose or one per robot pose."""
        local = self.local_poses(robot_poses, object_poses)
        ys = _angles(ys, local.shape[0], "y")
        keep = self._in_range(local)
        self.n_skipped += int(np.sum(~keep))
        self.n_observed += int(np.sum(keep))
        if np.any(keep):
            self.gp.add(features(local[keep], self.features), ys[keep])
        return keep

    def initialise(self, robot_poses: object, object_pose: object) -> int:
        """Add zero-angle samples at robot poses known to leave the object untouched."""
        local = self.local_poses(robot_poses, object_pose)
        return int(np.sum(self.observe_many(robot_poses, object_pose, np.zeros(local.shape[0]))))

    def initialise_boundary(self, ee_height: float, spacing: float = 0.01) -> int:
        """Zero-angle samples on the interaction-radius circle, in the object's own frame.

        Beyond the radius the object is known to be unaffected; these samples carry that
        knowledge into the GP, so that its uncertainty shrinks smoothly towards the boundary
        and a safe explorer can enter the circle from outside (otherwise the known region ends
        in a wall of prior uncertainty). They move with the object. Returns how many were added.
        """
        if self.interaction_radius is None:
            raise InvalidInputError("initialise_boundary needs an interaction_radius")
        _finite_at_least(spacing, "spacing", 0.0, "m", strict=True)
        r = self.interaction_radius
        count = boundary_count(r, spacing)
        if self.gp.n + count > gp_online.MAX_POINTS:  # before allocating the samples
            raise InvalidInputError(
                f"{count:,} boundary samples (interaction radius {r:g} m, spacing {spacing:g} m) "
                f"would take the GP over its limit of {gp_online.MAX_POINTS:,} points; use a "
                "larger spacing"
            )
        angle = np.arange(count) * (2 * np.pi / count)
        local = np.zeros((count, 7))
        local[:, 0], local[:, 1], local[:, 2], local[:, 6] = (r * np.cos(angle),
                                                              r * np.sin(angle), ee_height, 1.0)
        self.gp.add(features(local, self.features), np.zeros(count))
        return count

    def predict(self, robot_poses: object, object_pose: object) -> tuple[np.ndarray, np.ndarray]:
        """Mean and latent variance ``(m,)`` of the tip angle for robot poses ``(m, 7)``.

        Beyond the interaction radius the answer is angle 0 with variance 0 (unaffected).
        """
        return self._predict_checked(_robot_batch(robot_poses), object_pose)

    def _predict_checked(self, robots: np.ndarray, object_pose: object
                         ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`predict` for robot poses ``(m, 7)`` already validated (by the composite,
        which asks every object about the same batch)."""
        frame = self.object_frame(object_pose)
        if self.interaction_radius is not None and self.frame == "rest" and frame.ndim == 1:
            # The rest frame's z axis is the world's: local and world horizontal distances
            # agree, so only the points near the object need transforming.
            inside = (np.hypot(robots[:, 0] - frame[0], robots[:, 1] - frame[1])
                      <= self.interaction_radius)
            local = to_object_frame(robots[inside], frame)
        else:
            local = to_object_frame(robots, frame)
            inside = self._in_range(local)
            local = local[inside]
        if np.all(inside):
            return self.gp.predict(features(local, self.features))
        mean = np.zeros(robots.shape[0])
        var = np.zeros(robots.shape[0])
        if local.shape[0]:
            mean[inside], var[inside] = self.gp.predict(features(local, self.features))
        return mean, var

    def fit_hyperparameters(self, n_restarts: int = 0, rng: object = None):
        """Maximum-likelihood hyperparameters from the data gathered so far."""
        return self.gp.fit_hyperparameters(n_restarts=n_restarts, rng=rng)

    def to_arrays(self) -> dict[str, np.ndarray]:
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
        return arrays

    @classmethod
    def from_arrays(cls, data: Mapping[str, np.ndarray], source: str = "arrays", *,
                    prefix: str = "") -> ObjectCentricModel:
        """Rebuild a model from :meth:`to_arrays`, checking every array (InvalidInputError
        naming ``source`` and the key, ``prefix + key`` in the file)."""
        rec = _model_record(data, source, prefix, "object_centric")
        feats = rec.text("features", sorted(FEATURE_DIMS))
        frame = rec.text("frame", ("rest", "pose"))
        object_radius = rec.number("object_radius", positive=True)
        base_offset = rec.number("base_offset")
        radius = rec.number("interaction_radius", positive=True, allow_nan=True)
        counts = rec.array("counts", (2,), integer=True, low=0) if "counts" in rec else None
        gp = OnlineGP.from_arrays(_part(data, "gp/"), source=source, prefix=f"{prefix}gp/")
        with rec.checking():
            model = cls(gp, feats, frame, object_radius,  # type: ignore[arg-type]
                        base_offset, None if math.isnan(radius) else radius)
        if counts is not None:
            model.n_observed, model.n_skipped = (int(v) for v in counts)
        return model

    def save(self, path: str | Path) -> None:
        """Write the GP and the frame settings to one ``.npz`` (no pickle)."""
        np.savez_compressed(path, **self.to_arrays())


class CompositePrediction(NamedTuple):
    """The paper's composition: per query, the prediction of the object with the highest UCB."""

    mean: np.ndarray
    """``(m,)`` mean tip angle (rad) of the selected object."""
    var: np.ndarray
    """``(m,)`` latent variance (rad^2) of the selected object."""
    source: np.ndarray
    """``(m,)`` index of the object whose ``mu + beta * sigma`` was largest."""


class MultiObjectModel:
    """One :class:`ObjectCentricModel` per object, composed by the largest upper bound.

    Args:
        models: one model per object, in the environment's object order.
        beta: confidence multiplier of the upper bound ``mu + beta * sigma``.
        update_radius: only objects within this horizontal distance (m) of the end effector
            learn a new point; None to update every object.
        far_keep_every: objects beyond ``update_radius`` still learn one in this many of their
            zero-angle samples (0: none), so that far regions also become known.
        zero_angle_tol: angles below this (rad) count as zero for that thinning.
    """

    def __init__(
        self,
        models: Sequence[ObjectCentricModel],
        beta: float = 2.0,
        update_radius: float | None = None,
        far_keep_every: int = 0,
        zero_angle_tol: float = float(np.deg2rad(1.0)),
    ) -> None:
        if len(models) == 0:
            raise InvalidInputError("MultiObjectModel needs at least one object model")
        _finite_at_least(beta, "beta", 0.0)
        if update_radius is not None:
            _finite_at_least(update_radius, "update_radius", 0.0, "m or None", strict=True)
        _finite_at_least(zero_angle_tol, "zero_angle_tol", 0.0, "rad")
        if far_keep_every < 0:
            raise InvalidInputError(f"far_keep_every must be >= 0; got {far_keep_every!r}")
        self.models = list(models)
        self.beta = float(beta)
        self.update_radius = update_radius
        self.far_keep_every = int(far_keep_every)
        self.zero_angle_tol = float(zero_angle_tol)
        self._far_counts = np.zeros(len(self.models), dtype=np.int64)

    @classmethod
    def build(
        cls,
        n_objects: int,
        object_radii: Sequence[float] | float = 0.04,
        defaults: GPDefaults | None = None,
        features: str = "xy",
        frame: Frame = "rest",
        interaction_radius: float | None = None,
        **kwargs: object,
    ) -> MultiObjectModel:
        """``n_objects`` fresh object-centric models sharing defaults."""
        defaults = defaults or GPDefaults()
        radii = np.broadcast_to(np.asarray(object_radii, dtype=np.float64), (n_objects,))
        models = [
            ObjectCentricModel(defaults.make_gp(feature_dim(features)), features, frame,
                               float(radii[i]), interaction_radius=interaction_radius)
            for i in range(n_objects)
        ]
        return cls(models, **kwargs)  # type: ignore[arg-type]

    @property
    def n_objects(self) -> int:
        return len(self.models)

    @property
    def noise_variance(self) -> float:
        return max(m.noise_variance for m in self.models)

    def observe(self, robot_pose: object, object_poses: object, tip_angles: object) -> np.ndarray:
        """Feed each object's model with its own angle, gated by proximity; ``(N,)`` mask added."""
        robot = _robot_batch(robot_pose)
        if robot.shape[0] != 1:
            raise InvalidInputError(f"robot_pose must be one pose (7,); got {robot.shape}")
        objects = _object_batch(object_poses, self.n_objects)
        angles = _angles(tip_angles, self.n_objects, "tip_angles")
        added = np.zeros(self.n_objects, dtype=bool)
        for i, model in enumerate(self.models):
            if not self._gate(i, robot[0], objects[i], angles[i]):
                continue
            added[i] = model.observe(robot, objects[i], angles[i])
        return added

    def _gate(self, i: int, robot: np.ndarray, obj: np.ndarray, angle: float) -> bool:
        if self.update_radius is None:
            return True
        if np.hypot(*(robot[:2] - obj[:2])) <= self.update_radius:
            return True
        if self.far_keep_every == 0 or abs(angle) >= self.zero_angle_tol:
            return False
        self._far_counts[i] += 1
        return self._far_counts[i] % self.far_keep_every == 0

    def initialise(self, robot_poses: object, object_poses: object) -> np.ndarray:
        """Zero-angle samples for every object at robot poses in a known empty region."""
        objects = _object_batch(object_poses, self.n_objects)
        return np.array([m.initialise(robot_poses, objects[i])
                         for i, m in enumerate(self.models)])

    def initialise_boundary(self, ee_height: float, spacing: float = 0.01) -> np.ndarray:
        """:meth:`ObjectCentricModel.initialise_boundary` for every object; counts added."""
        return np.array([m.initialise_boundary(ee_height, spacing) for m in self.models])

    def predict_each(self, robot_poses: object, object_poses: object) -> tuple[np.ndarray,
                                                                              np.ndarray]:
        """Per-object means and variances, each ``(N, m)``."""
        robots = _robot_batch(robot_poses)
        objects = _object_batch(object_poses, self.n_objects)
        out = [m._predict_checked(robots, objects[i]) for i, m in enumerate(self.models)]
        return np.stack([o[0] for o in out]), np.stack([o[1] for o in out])

    def predict(self, robot_poses: object, object_poses: object) -> CompositePrediction:
        """For each query, ``(mu_i, sigma_i^2)`` of ``i = argmax_i mu_i + beta sigma_i``."""
        means, variances = self.predict_each(robot_poses, object_poses)
        upper = means + self.beta * np.sqrt(variances)
        source = np.argmax(upper, axis=0)
        cols = np.arange(means.shape[1])
        return CompositePrediction(means[source, cols], variances[source, cols], source)

    def fit_hyperparameters(self, n_restarts: int = 0, rng: object = None, min_points: int = 10):
        """Fit each object's GP that has at least ``min_points`` observed points (boundary
        samples do not count: all zeros, they would make the fit degenerate)."""
        return [m.fit_hyperparameters(n_restarts, rng) if m.n_observed >= min_points else None
                for m in self.models]

    def to_arrays(self) -> dict[str, np.ndarray]:
        arrays: dict[str, np.ndarray] = {
            "kind": np.array("multi_object"),
            "format_version": np.array(FORMAT_VERSION),
            "n_objects": np.array(self.n_objects),
            "beta": np.array(self.beta),
            "update_radius": np.array(np.nan if self.update_radius is None
                                      else self.update_radius),
            "far_keep_every": np.array(self.far_keep_every),
            "zero_angle_tol": np.array(self.zero_angle_tol),
            "far_counts": self._far_counts.copy(),
        }
        for i, model in enumerate(self.models):
            arrays.update({f"obj{i}/{k}": v for k, v in model.to_arrays().items()})
        return arrays

    @classmethod
    def from_arrays(cls, data: Mapping[str, np.ndarray], source: str = "arrays", *,
                    prefix: str = "") -> MultiObjectModel:
        """Rebuild a model from :meth:`to_arrays`, checking every array (InvalidInputError
        naming ``source`` and the key, ``prefix + key`` in the file)."""
        rec = _model_record(data, source, prefix, "multi_object")
        n = int(rec.number("n_objects", integer=True, low=1))
        absent = next((i for i in range(min(n, len(data) + 1)) if f"obj{i}/kind" not in data),
                      None)
        if absent is not None:
            rec.fail(f"{rec.name('n_objects')} is {n} but there are no arrays "
                     f"{rec.name(f'obj{absent}/...')} for object {absent}")
        beta = rec.number("beta", low=0.0)
        radius = rec.number("update_radius", positive=True, allow_nan=True)
        far_keep_every = int(rec.number("far_keep_every", integer=True, low=0))
        zero_angle_tol = rec.number("zero_angle_tol", low=0.0)
        far_counts = (rec.array("far_counts", (n,), integer=True, low=0)
                      if "far_counts" in rec else None)
        models = [ObjectCentricModel.from_arrays(_part(data, f"obj{i}/"), source,
                                                 prefix=f"{prefix}obj{i}/") for i in range(n)]
        with rec.checking():
            model = cls(models, beta=beta, update_radius=None if math.isnan(radius) else radius,
                        far_keep_every=far_keep_every, zero_angle_tol=zero_angle_tol)
        if far_counts is not None:
            model._far_counts = far_counts
        return model

    def save(self, path: str | Path) -> None:
        """Write every object's GP and the composition settings to one ``.npz`` (no pickle)."""
        np.savez_compressed(path, **self.to_arrays())


_STATE_DIMS = {"xy": 2, "xyz": 3, "pose": 7}


class FullStateModel:
    """The paper's baseline: one GP on world-frame robot and object states.

    The input is the robot's world position (``robot_state``) followed by every object's
    world state (``object_state``: positions ``"xy"``/``"xyz"``, or ``"pose"`` with the
    sign-canonicalised quaternion); the target is the largest tip angle in the scene.
    """

    def __init__(
        self,
        n_objects: int,
        gp: OnlineGP | None = None,
        object_state: ObjectState = "xy",
        robot_state: Literal["xy", "xyz"] = "xy",
    ) -> None:
        if n_objects < 1:
            raise InvalidInputError(f"n_objects must be >= 1; got {n_objects!r}")
        if object_state not in _STATE_DIMS:
            raise InvalidInputError(
                f"object_state must be one of {sorted(_STATE_DIMS)}; got {object_state!r}"
            )
        if robot_state not in ("xy", "xyz"):
            raise InvalidInputError(f"robot_state must be 'xy' or 'xyz'; got {robot_state!r}")
        self.n_objects = int(n_objects)
        self.object_state = object_state
        self.robot_state = robot_state
        dim = self.input_dim
        self.gp = GPDefaults().make_gp(dim) if gp is None else gp
        if self.gp.input_dim not in (None, dim):
            raise InvalidInputError(f"gp has input_dim={self.gp.input_dim}; expected {dim}")

    @property
    def input_dim(self) -> int:
        return _STATE_DIMS[self.robot_state] + self.n_objects * _STATE_DIMS[self.object_state]

    @property
    def noise_variance(self) -> float:
        return self.gp.noise_variance

    def inputs(self, robot_poses: object, object_poses: object) -> np.ndarray:
        """GP inputs ``(m, input_dim)`` for robot poses ``(m, 7)`` and one scene ``(N, 7)``."""
        robots = _robot_batch(robot_poses)
        objects = _object_batch(object_poses, self.n_objects)
        robot_part = features(robots, self.robot_state)
        object_part = features(objects, self.object_state).reshape(-1)
        return np.hstack([robot_part, np.broadcast_to(object_part,
                                                      (robots.shape[0], object_part.size))])

    def observe(self, robot_pose: object, object_poses: object, tip_angles: object) -> bool:
        """Learn the largest tip angle of the scene at this robot pose and object state."""
        angles = _angles(tip_angles, self.n_objects, "tip_angles")
        self.gp.add(self.inputs(robot_pose, object_poses), [float(np.max(angles))])
        return True

    def initialise(self, robot_poses: object, object_poses: object) -> int:
        X = self.inputs(robot_poses, object_poses)
        self.gp.add(X, np.zeros(X.shape[0]))
        return X.shape[0]

    def predict(self, robot_poses: object, object_poses: object) -> tuple[np.ndarray, np.ndarray]:
        """Mean and latent variance ``(m,)`` of the scene's largest tip angle."""
        return self.gp.predict(self.inputs(robot_poses, object_poses))

    def fit_hyperparameters(self, n_restarts: int = 0, rng: object = None):
        return self.gp.fit_hyperparameters(n_restarts=n_restarts, rng=rng)

    def to_arrays(self) -> dict[str, np.ndarray]:
        arrays = {f"gp/{k}": v for k, v in self.gp.to_arrays().items()}
        arrays.update(kind=np.array("full_state"), format_version=np.array(FORMAT_VERSION),
                      n_objects=np.array(self.n_objects),
                      object_state=np.array(self.object_state),
                      robot_state=np.array(self.robot_state))
        return arrays

    @classmethod
    def from_arrays(cls, data: Mapping[str, np.ndarray], source: str = "arrays", *,
                    prefix: str = "") -> FullStateModel:
        """Rebuild a model from :meth:`to_arrays`, checking every array (InvalidInputError
        naming ``source`` and the key, ``prefix + key`` in the file)."""
        rec = _model_record(data, source, prefix, "full_state")
        n = int(rec.number("n_objects", integer=True, low=1))
        object_state = rec.text("object_state", sorted(_STATE_DIMS))
        robot_state = rec.text("robot_state", ("xy", "xyz"))
        gp = OnlineGP.from_arrays(_part(data, "gp/"), source=source, prefix=f"{prefix}gp/")
        with rec.checking():
            return cls(n, gp, object_state, robot_state)  # type: ignore[arg-type]

    def save(self, path: str | Path) -> None:
        np.savez_compressed(path, **self.to_arrays())


Model = MultiObjectModel | FullStateModel | ObjectCentricModel
_KINDS: dict[str, type[MultiObjectModel] | type[FullStateModel] | type[ObjectCentricModel]] = {
    "multi_object": MultiObjectModel, "full_state": FullStateModel,
    "object_centric": ObjectCentricModel}


def _part(data: Mapping[str, np.ndarray], prefix: str) -> dict[str, np.ndarray]:
    """The arrays of ``data`` under ``prefix``, with the prefix taken off their keys."""
    return {k[len(prefix):]: v for k, v in data.items() if k.startswith(prefix)}


def _model_record(data: Mapping[str, np.ndarray], source: str, prefix: str, kind: str) -> Record:
    """A :class:`Record` of a saved model of ``kind``, its kind and format version checked."""
    rec = Record(data, source, prefix)
    rec.version(FORMAT_VERSION)
    rec.text("kind", (kind,))
    return rec


def read_model_file(path: str | Path) -> dict[str, np.ndarray]:
    """Every array of the model file at ``path``, read with the checks of
    :func:`ocgp.gp.online.read_npz` (missing, not an archive, truncated, corrupt, pickled)."""
    return read_npz(path, "an ocgp model file", "re-create it with ocgp fit")


def model_from_arrays(data: Mapping[str, np.ndarray], source: str = "arrays") -> Model:
    """The model saved in ``data`` (the arrays of a model file), of whichever kind it is."""
    rec = Record(data, source)
    if "kind" not in rec:
        rec.fail("no array 'kind'; not an ocgp model file (expected the .npz written by "
                 "ocgp fit or a model's save)")
    return _KINDS[rec.text("kind", tuple(_KINDS))].from_arrays(data, source)


def load_model(path: str | Path) -> Model:
    """Load any model written by a ``save`` method (``.npz``, no pickle).

    A missing, damaged or altered file raises one InvalidInputError naming it and what is
    wrong: not an archive, truncated or corrupt, pickled, a missing key, a wrong dtype or
    shape, NaN or inf, an unknown format version, or a GP whose factor does not fit its data.
    """
    return model_from_arrays(read_model_file(path), str(path))
