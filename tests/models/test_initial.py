"""The known-empty initial samples: drawn in the box around the start, learnt as zeros."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp import InvalidInputError, pose_from_xy_yaw
from ocgp.models import MultiObjectModel, initial_robot_poses

EE_Z = 0.1


def test_initialisation_adds_zero_samples_in_the_empty_region(rng):
    poses = initial_robot_poses(rng, (0.0, -0.3), (0.1, 0.05), 20, EE_Z)
    assert poses.shape == (20, 7)
    assert np.all(np.abs(poses[:, 0]) <= 0.1) and np.all(np.abs(poses[:, 1] + 0.3) <= 0.05)
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.2, 0.0)])
    multi = MultiObjectModel.build(2)
    np.testing.assert_array_equal(multi.initialise(poses, objs), [20, 20])
    mean, var = multi.models[0].predict(poses[:3], objs[0])
    np.testing.assert_allclose(mean, 0.0, atol=1e-3)
    assert np.all(var < 1e-3)


def test_a_negative_count_is_refused(rng):
    with pytest.raises(InvalidInputError, match="init count must be >= 0; got -1"):
        initial_robot_poses(rng, (0.0, 0.0), (0.1, 0.1), -1, EE_Z)
