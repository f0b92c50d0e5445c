"""The composition of per-object models: by default the paper's, where each query takes the
prediction of the object whose upper bound ``mu + beta * sigma`` is largest (the worst case a
safe planner must avoid); ``composition="nearest"`` is the alternative of
:mod:`ocgp.models.composition`.

:class:`MultiObjectModel` holds one :class:`~ocgp.models.object_centric.ObjectCentricModel`
per object, feeds each its own observed angle (optionally only objects near the end
effector), and answers with a :class:`CompositePrediction`. :meth:`MultiObjectModel.predict_grid`
answers the same for a set of poses asked about again and again (a planner's grid), reusing
each object's answer while its frame and data stay as they were (:mod:`ocgp.models.grid_cache`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import feature_dim
from ocgp.geometry.outcomes import TIP, Outcome, get_outcome
from ocgp.geometry.shapes import Shape
from ocgp.gp import FitResult, HyperPrior
from ocgp.io.npz import write_npz
from ocgp.models.actions import ACTION_DIM, DEFAULT_ACTION_SCALE
from ocgp.models.composition import COMPOSITIONS, Composition, check_composition, compose
from ocgp.models.defaults import DEFAULT_GP, GPDefaults
from ocgp.models.format import FORMAT_VERSION, model_record, part
from ocgp.models.grid_cache import DEFAULT_FRAME_TOLERANCE, GridCache
from ocgp.models.inputs import check_angles, check_at_least, check_seen, object_batch, robot_batch
from ocgp.models.object_centric import Frame, ObjectCentricModel, prepare_frames
from ocgp.models.pose_noise import check_pose_cov

__all__ = ["ZERO_ANGLE_TOL", "CompositePrediction", "MultiObjectModel"]

Float = NDArray[np.float64]

ZERO_ANGLE_TOL = float(np.deg2rad(1.0))
"""Angles below this (rad, 1 deg) count as zero when far objects' samples are thinned."""


class CompositePrediction(NamedTuple):
    """Per query, the prediction of the object the composition selected."""

    mean: Float
    """``(m,)`` mean tip angle (rad) of the selected object."""
    var: Float
    """``(m,)`` latent variance (rad^2) of the selected object."""
    source: NDArray[np.intp]
    """``(m,)`` index of the selected object (``max_ucb``: whose ``mu + beta * sigma`` was
    largest; ``nearest``: whose frame origin was nearest)."""


class MultiObjectModel:
    """One :class:`ObjectCentricModel` per object, composed by the largest upper bound (or
    another rule of :mod:`ocgp.models.composition`).

    Args:
        models: one model per object, in the environment's object order.
        beta: confidence multiplier of the upper bound ``mu + beta * sigma``.
        update_radius: only objects within this horizontal distance (m) of the end effector
            learn a new point; None to update every object.
        far_keep_every: objects beyond ``update_radius`` still learn one in this many of their
            zero-angle samples (0: none), so that far regions also become known.
        zero_angle_tol: angles below this (rad) count as zero for that thinning.
        composition: ``"max_ucb"`` (the paper's) or ``"nearest"``
            (:mod:`ocgp.models.composition`).
        frame_tolerance: metres an object's frame may move and still keep its cached grid
            answers in :meth:`predict_grid` (:mod:`ocgp.models.grid_cache`; 0: only an
            unmoved frame).
    """

    def __init__(
        self,
        models: Sequence[ObjectCentricModel],
        beta: float = 2.0,
        update_radius: float | None = None,
        far_keep_every: int = 0,
        zero_angle_tol: float = ZERO_ANGLE_TOL,
        composition: Composition = "max_ucb",
        frame_tolerance: float = DEFAULT_FRAME_TOLERANCE,
    ) -> None:
        if len(models) == 0:
            raise InvalidInputError("MultiObjectModel needs at least one object model")
        check_at_least(beta, "beta", 0.0)
        if update_radius is not None:
            check_at_least(update_radius, "update_radius", 0.0, "m or None", strict=True)
        check_at_least(zero_angle_tol, "zero_angle_tol", 0.0, "rad")
        if far_keep_every < 0:
            raise InvalidInputError(f"far_keep_every must be >= 0; got {far_keep_every!r}")
        self.models = list(models)
        self.beta = float(beta)
        self.update_radius = update_radius
        self.far_keep_every = int(far_keep_every)
        self.zero_angle_tol = float(zero_angle_tol)
        self.composition: Composition = check_composition(composition)
        check_at_least(frame_tolerance, "frame_tolerance", 0.0, "m")
        self.frame_tolerance = float(frame_tolerance)
        self._far_counts = np.zeros(len(self.models), dtype=np.int64)
        self._grids: list[GridCache] = []
        self._memo_batch: bytes | None = None
        self._memo: dict[int, tuple[Any, Float, Float]] = {}

    @classmethod
    def build(
        cls,
        n_objects: int,
        object_radii: Sequence[float] | float = 0.04,
        defaults: GPDefaults | None = None,
        features: str = "xy",
        frame: Frame = "rest",
        interaction_radius: float | None = None,
        *,
        beta: float = 2.0,
        update_radius: float | None = None,
        far_keep_every: int = 0,
        zero_angle_tol: float = ZERO_ANGLE_TOL,
        composition: Composition = "max_ucb",
        frame_tolerance: float = DEFAULT_FRAME_TOLERANCE,
        input_noise: bool = False,
        angle_noise: float = 0.0,
        outcome: Outcome | str = TIP,
        shapes: Sequence[Shape | None] | None = None,
        symmetry: bool = False,
        action_inputs: bool = False,
        action_scale: float = DEFAULT_ACTION_SCALE,
    ) -> MultiObjectModel:
        """``n_objects`` fresh object-centric models sharing ``defaults`` (:data:`DEFAULT_GP`
        when None); the keywords are those of the constructor, and ``input_noise``,
        ``angle_noise``, ``outcome``, ``symmetry``, ``action_inputs``, ``action_scale`` and
        each object's shape (``shapes``, None for bottles) those of
        :class:`ObjectCentricModel`."""
        defaults = defaults or DEFAULT_GP
        radii = np.broadcast_to(np.asarray(object_radii, dtype=np.float64), (n_objects,))
        each = [None] * n_objects if shapes is None else list(shapes)
        if len(each) != n_objects:
            raise InvalidInputError(f"shapes has {len(each)} entries; expected one per object "
                                    f"({n_objects})")
        names = get_outcome(outcome, "outcome").output_names
        actions: dict[str, Any] = {}
        if action_inputs:  # the keywords only then: the models as before without them
            actions = {"action_inputs": True, "action_scale": action_scale}
        dim = feature_dim(features) + (ACTION_DIM if action_inputs else 0)
        models = [
            ObjectCentricModel(defaults.make_gp(dim, names), features, frame,
                               float(radii[i]), interaction_radius=interaction_radius,
                               input_noise=input_noise, angle_noise=angle_noise,
                               outcome=outcome, shape=each[i], symmetry=symmetry, **actions)
            for i in range(n_objects)
        ]
        return cls(models, beta=beta, update_radius=update_radius,
                   far_keep_every=far_keep_every, zero_angle_tol=zero_angle_tol,
                   composition=composition, frame_tolerance=frame_tolerance)

    @property
    def n_objects(self) -> int:
        """How many objects (and object models) there are."""
        return len(self.models)

    @property
    def noise_variance(self) -> float:
        """The largest observation noise variance of the objects' GPs (rad^2)."""
        return max(m.noise_variance for m in self.models)

    @property
    def outcome(self) -> Outcome:
        """What the object models learn (the first's; :meth:`build` gives all the same)."""
        return self.models[0].outcome

    @property
    def action_inputs(self) -> bool:
        """Whether some object model takes the commanded push as input (then ``observe``
        and ``predict`` take ``actions``)."""
        return any(m.action_inputs for m in self.models)

    def observe_step(self, robot_pose: ArrayLike, before: ArrayLike, after: ArrayLike,
                     tip_angles: ArrayLike | None = None,
                     pose_cov: ArrayLike | None = None, *,
                     actions: ArrayLike | None = None,
                     seen: ArrayLike | None = None) -> NDArray[np.bool_]:
        """Feed each object's model with its own outcome of one step: the objects' poses
        ``before`` and ``after`` it ``(N, 7)`` and the measured ``tip_angles (N,)``
        (:meth:`ObjectCentricModel.observe_step`); gated and ``seen`` as :meth:`observe`."""
        objects = object_batch(before, self.n_objects)
        targets = self.outcome.targets(objects, object_batch(after, self.n_objects),
                                       tip_angles)
        return self.observe(robot_pose, objects,
                            targets[:, 0] if targets.shape[1] == 1 else targets, pose_cov,
                            actions=actions, seen=seen)

    def predict_outcome_each(self, robot_poses: ArrayLike, object_poses: ArrayLike, *,
                             actions: ArrayLike | None = None) -> tuple[Float, Float]:
        """Each object's outputs for robot poses ``(m, 7)``: mean and latent variance
        ``(N, m, k)`` (:meth:`ObjectCentricModel.predict_outcome`, each in its object's frame
        before the step)."""
        robots = robot_batch(robot_poses)
        objects = object_batch(object_poses, self.n_objects)
        out = [m.predict_outcome(robots, objects[i], actions=actions)
               for i, m in enumerate(self.models)]
        return np.stack([o[0] for o in out]), np.stack([o[1] for o in out])

    def observe(self, robot_pose: ArrayLike, object_poses: ArrayLike,
                tip_angles: ArrayLike, pose_cov: ArrayLike | None = None, *,
                actions: ArrayLike | None = None,
                seen: ArrayLike | None = None) -> NDArray[np.bool_]:
        """Feed each object's model with its own angle, gated by proximity; ``(N,)`` mask added.
        Models of several outputs take ``(N, k)`` targets instead of ``tip_angles`` (one row
        per object; :meth:`observe_step` computes them from the poses before and after a
        step); their far samples are thinned by the tip output (without one: not learnt
        beyond ``update_radius``).

        ``object_poses (N, 7)`` are the (estimated) poses before the move and ``pose_cov``
        their covariances ``(N, 6, 6)`` (world-frame ``[dx, dy, dz, rx, ry, rz]``, m and
        rad), turned into each point's extra noise by models built with ``input_noise``;
        ``actions (2,)`` the step's commanded move (world x-y, m; with action inputs).
        ``seen (N,)`` (None: all): an object the robot did not see this step learns nothing,
        since its outcome was not measured (a World reports its last estimate)."""
        robot = robot_batch(robot_pose)
        visible = check_seen(seen, self.n_objects)
        if robot.shape[0] != 1:
            raise InvalidInputError(f"robot_pose must be one pose (7,); got {robot.shape}")
        objects = object_batch(object_poses, self.n_objects)
        outputs = self.models[0].outputs
        if outputs.k == 1:
            angles = check_angles(tip_angles, self.n_objects, "tip_angles")
            gate = angles
        else:  # (N, k) targets; far samples are thinned by their tip angle, if any
            angles = outputs.targets(tip_angles, self.n_objects, "targets")
            gate = (outputs.tip_column(angles) if outputs.has_tip
                    else np.full(self.n_objects, np.inf))
        covs = None if pose_cov is None else check_pose_cov(pose_cov, self.n_objects)
        added = np.zeros(self.n_objects, dtype=bool)
        for i, model in enumerate(self.models):
            if (visible is not None and not visible[i]) or not self._gate(
                    i, robot[0], objects[i], gate[i]):
                continue
            act = {} if actions is None else {"actions": actions}
            if covs is None:
                added[i] = model.observe(robot, objects[i], angles[i], **act)
            else:
                added[i] = model.observe(robot, objects[i], angles[i], covs[i], **act)
        return added

    def set_pose_covariance(self, pose_cov: ArrayLike | None) -> None:
        """Every object's current pose covariance ``(N, 6, 6)`` (or None: exact poses), which
        :meth:`predict`, :meth:`predict_each` and :meth:`predict_grid` then include as
        input noise in models built with ``input_noise`` (the grid cache recomputes an object
        whose covariance changed). Call it before each decision, with the estimates' own
        covariances; the planner's ``predict(robot_poses, object_poses)`` is unchanged."""
        covs = None if pose_cov is None else check_pose_cov(pose_cov, self.n_objects)
        for i, model in enumerate(self.models):
            model.set_pose_covariance(None if covs is None else covs[i])

    def observation_variance(self, means: ArrayLike, object_poses: ArrayLike) -> Float:
        """Per object, the noise variance ``(N, m)`` an observation with predicted means
        ``(N, m)`` would carry (:meth:`ObjectCentricModel.observation_variance`)."""
        objects = object_batch(object_poses, self.n_objects)
        mu = np.asarray(means, dtype=np.float64).reshape(self.n_objects, -1)
        return np.stack([m.observation_variance(mu[i], objects[i])
                         for i, m in enumerate(self.models)])

    def _gate(self, i: int, robot: Float, obj: Float, angle: float) -> bool:
        if self.update_radius is None:
            return True
        if np.hypot(*(robot[:2] - obj[:2])) <= self.update_radius:
            return True
        if self.far_keep_every == 0 or abs(angle) >= self.zero_angle_tol:
            return False
        self._far_counts[i] += 1
        return bool(self._far_counts[i] % self.far_keep_every == 0)

    def initialise(self, robot_poses: ArrayLike, object_poses: ArrayLike) -> NDArray[np.int64]:
        """Zero-angle samples for every object at robot poses in a known empty region;
        ``(N,)`` counts added."""
        objects = object_batch(object_poses, self.n_objects)
        return np.array([m.initialise(robot_poses, objects[i])
                         for i, m in enumerate(self.models)])

    def initialise_boundary(self, ee_height: float, spacing: float = 0.01) -> NDArray[np.int64]:
        """:meth:`ObjectCentricModel.initialise_boundary` for every object; counts added."""
        return np.array([m.initialise_boundary(ee_height, spacing) for m in self.models])

    def predict_each(self, robot_poses: ArrayLike, object_poses: ArrayLike, *,
                     actions: ArrayLike | None = None) -> tuple[Float, Float]:
        """Per-object means and variances, each ``(N, m)``; ``actions (m, 2)`` the commanded
        moves (with action inputs).

        The answers of the last batch of robot poses are kept per object: asked again about
        the same poses, an object whose pose and :meth:`~ObjectCentricModel.data_key` are as
        they were gives the kept answer (the same numbers; a robust bound asks about one
        batch at several pose sets that move only the nearby objects)."""
        robots = robot_batch(robot_poses)
        objects = object_batch(object_poses, self.n_objects)
        batch = robots.tobytes()
        if actions is not None:
            batch += np.asarray(actions, dtype=np.float64).tobytes()
        if self._memo_batch != batch:
            self._memo_batch, self._memo = batch, {}
        todo = [i for i, m in enumerate(self.models)
                if self._memo.get(i, (None,))[0] != (objects[i].tobytes(), m.data_key())]
        prepare_frames([self.models[i] for i in todo], objects[todo])
        for i in todo:
            m = self.models[i]
            self._memo[i] = ((objects[i].tobytes(), m.data_key()),
                             *(m.predict_checked(robots, objects[i]) if actions is None
                               else m.predict_checked(robots, objects[i], actions)))
        out = [self._memo[i][1:] for i in range(self.n_objects)]
        return np.stack([o[0] for o in out]), np.stack([o[1] for o in out])

    def predict(self, robot_poses: ArrayLike, object_poses: ArrayLike, *,
                actions: ArrayLike | None = None) -> CompositePrediction:
        """For each query, ``(mu_i, sigma_i^2)`` of the object ``i`` the composition selects
        (``max_ucb``: ``i = argmax_i mu_i + beta sigma_i``); ``actions`` as
        :meth:`predict_each`."""
        robots = robot_batch(robot_poses)
        objects = object_batch(object_poses, self.n_objects)
        means, variances = self.predict_each(robots, objects, actions=actions)
        return self._compose(robots, objects, means, variances)

    def predict_grid(self, robot_poses: ArrayLike,
                     object_poses: ArrayLike) -> CompositePrediction:
        """:meth:`predict` for robot poses asked about again and again (a planner's grid).

        Each object's answer on these poses is kept and reused while its data and frame stay
        as they were (within ``frame_tolerance``, :mod:`ocgp.models.grid_cache`); only the
        objects that learnt a point or moved are predicted again. The last two pose sets are
        kept (a planner's grid, and its plots' grid)."""
        if self.action_inputs:
            raise InvalidInputError(
                "predict_grid has no actions; a model with action inputs (gp.action_inputs = "
                "true) answers through predict(..., actions=...)")
        robots = robot_batch(robot_poses)
        objects = object_batch(object_poses, self.n_objects)
        cache = self._grid_cache(robots)
        prepare_frames(self.models, objects)
        out = [cache.values(i, m, objects[i]) for i, m in enumerate(self.models)]
        means = np.stack([o[0] for o in out])
        variances = np.stack([o[1] for o in out])
        return self._compose(cache.robots, objects, means, variances)

    def _grid_cache(self, robots: Float) -> GridCache:
        for cache in self._grids:
            if cache.serves(robots):
                return cache
        cache = GridCache(robots, self.n_objects, self.frame_tolerance)
        self._grids = [cache, *self._grids[:1]]
        return cache

    def _compose(self, robots: Float, objects: Float, means: Float,
                 variances: Float) -> CompositePrediction:
        centres = np.zeros((0, 2))
        if self.composition == "nearest":
            centres = np.stack([m.frame_of(objects[i])[:2] for i, m in enumerate(self.models)])
        mean, var, source = compose(self.composition, means, variances, self.beta,
                                    robots[:, :2], centres)
        return CompositePrediction(mean, var, source)

    def fit_hyperparameters(self, n_restarts: int = 0,
                            rng: np.random.Generator | int | None = None,
                            min_points: int = 10,
                            prior: HyperPrior | None = None) -> list[FitResult | None]:
        """Fit each object's GP that has at least ``min_points`` observed points (boundary
        samples do not count: all zeros, they would make the fit degenerate); None for the
        others. ``prior``: MAP with it for each (None: maximum likelihood)."""
        return [m.fit_hyperparameters(n_restarts, rng, prior=prior)
                if m.n_observed >= min_points else None for m in self.models]

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """The settings as plain arrays, each object's model under ``obj<i>/``."""
        arrays: dict[str, NDArray[np.generic]] = {
            "kind": np.array("multi_object"),
            "format_version": np.array(FORMAT_VERSION),
            "n_objects": np.array(self.n_objects),
            "beta": np.array(self.beta),
            "update_radius": np.array(np.nan if self.update_radius is None
                                      else self.update_radius),
            "far_keep_every": np.array(self.far_keep_every),
            "zero_angle_tol": np.array(self.zero_angle_tol),
            "composition": np.array(self.composition),
            "frame_tolerance": np.array(self.frame_tolerance),
            "far_counts": self._far_counts.copy(),
        }
        for i, model in enumerate(self.models):
            arrays.update({f"obj{i}/{k}": v for k, v in model.to_arrays().items()})
        return arrays

    @classmethod
    def from_arrays(cls, data: Mapping[str, ArrayLike], source: str = "arrays", *,
                    prefix: str = "") -> MultiObjectModel:
        """Rebuild a model from :meth:`to_arrays`, checking every array (InvalidInputError
        naming ``source`` and the key, ``prefix + key`` in the file)."""
        rec = model_record(data, source, prefix, "multi_object")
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
        composition = (rec.text("composition", COMPOSITIONS) if "composition" in rec
                       else "max_ucb")
        tolerance = (rec.number("frame_tolerance", low=0.0) if "frame_tolerance" in rec
                     else DEFAULT_FRAME_TOLERANCE)
        models = [ObjectCentricModel.from_arrays(part(data, f"obj{i}/"), source,
                                                 prefix=f"{prefix}obj{i}/") for i in range(n)]
        with rec.checking():
            model = cls(models, beta=beta, update_radius=None if math.isnan(radius) else radius,
                        far_keep_every=far_keep_every, zero_angle_tol=zero_angle_tol,
                        composition=check_composition(composition),
                        frame_tolerance=tolerance)
        if far_counts is not None:
            model._far_counts = far_counts
        return model

    def save(self, path: str | Path) -> None:
        """Write every object's GP and the composition settings to one ``.npz`` (no pickle)."""
        write_npz(path, self.to_arrays())
