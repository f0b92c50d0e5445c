"""Robot logs: CSV/NPZ round trips, validation naming row and column, repairs, fitting."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ocgp.errors import InvalidInputError, LogFormatError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.models import FullStateModel, MultiObjectModel, load_model
from ocgp.robotlog import (
    DEFAULT_GP,
    LogRepairWarning,
    RobotLog,
    fit_full_state,
    fit_model,
    log_columns,
    model_metadata,
    observe_log,
    read_log,
    save_model,
    write_log,
)


def make_log(T=12, names=("bottle1", "bottle2"), radii=None, attribute="tip_angle", seed=0):
    rng = np.random.default_rng(seed)
    n = len(names)
    x = np.linspace(-0.1, 0.02, T)
    ee = pose_from_xy_yaw(x, 0.01 * np.sin(x * 30), 0.12)
    centres = np.array([[0.0, 0.0], [0.15, 0.05], [0.3, -0.1]])[:n]
    yaw = rng.uniform(-np.pi, np.pi, n)
    objects = np.stack([pose_from_xy_yaw(centres[:, 0] + 0.001 * k, centres[:, 1], 0.0, yaw)
                        for k in range(T)])
    values = np.abs(rng.normal(0.0, 0.1, (T, n)))
    return RobotLog(np.arange(T) * 0.1 + 3.0, ee, objects, values, list(names),
                    attribute=attribute, object_radii=radii)


def write_csv(path, header, rows):
    path.write_text("\n".join([",".join(header)] + [",".join(map(str, r)) for r in rows]) + "\n")


def csv_table(log):
    return log.columns(), log.table().tolist()


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
@pytest.mark.parametrize("radii", [None, [0.04, 0.035]])
def test_round_trip_is_exact(tmp_path, suffix, radii):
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


def test_csv_header_and_discovery_of_groups_attribute_and_prefixed_names(tmp_path):
    assert log_columns(["b"])[:9] == ["t", "ee_x", "ee_y", "ee_z", "ee_qx", "ee_qy", "ee_qz",
                                      "ee_qw", "b_x"]
    # "bottle" is a prefix of "bottle_2": each column goes to the longest matching name.
    log = make_log(names=("bottle", "bottle_2"), attribute="displacement")
    path = write_log(log, tmp_path / "log.csv")
    back = read_log(path)
    assert back.object_names == ("bottle", "bottle_2")
    assert back.attribute == "displacement" and not back.is_angle and back.units == ""
    np.testing.assert_array_equal(back.values, log.values)


def test_columns_in_any_order_extra_columns_ignored_with_warning(tmp_path):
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


def test_comments_and_blank_lines_are_skipped_and_lines_reported(tmp_path):
    log = make_log(names=("a",), T=4)
    cols, rows = csv_table(log)
    rows[2][9] = "oops"
    text = "# my robot, 2024-05-01\n" + ",".join(cols) + "\n\n"
    text += "\n".join(",".join(map(str, r)) for r in rows) + "\n"
    (tmp_path / "c.csv").write_text(text)
    with pytest.raises(LogFormatError, match=r"row 3 \(line 6\), column a_y is 'oops'"):
        read_log(tmp_path / "c.csv")


def _malformed(tmp_path, edit):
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
def test_malformed_csv_names_row_and_column(tmp_path, edit, pattern):
    with pytest.raises(LogFormatError, match=pattern):
        read_log(_malformed(tmp_path, edit))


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


def test_ambiguous_attribute_and_radius_rules(tmp_path):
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


def test_non_unit_quaternions_are_normalised_with_a_warning(tmp_path):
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


def test_npz_validation(tmp_path):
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


def test_missing_file_and_unknown_suffix(tmp_path):
    with pytest.raises(InvalidInputError, match="log file .*nope.csv does not exist"):
        read_log(tmp_path / "nope.csv")
    (tmp_path / "log.txt").write_text("t\n")
    with pytest.raises(InvalidInputError, match=r"unknown format '.txt'; expected .csv or .npz"):
        read_log(tmp_path / "log.txt")
    with pytest.raises(InvalidInputError, match="unknown format"):
        write_log(make_log(), tmp_path / "log.json")


def test_constructor_checks_name_the_field():
    log = make_log(T=4)
    with pytest.raises(LogFormatError, match=r"values has shape \(4, 3\); expected \(4, 2\)"):
        RobotLog(log.t, log.ee_poses, log.object_poses, np.zeros((4, 3)), log.object_names)
    with pytest.raises(LogFormatError, match="object name 'ee' is not allowed"):
        RobotLog(log.t, log.ee_poses, log.object_poses, log.values, ["ee", "b"])
    with pytest.raises(LogFormatError, match="object name 'b' appears twice"):
        RobotLog(log.t, log.ee_poses, log.object_poses, log.values, ["b", "b"])
    with pytest.raises(LogFormatError, match="object_radii"):
        RobotLog(log.t, log.ee_poses, log.object_poses, log.values, log.object_names,
                 object_radii=[0.04, -1.0])


def test_pairs_follow_the_model_convention():
    log = make_log(T=6)
    robot, objects, values = log.pairs()
    np.testing.assert_array_equal(robot, log.ee_poses[1:])
    np.testing.assert_array_equal(objects, log.object_poses[:-1])
    np.testing.assert_array_equal(values, log.values[1:])
    robot, objects, values = log.pairs(same_row=True, stride=2)
    np.testing.assert_array_equal(objects, log.object_poses[::2])
    assert robot.shape == (3, 7) and values.shape == (3, 2)
    one = RobotLog(log.t[:1], log.ee_poses[:1], log.object_poses[:1], log.values[:1],
                   log.object_names)
    with pytest.raises(LogFormatError, match="at least 2"):
        one.pairs()
    assert log.row(1) == 0 and log.row(-1) == 5
    with pytest.raises(InvalidInputError, match=r"row 7 is out of range.*6 rows"):
        log.row(7)


def test_batch_learning_equals_step_by_step_observe():
    log = make_log(T=15)
    batch = fit_model(log, interaction_radius=0.10, boundary_spacing=None)
    steps = MultiObjectModel.build(2, 0.04, DEFAULT_GP, interaction_radius=0.10)
    robot, objects, values = log.pairs()
    for k in range(robot.shape[0]):
        steps.observe(robot[k], objects[k], values[k])
    queries = pose_from_xy_yaw(np.linspace(-0.1, 0.2, 25), 0.0, 0.12)
    a, b = batch.predict(queries, log.object_poses[-1]), steps.predict(queries,
                                                                       log.object_poses[-1])
    np.testing.assert_allclose(a.mean, b.mean, atol=1e-8)
    np.testing.assert_allclose(a.var, b.var, atol=1e-8)

    fs_batch = fit_full_state(log)
    fs_steps = FullStateModel(2, DEFAULT_GP.make_gp(6))
    for k in range(robot.shape[0]):
        fs_steps.observe(robot[k], objects[k], values[k])
    m1, v1 = fs_batch.predict(queries, log.object_poses[-1])
    m2, v2 = fs_steps.predict(queries, log.object_poses[-1])
    np.testing.assert_allclose(m1, m2, atol=1e-8)
    np.testing.assert_allclose(v1, v2, atol=1e-8)
    with pytest.raises(InvalidInputError, match="model has 1 objects"):
        observe_log(MultiObjectModel.build(1), log)


def test_fit_model_boundary_samples_and_saved_metadata(tmp_path):
    log = make_log(T=15, radii=[0.04, 0.03])
    model = fit_model(log, fit_hyperparameters=True)
    for m, r in zip(model.models, (0.04, 0.03), strict=True):
        assert m.object_radius == r and m.gp.n > 60  # boundary circle: 2 pi 0.1 / 0.01 = 63
    path = save_model(model, tmp_path / "m.npz", log)
    loaded = load_model(path)
    queries = pose_from_xy_yaw(np.linspace(-0.1, 0.2, 9), 0.01, 0.12)
    np.testing.assert_allclose(loaded.predict(queries, log.object_poses[-1]).mean,
                               model.predict(queries, log.object_poses[-1]).mean, atol=1e-12)
    meta = model_metadata(path)
    assert meta["object_names"] == ["bottle1", "bottle2"] and meta["attribute"] == "tip_angle"
    assert meta["ee_height"] == pytest.approx(0.12)
    np.testing.assert_array_equal(meta["object_poses"], log.object_poses[-1])
    model.save(tmp_path / "plain.npz")
    assert model_metadata(tmp_path / "plain.npz") == {}
