"""The largest tip angle of each object inside a step, sampled at every physics substep.

A pushed bottle may lean further during a move than where it comes to rest (it springs back when
the end effector lets go), so the angle at rest alone can hide how close it came to falling.
:class:`TipPeaks` keeps, per object, the largest ``qx^2 + qy^2`` of its free joint's quaternion
since :meth:`TipPeaks.reset`; for a unit quaternion ``cos(tip angle) = 1 - 2 (qx^2 + qy^2)``, as
in :func:`ocgp.geometry.tip_angle`. Sampling reads ``qpos`` only: the physics is untouched.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["TipPeaks"]


class TipPeaks:
    """Per-object peak tip angle over a window of substeps.

    Args:
        data: the MuJoCo data whose ``qpos`` is sampled.
        quat_adr: ``(N,)`` ``qpos`` address of each object's free-joint quaternion (``qw``).
    """

    def __init__(self, data: mujoco.MjData, quat_adr: NDArray[np.intp]) -> None:
        self._data = data
        # qpos indices of each object's (qx, qy).
        self._qxy = (np.asarray(quat_adr, dtype=np.intp)[:, None] + np.arange(1, 3)).ravel()
        self._peak = np.zeros(len(quat_adr))

    def reset(self) -> None:
        """Start a new window at the current angles."""
        q = self._data.qpos[self._qxy]
        self._peak = (q * q).reshape(-1, 2).sum(axis=1)

    def sample(self) -> None:
        """Fold the current angles into the window's peak (call after each substep)."""
        q = self._data.qpos[self._qxy]
        np.maximum(self._peak, (q * q).reshape(-1, 2).sum(axis=1), out=self._peak)

    def angles(self, now: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(N,)`` peak tip angles (rad) of the window, at least the angles ``now`` at rest."""
        self.sample()
        peak = np.arccos(np.clip(1.0 - 2.0 * self._peak, -1.0, 1.0))
        out: NDArray[np.float64] = np.maximum(peak, now)
        return out
