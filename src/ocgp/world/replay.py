"""A recorded run or robot log as a :class:`~ocgp.world.base.World`: the same interface a
live robot has, for replaying what one saw.

:class:`ReplayWorld` plays a :class:`ocgp.robotlog.RobotLog` back one row per step: each
:meth:`~ReplayWorld.step` returns the next recorded moment whatever the target (a recording
cannot respond to another action); :attr:`ReplayWorld.target_error_m` keeps how far each
requested target was from where the recorded robot went, so that a learner driven by a
replay can tell when it asked for something else. The log's values are the measured
outcomes; its truth is the recording itself (no other truth exists).

Rows are snapshots (the log's ``previous-row`` pairing). A ``same-row`` log (whose rows hold
the object poses from *before* their move, as ``ocgp export-log`` writes open-loop runs) is
played as the snapshots it implies: moment 0 has row 0's object poses and end effector;
moment ``k >= 1`` has row ``k - 1``'s end effector and value with row ``k``'s object poses
(the poses after that move; the last row's own for the last moment).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import Workspace, check_xy
from ocgp.robotlog.export import log_from_run
from ocgp.robotlog.files import read_log
from ocgp.robotlog.schema import RobotLog
from ocgp.world.base import Observation, Truth, WorldDescription, exact_covariance

__all__ = ["ReplayWorld"]

Float = NDArray[np.float64]

DEFAULT_RADIUS = 0.04
"""Base radius (m) of an object whose log names none (the bottles')."""
_MARGIN = 0.05  # the replayed workspace: the recorded end effector's box and this (m)


class _ReplayEvaluation:
    def __init__(self, world: ReplayWorld) -> None:
        self._world = world

    def truth(self) -> Truth:
        """The recorded moment: recorded poses and values (the only truth a recording has)."""
        w = self._world
        k = max(w._k, 0)
        values = w._values[k]
        return Truth(object_poses=w._poses[k], tip_angles=values, tip_peaks=values,
                     fallen=np.zeros(w.n_objects, dtype=bool))


class ReplayWorld:
    """A :class:`RobotLog` played back as a world (module docstring).

    Args:
        log: the log to play.
        tip_noise_std: the recorded sensor's noise std (rad), for :attr:`description`.
        object_heights: ``(N,)`` heights (m), if known (default 0.2 m each).
    """

    def __init__(self, log: RobotLog, tip_noise_std: float = 0.0,
                 object_heights: ArrayLike | None = None) -> None:
        if not isinstance(log, RobotLog):
            raise InvalidInputError(f"log must be a RobotLog; got {type(log).__name__}")
        if not (np.isfinite(tip_noise_std) and tip_noise_std >= 0):
            raise InvalidInputError(f"tip_noise_std must be >= 0 rad; got {tip_noise_std!r}")
        self.log = log
        n = log.n_objects
        ee, poses, values, t = log.ee_poses, log.object_poses, log.values, log.t
        if log.same_row():
            after = np.concatenate([poses[1:], poses[-1:]], axis=0)
            ee = np.concatenate([ee[:1], ee], axis=0)
            poses = np.concatenate([poses[:1], after], axis=0)
            values = np.concatenate([np.zeros((1, n)), values], axis=0)
            t = np.concatenate([t[:1] - 1.0, t], axis=0)
        self._ee, self._poses, self._values = ee, poses, values
        self._t = t - t[0]
        self._k = -1
        self.target_error_m: list[float] = []
        radii = (log.object_radii if log.object_radii is not None
                 else np.full(n, DEFAULT_RADIUS))
        heights = (np.full(n, 0.2) if object_heights is None
                   else np.asarray(object_heights, dtype=np.float64).reshape(-1))
        if heights.shape != (n,) or not np.all(heights > 0):
            raise InvalidInputError(f"object_heights must be {n} heights > 0 m; got {heights}")
        lo, hi = ee[:, :2].min(axis=0) - _MARGIN, ee[:, :2].max(axis=0) + _MARGIN
        ws = Workspace(float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))
        steps = np.hypot(*np.diff(ee[:, :2], axis=0).T) if len(ee) > 1 else np.zeros(1)
        self.description = WorldDescription(
            n_objects=n, object_radii=np.array(radii, dtype=np.float64),
            object_heights=heights, workspace=ws, robot_workspace=ws,
            ee_height=float(np.median(ee[:, 2])), max_step=float(max(steps.max(), 1e-6)),
            tip_noise_std=float(tip_noise_std), robot="replay",
            note=f"replay of {log.source}")
        self.evaluation = _ReplayEvaluation(self)

    @classmethod
    def from_file(cls, path: str | Path, tip_noise_std: float = 0.0) -> ReplayWorld:
        """The world of a robot-log file (CSV or NPZ) or of a simulated run directory."""
        path = Path(path)
        if path.is_dir() or path.name in ("data.npz", "steps.jsonl"):
            return cls(log_from_run(path), tip_noise_std)
        return cls(read_log(path), tip_noise_std)

    @property
    def n_objects(self) -> int:
        """How many objects the log holds."""
        return int(self._poses.shape[1])

    @property
    def n_moments(self) -> int:
        """Moments in the replay: the reset and one per step."""
        return int(self._poses.shape[0])

    def reset(self, seed: int | None = None) -> Observation:
        """Back to the first recorded moment (``seed`` is accepted and ignored: a recording
        has no randomness)."""
        self._k = 0
        self.target_error_m = []
        return self._observe()

    def step(self, target_xy: ArrayLike) -> Observation:
        """The next recorded moment; the target's distance from the recorded move is kept in
        :attr:`target_error_m`."""
        if self._k < 0:
            raise InvalidInputError("ReplayWorld.step before reset(); call reset() first")
        target = check_xy(target_xy, "target_xy")
        if self._k + 1 >= self.n_moments:
            raise InvalidInputError(
                f"ReplayWorld: the recording has {self.n_moments - 1} steps and all were "
                "played; reset() to play it again")
        self._k += 1
        self.target_error_m.append(float(np.hypot(*(target - self._ee[self._k, :2]))))
        return self._observe()

    def _observe(self) -> Observation:
        k, n = self._k, self.n_objects
        return Observation(
            time=float(self._t[k]), step=k, robot_pose=self._ee[k],
            object_poses=self._poses[k], pose_cov=exact_covariance(n),
            tip_angles=self._values[k], tip_var=np.full(n, self.description.tip_noise_std ** 2),
            seen=np.ones(n, dtype=bool))

    def close(self) -> None:
        """Nothing to release."""
