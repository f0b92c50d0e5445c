"""ocgp.robotlog.rosbag: bags written with rosbags (ROS 1, ROS 2 SQLite and MCAP) read back
as robot logs with the values the topics held, on one clock."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ocgp.errors import InvalidInputError
from ocgp.robotlog.rosbag import object_names_of, read_bag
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

OBJECTS = ["/vicon/bottle1/pose", "/vicon/bottle2/pose"]


def _check_values(log, start=T0):
    """The log holds the analytic streams at the angle stamps inside T0 .. T0 + 2 s."""
    stamps = T0 + np.arange(21) * 0.1
    np.testing.assert_allclose(log.t, stamps - stamps[0], atol=1e-6)
    np.testing.assert_allclose(log.ee_poses, ee_at(stamps), atol=1e-6)
    for i in range(2):
        got, want = log.object_poses[:, i], bottle_at(i, stamps)
        np.testing.assert_allclose(got[:, :3], want[:, :3], atol=1e-9)
        angle = (Rotation.from_quat(got[:, 3:]).inv() * Rotation.from_quat(want[:, 3:])
                 ).magnitude()
        assert np.max(angle) < 1e-6  # slerp of a constant-rate turn is exact
        np.testing.assert_allclose(log.values[:, i], angle_at(i, stamps), atol=1e-9)


@pytest.mark.parametrize("version, storage", [(1, ""), (2, "sqlite3"), (2, "mcap")])
def test_a_bag_becomes_a_log_on_the_angle_clock(tmp_path, version, storage):
    bag = write_bag(tmp_path / ("run.bag" if version == 1 else "run"), version,
                    scene_topics(version), storage)
    done = read_bag(bag, ee_topic="/ee_pose", object_topics=OBJECTS, angle_topic="/tip_angles")
    assert done.log.object_names == ("bottle1", "bottle2")
    _check_values(done.log)
    assert done.summary[-1].startswith("clock: the stamps of /tip_angles; common span 2.000 s")
    assert "kept 21 stamp(s), dropped 5 before and 5 after the span" in done.summary[-1]
    assert done.summary[0] == "/ee_pose: 101 message(s)" and done.warnings == []


def test_one_float64_topic_per_object(tmp_path):
    bag = write_bag(tmp_path / "run.bag", 1, scene_topics(1, "floats"))
    done = read_bag(bag, ee_topic="/ee_pose", object_topics=OBJECTS,
                    angle_topics=["/bottle1/tip", "/bottle2/tip"])
    _check_values(done.log)


def test_joint_states_are_matched_by_name(tmp_path):
    bag = write_bag(tmp_path / "run", 2, scene_topics(2, "joints"))
    done = read_bag(bag, ee_topic="/ee_pose", object_topics=OBJECTS, angle_topic="/tip_angles")
    _check_values(done.log)  # the joints are stored bottle2, bottle1


def test_a_fixed_rate_clock_interpolates_the_angles(tmp_path):
    bag = write_bag(tmp_path / "run", 2, scene_topics(2))
    done = read_bag(bag, ee_topic="/ee_pose", object_topics=OBJECTS, angle_topic="/tip_angles",
                    rate_hz=25.0)
    stamps = T0 + np.arange(51) / 25.0
    np.testing.assert_allclose(done.log.values[:, 1], angle_at(1, stamps), atol=1e-9)
    np.testing.assert_allclose(done.log.ee_poses, ee_at(stamps), atol=1e-6)
    assert "clock: 25 Hz" in done.summary[-1]


def test_header_stamps(tmp_path):
    topics = scene_topics(2)
    # Shift the record times of the end effector by 50 ms; its header stamps stay right.
    msgtype, msgs = topics["/ee_pose"]
    topics["/ee_pose"] = (msgtype, [(t + 0.05, m) for t, m in msgs])
    bag = write_bag(tmp_path / "run", 2, topics)
    args = dict(ee_topic="/ee_pose", object_topics=OBJECTS, angle_topic="/tip_angles")
    _check_values(read_bag(bag, stamps="header", **args).log)
    shifted = read_bag(bag, **args).log
    assert not np.allclose(shifted.ee_poses[:, 0], ee_at(T0 + shifted.t)[:, 0], atol=1e-4)


def test_names_from_topics():
    assert object_names_of(["/vicon/bottle1/pose", "/mocap/cup/pose_stamped"]) == ["bottle1",
                                                                                   "cup"]
    assert object_names_of(["/a/pose", "/b/pose", "/a/odom"]) == ["obj1", "obj2", "obj3"]


def test_what_does_not_fit_is_named(tmp_path):
    bag = write_bag(tmp_path / "run", 2, scene_topics(2))
    base = dict(ee_topic="/ee_pose", object_topics=OBJECTS, angle_topic="/tip_angles")
    cases = [
        (dict(base, ee_topic="/nope"), "has no topic /nope; its topics: /ee_pose "
                                       "(geometry_msgs/msg/PoseStamped)"),
        (dict(base, ee_topic="/tip_angles", angle_topic="/ee_pose"), "a pose topic must be one"),
        (dict(base, object_topics=OBJECTS[:1]), "holds 2 value(s); expected one"),
        (dict(base, angle_topics=["/tip_angles"]), "not both or neither"),
        (dict(base, names=["a"]), "--names has 1 name(s)"),
        (dict(base, object_topics=[OBJECTS[0], OBJECTS[0]]), "given twice"),
    ]
    for kwargs, message in cases:
        with pytest.raises(InvalidInputError, match=message.replace("(", r"\(").replace(")",
                                                                                        r"\)")):
            read_bag(bag, **kwargs)
    with pytest.raises(InvalidInputError, match="does not exist"):
        read_bag(tmp_path / "none.bag", **base)


def test_frames_that_differ_are_a_warning(tmp_path):
    topics = scene_topics(2)
    types = typestore(2)
    msgtype, msgs = topics["/ee_pose"]
    topics["/ee_pose"] = (msgtype, [(t, pose_message(types, msgtype, t, p, frame="camera"))
                                    for t, p in zip([t for t, _ in msgs],
                                                    ee_at([t for t, _ in msgs]), strict=True)])
    bag = write_bag(tmp_path / "run", 2, topics)
    done = read_bag(bag, ee_topic="/ee_pose", object_topics=OBJECTS, angle_topic="/tip_angles")
    assert done.warnings == ["the pose topics are in different frames (/ee_pose: 'camera', "
                             "/vicon/bottle1/pose: 'world', /vicon/bottle2/pose: 'world'); the "
                             "log takes them all as one world frame"]


def test_a_bare_mcap_file(tmp_path):
    import shutil

    bag = write_bag(tmp_path / "run", 2, scene_topics(2), "mcap")
    (tmp_path / "alone").mkdir()
    lone = shutil.copy(next(bag.glob("*.mcap")), tmp_path / "alone" / "episode.mcap")
    done = read_bag(lone, ee_topic="/ee_pose", object_topics=OBJECTS, angle_topic="/tip_angles")
    _check_values(done.log)


def test_tf_messages_by_child_frame(tmp_path):
    types = typestore(2)
    topics = scene_topics(2)
    ts = [t for t, _ in topics["/ee_pose"][1]]  # 50 Hz: one TF message holds all three frames
    tf_type = "geometry_msgs/msg/TransformStamped"
    msgs = []
    for t in ts:
        frames = [("ee_link", ee_at([t])[0]), ("bottle1", bottle_at(0, [t])[0]),
                  ("bottle2", bottle_at(1, [t])[0])]
        transforms = []
        for child, pose in frames:
            tf = pose_message(types, tf_type, t, pose)
            transforms.append(type(tf)(header=tf.header, child_frame_id=child,
                                       transform=tf.transform))
        msgs.append((t, types["tf2_msgs/msg/TFMessage"](transforms=transforms)))
    bag = write_bag(tmp_path / "tf", 2, {"/tf": ("tf2_msgs/msg/TFMessage", msgs),
                                         "/tip_angles": topics["/tip_angles"]})
    done = read_bag(bag, ee_topic="/tf:ee_link", object_topics=["/tf:bottle1", "/tf:bottle2"],
                    angle_topic="/tip_angles")
    assert done.log.object_names == ("bottle1", "bottle2")
    _check_values(done.log)
    base = dict(object_topics=["/tf:bottle1", "/tf:bottle2"], angle_topic="/tip_angles")
    with pytest.raises(InvalidInputError, match="needs the child frame to read, e.g. /tf:bottle1"):
        read_bag(bag, ee_topic="/tf", **base)
    with pytest.raises(InvalidInputError, match="no transform has child_frame_id 'hand'; its "
                                                "child frames: bottle1, bottle2, ee_link"):
        read_bag(bag, ee_topic="/tf:hand", **base)
    with pytest.raises(InvalidInputError, match="has no child frames; drop ':x'"):
        read_bag(bag, ee_topic="/tip_angles:x", object_topics=["/tf:bottle1", "/tf:bottle2"],
                 angle_topics=["/tf:ee_link", "/tf:hand"])
