"""Object shapes in robot logs: a ``<name>_shape`` JSON column (CSV) or an ``object_shapes``
array (NPZ), round-tripping exactly beside ``<name>_radius``; logs without them load as
before; a bad shape is one line naming the column."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ocgp.errors import LogFormatError
from ocgp.geometry import Box, Compound, Cylinder, shape_to_dict
from ocgp.robotlog import RobotLog, read_log, write_log
from ocgp.robotlog.offset import apply_object_offset

SHAPES = (Box([0.03, 0.02, 0.1]), None, Compound.l_shape(0.12, 0.1, 0.04, 0.1))


def _shaped(make_log, radii=None, shapes=SHAPES) -> RobotLog:
    log = make_log(names=("box", "bottle", "ell"), radii=radii)
    return RobotLog(log.t, log.ee_poses, log.object_poses, log.values, log.object_names,
                    log.attribute, log.object_radii, object_shapes=shapes)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
@pytest.mark.parametrize("radii", [None, [0.04, 0.04, 0.05]], ids=["no-radii", "radii"])
def test_shapes_round_trip_beside_the_radii(tmp_path, make_log, suffix, radii) -> None:
    log = _shaped(make_log, radii)
    back = read_log(write_log(log, tmp_path / f"log{suffix}"))
    assert back.object_shapes == SHAPES
    for name in ("t", "ee_poses", "object_poses", "values"):
        np.testing.assert_array_equal(getattr(back, name), getattr(log, name))
    assert back.object_names == log.object_names
    if radii is None:
        assert back.object_radii is None
    else:
        np.testing.assert_array_equal(back.object_radii, radii)
    if suffix == ".csv":
        header = (tmp_path / "log.csv").read_text().splitlines()[0].split(",")
        assert [c for c in header if c.endswith("_shape")] == ["box_shape", "bottle_shape",
                                                               "ell_shape"]
        assert ("box_radius" in header) == (radii is not None)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_a_log_without_shapes_is_written_and_read_as_before(tmp_path, make_log, suffix) -> None:
    log = make_log(radii=[0.04, 0.05])
    path = write_log(log, tmp_path / f"log{suffix}")
    assert read_log(path).object_shapes is None
    if suffix == ".csv":
        assert "shape" not in path.read_text()
    else:
        assert "object_shapes" not in np.load(path).files


def test_a_shape_column_may_be_given_for_some_objects_only(tmp_path, make_log) -> None:
    log = make_log(names=("box", "bottle"))
    cols, rows = log.columns(), log.table().tolist()
    cell = '"' + json.dumps(shape_to_dict(SHAPES[0])).replace('"', '""') + '"'
    text = ",".join([*cols, "box_shape"]) + "\n" + "\n".join(
        ",".join([*map(repr, r), cell]) for r in rows) + "\n"
    (tmp_path / "some.csv").write_text(text)
    assert read_log(tmp_path / "some.csv").object_shapes == (SHAPES[0], None)
    # the read-only constructor forms are taken too, and a cylinder is a shape like any other
    log = RobotLog(log.t, log.ee_poses, log.object_poses, log.values, log.object_names,
                   object_shapes=[{"kind": "lshape", "length_x": 0.12, "length_y": 0.1,
                                   "width": 0.04, "height": 0.1}, Cylinder(0.04, 0.2)])
    assert log.object_shapes == (SHAPES[2], Cylinder(0.04, 0.2))


def test_offsets_keep_the_shapes(make_log) -> None:
    log = _shaped(make_log)
    assert apply_object_offset(log, [0.0, 0.0, 0.01]).object_shapes == SHAPES


def _with_cell(tmp_path, make_log, cells) -> str:
    log = make_log(names=("box",), T=3)
    cols, rows = log.columns(), log.table().tolist()
    lines = [",".join([*cols, "box_shape"])]
    lines += [",".join([*map(repr, r), cells[k]]) for k, r in enumerate(rows)]
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


@pytest.mark.parametrize(("cells", "message"), [
    (['"{""kind"": ""box""}"'] * 3, r"row 1 \(line 2\): box_shape is missing 'half_extents'"),
    (['"{""kind"": ""box"", ""half_extents"": [0.1, -1, 0.1]}"'] * 3,
     r"row 1 \(line 2\): box_shape\.half_extents must be 3 finite numbers > 0"),
    (['"{""kind"": ""sphere""}"'] * 3, r"box_shape\.kind must be one of cylinder, box"),
    (["box"] * 3, r"row 1 \(line 2\): column box_shape is not JSON"),
    (['"{""kind"": ""box"", ""half_extents"": [0.1, 0.1, 0.1]}"'] * 2 + [""],
     r"row 3 \(line 4\), column box_shape differs from row 1's; an object's shape is constant"),
])
def test_a_bad_shape_cell_is_one_line_naming_the_column(tmp_path, make_log, cells,
                                                        message) -> None:
    path = _with_cell(tmp_path, make_log, cells)
    with pytest.raises(LogFormatError, match=message) as err:
        read_log(path)
    assert "\n" not in str(err.value) and str(err.value).startswith(path)


def test_a_bad_npz_shape_entry_is_one_line_naming_it(tmp_path, make_log) -> None:
    log = make_log(names=("a", "b"))
    path = tmp_path / "bad.npz"
    arrays = dict(t=log.t, ee_poses=log.ee_poses, object_poses=log.object_poses,
                  values=log.values, object_names=np.array(log.object_names))
    np.savez(path, **arrays, object_shapes=np.array(["", '{"kind": "box"}']))
    with pytest.raises(LogFormatError, match=r"object_shapes\[1\] is missing 'half_extents'"):
        read_log(path)
    np.savez(path, **arrays, object_shapes=np.array([""]))
    with pytest.raises(LogFormatError, match=r"'object_shapes' has dtype .*expected \(2,\)"):
        read_log(path)
    with pytest.raises(LogFormatError, match=r"object_shapes is .*expected 2 entries"):
        RobotLog(log.t, log.ee_poses, log.object_poses, log.values, log.object_names,
                 object_shapes=[None])


def test_a_runs_object_shapes_are_carried_into_its_log(tmp_path) -> None:
    from ocgp.io.npz import write_npz
    from ocgp.robotlog.export import log_from_run
    from ocgp.robotlog.schema import shape_cell

    T, n = 4, 3
    poses = np.zeros((T, n, 7))
    poses[..., 0] = np.arange(n) * 0.2
    poses[..., 6] = 1.0
    data = dict(ee=np.zeros((T, 2)), poses=poses, tips_true=np.zeros((T, n)),
                tips_obs=np.zeros((T, n)), mode=np.array(["start"] * T),
                object_shapes=np.array([shape_cell(s) for s in SHAPES]))
    run = tmp_path / "run"
    run.mkdir()
    write_npz(run / "data.npz", data)
    (run / "status.json").write_text('{"state": "complete"}')
    log = log_from_run(run)
    assert log.object_shapes == SHAPES
    assert read_log(write_log(log, tmp_path / "out.csv")).object_shapes == SHAPES
    data["object_shapes"] = np.array(['{"kind": "box", "half_extents": [1, 1]}', "", ""])
    write_npz(run / "data.npz", data)
    with pytest.raises(LogFormatError, match=r"object_shapes\[0\]\.half_extents must be 3"):
        log_from_run(run)
