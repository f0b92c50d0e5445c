"""The World interface: what a robot perceives, apart from what only the evaluation may know.

A :class:`World` is anything a learner can push objects in: ocgp's MuJoCo tabletop
(:class:`~ocgp.world.sim_world.SimWorld`), a replay of a recorded run or robot log
(:class:`~ocgp.world.replay.ReplayWorld`), a real robot, another simulator. It speaks three
calls: :meth:`World.reset`, :meth:`World.step` with an end-effector target, and the
:attr:`World.description` the robot knows before it touches anything. Each returns or holds
plain typed values:

* :class:`Observation`: time, the robot's own pose, every object's *estimated* pose with its
  covariance, the measured outcomes (tip angles) with their variance, and which objects were
  seen. Models and planners get this and nothing else.
* :class:`Truth`: the true poses, true and peak tip angles, falls and contacts. Only the
  evaluation reads it, through :attr:`World.evaluation` (a judge, a record, a figure), never a
  model or a planner: an experiment that hands the truth to its learner is a bug this split
  makes visible.

Covariances are over the world-frame pose error ``[dx, dy, dz, rx, ry, rz]`` (m, rad; ``r`` a
small rotation vector in the world frame), one ``(6, 6)`` per object.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import Workspace

__all__ = ["Evaluation", "Observation", "Truth", "World", "WorldDescription"]

Float = NDArray[np.float64]
Bool = NDArray[np.bool_]


def _frozen(value: Any, dtype: Any) -> NDArray[Any]:
    """A read-only copy, so that an observation handed to a model cannot change under it."""
    out = np.array(value, dtype=dtype)
    out.flags.writeable = False
    return out


@dataclass(frozen=True)
class Observation:
    """What the robot perceives at one moment (after a reset or a step).

    Attributes:
        time: seconds since the reset (the world's clock).
        step: steps since the reset (0 after it).
        robot_pose: ``(7,)`` the end-effector pose, world frame (proprioception: exact).
        object_poses: ``(N, 7)`` estimated object poses, world frame.
        pose_cov: ``(N, 6, 6)`` covariance of each estimate's error ``[dx, dy, dz, rx, ry, rz]``
            (m^2, rad^2); zeros when the poses are exact.
        tip_angles: ``(N,)`` measured tip angles (rad), the outcome the models learn.
        tip_var: ``(N,)`` variance of each measured angle (rad^2).
        seen: ``(N,)`` whether each object was seen at this moment; an unseen object's pose
            is its last estimate (with the covariance grown).
    """

    time: float
    step: int
    robot_pose: Float
    object_poses: Float
    pose_cov: Float
    tip_angles: Float
    tip_var: Float
    seen: Bool

    def __post_init__(self) -> None:
        n = np.shape(self.object_poses)[0] if np.ndim(self.object_poses) == 2 else -1
        shapes = {"robot_pose": (7,), "object_poses": (n, 7), "pose_cov": (n, 6, 6),
                  "tip_angles": (n,), "tip_var": (n,), "seen": (n,)}
        for name, want in shapes.items():
            got = np.shape(getattr(self, name))
            if got != want:
                raise InvalidInputError(f"Observation.{name} has shape {got}; expected {want}")
        for name in ("robot_pose", "object_poses", "pose_cov", "tip_angles", "tip_var"):
            object.__setattr__(self, name, _frozen(getattr(self, name), np.float64))
        object.__setattr__(self, "seen", _frozen(self.seen, np.bool_))

    @property
    def n_objects(self) -> int:
        """How many objects the world holds (seen or not)."""
        return int(self.object_poses.shape[0])

    @property
    def ee_xy(self) -> Float:
        """``(2,)`` the end effector's position on the table (m), a fresh array."""
        return np.array(self.robot_pose[:2])


@dataclass(frozen=True)
class Truth:
    """What only the evaluation may know at one moment.

    Attributes:
        object_poses: ``(N, 7)`` true object poses.
        tip_angles: ``(N,)`` true tip angles (rad) now.
        tip_peaks: ``(N,)`` the largest true tip angle (rad) during the last step (the judged
            angle); after a reset, the angle now.
        fallen: ``(N,)`` which objects have fallen since the reset.
        extras: the world's other records (the arm's tracking error, link poses, ...), by
            name; plain arrays.
    """

    object_poses: Float
    tip_angles: Float
    tip_peaks: Float
    fallen: Bool
    extras: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class WorldDescription:
    """What the robot knows of a world before it acts: the table, itself and the objects'
    shapes (never their mass, friction or centre of mass).

    Attributes:
        n_objects: how many objects.
        object_radii: ``(N,)`` base radii (m).
        object_heights: ``(N,)`` heights (m).
        workspace: where the end effector may be commanded.
        robot_workspace: where the robot's tip can actually go (the arm's reach; the
            workspace for a floating pusher).
        ee_height: the end effector's fixed height (m).
        max_step: the longest move per step (m).
        tip_noise_std: the outcome sensor's noise std (rad), as the robot's datasheet gives it.
        ee_radius: the end effector's radius (m).
        robot: the robot's name.
        note: one sentence on the robot's reach, for reports.
    """

    n_objects: int
    object_radii: Float
    object_heights: Float
    workspace: Workspace
    robot_workspace: Workspace
    ee_height: float
    max_step: float
    tip_noise_std: float
    ee_radius: float = 0.012
    robot: str = "floating"
    note: str = ""


@runtime_checkable
class Evaluation(Protocol):
    """The evaluation's window into a world: the truth of the latest moment."""

    def truth(self) -> Truth:
        """The truth at the latest observation."""
        ...


@runtime_checkable
class World(Protocol):
    """Something a learner pushes objects in (module docstring)."""

    @property
    def description(self) -> WorldDescription:
        """What the robot knows before it acts."""
        ...

    @property
    def evaluation(self) -> Evaluation:
        """The truth, for judges and records only."""
        ...

    def reset(self, seed: int | None = None) -> Observation:
        """Start an episode; the first observation."""
        ...

    def step(self, target_xy: Float) -> Observation:
        """Move the end effector towards ``target_xy (2,)`` (m, world frame; the world may
        shorten the move to its ``max_step`` and clip it to its workspace) and observe."""
        ...

    def close(self) -> None:
        """Release what the world holds (renderers, files)."""
        ...


def exact_covariance(n: int) -> Float:
    """``(n, 6, 6)`` zeros: the covariance of poses known exactly."""
    return np.zeros((n, 6, 6))
