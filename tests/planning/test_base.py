"""What every planner shares: the input checks, the model check, Decision."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.planning import Decision, TippingModel
from ocgp.planning.base import check_model, check_object_poses, check_tip_angles, make_decision
from ocgp.planning.stubs import FieldModel


def test_object_poses_may_be_empty_and_are_normalised():
    assert check_object_poses(np.zeros((0, 7))).shape == (0, 7)
    poses = check_object_poses([[0.1, 0.2, 0.0, 0.0, 0.0, 0.0, 2.0]])
    assert poses[0, 6] == pytest.approx(1.0)
    with pytest.raises(InvalidInputError, match="object_poses"):
        check_object_poses(np.zeros((2, 6)))
    with pytest.raises(InvalidInputError, match=r"has shape \(7,\); expected \(N, 7\)"):
        check_object_poses([0, 0, 0, 0, 0, 0, 1.0])
    with pytest.raises(InvalidInputError, match="object_poses is not numeric"):
        check_object_poses("bottles")


def test_tip_angles():
    assert check_tip_angles(None, 3) is None
    assert check_tip_angles([0.0, 0.1], 2).tolist() == [0.0, 0.1]
    with pytest.raises(InvalidInputError, match=r"has shape \(3,\); expected \(2,\)"):
        check_tip_angles(np.zeros(3), 2)
    with pytest.raises(InvalidInputError, match="not finite"):
        check_tip_angles([0.0, np.nan], 2)


def test_model_check_and_protocol():
    stub = FieldModel(lambda xy, o: 0.0, lambda xy, o: 0.1)
    check_model(stub)
    assert isinstance(stub, TippingModel)
    with pytest.raises(InvalidInputError, match="model must have predict"):
        check_model(object())


def test_decision_pose_and_finished():
    d = make_decision(0.12, [0.1, 0.2], "explore", reason="why")
    assert isinstance(d, Decision)
    assert d.target_pose[:3] == pytest.approx([0.1, 0.2, 0.12])
    assert d.target_pose[3:] == pytest.approx([0.0, 0.0, 0.0, 1.0])
    assert not d.finished
    assert make_decision(0.0, [0.0, 0.0], "stuck").finished
    assert make_decision(0.0, [0.0, 0.0], "done").finished
