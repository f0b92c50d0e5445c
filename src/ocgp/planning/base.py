"""What every planner shares: the model protocol it reads, the decision it returns, checks."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, TypeAlias, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import check_pose, pose_from_xy_yaw

__all__ = [
    "MODES",
    "BoolArray",
    "Decision",
    "FloatArray",
    "GridModel",
    "IndexArray",
    "OutcomeModel",
    "Planner",
    "TippingModel",
    "check_object_poses",
    "check_tip_angles",
]

FloatArray: TypeAlias = NDArray[np.float64]
"""A float64 array (positions in metres, angles in radians)."""
BoolArray: TypeAlias = NDArray[np.bool_]
"""A boolean mask, e.g. ``(n,)`` over the grid's cells."""
IndexArray: TypeAlias = NDArray[np.intp]
"""Indices into the grid's cells or edges."""

MODES = ("exploit", "explore", "retreat", "stuck", "done")
"""Decision modes: follow a safe path to the goal; learn at the safe set's frontier; back off
after a near-threshold observation; no safe progress possible; already in the goal."""


@runtime_checkable
class TippingModel(Protocol):
    """The model protocol of architecture.md section 7, as far as planners use it."""

    @property
    def noise_variance(self) -> float:
        """Observation noise variance, rad^2."""
        ...

    def predict(
        self, robot_poses: FloatArray, object_poses: FloatArray
    ) -> Sequence[ArrayLike]:
        """``robot_poses (m, 7)``, ``object_poses (N, 7)`` -> ``(mean (m,), var (m,), ...)``."""
        ...


@runtime_checkable
class GridModel(Protocol):
    """A tipping model that can keep its answers on a fixed set of poses between calls.

    ``predict_grid`` means the same as ``predict``; the planner calls it for its grid, the
    same poses at every decision, so the model may reuse what did not change since the last
    call (the object-centric model reuses each object's answer until the object learns or
    moves). Other queries go through ``predict``.
    """

    def predict_grid(
        self, robot_poses: FloatArray, object_poses: FloatArray
    ) -> Sequence[ArrayLike]:
        """As ``predict``, for poses asked about again and again."""
        ...


@runtime_checkable
class OutcomeModel(Protocol):
    """A model that answers each object's outcome, for a constraint other than the tip angle
    (:class:`~ocgp.planning.constraint.Constraint`): ``outcome.output_names`` name the ``k``
    outputs, in each object's frame before the step."""

    @property
    def outcome(self) -> Any:
        """The :class:`~ocgp.geometry.outcomes.Outcome` the model learns."""
        ...

    def predict_outcome_each(
        self, robot_poses: FloatArray, object_poses: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``robot_poses (m, 7)``, ``object_poses (N, 7)`` -> mean and latent variance
        ``(N, m, k)`` of every object's outputs."""
        ...


@dataclass(frozen=True)
class Decision:
    """One planning decision.

    Attributes:
        target_xy: ``(2,)`` where the end effector should go next (metres).
        target_pose: ``(7,)`` the same as a pose at the planner's end-effector height.
        mode: one of :data:`MODES`.
        reason: a sentence saying why (always set for ``stuck`` and ``retreat``).
        step: 1-based index of this decision since the last ``reset``.
        path_xy: ``(k, 2)`` the planned polyline from the current position (for plots).
        expander_xy: ``(2,)`` safe frontier cell chosen to learn at (``explore`` only).
        frontier_xy: ``(2,)`` the uncertain neighbour it probes toward (``explore`` only).
        segment_max_upper: largest upper bound sampled on the segment to the target, in the
            constraint's unit (rad for the tip angle); NaN if the segment was not checked.
        n_safe: grid cells whose upper bound is below the constraint's bound.
        n_reachable: safe cells reachable from the current position through safe cells.
        n_queried: points sent to ``model.predict`` for this decision.
        elapsed_s: wall time of the decision, seconds.
        info: further diagnostics (free-form, JSON-friendly values).
    """

    target_xy: FloatArray
    target_pose: FloatArray
    mode: str
    reason: str = ""
    step: int = 0
    path_xy: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    expander_xy: FloatArray | None = None
    frontier_xy: FloatArray | None = None
    segment_max_upper: float = float("nan")
    n_safe: int = 0
    n_reachable: int = 0
    n_queried: int = 0
    elapsed_s: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def finished(self) -> bool:
        """True for ``done`` and ``stuck``: the episode should end."""
        return self.mode in ("done", "stuck")


class Planner(Protocol):
    """The interface the experiment loop drives."""

    name: str

    def reset(self) -> None:
        """Forget the episode's memory (history, probe counts, step count)."""
        ...

    def decide(
        self,
        ee_xy: ArrayLike,
        object_poses: ArrayLike,
        last_tip_angles: ArrayLike | None = None,
    ) -> Decision:
        """The next target from the end-effector xy, objects' poses and last observed angles."""
        ...


def make_decision(ee_height: float, target_xy: ArrayLike, mode: str, **kwargs: Any) -> Decision:
    """A :class:`Decision` with ``target_pose`` filled in from ``target_xy``; ``kwargs`` are the
    other :class:`Decision` fields."""
    target = np.asarray(target_xy, dtype=np.float64).copy()
    pose = pose_from_xy_yaw(target[0], target[1], z=ee_height)
    return Decision(target_xy=target, target_pose=pose, mode=mode, **kwargs)


def check_object_poses(object_poses: ArrayLike) -> FloatArray:
    """Validate ``(N, 7)`` object poses (``N`` may be 0)."""
    try:
        arr = np.asarray(object_poses, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"object_poses is not numeric ({describe(object_poses)}); expected (N, 7)"
        ) from exc
    if arr.shape == (0, 7):
        return arr.copy()
    poses = check_pose(arr, "object_poses")
    if poses.ndim != 2:
        raise InvalidInputError(f"object_poses has shape {poses.shape}; expected (N, 7)")
    return poses


def check_tip_angles(tip_angles: ArrayLike | None, n_objects: int) -> FloatArray | None:
    """Validate ``(N,)`` observed tip angles (radians) or pass ``None`` through."""
    if tip_angles is None:
        return None
    try:
        arr = np.asarray(tip_angles, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"last_tip_angles is not numeric ({describe(tip_angles)}); expected ({n_objects},)"
        ) from exc
    if arr.shape != (n_objects,):
        raise InvalidInputError(
            f"last_tip_angles has shape {arr.shape}; expected ({n_objects},), one per object"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"last_tip_angles is not finite: {describe(arr)}")
    return arr


def check_model(model: object) -> None:
    """Fail early, naming what is missing, if ``model`` cannot serve as a tipping model.

    ``model`` is typed ``object`` on purpose: this is the check that anything passed in has
    the protocol's ``predict``."""
    if not callable(getattr(model, "predict", None)):
        raise InvalidInputError(
            "model must have predict(robot_poses (m, 7), object_poses (N, 7)); "
            f"got {describe(model)}"
        )
