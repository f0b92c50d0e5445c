"""Shared checks of the external worlds' tests (tests/external, run by ``make test-external``
in .venv-external)."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.world import Observation

EXTERNAL_ONLY = ("the external worlds' tests run in .venv-external (make test-external; "
                 "docs/external.md)")


def check_observation(obs: Observation, step: int) -> None:
    """Shapes, unit quaternions, a PSD covariance and read-only arrays."""
    assert isinstance(obs, Observation)
    assert obs.step == step and obs.n_objects == 1
    assert obs.robot_pose.shape == (7,) and obs.object_poses.shape == (1, 7)
    assert np.allclose(np.linalg.norm(obs.object_poses[:, 3:], axis=1), 1.0)
    assert np.all(np.linalg.eigvalsh(obs.pose_cov) >= -1e-12)
    assert obs.tip_angles.shape == (1,) and np.all(np.isfinite(obs.tip_angles))
    with pytest.raises(ValueError):
        obs.object_poses[...] = 0
