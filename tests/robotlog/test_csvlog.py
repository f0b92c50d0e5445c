"""CSV logs: column groups found in any order, attributes picked, comments skipped, every
malformed cell named by row, line and column, quaternions repaired with one warning."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ocgp.errors import LogFormatError
from ocgp.robotlog import LogRepairWarning, log_columns, read_log, write_log


def test_csv_header_and_discovery_of_groups_attribute_and_prefixed_names(tmp_path, make_log):
    assert log_columns(["b"])[:9] == ["t", "ee_x", "ee_y", "ee_z", "ee_qx", "ee_qy", "ee_qz",
                                      "ee_qw", "b_x"]
    # "bottle" is a prefix of "bottle_2": each column goes to the longest matching name.
    log = make_log(names=("bottle", "bottle_2"), attribute="displacement")
    path = write_log(log, tmp_path / "log.csv")
    back = read_log(path)
    assert back.object_names == ("bottle", "bottle_2")
    assert back.attribute == "displacement" and not back.is_angle and back.units == ""
    np.testing.assert_array_equal(back.values, log.values)


def test_columns_in_any_order_extra_columns_ignored_with_warning(tmp_path, make_log, write_csv,
                                                                csv_table):
    log = make_log(names=("a",))
    cols, rows = csv_table(log)
    order = list(reversed(range(len(cols))))
    header = [cols[i] for i in order] + ["gripper_force", "a_contact"]
    data = [[r[i] for i in order] + [1.0, 0.0] for r in rows]
    write_csv(tmp_path / "x.csv", header, data)
    with pytest.warns(LogRepairWarning, match="ignored column.*gripper_force.*a_contact"):
        back = read_log(tmp_path / "x.csv", attribute="tip_angle")
    np.testing.assert_array_equal(back.values, log.values)
    # Without attribute=..., two candidate value columns, one of them tip_angle: that one.
    with pytest.warns(LogRepairWarning):
        assert read_log(tmp_path / "x.csv").attribute == "tip_angle"


def test_comments_and_blank_lines_are_skipped_and_lines_reported(tmp_path, make_log, csv_table):
    log = make_log(names=("a",), T=4)
    cols, rows = csv_table(log)
    rows[2][9] = "oops"
    text = "# my robot, 2024-05-01\n" + ",".join(cols) + "\n\n"
    text += "\n".join(",".join(map(str, r)) for r in rows) + "\n"
    (tmp_path / "c.csv").write_text(text)
    with pytest.raises(LogFormatError, match=r"row 3 \(line 6\), column a_y is 'oops'"):
        read_log(tmp_path / "c.csv")


def _malformed(tmp_path, edit, make_log, csv_table, write_csv):
    log = make_log(names=("bottle1", "bottle2"), T=6)
    cols, rows = csv_table(log)
    cols, rows = edit(list(cols), [list(r) for r in rows])
    path = tmp_path / "bad.csv"
    write_csv(path, cols, rows)
    return path


def _drop(name):
    def edit(cols, rows):
        i = cols.index(name)
        return cols[:i] + cols[i + 1:], [r[:i] + r[i + 1:] for r in rows]
    return edit


def _set(row, col, value):
    def edit(cols, rows):
        rows[row][cols.index(col)] = value
        return cols, rows
    return edit


def _zero_quat(row, prefix):
    def edit(cols, rows):
        for s in ("qx", "qy", "qz", "qw"):
            rows[row][cols.index(f"{prefix}_{s}")] = 0.0
        return cols, rows
    return edit


@pytest.mark.parametrize(
    ("edit", "pattern"),
    [
        (_drop("ee_qw"), r"missing column\(s\) ee_qw \(end-effector group"),
        (_drop("t"), r"missing column\(s\) t \(time\)"),
        (_drop("bottle2_qy"), r"missing column\(s\) bottle2_qy \(object group 'bottle2'\)"),
        (_drop("bottle1_tip_angle"),
         r"missing column bottle1_tip_angle \(object group 'bottle1'"),
        (_set(2, "bottle2_z", "abc"), r"row 3 \(line 4\), column bottle2_z is 'abc', not a num"),
        (_set(0, "ee_y", ""), r"row 1 \(line 2\), column ee_y is empty"),
        (_set(3, "bottle1_tip_angle", "nan"),
         r"row 4 \(line 5\), column bottle1_tip_angle is nan; expected a finite number"),
        (_set(4, "ee_x", "-inf"), r"row 5 \(line 6\), column ee_x is -inf"),
        (_zero_quat(2, "bottle2"),
         r"row 3 \(line 4\): quaternion bottle2_qx..bottle2_qw \(object group 'bottle2'\) is "
         "zero"),
        (_zero_quat(0, "ee"), r"row 1 \(line 2\): quaternion ee_qx..ee_qw \(end-effector"),
        (_set(3, "t", 3.1), r"row 4 \(line 5\), column t = 3.1 is not after row 3 \(line 4\)'s "
                            r"t = 3.2; time must be strictly increasing"),
        (_set(3, "t", 3.2), r"row 4 \(line 5\), column t = 3.2 is not after"),
    ],
)
def test_malformed_csv_names_row_and_column(tmp_path, edit, pattern, make_log, csv_table,
                                            write_csv):
    with pytest.raises(LogFormatError, match=pattern):
        read_log(_malformed(tmp_path, edit, make_log, csv_table, write_csv))


def test_malformed_structure(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("")
    with pytest.raises(LogFormatError, match="empty file"):
        read_log(path)
    path.write_text(",".join(log_columns(["a"])) + "\n")
    with pytest.raises(LogFormatError, match="no data rows"):
        read_log(path)
    path.write_text(",".join(log_columns(["a"])) + "\n1,2,3\n")
    with pytest.raises(LogFormatError, match=r"row 1 \(line 2\) has 3 cells; the header has 16"):
        read_log(path)
    path.write_text("t,ee_x,ee_y,ee_z,ee_qx,ee_qy,ee_qz,ee_qw\n0,0,0,0,0,0,0,1\n")
    with pytest.raises(LogFormatError, match="no object column group"):
        read_log(path)
    path.write_text("t,t,ee_x\n")
    with pytest.raises(LogFormatError, match="column t appears twice"):
        read_log(path)


def test_ambiguous_attribute_and_radius_rules(tmp_path, make_log, write_csv, csv_table):
    log = make_log(names=("a",), T=3)
    cols, rows = csv_table(log)
    write_csv(tmp_path / "two.csv", cols + ["a_force"], [r + [1.0] for r in rows])
    cols2 = [c.replace("tip_angle", "slip") for c in cols]
    write_csv(tmp_path / "amb.csv", cols2 + ["a_force"], [r + [1.0] for r in rows])
    with pytest.raises(LogFormatError, match=r"several value columns \(force, slip\).*--attrib"):
        read_log(tmp_path / "amb.csv")
    with pytest.warns(LogRepairWarning, match="ignored column.*a_slip"):
        assert read_log(tmp_path / "amb.csv", attribute="force").values[0, 0] == 1.0
    with pytest.raises(LogFormatError, match=r"missing column a_mass \(object group 'a'"):
        read_log(tmp_path / "two.csv", attribute="mass")
    radii = [[0.04], [0.04], [0.05]]
    write_csv(tmp_path / "r.csv", cols + ["a_radius"], [r + q for r, q in zip(rows, radii,
                                                                              strict=True)])
    with pytest.raises(LogFormatError, match=r"row 3 \(line 4\), column a_radius = 0.05 differs"):
        read_log(tmp_path / "r.csv")


def test_non_unit_quaternions_are_normalised_with_a_warning(tmp_path, make_log, write_csv,
                                                           csv_table):
    log = make_log(T=5)
    cols, rows = csv_table(log)
    q = cols.index("bottle1_qx")
    for r, f in ((1, 2.0), (3, 3.0)):
        rows[r][q:q + 4] = [f * v for v in rows[r][q:q + 4]]
    e = cols.index("ee_qw")
    rows[3][e] = 1.5
    rows[4][e] = 1.0 + 1e-7  # rounding: normalised silently
    write_csv(tmp_path / "q.csv", cols, rows)
    with pytest.warns(LogRepairWarning, match=r"normalised 3 non-unit quaternion\(s\) in 2 "
                                              r"row\(s\) \(2, 4; .*row 4 \(line 5\), bottle1_qx"):
        back = read_log(tmp_path / "q.csv")
    np.testing.assert_allclose(np.linalg.norm(back.object_poses[..., 3:], axis=-1), 1.0)
    np.testing.assert_allclose(np.linalg.norm(back.ee_poses[:, 3:], axis=-1), 1.0)
    np.testing.assert_allclose(back.object_poses, log.object_poses, atol=1e-15)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_log(write_log(back, tmp_path / "clean.csv"))  # normalised: no second warning


def test_repair_warnings_point_at_the_caller_of_read_log(tmp_path, make_log, write_csv,
                                                         csv_table):
    cols, rows = csv_table(make_log(T=3))
    q = cols.index("bottle1_qx")
    rows[1][q:q + 4] = [2 * v for v in rows[1][q:q + 4]]
    write_csv(tmp_path / "q.csv", cols + ["extra"], [r + [0.0] for r in rows])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        read_log(tmp_path / "q.csv")
    assert [w.category for w in caught] == [LogRepairWarning, LogRepairWarning]
    assert {w.filename for w in caught} == {__file__}  # ignored column, then the repair
