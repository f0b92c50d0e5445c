"""``ocgp fit | predict | report`` on logs in degrees, millimetres and with the object pose
logged away from the base: a warning with the cause and the fix, options that convert, and
the same model as from the SI log."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cli_runner import run
from ocgp.cli import main
from ocgp.robotlog import RobotLog, write_log

CAP = np.array([0.0, 0.0, 0.2])  # a marker on the cap of a 20 cm bottle, in the bottle's frame



def _si_log() -> RobotLog:
    """40 rows: the EE pushes a bottle at (0.05, 0.02, yaw 0.4) which tilts up to 0.28 rad."""
    T = 40
    x = np.linspace(-0.1, 0.02, T)
    ee = np.zeros((T, 7))
    ee[:, 0], ee[:, 1], ee[:, 2], ee[:, 6] = x + 0.05, 0.02, 0.12, 1.0
    tilt = np.clip((x + 0.05) * 4.0, 0.0, 0.3)
    rot = Rotation.from_euler("z", 0.4) * Rotation.from_rotvec(
        np.outer(tilt, [0.0, 1.0, 0.0]))
    objects = np.zeros((T, 1, 7))
    objects[:, 0, :2] = [0.05, 0.02]
    objects[:, 0, 3:] = rot.as_quat()
    return RobotLog(np.arange(T) * 0.1, ee, objects, tilt[:, None] + 0.001, ["bottle1"])


def _variant(log: RobotLog, *, deg=False, mm=False, cap=False) -> RobotLog:
    objects = log.object_poses.copy()
    if cap:  # what a tracker on the cap reports: the base pose moved by +0.2 m along the axis
        objects[:, 0, :3] += Rotation.from_quat(objects[:, 0, 3:]).apply(CAP)
    ee = log.ee_poses.copy()
    if mm:
        ee[:, :3] *= 1e3
        objects[:, :, :3] *= 1e3
    values = np.degrees(log.values) if deg else log.values
    return RobotLog(log.t, ee, objects, values, log.object_names)


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    root = tmp_path_factory.mktemp("units")
    si = _si_log()
    paths = {"si": write_log(si, root / "si.csv"),
             "deg": write_log(_variant(si, deg=True), root / "deg.csv"),
             "mm": write_log(_variant(si, mm=True), root / "mm.csv"),
             "cap": write_log(_variant(si, cap=True), root / "cap.csv"),
             "all": write_log(_variant(si, deg=True, mm=True, cap=True), root / "all.csv")}
    assert main(["fit", str(paths["si"]), "--out", str(root / "si.npz")]) == 0
    return root, paths


def _predict(model, capsys, *extra):
    code, out, err = run(["predict", model, "--robot", "0.03,0.02,0.12", "--robot",
                          "0.045,0.01,0.12", "--json", *extra], capsys)
    assert code == 0, err
    return [p["mean"] for p in json.loads(out)["predictions"]]


def test_degrees_are_an_error_then_accepted_or_converted(logs, tmp_path, capsys):
    root, paths = logs
    code, _, err = run(["fit", paths["deg"], "--out", tmp_path / "a.npz"], capsys)
    assert code == 2 and not (tmp_path / "a.npz").exists()
    assert err.splitlines() == [
        "ocgp: error: " + str(paths["deg"]) + ": tip_angle values look like degrees: "
        "largest 16.1 > pi (row 40, column bottle1_tip_angle); convert to radians or pass "
        "--angle-unit deg (Python: angle_unit='deg'); if the values are right as they are, say "
        "so with --angle-unit rad"]
    code, _, err = run(["fit", paths["deg"], "--out", tmp_path / "a.npz", "--angle-unit", "rad"],
                       capsys)
    assert code == 0 and "ocgp: warning: " + str(paths["deg"]) + ": tip_angle values look " \
        "like degrees" in err
    code, _, err = run(["fit", paths["deg"], "--out", tmp_path / "b.npz", "--angle-unit", "deg"],
                       capsys)
    assert code == 0 and "warning" not in err
    np.testing.assert_allclose(_predict(tmp_path / "b.npz", capsys),
                               _predict(root / "si.npz", capsys), atol=1e-12)


def test_millimetres_are_an_error_then_warn_twice_or_convert(logs, tmp_path, capsys):
    root, paths = logs
    code, out, err = run(["fit", paths["mm"], "--out", tmp_path / "a.npz"], capsys)
    assert code == 2 and "positions look like millimetres" in err and err.count("\n") == 1
    code, out, err = run(["fit", paths["mm"], "--out", tmp_path / "a.npz", "--length-unit", "m"],
                         capsys)
    assert code == 0
    lines = err.strip().splitlines()
    assert lines[0].startswith(f"ocgp: warning: {paths['mm']}: positions look like millimetres")
    assert lines[1] == ("ocgp: warning: none of the 39 training pairs is within 0.1 m (the "
                        "interaction radius) of it, so the model learnt no data; check the log's "
                        "units (--length-unit) and where the object poses are taken "
                        "(--object-offset)")
    code, _, err = run(["fit", paths["mm"], "--out", tmp_path / "b.npz", "--length-unit", "mm"],
                       capsys)
    assert code == 0 and "warning" not in err
    np.testing.assert_allclose(_predict(tmp_path / "b.npz", capsys),
                               _predict(root / "si.npz", capsys), atol=1e-9)


def test_the_object_offset_is_applied_in_fit_predict_and_report(logs, tmp_path, capsys):
    root, paths = logs
    model = tmp_path / "cap.npz"
    args = ["--angle-unit", "deg", "--length-unit", "mm", "--object-offset", "0,0,-0.2"]
    code, _, err = run(["fit", paths["all"], "--out", model, *args], capsys)
    assert code == 0 and "warning" not in err, err
    want = _predict(root / "si.npz", capsys)
    np.testing.assert_allclose(_predict(model, capsys), want, atol=1e-9)
    # A row of the tracker's log: read in the model's units, with its offset.
    np.testing.assert_allclose(_predict(model, capsys, "--objects-from", paths["all"]), want,
                               atol=1e-9)
    # --objects are the tracker's poses too (in m): the offset applies to them.
    cap_pose = _variant(_si_log(), cap=True).object_poses[-1, 0]
    objects = ",".join(repr(float(v)) for v in cap_pose)
    np.testing.assert_allclose(_predict(model, capsys, "--objects", objects), want, atol=1e-9)
    # Without the offset the bottle would be taken 20 cm up its axis: another answer.
    no_offset = _predict(model, capsys, "--objects", objects, "--object-offset", "0,0,0")
    assert not np.allclose(no_offset, want, atol=1e-6)
    code, out, err = run(["report", model, "--log", paths["all"], "--out", tmp_path / "rep",
                          "--grid-step", "0.01"], capsys)
    assert code == 0, err
    assert (tmp_path / "rep" / "report.html").is_file()


@pytest.mark.parametrize("column, value, message", [
    ("bottle1_tip_angle", "1000", "more than a full turn in rad or in deg"),
    ("ee_x", "1e7", "beyond 5 m from the origin even in millimetres"),
])
def test_impossible_values_are_one_line_errors(logs, tmp_path, capsys, column, value, message):
    _, paths = logs
    text = paths["si"].read_text().splitlines()
    header = text[0].split(",")
    row = text[5].split(",")
    row[header.index(column)] = value
    text[5] = ",".join(row)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(text) + "\n")
    code, _, err = run(["fit", bad, "--out", tmp_path / "m.npz"], capsys)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert "row 5" in err and column in err


def test_bad_unit_options_are_one_line(logs, tmp_path, capsys):
    _, paths = logs
    for extra, message in [(["--angle-unit", "grad"], "invalid choice: 'grad'"),
                           (["--object-offset", "0,0"], "expected x,y,z in m"),
                           (["--object-offset", "5,0,0"], "longer than 2 m")]:
        code, _, err = run(["fit", paths["si"], "--out", tmp_path / "m.npz", *extra], capsys)
        assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
