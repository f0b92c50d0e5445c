"""prepare_frames: several objects' rest frames in one batch equal each model's own (to the
last bits: numpy's sin and cos may round a batch differently from one value)."""

from __future__ import annotations

import numpy as np

from ocgp.geometry import check_pose, rest_pose
from ocgp.models import ObjectCentricModel
from ocgp.models.object_centric import prepare_frames


def test_batched_rest_frames_equal_each_models_own(rng):
    models = [ObjectCentricModel(object_radius=r, base_offset=b, frame=f)
              for r, b, f in ((0.03, 0.0, "rest"), (0.05, 0.02, "rest"), (0.04, 0.0, "pose"))]
    tilt = rng.normal(0.0, 0.05, (3, 2))
    poses = check_pose(np.concatenate(
        [rng.normal(0.0, 0.2, (3, 3)), tilt, rng.normal(0.0, 1.0, (3, 1)), np.ones((3, 1))], 1))
    prepare_frames(models, poses)
    assert models[2]._frame_key is None  # the paper's literal frame needs no work
    for model, pose in zip(models, poses, strict=True):
        fresh = ObjectCentricModel(object_radius=model.object_radius,
                                   base_offset=model.base_offset, frame=model.frame)
        np.testing.assert_allclose(model.frame_of(pose), fresh.object_frame(pose), rtol=0,
                                   atol=1e-15)
    np.testing.assert_allclose(models[1].object_frame(poses[1]), rest_pose(poses[1], 0.05, 0.02))
