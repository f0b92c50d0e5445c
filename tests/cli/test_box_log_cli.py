"""A robot log of a box and a bottle, written by hand as CSV (a ``<name>_shape`` JSON column
beside the poses): ``ocgp fit``, ``predict`` and ``report`` end to end; the fitted model knows
the box's shape (its rest frame) and the report draws its outline."""

from __future__ import annotations

import json
import math

import numpy as np

from ocgp.cli import main
from ocgp.geometry import Box, pose_from_xy_yaw
from ocgp.models import load_model

BOX = '{""kind"":""box"",""half_extents"":[0.03,0.05,0.1]}'


def _box_log(path) -> None:
    """T rows: the end effector moves along x into a box at (0, 0) turned by 0.3 rad; the box
    tips a little more with each row once the end effector is within 5 cm; a bottle far off
    stays still. The box's shape cell is JSON (quotes doubled, as CSV writes them), the
    bottle's is empty: a cylinder of its radius column."""
    cols = ["t", "ee_x", "ee_y", "ee_z", "ee_qx", "ee_qy", "ee_qz", "ee_qw"]
    for name in ("box", "bottle"):
        cols += [f"{name}_{s}" for s in ("x", "y", "z", "qx", "qy", "qz", "qw")]
        cols += [f"{name}_tip_angle", f"{name}_radius", f"{name}_shape"]
    box = pose_from_xy_yaw(0.0, 0.0, 0.0, 0.3)
    bottle = pose_from_xy_yaw(0.3, 0.2)
    lines = [",".join(cols)]
    for k, x in enumerate(np.linspace(-0.12, -0.035, 18)):
        ee = pose_from_xy_yaw(x, 0.0, 0.12)
        tip = max(0.0, (x + 0.05) * 2.0)
        row = [f"{0.1 * k:g}", *(f"{v:.9g}" for v in ee)]
        row += [*(f"{v:.9g}" for v in box), f"{tip:.9g}", "0.06", f'"{BOX}"']
        row += [*(f"{v:.9g}" for v in bottle), "0", "0.04", ""]
        lines.append(",".join(row))
    path.write_text("\n".join(lines) + "\n")


def test_fit_predict_and_report_on_a_box_log(tmp_path, capsys) -> None:
    log = tmp_path / "box.csv"
    _box_log(log)
    model_file = tmp_path / "model.npz"
    assert main(["fit", str(log), "--out", str(model_file)]) == 0
    model = load_model(model_file)
    assert isinstance(model.models[0].shape, Box) and model.models[0].shape.half_extents == (
        0.03, 0.05, 0.1)
    assert model.models[1].shape is None  # the bottle: its radius column
    capsys.readouterr()
    assert main(["predict", str(model_file), "--robot", "-0.036,0,0.12", "--objects-from",
                 str(log), "--row", "17", "--json"]) == 0
    answer = json.loads(capsys.readouterr().out)
    text = json.dumps(answer)
    assert "mean" in text and "object" in text
    assert main(["report", str(model_file), "--grid-step", "0.01"]) == 0
    metrics = json.loads((tmp_path / "model-report" / "metrics.json").read_text("utf-8"))
    assert metrics  # the report ran; its figure draws the box's outline (below)
    assert (tmp_path / "model-report" / "worst_case.png").is_file()


def test_the_reports_maps_carry_the_box_outline_turned_by_its_yaw(tmp_path) -> None:
    from ocgp.experiments.model_report import _outlines
    from ocgp.robotlog import fit_model, read_log

    log = tmp_path / "box.csv"
    _box_log(log)
    model = fit_model(read_log(log))
    objects = read_log(log).object_poses[-1]
    extra = _outlines(model, objects)
    assert extra["outlines"][0] == model.models[0].shape and extra["outlines"][1] is None
    assert math.isclose(float(extra["yaw"][0]), 0.3, abs_tol=1e-7)
