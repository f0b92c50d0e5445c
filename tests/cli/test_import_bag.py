"""``ocgp import-bag`` end to end: a bag written with rosbags becomes a log that
``ocgp fit`` and ``ocgp predict`` take; units and the object offset as in ``ocgp fit``; bad
input and a missing rosbags package are one line."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cli_runner import run
from ocgp.robotlog import read_log
from robotlog.bags import (
    T0,
    angle_at,
    bottle_at,
    ee_at,
    pose_message,
    scene_topics,
    typestore,
    write_bag,
)

ARGS = ["--ee-topic", "/ee_pose", "--object-topics", "/vicon/bottle1/pose,/vicon/bottle2/pose",
        "--angle-topic", "/tip_angles"]



@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    """The SI bag, and the same scene as a tracker in millimetres and degrees would log it
    with the marker 0.2 m up each bottle's axis."""
    root = tmp_path_factory.mktemp("bags")
    si = write_bag(root / "si", 2, scene_topics(2))
    topics = scene_topics(2)
    types = typestore(2)
    for name in ("/ee_pose", "/vicon/bottle1/pose", "/vicon/bottle2/pose"):
        msgtype, msgs = topics[name]
        stamps = np.array([t for t, _ in msgs])
        poses = (ee_at(stamps) if name == "/ee_pose"
                 else bottle_at(int(name[13]) - 1, stamps))
        if name != "/ee_pose":
            poses[:, :3] += Rotation.from_quat(poses[:, 3:]).apply([0.0, 0.0, 0.2])
        poses[:, :3] *= 1e3
        topics[name] = (msgtype, [(t, pose_message(types, msgtype, t, p))
                                  for t, p in zip(stamps, poses, strict=True)])
    msgtype, msgs = topics["/tip_angles"]
    topics["/tip_angles"] = (msgtype, [(t, type(m)(layout=m.layout, data=np.degrees(m.data)))
                                       for t, m in msgs])
    tracker = write_bag(root / "tracker", 2, topics)
    return root, si, tracker


def test_import_then_fit_and_predict(bags, tmp_path, capsys):
    _, si, _ = bags
    log_path = tmp_path / "episode.csv"
    code, out, err = run(["import-bag", si, *ARGS, "--out", log_path, "--object-radius", "0.04"],
                         capsys)
    assert code == 0, err
    assert "clock: the stamps of /tip_angles; common span 2.000 s" in out
    assert "dropped 5 before and 5 after the span" in out
    assert "21 rows, 2 object(s) (bottle1, bottle2)" in out
    log = read_log(log_path)
    stamps = T0 + np.arange(21) * 0.1
    np.testing.assert_allclose(log.values[:, 1], angle_at(1, stamps), atol=1e-9)
    np.testing.assert_array_equal(log.object_radii, [0.04, 0.04])
    code, _, err = run(["fit", log_path, "--out", tmp_path / "model.npz"], capsys)
    assert code == 0, err
    code, out, err = run(["predict", tmp_path / "model.npz", "--robot", "0.0,0.0,0.12"], capsys)
    assert code == 0 and "bottle" in out, err


def test_tracker_units_and_offset_give_the_si_log(bags, tmp_path, capsys):
    _, si, tracker = bags
    assert run(["import-bag", si, *ARGS, "--out", tmp_path / "si.npz"], capsys)[0] == 0
    code, _, err = run(["import-bag", tracker, *ARGS, "--out", tmp_path / "raw.npz"], capsys)
    assert code == 0
    assert "look like degrees" in err and "look like millimetres" in err
    code, _, err = run(["import-bag", tracker, *ARGS, "--out", tmp_path / "conv.npz",
                        "--angle-unit", "deg", "--length-unit", "mm",
                        "--object-offset", "0,0,-0.2"], capsys)
    assert code == 0 and "warning" not in err, err
    want, got = read_log(tmp_path / "si.npz"), read_log(tmp_path / "conv.npz")
    np.testing.assert_allclose(got.table(), want.table(), atol=1e-9)


def test_one_float64_topic_per_object_on_a_ros1_bag_at_a_rate(tmp_path, capsys):
    bag = write_bag(tmp_path / "run.bag", 1, scene_topics(1, "floats"))
    code, out, err = run(["import-bag", bag, "--ee-topic", "/ee_pose", "--object-topics",
                          "/vicon/bottle1/pose,/vicon/bottle2/pose", "--angle-topics",
                          "/bottle1/tip,/bottle2/tip", "--rate", "5", "--names", "cup,can",
                          "--out", tmp_path / "ep.csv"], capsys)
    assert code == 0, err
    log = read_log(tmp_path / "ep.csv")
    assert log.object_names == ("cup", "can") and log.n_rows == 11


def test_bad_input_is_one_line(bags, tmp_path, capsys):
    _, si, _ = bags
    (tmp_path / "taken.csv").write_text("x")
    for argv, message in [
        (["import-bag", tmp_path / "none", *ARGS, "--out", tmp_path / "a.csv"], "does not exist"),
        (["import-bag", si, *ARGS, "--out", tmp_path / "taken.csv"], "already exists"),
        (["import-bag", si, *ARGS, "--out", tmp_path / "a.txt"], "expected .csv or .npz"),
        (["import-bag", si, *ARGS[:4], "--out", tmp_path / "a.csv"],
         "one of the arguments --angle-topic --angle-topics is required"),
        (["import-bag", si, *ARGS[:-1], "/nope", "--out", tmp_path / "a.csv"],
         "has no topic /nope"),
        (["import-bag", si, *ARGS, "--object-radius", "0.04,0.04,0.04", "--out",
          tmp_path / "a.csv"], "--object-radius has 3 values"),
        (["import-bag", tmp_path / "taken.csv", *ARGS, "--out", tmp_path / "a.csv"],
         "cannot be read"),
    ]:
        code, _, err = run(argv, capsys)
        assert code == 2 and message in err and len(err.strip().splitlines()) == 1, (argv, err)
    assert (tmp_path / "taken.csv").read_text() == "x"


def test_without_rosbags_the_error_says_how_to_install(bags, tmp_path, capsys, monkeypatch):
    _, si, _ = bags
    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)  # import raises ImportError
    code, _, err = run(["import-bag", si, *ARGS, "--out", tmp_path / "a.csv"], capsys)
    assert code == 2
    assert err.strip() == ("ocgp: error: reading ROS bags needs the rosbags package: "
                           "pip install 'ocgp[ros]'")


def test_the_help_examples_run_as_written(tmp_path, monkeypatch, capsys):
    from robotlog.bags import write_help_example_bags
    from robotlog.help_examples import help_examples

    examples = help_examples("import-bag")
    assert len(examples) == 2 and all(argv[0] == "import-bag" for argv in examples)
    write_help_example_bags(tmp_path)
    monkeypatch.chdir(tmp_path)
    for argv in examples:
        code, out, err = run(argv, capsys)
        assert code == 0 and "warning" not in err, (argv, err)
    np.testing.assert_allclose(read_log(tmp_path / "ep.npz").ee_poses[:, :3],
                               ee_at(T0 + np.arange(41) / 20.0)[:, :3], atol=1e-6)
