"""Small ROS bags written with ``rosbags`` itself, for the tests of ``read_bag`` and
``ocgp import-bag``: an end effector moving along x at 0.1 m/s, bottles turning about z at
0.2 rad/s, and tip angles growing linearly, each topic at its own rate (so interpolation at
the angle stamps gives the exact values back)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

T0 = 100.0
"""Bag time (s) of the first pose messages."""


def ee_at(t):
    """End-effector pose at bag times ``t (m,)``: x = -0.1 + 0.1 (t - T0), y = 0, z = 0.12."""
    t = np.asarray(t, dtype=np.float64)
    out = np.zeros((t.size, 7))
    out[:, 0], out[:, 2], out[:, 6] = -0.1 + 0.1 * (t - T0), 0.12, 1.0
    return out


def bottle_at(i, t):
    """Bottle ``i`` at (0.05 i, 0.02, 0), turning about z at 0.2 rad/s from yaw 0.3 i."""
    t = np.asarray(t, dtype=np.float64)
    out = np.zeros((t.size, 7))
    out[:, 0], out[:, 1] = 0.05 * i, 0.02
    out[:, 3:] = Rotation.from_euler("z", (0.3 * i + 0.2 * (t - T0))[:, None]).as_quat()
    return out


def angle_at(i, t):
    """Tip angle of bottle ``i`` (rad): 0.01 (i + 1) (t - T0 + 1)."""
    return 0.01 * (i + 1) * (np.asarray(t, dtype=np.float64) - T0 + 1.0)


def _time(types, t):
    sec = int(np.floor(t))
    return types["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((t - sec) * 1e9)))


def _header(types, t, frame, ros1):
    stamp = _time(types, t)
    if ros1:
        return types["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame)
    return types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)


def _pose(types, p):
    point = types["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(p[2]))
    quat = types["geometry_msgs/msg/Quaternion"](x=float(p[3]), y=float(p[4]), z=float(p[5]),
                                                 w=float(p[6]))
    return types["geometry_msgs/msg/Pose"](position=point, orientation=quat)


def pose_message(types, msgtype, t, p, frame="world", ros1=False):
    """A message of ``msgtype`` holding pose ``p`` stamped ``t``."""
    header = _header(types, t, frame, ros1)
    if msgtype == "geometry_msgs/msg/PoseStamped":
        return types[msgtype](header=header, pose=_pose(types, p))
    if msgtype == "geometry_msgs/msg/TransformStamped":
        v = types["geometry_msgs/msg/Vector3"](x=float(p[0]), y=float(p[1]), z=float(p[2]))
        q = types["geometry_msgs/msg/Quaternion"](x=float(p[3]), y=float(p[4]), z=float(p[5]),
                                                  w=float(p[6]))
        tf = types["geometry_msgs/msg/Transform"](translation=v, rotation=q)
        return types[msgtype](header=header, child_frame_id="bottle", transform=tf)
    if msgtype == "nav_msgs/msg/Odometry":
        cov = np.zeros(36)
        pose = types["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(types, p), covariance=cov)
        zero = types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
        twist = types["geometry_msgs/msg/TwistWithCovariance"](
            twist=types["geometry_msgs/msg/Twist"](linear=zero, angular=zero), covariance=cov)
        return types[msgtype](header=header, child_frame_id="bottle", pose=pose, twist=twist)
    raise AssertionError(msgtype)


def array_message(types, values):
    layout = types["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
    return types["std_msgs/msg/Float64MultiArray"](layout=layout,
                                                   data=np.asarray(values, dtype=np.float64))


def joint_message(types, t, names, values, ros1=False):
    return types["sensor_msgs/msg/JointState"](
        header=_header(types, t, "", ros1), name=list(names),
        position=np.array(values, dtype=np.float64), velocity=np.zeros(0),
        effort=np.zeros(0))


def float_message(types, value):
    return types["std_msgs/msg/Float64"](data=float(value))


def times(start, end, rate):
    return start + np.arange(int(round((end - start) * rate)) + 1) / rate


def write_bag(path: Path, version: int, topics: dict[str, tuple[str, list[tuple[float, object]]]],
              storage: str = "sqlite3") -> Path:
    """Write ``topics`` (topic -> (msgtype, [(bag time s, message)])) as a ROS ``version``
    (1 or 2) bag at ``path``; ROS 2 with ``storage`` sqlite3 or mcap."""
    from rosbags.typesys import Stores, get_typestore

    if version == 1:
        from rosbags.rosbag1 import Writer as Writer1

        store = get_typestore(Stores.ROS1_NOETIC)
        with Writer1(path) as writer:
            for topic, (msgtype, msgs) in topics.items():
                conn = writer.add_connection(topic, msgtype, typestore=store)
                for t, msg in msgs:
                    writer.write(conn, int(round(t * 1e9)), store.serialize_ros1(msg, msgtype))
        return path
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = get_typestore(Stores.ROS2_HUMBLE)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        for topic, (msgtype, msgs) in topics.items():
            conn = writer.add_connection(topic, msgtype, typestore=store)
            for t, msg in msgs:
                writer.write(conn, int(round(t * 1e9)), store.serialize_cdr(msg, msgtype))
    return path


def typestore(version: int):
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS1_NOETIC if version == 1 else Stores.ROS2_HUMBLE).types


def scene_topics(version: int, angles: str = "array"):
    """The three pose topics (PoseStamped, TransformStamped, Odometry at 50, 30, 20 Hz over
    T0 .. T0 + 2 s) and the angles at 10 Hz over T0 - 0.5 .. T0 + 2.5 s (five stamps before
    the pose topics start and five after they end): as one Float64MultiArray topic
    (``array``), a JointState topic with the joints in reverse order (``joints``) or one
    Float64 topic per bottle (``floats``)."""
    types = typestore(version)
    ros1 = version == 1
    out: dict[str, tuple[str, list[tuple[float, object]]]] = {}
    ee_t = times(T0, T0 + 2.0, 50)
    out["/ee_pose"] = ("geometry_msgs/msg/PoseStamped",
                       [(t, pose_message(types, "geometry_msgs/msg/PoseStamped", t, p, ros1=ros1))
                        for t, p in zip(ee_t, ee_at(ee_t), strict=True)])
    for i, (msgtype, rate) in enumerate([("geometry_msgs/msg/TransformStamped", 30),
                                         ("nav_msgs/msg/Odometry", 20)]):
        ts = times(T0, T0 + 2.0, rate)
        out[f"/vicon/bottle{i + 1}/pose"] = (
            msgtype, [(t, pose_message(types, msgtype, t, p, ros1=ros1))
                      for t, p in zip(ts, bottle_at(i, ts), strict=True)])
    at = times(T0 - 0.5, T0 + 2.5, 10)
    values = np.stack([angle_at(0, at), angle_at(1, at)], axis=1)
    if angles == "array":
        out["/tip_angles"] = ("std_msgs/msg/Float64MultiArray",
                              [(t, array_message(types, v)) for t, v in zip(at, values,
                                                                           strict=True)])
    elif angles == "joints":
        out["/tip_angles"] = ("sensor_msgs/msg/JointState",
                              [(t, joint_message(types, t, ["bottle2", "bottle1"], v[::-1],
                                                 ros1=ros1))
                               for t, v in zip(at, values, strict=True)])
    else:
        for i in range(2):
            out[f"/bottle{i + 1}/tip"] = ("std_msgs/msg/Float64",
                                          [(t, float_message(types, v[i]))
                                           for t, v in zip(at, values, strict=True)])
    return out


def write_help_example_bags(root: Path) -> None:
    """The bags the examples of ``ocgp import-bag --help`` read, in ``root``: ``run.bag``
    (ROS 1: ``/ee_pose``, ``/bottle1/pose``, ``/tip_angles``) and ``rosbag2_run`` (ROS 2, in
    millimetres: ``/tf_ee``, ``/b1``, ``/b2``, ``/b1_tip``, ``/b2_tip``)."""
    one = scene_topics(1)
    write_bag(root / "run.bag", 1, {
        "/ee_pose": one["/ee_pose"], "/bottle1/pose": one["/vicon/bottle1/pose"],
        "/tip_angles": ("std_msgs/msg/Float64MultiArray",
                        [(t, array_message(typestore(1), m.data[:1]))
                         for t, m in one["/tip_angles"][1]])})
    two = scene_topics(2, "floats")
    types = typestore(2)
    renamed: dict[str, tuple[str, list[tuple[float, object]]]] = {}
    for old, new in [("/ee_pose", "/tf_ee"), ("/vicon/bottle1/pose", "/b1"),
                     ("/vicon/bottle2/pose", "/b2")]:
        msgtype, msgs = two[old]
        stamps = np.array([t for t, _ in msgs])
        poses = ee_at(stamps) if new == "/tf_ee" else bottle_at(int(new[-1]) - 1, stamps)
        poses[:, :3] *= 1e3
        renamed[new] = (msgtype, [(t, pose_message(types, msgtype, t, p))
                                  for t, p in zip(stamps, poses, strict=True)])
    renamed["/b1_tip"], renamed["/b2_tip"] = two["/bottle1/tip"], two["/bottle2/tip"]
    write_bag(root / "rosbag2_run", 2, renamed)
