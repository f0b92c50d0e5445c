"""read_log / write_log: exact CSV and NPZ round trips; missing files and unknown suffixes."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.robotlog import read_log, write_log


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
@pytest.mark.parametrize("radii", [None, [0.04, 0.035]])
def test_round_trip_is_exact(tmp_path, suffix, radii, make_log):
    log = make_log(radii=radii)
    path = write_log(log, tmp_path / f"log{suffix}")
    back = read_log(path)
    for name in ("t", "ee_poses", "object_poses", "values"):
        np.testing.assert_array_equal(getattr(back, name), getattr(log, name), err_msg=name)
    assert back.object_names == ("bottle1", "bottle2")
    assert back.attribute == "tip_angle" and back.is_angle and back.units == "rad"
    if radii is None:
        assert back.object_radii is None
    else:
        np.testing.assert_array_equal(back.object_radii, radii)


def test_missing_file_and_unknown_suffix(tmp_path, make_log):
    with pytest.raises(InvalidInputError, match="log file .*nope.csv does not exist"):
        read_log(tmp_path / "nope.csv")
    (tmp_path / "log.txt").write_text("t\n")
    with pytest.raises(InvalidInputError, match=r"unknown format '.txt'; expected .csv or .npz"):
        read_log(tmp_path / "log.txt")
    with pytest.raises(InvalidInputError, match="unknown format"):
        write_log(make_log(), tmp_path / "log.json")
