"""The own-log path in Python checks what the CLI checks: read_log refuses a log that looks like
degrees or millimetres unless its unit is given (then converts it, or trusts it with a
warning), notices tips past 90 deg, names a missing quaternion column instead of dropping its
object, suggests the column a misspelt one was meant to be, and the README's Python block
(as corrected) writes a model file that ocgp predict reads."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from cli_runner import run
from ocgp.errors import LogFormatError
from ocgp.robotlog import RobotLog, read_log, write_log
from ocgp.robotlog.units import UnitWarning


def _written(make_log, tmp_path, *, deg=False, mm=False, name="robot.csv"):
    log = make_log(T=20)
    ee, objects = log.ee_poses.copy(), log.object_poses.copy()
    if mm:
        ee[:, :3] *= 1e3
        objects[:, :, :3] *= 1e3
    values = np.degrees(log.values) if deg else log.values
    values[3, 0] = 20.0 if deg else values[3, 0]  # one tip well beyond pi in degrees
    out = RobotLog(log.t, ee, objects, values, log.object_names)
    return log, write_log(out, tmp_path / name)


def test_read_log_refuses_degrees_unless_told(make_log, tmp_path):
    _, path = _written(make_log, tmp_path, deg=True)
    with pytest.raises(LogFormatError) as exc:
        read_log(path)
    message = str(exc.value)
    assert "look like degrees" in message and "angle_unit='deg'" in message
    assert len(message.splitlines()) == 1
    converted = read_log(path, angle_unit="deg")
    assert converted.values.max() == pytest.approx(math.radians(20.0))
    with pytest.warns(UnitWarning, match="look like degrees"):
        as_given = read_log(path, angle_unit="rad")
    assert as_given.values.max() == pytest.approx(20.0)


def test_read_log_refuses_millimetres_unless_told(make_log, tmp_path):
    log, path = _written(make_log, tmp_path, mm=True)
    with pytest.raises(LogFormatError, match="look like millimetres"):
        read_log(path)
    np.testing.assert_allclose(read_log(path, length_unit="mm").ee_poses, log.ee_poses,
                               atol=1e-9)


def test_a_tip_past_90_degrees_is_a_warning(make_log, tmp_path):
    log = make_log(T=20)
    log.values[5, 0] = 2.5  # 143 deg read as rad; or 2.5 deg written in degrees
    path = write_log(log, tmp_path / "tipped.csv")
    with pytest.warns(UnitWarning, match="past lying on its side"):
        read_log(path)


def test_an_si_log_reads_without_a_word(make_log, tmp_path):
    log = make_log(T=20)
    path = write_log(log, tmp_path / "si.csv")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = read_log(path)
    np.testing.assert_allclose(again.values, log.values)


def _header_edit(path, old, new):
    text = path.read_text()
    path.write_text(text.replace(old, new, 1))


def test_a_missing_qw_column_is_an_error_naming_it(make_log, tmp_path):
    path = write_log(make_log(T=12), tmp_path / "log.csv")
    _header_edit(path, "bottle2_qw", "bottle2_w")
    with pytest.raises(LogFormatError) as exc:
        read_log(path)
    assert "missing column(s) bottle2_qw (object group 'bottle2') (did you mean " \
           "'bottle2_w'?)" in str(exc.value)


@pytest.mark.parametrize(("old", "new", "fragment"), [
    ("bottle1_tip_angle", "bottle1_tip_angel",
     "missing column bottle1_tip_angle (object group 'bottle1': its measured tip_angle) "
     "(did you mean 'bottle1_tip_angel'?)"),
    ("ee_qz", "ee_qzz", "missing column(s) ee_qz (end-effector group ee_x..ee_qw) (did you "
                        "mean 'ee_qzz'?)"),
    ("bottle1_y", "botle1_y", "missing column(s) bottle1_y (object group 'bottle1') (did you "
                              "mean 'botle1_y'?)"),
])
def test_a_misspelt_column_gets_the_near_match(make_log, tmp_path, old, new, fragment):
    path = write_log(make_log(T=12), tmp_path / "log.csv")
    _header_edit(path, old, new)
    with pytest.raises(LogFormatError) as exc:
        read_log(path, attribute="tip_angle")
    assert fragment in str(exc.value)


README_BLOCK = '''
from ocgp.models import MultiObjectModel
from ocgp.robotlog import load_model_file, read_log, save_model

log = read_log("episode.csv")  # rad and m, checked (angle_unit="deg", length_unit="mm" convert)
model = MultiObjectModel.build(log.n_objects, object_radii=0.04, interaction_radius=0.10)
for robot, objects, values in zip(*log.pairs(), strict=True):  # row k's EE, row k-1's objects
    model.observe(robot, objects, values)
save_model(model, "own_model.npz", log)  # with the log's names and last poses, for ocgp predict
model, meta = load_model_file("own_model.npz")
'''


def test_the_corrected_readme_block_writes_a_file_predict_reads(make_log, tmp_path, capsys,
                                                                monkeypatch):
    log = make_log(T=30, names=("tipping1", "pushing2"))
    write_log(log, tmp_path / "episode.csv")
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {}
    exec(README_BLOCK, namespace)  # noqa: S102 - the block as the README would show it
    assert namespace["meta"]["object_names"] == ["tipping1", "pushing2"]
    code, out, err = run(["predict", "own_model.npz", "--robot", "0.0,0.0,0.12"], capsys)
    assert code == 0, err
    assert "tipping1" in out or "pushing2" in out or " -" in out
    assert "objects as at the last row of episode.csv" in out
