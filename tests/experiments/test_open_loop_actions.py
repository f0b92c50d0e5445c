"""``gp.action_inputs`` and ``probe = "fan"`` in the open-loop experiments: a small run end to
end (the commanded moves recorded and learnt by both models), and one-line config errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ocgp.cli import main
from ocgp.experiments.open_loop.single import FAN_ANGLES_DEG, fan_probe

SMALL = ["--set", "moments=2", "--set", "grid_step=0.04", "--set", "render=false",
         "--set", "step=0.02", "--quiet"]


def run(args, capsys):
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_the_fan_probe_pushes_from_several_directions():
    path = fan_probe(0.01, 0.04, 0.04)
    moves = np.diff(path, axis=0)
    heading = np.degrees(np.arctan2(moves[:, 1], moves[:, 0]))
    for angle in set(FAN_ANGLES_DEG):  # each push's heading (from -x: along +x turned)
        assert np.any(np.abs(heading - angle) < 1e-6), angle
    assert np.any(np.abs(np.abs(heading) - 180 + 40) < 1e-6)  # from +x, turned 40 deg
    assert np.all(np.hypot(*moves.T) <= 0.01 + 1e-12)


def test_single_box_with_action_inputs_end_to_end(tmp_path, capsys):
    out = tmp_path / "act"
    code, _, stderr = run(["experiment", "single", "--object", "box", "--seed", "0",
                           "--out", str(out), "--set", "probe=fan",
                           "--set", "gp.outcome=tip+displacement",
                           "--set", "gp.action_inputs=true", *SMALL], capsys)
    assert code == 0, stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["figures"] == "written"
    assert (out / "outcome_maps.png").stat().st_size > 10_000
    for model in ("object_centric", "full_state"):
        assert metrics["per_output"][model]["reprobe"]["dx"]["n"] > 0
    with np.load(out / "data.npz") as data:
        ee, action, phase = data["ee"], data["action"], data["phase"]
    assert action.shape == (ee.shape[0], 2)
    probe = phase == 0
    # the commanded move of a probe step: its waypoint minus where the robot stood
    np.testing.assert_allclose(np.hypot(*action[probe].T).max(), 0.02, atol=1e-3)
    assert len({tuple(np.round(a / np.hypot(*a), 2)) for a in action[probe]
                if np.hypot(*a) > 1e-3}) >= 6


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["single", "--set", "gp.action_inputs=maybe"], "key 'model.action_inputs'"),
        (["single", "--set", "gp.action_scale=0"], "key 'model.action_scale'"),
        (["single", "--set", "gp.action_inputs=true", "--set", "gp.input_noise=true"],
         "action_inputs = true does not combine with input_noise = true"),
        (["single", "--object", "tipping", "--set", "probe=fan"],
         "probe = 'fan' is a probe of a box or L shape; got object = 'tipping'"),
        (["single", "--object", "box", "--set", "probe=star"], "key 'probe'"),
    ],
)
def test_bad_action_settings_are_one_line(tmp_path, capsys, args, fragment):
    out = tmp_path / "bad"
    code, _, stderr = run(["experiment", *args, "--out", str(out)], capsys)
    assert code == 2
    assert fragment in stderr
    assert len(stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_the_long_run_refuses_action_inputs_in_one_line(tmp_path, capsys):
    out = tmp_path / "long"
    code, _, stderr = run(["experiment", "long", "--set", "gp.action_inputs=true",
                           "--out", str(out)], capsys)
    assert code == 2
    assert "gp.action_inputs = true is for the open-loop experiments" in stderr
    assert len(stderr.strip().splitlines()) == 1
    assert not out.exists()
