"""The planner's one door to the model: end-effector xy in, mean and std of the constrained
number out (the tip angle, or what a :class:`~ocgp.planning.constraint.Constraint` limits).

:class:`ModelQuery` holds the objects' poses of one decision, builds the end-effector poses at
the planner's height, checks what the model returns and counts the points sent (the decision's
cost); :func:`grid_maps` turns the grid's values into the images of :class:`GridMaps` for plots.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import pose_from_xy_yaw
from ocgp.planning.base import BoolArray, FloatArray, GridModel, OutcomeModel, TippingModel
from ocgp.planning.constraint import Constraint
from ocgp.planning.grid import PlanningGrid
from ocgp.planning.robust import worst_of

__all__ = ["GridMaps", "ModelQuery", "check_constraint_model", "grid_maps"]

Ask = Callable[[FloatArray, FloatArray], Sequence[ArrayLike]]
"""``(robot_poses (m, 7), object_poses (N, 7)) -> (mean (m,), var (m,), ...)``."""


def check_constraint_model(model: object, constraint: Constraint) -> None:
    """Fail early, in one line, if ``model`` cannot answer ``constraint``: a constraint other
    than the tip angle needs an :class:`~ocgp.planning.base.OutcomeModel` whose outcome has
    the limited outputs."""
    if constraint.reads_tip:
        return
    if not isinstance(model, OutcomeModel):
        raise InvalidInputError(
            f"a constraint on {constraint.name} needs a model with outcome and "
            f"predict_outcome_each (each object's outputs); got {describe(model)}")
    constraint.columns(tuple(model.outcome.output_names),
                       f"the model's outcome {model.outcome.name!r}")


class ModelQuery:
    """Mean and std of the constrained number at end-effector positions, at fixed object poses.

    The tip angle (no ``constraint``, or one that :attr:`~Constraint.reads_tip`) is the
    model's ``predict`` (and ``predict_grid``), radians, as the model composes its objects.
    Any other constraint asks every object's outcome (``predict_outcome_each``), reduces it
    to the constrained number (:meth:`Constraint.reduce`) and keeps, per position, the object
    of largest upper bound.

    With ``pose_sets`` (the robust bound of :mod:`~ocgp.planning.robust`) every answer is the
    worst over the estimate and those pose sets: at each position, the ``(mean, std)`` whose
    ``mean + beta * std`` is largest.

    Args:
        model: a tipping model (``predict(robot_poses (m, 7), object_poses (N, 7))`` whose
            first two items are mean and latent variance, radians and rad^2).
        object_poses: ``(N, 7)`` the objects' current poses, world frame.
        ee_height: end-effector height (m) of the queried poses.
        beta: confidence multiplier of the upper bound ``mean + beta * std``.
        pose_sets: ``(S, N, 7)`` other object poses to ask at (None or ``S = 0``: the
            estimate only).
        constraint: what is limited; None: the tip angle.

    Attributes:
        n_points: positions sent to ``model.predict`` so far (each pose set counts).
    """

    def __init__(
        self, model: TippingModel, object_poses: FloatArray, ee_height: float, beta: float,
        pose_sets: FloatArray | None = None, constraint: Constraint | None = None,
    ) -> None:
        self.model = model
        self.object_poses = object_poses
        self.ee_height = ee_height
        self.beta = beta
        self.pose_sets = [] if pose_sets is None else list(pose_sets)
        self.n_points = 0
        self._predict: Ask = model.predict
        self._predict_grid: Ask = (model.predict_grid if isinstance(model, GridModel)
                                   else model.predict)
        self._grid_model = isinstance(model, GridModel)
        if constraint is not None and not constraint.reads_tip:
            check_constraint_model(model, constraint)
            self._predict = self._predict_grid = self._constrained(constraint)
            self._grid_model = False

    def _constrained(self, constraint: Constraint) -> Ask:
        """``predict`` of the constrained number: each object's outcome reduced, then the
        object of largest upper bound per position."""
        model = self.model
        assert isinstance(model, OutcomeModel)
        columns = constraint.columns(tuple(model.outcome.output_names))

        def ask(robot_poses: FloatArray, object_poses: FloatArray) -> Sequence[ArrayLike]:
            mean, var = model.predict_outcome_each(robot_poses, object_poses)
            mu, v = constraint.reduce(np.asarray(mean, dtype=np.float64),
                                      np.asarray(var, dtype=np.float64), columns)
            if mu.ndim != 2 or mu.shape[0] == 0:
                raise InvalidInputError(
                    f"model.predict_outcome_each returned means of shape {np.shape(mean)}; "
                    "expected (N, m, k) with N >= 1")
            upper = mu + self.beta * np.sqrt(np.maximum(v, 0.0))
            pick = np.argmax(upper, axis=0)
            cols = np.arange(mu.shape[1])
            return mu[pick, cols], v[pick, cols]

        return ask

    def predict_at_estimate(self, xy: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`predict` at the estimated poses only, whatever the pose sets."""
        poses = pose_from_xy_yaw(xy[:, 0], xy[:, 1], z=self.ee_height)
        return self._ask_at(self._predict, poses, self.object_poses)

    def predict(self, xy: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(mean (m,), std (m,))`` at the ``(m, 2)`` positions ``xy`` (m)."""
        poses = pose_from_xy_yaw(xy[:, 0], xy[:, 1], z=self.ee_height)
        return self._ask(self._predict, poses)

    def predict_grid(self, poses: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`predict` at the ``(m, 7)`` poses of the planner's grid, which are asked about
        at every decision: through the model's ``predict_grid`` if it has one
        (:class:`~ocgp.planning.base.GridModel`, which may keep answers between decisions),
        else its ``predict``."""
        return self._ask(self._predict_grid, poses)

    def predict_with_grid(self, grid_poses: FloatArray, grid_xy: FloatArray,
                          xy: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(mean, std)`` on the grid (``grid_poses (g, 7)`` at ``grid_xy (g, 2)``) followed
        by the positions ``xy (m, 2)``: the grid through :meth:`predict_grid` if the model
        has it, else grid and positions in one ``predict`` (as before there was a
        ``predict_grid``, so that such models see the very same query)."""
        if not self._grid_model:
            return self.predict(np.vstack([grid_xy, xy]))
        grid_mean, grid_std = self.predict_grid(grid_poses)
        mean, std = self.predict(xy)
        return np.concatenate([grid_mean, mean]), np.concatenate([grid_std, std])

    def _ask(self, ask: Ask, poses: FloatArray) -> tuple[FloatArray, FloatArray]:
        mean, std = self._ask_at(ask, poses, self.object_poses)
        if not self.pose_sets:
            return mean, std
        answers = [(mean, std)] + [self._ask_at(ask, poses, objs) for objs in self.pose_sets]
        return worst_of(np.stack([a[0] for a in answers]), np.stack([a[1] for a in answers]),
                        self.beta)

    def _ask_at(self, ask: Ask, poses: FloatArray,
                object_poses: FloatArray) -> tuple[FloatArray, FloatArray]:
        m = len(poses)
        out = ask(poses, object_poses)
        mean = np.asarray(out[0], dtype=np.float64)
        var = np.asarray(out[1], dtype=np.float64)
        if mean.shape != (m,) or var.shape != (m,):
            raise InvalidInputError(
                f"model.predict returned mean {mean.shape} and var {var.shape} for {m} poses; "
                f"expected ({m},) each"
            )
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(var))):
            raise InvalidInputError(
                f"model.predict returned non-finite values: mean {describe(mean)}, "
                f"var {describe(var)}"
            )
        self.n_points += m
        return mean, np.sqrt(np.maximum(var, 0.0))

    def upper(self, xy: FloatArray) -> FloatArray:
        """``(m,)`` upper bound ``mean + beta * std`` (the constraint's unit) at the ``(m, 2)``
        positions."""
        mean, std = self.predict(xy)
        return mean + self.beta * std


@dataclass(frozen=True)
class GridMaps:
    """The model's maps on the planning grid, ``(ny, nx)`` each (row = y), in the constraint's
    unit (radians for the tip angle)."""

    xs: FloatArray
    ys: FloatArray
    mean: FloatArray
    std: FloatArray
    upper: FloatArray
    safe: BoolArray


def grid_maps(
    grid: PlanningGrid, mean: FloatArray, std: FloatArray, beta: float, threshold: float
) -> GridMaps:
    """The ``(n,)`` grid values ``mean`` and ``std`` as images, with the upper bound and the safe
    set ``upper < threshold`` (the constraint's bound)."""
    upper = mean + beta * std
    r = grid.reshape
    return GridMaps(
        xs=grid.xs,
        ys=grid.ys,
        mean=r(mean),
        std=r(std),
        upper=r(upper),
        safe=r(upper < threshold),
    )
