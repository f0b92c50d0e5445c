"""``ocgp fit | predict | report`` end to end on a log written from a simulated episode."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from cli_runner import run
from ocgp.cli import main
from ocgp.geometry import check_pose
from ocgp.models import FullStateModel, MultiObjectModel, load_model
from ocgp.robotlog import RobotLog, write_log


@pytest.fixture(scope="module")
def episode(tmp_path_factory):
    """A 38-step episode: the EE pushes a tipping bottle twice (y = 0 and y = 2 cm) and backs
    off; every row is a snapshot after a step (row 1: after reset). Written as CSV."""
    from ocgp.sim import ObjectSpec, TabletopPushEnv

    env = TabletopPushEnv(objects=[ObjectSpec.tipping(x=0.0, y=0.0)], seed=0,
                          obs_noise_std=math.radians(0.5))
    obs, info = env.reset(seed=0, options={"ee_xy": (-0.1, 0.0)})
    actions = ([(0.01, 0.0)] * 9 + [(-0.01, 0.0)] * 9 + [(0.0, 0.01)] * 2
               + [(0.01, 0.0)] * 9 + [(-0.01, 0.0)] * 9)
    rows = [(info["sim_time"], obs["ee_pose"], obs["object_poses"], obs["tip_angles"])]
    for action in actions:
        obs, _, _, _, info = env.step(action)
        rows.append((info["sim_time"], obs["ee_pose"], obs["object_poses"], obs["tip_angles"]))
    env.close()
    t = np.array([r[0] for r in rows])
    t = t - t[0] + np.arange(len(rows)) * 1e-3  # strictly increasing even if a step took 0 s
    log = RobotLog(t, np.array([r[1] for r in rows]), np.array([r[2] for r in rows]),
                   np.array([r[3] for r in rows]), ["bottle1"], object_radii=[0.04])
    assert np.degrees(log.values.max()) > 10.0  # the bottle did tip
    root = tmp_path_factory.mktemp("episode")
    return write_log(log, root / "episode.csv"), log


@pytest.fixture(scope="module")
def fitted(episode, tmp_path_factory):
    path, _ = episode
    model = tmp_path_factory.mktemp("fitted") / "model.npz"
    code = main(["fit", str(path), "--out", str(model)])
    assert code == 0
    return model


def test_fit_prints_a_summary_and_saves_a_loadable_model(episode, tmp_path, capsys):
    path, log = episode
    out = tmp_path / "m.npz"
    code, stdout, stderr = run(["fit", path, "--out", out], capsys)
    assert code == 0, stderr
    assert f"{log.n_rows} rows, 1 object(s), attribute tip_angle [rad]" in stdout
    assert f"training pairs: {log.n_rows - 1}" in stdout
    line = next(ln for ln in stdout.splitlines() if ln.startswith("bottle1"))
    points, data, beyond, boundary = (int(v) for v in line.split()[1:5])
    assert boundary == 63 and data + beyond == log.n_rows - 1 and points == data + boundary
    model = load_model(out)
    assert isinstance(model, MultiObjectModel) and model.models[0].gp.n == points
    assert f"model: {out}" in stdout


def test_fit_predict_round_trip_matches_the_python_api(episode, fitted, capsys):
    path, log = episode
    robots = ["-0.03,0,0.12", "-0.02,0.02,0.12", "0.0,-0.08,0.12", "-0.2,0,0.12"]
    args = ["predict", fitted, *[f"--robot={r}" for r in robots],
            "--objects-from", path, "--row", "1"]
    code, stdout, stderr = run([*args, "--json", "--each"], capsys)
    assert code == 0, stderr
    doc = json.loads(stdout)
    assert doc["attribute"] == "tip_angle" and doc["units"] == "rad"
    model = load_model(fitted)
    poses = check_pose(np.array([[float(v) for v in r.split(",")] + [0, 0, 0, 1]
                                 for r in robots]))
    expected = model.predict(poses, log.object_poses[0])
    got = np.array([p["mean"] for p in doc["predictions"]])
    np.testing.assert_allclose(got, expected.mean, atol=1e-12)
    np.testing.assert_allclose([p["sigma"] for p in doc["predictions"]],
                               np.sqrt(expected.var), atol=1e-12)
    assert all(p["object"] == "bottle1" for p in doc["predictions"])
    assert doc["predictions"][0]["each"]["bottle1"]["mean"] == pytest.approx(got[0])
    # The pushes tipped the bottle; far away nothing happens (beyond the interaction radius).
    assert np.degrees(got[0]) > 5.0 and abs(np.degrees(got[3])) < 1e-9

    code, stdout, _ = run(args, capsys)  # the table: same numbers, in degrees
    assert code == 0
    rows = [ln.split() for ln in stdout.splitlines() if re.match(r"^\s*-?\d", ln)]
    assert len(rows) == len(robots)
    np.testing.assert_allclose([float(r[3]) for r in rows], np.degrees(expected.mean),
                               atol=6e-4)
    np.testing.assert_allclose([float(r[4]) for r in rows], np.degrees(np.sqrt(expected.var)),
                               atol=6e-4)
    assert all(r[5] == "bottle1" for r in rows)


def test_predict_objects_option_and_default_scene(episode, fitted, capsys):
    _, log = episode
    model = load_model(fitted)
    moved = "0.05,0.03,0,0,0,0.3826834,0.9238795"  # the bottle moved and turned 45 deg
    code, stdout, _ = run(["predict", fitted, "--robot", "0.02,0.03,0.12", "--objects", moved,
                           "--json"], capsys)
    assert code == 0
    pose = check_pose(np.array([float(v) for v in moved.split(",")]))
    want = model.predict(np.array([[0.02, 0.03, 0.12, 0, 0, 0, 1.0]]), pose[None])
    assert json.loads(stdout)["predictions"][0]["mean"] == pytest.approx(want.mean[0], abs=1e-12)
    # No scene given: the last row of the fitted log; x,y robot poses take the log's EE height.
    code, stdout, _ = run(["predict", fitted, "--robot", "-0.03,0", "--json"], capsys)
    assert code == 0
    want = model.predict(np.array([[-0.03, 0.0, log.ee_height, 0, 0, 0, 1.0]]),
                         log.object_poses[-1])
    assert json.loads(stdout)["predictions"][0]["mean"] == pytest.approx(want.mean[0], abs=1e-12)


def test_fit_full_state_and_hyperparameters(episode, tmp_path, capsys):
    path, log = episode
    out, fs = tmp_path / "oc.npz", tmp_path / "fs.npz"
    code, stdout, stderr = run(["fit", path, "--out", out, "--full-state", fs,
                                "--fit-hyperparameters", "--interaction-radius", "none",
                                "--lengthscale", "0.03"], capsys)
    assert code == 0, stderr
    assert "full-state model:" in stdout and f"({log.n_rows - 1} points, input dim 4" in stdout
    model = load_model(fs)
    assert isinstance(model, FullStateModel) and model.gp.n == log.n_rows - 1
    assert load_model(out).models[0].interaction_radius is None
    code, stdout, _ = run(["predict", fs, "--robot", "-0.03,0,0.12", "--json"], capsys)
    assert code == 0
    want = model.predict(np.array([[-0.03, 0, 0.12, 0, 0, 0, 1.0]]), log.object_poses[-1])
    doc = json.loads(stdout)["predictions"][0]
    assert doc["mean"] == pytest.approx(want[0][0], abs=1e-12) and doc["object"] is None


def test_report_writes_maps_and_html(episode, fitted, tmp_path, capsys):
    path, _ = episode
    out = tmp_path / "report"
    code, stdout, stderr = run(["report", fitted, "--log", path, "--row", "9", "--out", out,
                                "--grid-step", "0.01", "--threshold-deg", "20"], capsys)
    assert code == 0, stderr
    png = out / "worst_case.png"
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    html = (out / "report.html").read_text()
    assert "data:image/png;base64" in html and "row 9" in html
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["max_mean_deg"] > 5.0 and 0.0 < metrics["safe_fraction"] < 1.0
    assert str(out / "report.html") in stdout
    code, _, stderr = run(["report", fitted, "--out", out], capsys)  # not over a finished one
    assert code == 2 and "already exists" in stderr and len(stderr.strip().splitlines()) == 1
    assert png.is_file()


def test_help_says_what_options_defaults_units_and_example(capsys):
    for command, fragments in {
        "fit": ["--interaction-radius", "(default: 0.1 m)", "--lengthscale", "example",
                "ocgp fit episode.csv --out model.npz", "--same-row"],
        "predict": ["--robot", "--objects", "(default: -1, the last)", "example", "sigma"],
        "report": ["--threshold-deg", "(default: the one the model file records", "example",
                       "report.html"],
    }.items():
        code, stdout, _ = run([command, "--help"], capsys)
        assert code == 0
        text = " ".join(stdout.split())
        for fragment in fragments:
            assert fragment in text, (command, fragment)


def _bad_log(tmp_path, log):
    cols, table = log.columns(), log.table()
    lines = [",".join(cols)] + [",".join(map(repr, row)) for row in
                                np.hstack([table, np.full((log.n_rows, 1), 0.04)]).tolist()]
    cells = lines[5].split(",")
    cells[cols.index("bottle1_y")] = "nan"
    lines[5] = ",".join(cells)
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["fit", "{log}", "--out", "{tmp}/x.npz", "--lengthscale", "abc"],
         "argument --lengthscale: 'abc' is not a number"),
        (["fit", "{log}", "--out", "{tmp}/x.npz", "--lengthscale", "-1"],
         "argument --lengthscale: must be > 0 m"),
        (["fit", "{log}", "--out", "{tmp}/x.npz", "--features", "polar"],
         "argument --features: invalid choice: 'polar'"),
        (["fit", "{log}", "--out", "{tmp}/x.npz", "--colour", "red"],
         "unrecognized argument(s): --colour red"),
        (["fit", "{log}"], "required: --out"),
        (["fit", "{tmp}/missing.csv", "--out", "{tmp}/x.npz"], "missing.csv does not exist"),
        (["fit", "{bad}", "--out", "{tmp}/x.npz"], "row 5 (line 6), column bottle1_y is nan"),
        (["fit", "{log}", "--out", "{tmp}/x.npz", "--object-radius", "0.04,0.05"],
         "--object-radius has 2 values"),
        (["predict", "{tmp}/missing.npz", "--robot", "0,0,0.12"], "missing.npz does not exist"),
        (["predict", "{log}", "--robot", "0,0,0.12"], "is not an ocgp model file"),
        (["predict", "{model}", "--robot", "0,0,0.12,1"], "argument --robot: '0,0,0.12,1' has 4"),
        (["predict", "{model}", "--robot", "0,zero,0.12"], "'zero' is not a number"),
        (["predict", "{model}", "--robot", "0,0,0.12", "--objects", "0,0,0;0.1,0,0"],
         "--objects has 2 pose(s); the model has 1 object(s) (bottle1)"),
        (["predict", "{model}", "--robot", "0,0,0.12", "--objects", "0,0,0,0,0,0,0"],
         "zero-norm quaternion"),
        (["predict", "{model}", "--robot", "0,0,0.12", "--objects-from", "{log}", "--row", "99"],
         "row 99 is out of range"),
        (["predict", "{model}", "--robot", "0,0,0.12", "--row", "0"], "rows count from 1"),
        (["report", "{model}", "--grid-step", "0", "--out", "{tmp}/r"], "--grid-step: must be"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(episode, fitted, tmp_path, capsys, args, fragment):
    path, log = episode
    subs = {"{log}": str(path), "{tmp}": str(tmp_path), "{model}": str(fitted),
            "{bad}": str(_bad_log(tmp_path, log))}
    argv = []
    for a in args:
        for key, value in subs.items():
            a = a.replace(key, value)
        argv.append(a)
    code, stdout, stderr = run(argv, capsys)
    assert code == 2
    assert fragment in stderr
    assert len(stderr.strip().splitlines()) == 1, stderr
    assert stdout == ""
    assert not (tmp_path / "x.npz").exists() and not (tmp_path / "r").exists()


def test_existing_model_is_not_overwritten_unless_asked(episode, tmp_path, capsys):
    path, _ = episode
    out = tmp_path / "keep.npz"
    out.write_bytes(b"precious")
    code, _, stderr = run(["fit", path, "--out", out], capsys)
    assert code == 2 and "keep.npz already exists" in stderr and "--overwrite" in stderr
    assert out.read_bytes() == b"precious"
    code, _, _ = run(["fit", path, "--out", out, "--overwrite"], capsys)
    assert code == 0 and isinstance(load_model(out), MultiObjectModel)


def test_quaternion_repair_is_one_warning_line_and_the_fit_goes_on(episode, tmp_path, capsys):
    path, _ = episode
    lines = path.read_text().splitlines()
    cols = lines[0].split(",")
    cells = lines[3].split(",")
    q = cols.index("bottle1_qx")
    cells[q:q + 4] = [repr(2 * float(v)) for v in cells[q:q + 4]]
    lines[3] = ",".join(cells)
    fixed = tmp_path / "unnormalised.csv"
    fixed.write_text("\n".join(lines) + "\n")
    code, stdout, stderr = run(["fit", fixed, "--out", tmp_path / "m.npz"], capsys)
    assert code == 0
    assert stderr.startswith("ocgp: warning:") and len(stderr.strip().splitlines()) == 1
    assert "normalised 1 non-unit quaternion(s) in 1 row(s) (3;" in stderr
    assert (tmp_path / "m.npz").is_file()


def test_the_documented_python_example_runs(episode, tmp_path, monkeypatch, capsys):
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "robot_logs.md").read_text()
    code = doc.split("```python\n", 1)[1].split("```", 1)[0]
    path, _ = episode
    (tmp_path / "episode.csv").write_bytes(path.read_bytes())
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "docs/robot_logs.md", "exec"), {})
    assert "bottle1" in capsys.readouterr().out
    assert isinstance(load_model(tmp_path / "model.npz"), MultiObjectModel)


def make_log(T, names, radii=None, attribute="tip_angle"):
    """A synthetic log: the EE moves along x past objects at (0, 0) and (0.18, 0.05)."""
    from ocgp.geometry import pose_from_xy_yaw

    rng = np.random.default_rng(1)
    ee = pose_from_xy_yaw(np.linspace(-0.1, 0.02, T), 0.0, 0.12)
    centres = np.array([[0.0, 0.0], [0.18, 0.05]])[: len(names)]
    objects = np.repeat(pose_from_xy_yaw(centres[:, 0], centres[:, 1])[None], T, axis=0)
    values = np.abs(rng.normal(0.0, 0.1, (T, len(names))))
    return RobotLog(np.arange(T) * 0.1, ee, objects, values, list(names), attribute=attribute,
                    object_radii=radii)


def test_two_objects_and_an_attribute_that_is_not_an_angle(tmp_path, capsys):
    log = make_log(T=30, names=("cup", "can"), radii=[0.04, 0.03])
    path = write_log(log, tmp_path / "two.csv")
    out = tmp_path / "two.npz"
    code, stdout, stderr = run(["fit", path, "--out", out, "--fit-hyperparameters"], capsys)
    assert code == 0, stderr
    can = next(ln for ln in stdout.splitlines() if ln.startswith("can")).split()
    assert can[2] == "0" and can[5:] == ["0.02", "17", "0.6"]  # no data: defaults kept
    code, stdout, _ = run(["predict", out, "--robot", "-0.02,0", "--robot", "0.16,0.05",
                           "--each", "--json"], capsys)
    assert code == 0
    doc = json.loads(stdout)
    model = load_model(out)
    robots = np.array([[-0.02, 0, log.ee_height, 0, 0, 0, 1], [0.16, 0.05, log.ee_height,
                                                                 0, 0, 0, 1]])
    means, _ = model.predict_each(robots, log.object_poses[-1])
    for j, p in enumerate(doc["predictions"]):
        assert [p["each"][n]["mean"] for n in ("cup", "can")] == pytest.approx(means[:, j])
    assert [p["object"] for p in doc["predictions"]] == ["cup", "can"]
    code, _, stderr = run(["report", out, "--grid-step", "0.02"], capsys)
    assert code == 0, stderr
    assert (tmp_path / "two-report" / "objects.png").is_file()

    disp = make_log(T=20, names=("box",), attribute="displacement")
    path = write_log(disp, tmp_path / "disp.npz")
    code, stdout, _ = run(["fit", path, "--out", tmp_path / "d.npz", "--signal-std", "0.05",
                           "--noise-std", "0.005"], capsys)
    assert code == 0 and "attribute displacement\n" in stdout
    assert next(ln for ln in stdout.splitlines() if ln.startswith("box")).split()[-2:] == [
        "0.05", "0.005"]
    code, stdout, _ = run(["predict", tmp_path / "d.npz", "--robot", "-0.02,0", "--json"],
                          capsys)
    doc = json.loads(stdout)
    assert doc["units"] == "" and "mean_deg" not in doc["predictions"][0]
