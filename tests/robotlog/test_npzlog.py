"""NPZ logs: missing arrays, NaN cells, wrong shapes and pickled arrays are refused by name."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import LogFormatError
from ocgp.robotlog import read_log


def test_npz_validation(tmp_path, make_log):
    log = make_log()
    np.savez(tmp_path / "miss.npz", t=log.t, ee_poses=log.ee_poses)
    with pytest.raises(LogFormatError, match=r"missing array\(s\) object_poses, values, "
                                             "object_names"):
        read_log(tmp_path / "miss.npz")
    values = log.values.copy()
    values[4, 1] = np.nan
    np.savez(tmp_path / "nan.npz", t=log.t, ee_poses=log.ee_poses, object_poses=log.object_poses,
             values=values, object_names=np.array(log.object_names))
    with pytest.raises(LogFormatError, match=r"row 5, column bottle2_tip_angle is nan"):
        read_log(tmp_path / "nan.npz")
    np.savez(tmp_path / "shape.npz", t=log.t, ee_poses=log.ee_poses[:, :6],
             object_poses=log.object_poses, values=log.values,
             object_names=np.array(log.object_names))
    with pytest.raises(LogFormatError, match=r"ee_poses has shape \(12, 6\); expected \(12, 7\)"):
        read_log(tmp_path / "shape.npz")
    np.savez(tmp_path / "pickled.npz", t=log.t, ee_poses=log.ee_poses,
             object_poses=log.object_poses, values=log.values,
             object_names=np.array(list(log.object_names), dtype=object))
    with pytest.raises(LogFormatError, match="pickle"):
        read_log(tmp_path / "pickled.npz")
