"""Where the models' first, known-zero samples come from: the empty region around the start."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError

__all__ = ["initial_robot_poses"]


def initial_robot_poses(
    rng: np.random.Generator,
    centre_xy: Sequence[float],
    half_extent: Sequence[float],
    count: int,
    ee_height: float,
) -> NDArray[np.float64]:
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
