"""Models learnt from a robot log: one object-centric GP per object, or the full-state
baseline, each fed the log's training pairs (:meth:`~ocgp.robotlog.RobotLog.pairs`).

Their GP hyperparameters default to :data:`ocgp.models.DEFAULT_GP` (re-exported here as
``DEFAULT_GP``), the one source the experiments and ``ocgp fit`` read too. Its ``kind`` picks
the exact GP or the bounded one (``"sparse"``: exact up to ``budget`` points, then summarised
on at most ``budget`` support points, so any length of log fits in bounded memory; the size
limits of :func:`~ocgp.robotlog.size.check_fit_size` are the exact GP's and do not apply).

Hyperparameters of a bounded GP can only be fitted while it still holds its data: with
``fit_hyperparameters`` each GP learns the log's pairs in order until it holds
``min(budget, MAX_FIT_POINTS)`` points (boundary samples included), is fitted there, and
learns the rest with the fitted values. A log that fits in that many points is fitted on
all of it, as the exact GP is.

Fitting is MAP with :func:`ocgp.models.priors.physical_prior` of the ``defaults`` by default
(``prior="physical"``: a lengthscale below the sensing resolution or a noise below the
sensor's needs evidence; ``docs/gp_fitting.md``); ``prior=None`` is the plain
maximum-likelihood fit. A :class:`~ocgp.gp.FitWarning` of a fit is re-issued with the
object's name in front (``tipping3: the fit is over-confident ...``).

Example::

    log = read_log("episode.csv")
    model = fit_model(log, interaction_radius=0.10)
    mean, var, source = model.predict(robot_poses, log.object_poses[-1])
"""

from __future__ import annotations

import warnings
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.gp import FitResult, FitWarning, HyperPrior
from ocgp.gp import fit as gp_fit
from ocgp.models import (
    DEFAULT_GP,
    FullStateModel,
    GPDefaults,
    Model,
    MultiObjectModel,
    ObjectCentricModel,
    boundary_count,
)
from ocgp.models.priors import physical_prior
from ocgp.robotlog.schema import Floats, RobotLog, check_stride
from ocgp.robotlog.size import check_fit_size

__all__ = [
    "DEFAULT_BOUNDARY_SPACING",
    "DEFAULT_GP",
    "DEFAULT_INTERACTION_RADIUS",
    "DEFAULT_OBJECT_RADIUS",
    "MIN_FIT_POINTS",
    "boundary_samples",
    "check_fit_room",
    "fit_cap",
    "fit_full_state",
    "fit_model",
    "fit_named",
    "object_radii_of",
    "observe_log",
    "resolve_prior",
]

MIN_FIT_POINTS = 10
"""Hyperparameters are fitted only for objects with at least this many logged points."""

DEFAULT_OBJECT_RADIUS = 0.04
"""Base radius (m) of an object whose log gives none."""

DEFAULT_INTERACTION_RADIUS = 0.10
"""Beyond this distance (m) from its axis an object is taken as unaffected (``fit_model``,
``ocgp fit``)."""

DEFAULT_BOUNDARY_SPACING = 0.01
"""Spacing (m) of the known-zero samples on the interaction circle (``fit_model``,
``ocgp fit``)."""

Seed = np.random.Generator | int | None
PriorChoice = HyperPrior | Literal["physical"] | None
"""A fit's prior: a :class:`~ocgp.gp.HyperPrior`, ``"physical"`` (the defaults'
:func:`~ocgp.models.priors.physical_prior`) or None (maximum likelihood)."""


def resolve_prior(prior: PriorChoice, defaults: GPDefaults) -> HyperPrior | None:
    """The :class:`~ocgp.gp.HyperPrior` that ``prior`` names for GPs of ``defaults``."""
    if prior == "physical":
        return physical_prior(defaults)
    if prior is None or isinstance(prior, HyperPrior):
        return prior
    raise InvalidInputError(f"prior must be 'physical', None or an ocgp.gp.HyperPrior; got "
                            f"{describe(prior)}")


def fit_named(model: ObjectCentricModel | FullStateModel, label: str, n_restarts: int,
              rng: Seed, prior: HyperPrior | None) -> FitResult:
    """``model.fit_hyperparameters(...)``, its :class:`~ocgp.gp.FitWarning` re-issued with
    ``label`` (the object's name) in front; other warnings pass as they came."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = model.fit_hyperparameters(n_restarts=n_restarts, rng=rng, prior=prior)
    for w in caught:
        if issubclass(w.category, FitWarning):
            warnings.warn(w.category(f"{label}: {w.message}"), stacklevel=2)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return result


def fit_cap(defaults: GPDefaults) -> int | None:
    """Points a GP of ``defaults`` holds when its hyperparameters are fitted: the bounded
    GP's ``min(budget, MAX_FIT_POINTS)`` (beyond its budget the data are gone); None for the
    exact GP, fitted on all its data."""
    if defaults.kind != "sparse":
        return None
    return min(defaults.budget, gp_fit.MAX_FIT_POINTS)


def boundary_samples(interaction_radius: float | None, boundary_spacing: float | None) -> int:
    """How many boundary samples a GP starts with: on the interaction circle at
    ``boundary_spacing``, none without a radius or a spacing."""
    if interaction_radius is None or boundary_spacing is None:
        return 0
    return boundary_count(interaction_radius, boundary_spacing)


def check_fit_room(defaults: GPDefaults, boundary: int, *, cli: bool = False) -> None:
    """Refuse fitting hyperparameters of a bounded GP whose budget leaves no room for
    :data:`MIN_FIT_POINTS` logged points after its ``boundary`` samples (the fit would never
    happen); one line naming the budget (``--gp-budget`` if ``cli``) and the least that
    works."""
    cap = fit_cap(defaults)
    if cap is None or cap - boundary >= MIN_FIT_POINTS:
        return
    flag, fit = ("--gp-budget ", "--fit-hyperparameters") if cli else (
        "gp.budget=", "fit_hyperparameters")
    raise InvalidInputError(
        f"{flag}{defaults.budget} is too small for {fit}: the bounded GP is fitted while it "
        f"still holds its data, and after the {boundary} boundary samples that leaves room for "
        f"{max(0, cap - boundary)} logged points (at least {MIN_FIT_POINTS} needed); use "
        f"{flag}{boundary + MIN_FIT_POINTS} or more")


def _check_size(log: RobotLog, defaults: GPDefaults, same_row: bool, stride: int,
                interaction_radius: float | None, boundary_spacing: float | None,
                fit_hyperparameters: bool) -> None:
    """The exact GP: :func:`check_fit_size`. The bounded one holds any log; only the stride
    and, when fitting, the room under its budget are checked."""
    if defaults.kind != "sparse":
        check_fit_size(log.source, log.n_rows, same_row=same_row, stride=stride,
                       interaction_radius=interaction_radius,
                       boundary_spacing=boundary_spacing,
                       fit_hyperparameters=fit_hyperparameters)
        return
    check_stride(stride)
    if fit_hyperparameters:
        check_fit_room(defaults, boundary_samples(interaction_radius, boundary_spacing))


def _learn_and_fit(model: ObjectCentricModel, robot: Floats, objects: Floats, values: Floats,
                   cap: int | None, fit: bool, n_restarts: int,
                   rng: np.random.Generator, prior: HyperPrior | None, label: str) -> int:
    """Feed the pairs to ``model`` in order and, if ``fit``, fit its hyperparameters once its
    GP holds ``cap`` points (None: after all of them), when it has at least
    :data:`MIN_FIT_POINTS` logged points by then; then feed the rest. Returns the logged
    points added."""
    n_pairs, k, added = robot.shape[0], 0, 0
    if not fit or cap is None:
        k = n_pairs
        added = int(np.sum(model.observe_many(robot, objects, values)))
    else:
        # Each slice adds at most its length, so the GP never passes the cap (nor the budget).
        while k < n_pairs and model.gp.n < cap:
            step = cap - model.gp.n
            added += int(np.sum(model.observe_many(robot[k:k + step], objects[k:k + step],
                                                   values[k:k + step])))
            k += step
    # Fit on real data only: an object seen only through its boundary samples (all zero)
    # would drive the signal variance to its bound.
    if fit and added >= MIN_FIT_POINTS:
        fit_named(model, label, n_restarts, rng, prior)
    if k < n_pairs:
        added += int(np.sum(model.observe_many(robot[k:], objects[k:], values[k:])))
    return added


def _full_state_data(model: FullStateModel, robot: Floats, objects: Floats,
                     values: Floats) -> tuple[Floats, Floats]:
    """The full-state GP's inputs ``(n, d)`` and targets ``(n,)`` (each row's largest value) of
    the training pairs ``robot (n, 7)``, ``objects (n, N, 7)``, ``values (n, N)``."""
    X = np.vstack([model.inputs(robot[k], objects[k]) for k in range(robot.shape[0])])
    return X, np.max(values, axis=1)


def observe_log(model: Model, log: RobotLog, same_row: bool | None = None, stride: int = 1
                ) -> NDArray[np.int64]:
    """Feed every training pair of ``log`` (:meth:`RobotLog.pairs`) to ``model``.

    Works for :class:`MultiObjectModel` (each object's GP learns its own column, in one batch
    per object unless the model gates updates by ``update_radius``), :class:`FullStateModel`
    (one batch of the scene's largest value) and :class:`ObjectCentricModel` (one object).
    Returns the points added per object ``(N,)`` (full-state: ``(1,)``). ``same_row=None``
    follows the log's :attr:`~RobotLog.pairing`.
    """
    robot, objects, values = log.pairs(same_row, stride)
    if isinstance(model, MultiObjectModel):
        if model.n_objects != log.n_objects:
            raise InvalidInputError(f"model has {model.n_objects} objects; {log.source} has "
                                    f"{log.n_objects}")
        if model.update_radius is not None:
            added = np.zeros(log.n_objects, dtype=np.int64)
            for k in range(robot.shape[0]):
                added += model.observe(robot[k], objects[k], values[k])
            return added
        return np.array([int(np.sum(m.observe_many(robot, objects[:, i], values[:, i])))
                         for i, m in enumerate(model.models)])
    if isinstance(model, ObjectCentricModel):
        if log.n_objects != 1:
            raise InvalidInputError(f"an ObjectCentricModel learns one object; {log.source} has "
                                    f"{log.n_objects} (use MultiObjectModel)")
        return np.array([int(np.sum(model.observe_many(robot, objects[:, 0], values[:, 0])))])
    if isinstance(model, FullStateModel):
        if model.n_objects != log.n_objects:
            raise InvalidInputError(f"model has {model.n_objects} objects; {log.source} has "
                                    f"{log.n_objects}")
        if robot.shape[0] == 0:
            return np.zeros(1, dtype=np.int64)
        model.gp.add(*_full_state_data(model, robot, objects, values))
        return np.array([robot.shape[0]])
    raise InvalidInputError(f"model is {describe(model)}; expected a MultiObjectModel, "
                            "ObjectCentricModel or FullStateModel")


def object_radii_of(log: RobotLog, object_radii: ArrayLike | None = None) -> Floats:
    """The ``(N,)`` base radii (m) of the log's objects: ``object_radii`` (one for all, or one
    per object) if given, else the log's own, else a shaped object's circumradius (its
    ``<name>_shape`` column) and :data:`DEFAULT_OBJECT_RADIUS` for the others."""
    if object_radii is None:
        if log.object_radii is not None:
            return log.object_radii
        shapes = log.object_shapes or (None,) * log.n_objects
        return np.array([DEFAULT_OBJECT_RADIUS if s is None else float(s.circumradius)
                         for s in shapes])
    radii = np.atleast_1d(np.asarray(object_radii, dtype=np.float64)).reshape(-1)
    if radii.size == 1:
        radii = np.full(log.n_objects, float(radii[0]))
    if radii.shape != (log.n_objects,) or not np.all(np.isfinite(radii)) or np.any(radii <= 0):
        raise InvalidInputError(f"object_radii is {describe(object_radii)}; expected one radius "
                                f"> 0 m or {log.n_objects} (one per object)")
    return radii


def fit_model(
    log: RobotLog,
    *,
    defaults: GPDefaults | None = None,
    features: str = "xy",
    frame: Literal["rest", "pose"] = "rest",
    interaction_radius: float | None = DEFAULT_INTERACTION_RADIUS,
    boundary_spacing: float | None = DEFAULT_BOUNDARY_SPACING,
    object_radii: ArrayLike | None = None,
    beta: float = 2.0,
    same_row: bool | None = None,
    stride: int = 1,
    fit_hyperparameters: bool = False,
    n_restarts: int = 0,
    rng: Seed = None,
    prior: PriorChoice = "physical",
) -> MultiObjectModel:
    """One object-centric GP per object of ``log``, composed by the largest upper bound.

    Args:
        log: the data.
        defaults: GP hyperparameters (default :data:`ocgp.models.DEFAULT_GP`: 2 cm, 17 deg,
            0.6 deg).
        features: see :class:`ObjectCentricModel`.
        frame: see :class:`ObjectCentricModel`.
        interaction_radius: beyond it (m) an object is taken as unaffected; None: off.
        boundary_spacing: spacing (m) of known-zero samples on the interaction circle, added
            before the data (None: none); needs an interaction radius.
        object_radii: one radius (m) or one per object; default the log's, else 0.04 m.
        beta: upper-bound multiplier of the composition.
        same_row: with ``stride``, how rows become training pairs (:meth:`RobotLog.pairs`;
            None: the log's own pairing).
        stride: see ``same_row``.
        fit_hyperparameters: fit the hyperparameters after learning (MAP with ``prior``), for each
            object with at least :data:`MIN_FIT_POINTS` logged points in range (the bounded
            GP: once it holds ``min(budget, MAX_FIT_POINTS)`` points; see the module).
        n_restarts: restarts of that fit.
        rng: their random starts (a generator or seed).
        prior: that fit's prior: ``"physical"`` (MAP with the defaults'
            :func:`~ocgp.models.priors.physical_prior`), a :class:`~ocgp.gp.HyperPrior`, or
            None (maximum likelihood).

    ``defaults.kind="sparse"`` gives every object a bounded GP of ``defaults.budget`` points
    (:class:`~ocgp.gp.SparseOnlineGP`; saved and loaded like the exact one), and lifts the
    exact GP's size limits.
    """
    same_row = log.same_row(same_row)
    defaults = defaults or DEFAULT_GP
    _check_size(log, defaults, same_row, stride, interaction_radius, boundary_spacing,
                fit_hyperparameters)
    radii = object_radii_of(log, object_radii)
    # a log's shape column gives each shaped object its rest frame (pivot on the shape's
    # base edge); a log of bottles builds the model it always did
    shapes = (list(log.object_shapes) if log.object_shapes is not None
              and any(s is not None for s in log.object_shapes) else None)
    model = MultiObjectModel.build(log.n_objects, radii.tolist(), defaults,
                                   features=features, frame=frame,
                                   interaction_radius=interaction_radius, beta=beta,
                                   shapes=shapes)
    robot, objects, values = log.pairs(same_row, stride)
    if interaction_radius is not None and boundary_spacing is not None:
        for i, m in enumerate(model.models):
            # Boundary samples sit at the end effector's usual height in the object's frame.
            height = float(np.median(m.local_poses(robot, objects[:, i])[:, 2]))
            m.initialise_boundary(height, boundary_spacing)
    generator = np.random.default_rng(rng)
    hyperprior = resolve_prior(prior, defaults)
    for i, m in enumerate(model.models):
        _learn_and_fit(m, robot, objects[:, i], values[:, i], fit_cap(defaults),
                       fit_hyperparameters, n_restarts, generator, hyperprior,
                       log.object_names[i])
    return model


def fit_full_state(
    log: RobotLog,
    *,
    defaults: GPDefaults | None = None,
    object_state: Literal["xy", "xyz", "pose"] = "xy",
    same_row: bool | None = None,
    stride: int = 1,
    fit_hyperparameters: bool = False,
    n_restarts: int = 0,
    rng: Seed = None,
    prior: PriorChoice = "physical",
) -> FullStateModel:
    """The paper's baseline on ``log``: one GP on the robot's and all objects' world states,
    learning the largest value of each row; ``defaults.kind="sparse"`` makes it the bounded GP
    (fitted as :func:`fit_model` fits one, with its ``prior``; warnings named
    ``full-state``)."""
    same_row = log.same_row(same_row)
    defaults = defaults or DEFAULT_GP
    _check_size(log, defaults, same_row, stride, None, None, fit_hyperparameters)
    model = FullStateModel(log.n_objects, object_state=object_state)
    model.gp = defaults.make_gp(model.input_dim)
    hyperprior = resolve_prior(prior, defaults)
    cap = fit_cap(defaults)
    if not fit_hyperparameters or cap is None:
        observe_log(model, log, same_row, stride)
        if fit_hyperparameters and model.gp.n >= MIN_FIT_POINTS:
            fit_named(model, "full-state", n_restarts, rng, hyperprior)
        return model
    robot, objects, values = log.pairs(same_row, stride)
    if robot.shape[0] == 0:
        return model
    X, y = _full_state_data(model, robot, objects, values)
    model.gp.add(X[:cap], y[:cap])  # every row is one point: the first cap rows fill it
    if model.gp.n >= MIN_FIT_POINTS:
        fit_named(model, "full-state", n_restarts, rng, hyperprior)
    if X.shape[0] > cap:
        model.gp.add(X[cap:], y[cap:])
    return model
