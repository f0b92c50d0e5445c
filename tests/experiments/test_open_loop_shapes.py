"""Open-loop runs on shapes that slide and turn, learning the displacement: the targets against
MuJoCo's poses, ``experiment single --object box|lshape`` and ``multi --set shapes=...``
end to end at a small size, ``per_output`` in metrics.json, and one-line errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ocgp.cli import main
from ocgp.experiments.metrics import OUTPUT_KEYS, output_scores
from ocgp.experiments.open_loop.probe_paths import stroke
from ocgp.experiments.open_loop.single import SHAPE_PRESETS, shape_spec
from ocgp.geometry import tip_angle
from ocgp.geometry.outcomes import DISPLACEMENT

SMALL = ["--set", "moments=2", "--set", "grid_step=0.04", "--set", "render=false",
         "--set", "step=0.02", "--quiet"]
SUBSETS = ("prequential", "reprobe", "reprobe_contact")


def run(args, capsys):
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize("kind", list(SHAPE_PRESETS))
def test_a_pushed_shape_slides_and_turns_and_its_targets_match_mujoco(kind):
    """An off-axis push slides and turns the shape without tipping it, and the displacement
    targets are MuJoCo's relative pose of the object after each step in its frame before."""
    from ocgp.sim import TabletopPushEnv
    from ocgp.world.sim_world import SimWorld

    spec = shape_spec(kind, None, x=0.0, y=0.0, yaw=0.0, name=kind)
    env = TabletopPushEnv(objects=[spec], seed=0, workspace=(-0.35, 0.35, -0.25, 0.25),
                          obs_noise_std=0.0)
    world = SimWorld(env, seed=0)
    obs = world.reset(seed=0, ee_xy=(-0.15, 0.015))
    face = spec.support_distance((-1.0, 0.0))
    moved, tips = [], []
    for target in stroke((-0.15, 0.015), (-face + 0.04, 0.015), 0.01, back=False):
        before = world.evaluation.truth().object_poses
        obs = world.step(target)
        after = world.evaluation.truth().object_poses
        d = DISPLACEMENT.targets(before, after)[0]
        rel = (Rotation.from_quat(before[0, 3:]).inv()
               * Rotation.from_quat(after[0, 3:]))
        shift = Rotation.from_quat(before[0, 3:]).inv().apply(after[0, :3] - before[0, :3])
        np.testing.assert_allclose(d[:2], shift[:2], atol=2e-5)  # upright: tilt < 0.2 deg
        np.testing.assert_allclose(d[2], rel.as_euler("ZYX")[0], atol=2e-5)
        moved.append(d)
        tips.append(float(tip_angle(after[0])))
    total = np.sum(moved, axis=0)
    assert total[0] > 0.02  # slid along the push
    assert abs(math.degrees(total[2])) > 2.0  # and turned: the push was off its axis
    assert max(tips) < math.radians(2.0)  # without tipping
    assert not obs.tip_angles.size or np.all(np.abs(obs.tip_angles) < math.radians(3.0))


def check_per_output(metrics, names):
    po = metrics["per_output"]
    assert list(po["units"]) == list(names)
    for model in ("object_centric", "full_state"):
        for subset in SUBSETS:
            assert list(po[model][subset]) == list(names)
            for scores in po[model][subset].values():
                assert set(OUTPUT_KEYS) == set(scores)
    return po


def test_single_box_learns_tip_and_displacement_end_to_end(tmp_path, capsys):
    out = tmp_path / "box"
    code, stdout, stderr = run(["experiment", "single", "--object", "box", "--seed", "1",
                                "--out", str(out), "--set", "gp.outcome=tip+displacement",
                                "--set", "gp.symmetry=true", "--set", "near_radius=0.08",
                                *SMALL], capsys)
    assert code == 0, stderr
    assert "dyaw" in stdout and "nmse" in stdout
    metrics = json.loads((out / "metrics.json").read_text())
    po = check_per_output(metrics, ("tip", "dx", "dy", "dyaw"))
    oc, fs = po["object_centric"]["reprobe"], po["full_state"]["reprobe"]
    assert oc["dx"]["n"] == fs["dx"]["n"] > 0
    assert oc["dx"]["nmse"] < fs["dx"]["nmse"]  # the object-centric model carries its data
    # the tip output is scored as the tip metrics are, in rad
    assert po["object_centric"]["reprobe"]["tip"]["rmse"] == pytest.approx(
        math.radians(metrics["object_centric"]["reprobe"]["rmse_deg"]))
    assert metrics["scene"]["probe_displacement_m"][0] > 0.005
    assert max(metrics["scene"]["probe_max_tip_deg"]) < 3.0
    with np.load(out / "data.npz") as data:
        T = data["ee"].shape[0]
        assert data["targets"].shape == data["oc_out_mean"].shape == (T, 1, 4)
        assert data["fs_out_mean"].shape == (T, 4)
        np.testing.assert_array_equal(data["targets"][:, 0, 0], data["y_obs"][:, 0])
    config = (out / "config.toml").read_text()
    assert 'outcome = "tip+displacement"' in config and "symmetry = true" in config


def test_single_lshape_learns_the_displacement_alone(tmp_path, capsys):
    out = tmp_path / "l"
    code, _, stderr = run(["experiment", "single", "--object", "lshape", "--no-relocate",
                           "--out", str(out), "--set", "gp.outcome=displacement", *SMALL],
                          capsys)
    assert code == 0, stderr
    metrics = json.loads((out / "metrics.json").read_text())
    check_per_output(metrics, ("dx", "dy", "dyaw"))
    assert "object_centric" not in metrics  # no tip output: no tip scores, no tip maps
    assert metrics["figures"] == "written" and not (out / "maps.png").exists()
    with np.load(out / "data.npz") as data:
        assert "oc_mean" not in data and data["targets"].shape[2] == 3


def test_multi_with_shapes_end_to_end(tmp_path, capsys):
    out = tmp_path / "multi"
    code, _, stderr = run(["experiment", "multi", "--objects", "2", "--out", str(out),
                           "--set", 'shapes=["box", "cylinder"]',
                           "--set", "gp.outcome=tip+displacement", *SMALL], capsys)
    assert code == 0, stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scene"]["objects"] == ["box0", "pushing1"]
    assert min(metrics["scene"]["probe_displacement_m"]) > 0.03  # both slid
    po = check_per_output(metrics, ("tip", "dx", "dy", "dyaw"))
    with np.load(out / "data.npz") as data:
        T = data["ee"].shape[0]
        # the pairs of every step and object, each object answered by its own model
        assert po["object_centric"]["prequential"]["dx"]["n"] == 2 * int(
            np.sum(data["phase"] == 0))
        assert data["fs_out_mean"].shape == (T, 7)


def test_the_default_outcome_scores_the_tip_alone(tmp_path, capsys):
    out = tmp_path / "tip"
    code, _, _ = run(["experiment", "single", "--object", "pushing", "--no-relocate",
                      "--out", str(out), *SMALL], capsys)
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    check_per_output(metrics, ("tip",))
    with np.load(out / "data.npz") as data:
        assert not {"targets", "oc_out_mean", "fs_out_mean"} & set(data.files)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["multi", "--objects", "3", "--set", 'shapes=["box", "lshape"]'],
         "shapes has 2 entries (box, lshape); expected one per object (objects = 3)"),
        (["multi", "--set", 'shapes=["box", "cube", "box"]'],
         "key 'shapes.1' = \"cube\" is not one of"),
        (["multi", "--set", "shapes=box,lshape,cylinder"], "key 'shapes'"),
        (["single", "--set", "gp.outcome=slide"],
         "key 'model.outcome' = \"slide\" is not one of \"tip\", \"displacement\""),
        (["single", "--set", "gp.symmetry=true", "--set", "gp.features=pose"],
         "symmetry = true needs features xy or xyz"),
    ],
)
def test_bad_shapes_and_outcomes_are_one_line(tmp_path, capsys, args, fragment):
    out = tmp_path / "bad"
    code, _, stderr = run(["experiment", *args, "--out", str(out)], capsys)
    assert code == 2
    assert fragment in stderr
    assert len(stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_output_scores_by_hand():
    y = np.array([0.0, 0.01, 0.02, 0.03])
    mean = np.array([0.0, 0.012, 0.018, 0.03])
    var = np.full(4, 1e-6)
    scores = output_scores(y, mean, var, 1e-6)
    mse = np.mean((y - mean) ** 2)
    assert scores["rmse"] == pytest.approx(math.sqrt(mse))
    assert scores["nmse"] == pytest.approx(mse / np.var(y))
    assert scores["nlpd"] == pytest.approx(np.mean(0.5 * np.log(2 * np.pi * 2e-6)
                                                   + 0.5 * (y - mean) ** 2 / 2e-6))
    assert output_scores(np.zeros(3), np.zeros(3), var[:3], 1e-6)["nmse"] is None
    assert output_scores(y[:0], y[:0], y[:0], 1e-6) == {"rmse": None, "nmse": None,
                                                         "nlpd": None, "n": 0}
