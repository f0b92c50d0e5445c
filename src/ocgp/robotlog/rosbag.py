"""ROS bags as robot logs: what ``ocgp import-bag`` reads, through the ``rosbags`` package.

ROS 1 bags (``.bag``), ROS 2 bags (a directory with ``metadata.yaml``, SQLite or MCAP storage)
are read with :class:`rosbags.highlevel.AnyReader`; ``rosbags`` is imported only here and
only when a bag is read (``pip install 'ocgp[ros]'``).

Accepted message types:

* **poses** (the end effector, one topic per object): ``geometry_msgs/PoseStamped``,
  ``geometry_msgs/Pose``, ``geometry_msgs/TransformStamped``, ``nav_msgs/Odometry``
  (its ``pose.pose``), and ``tf2_msgs/TFMessage`` as ``TOPIC:CHILD`` (``/tf:bottle1``: the
  transforms whose ``child_frame_id`` is ``bottle1``, taken as given in their parent frame;
  transform chains are not composed);
* **tip angles**, either one topic for all objects (``angle_topic``): one value per object in
  each message of ``std_msgs/Float64MultiArray`` / ``Float32MultiArray`` (``data``) or
  ``sensor_msgs/JointState`` (``position``; with joint names equal to the object names they
  are matched by name, else taken in order), or ``std_msgs/Float64`` / ``Float32`` for a
  single object; or one topic per object (``angle_topics``), each message one value of those
  types.

Time: each message is stamped with the time the bag recorded it (``stamps="bag"``, the one
clock every message has), or with its header stamp where it has one (``stamps="header"``;
``Float64`` has none and keeps the bag's). The log's clock is the angle topic's stamps (the
first one's with ``angle_topics``), or ``rate_hz`` stamps over the common span; every stream
is interpolated there (:mod:`ocgp.robotlog.resample`) and ``t`` counts seconds from the first
kept stamp. Units are as recorded; :mod:`ocgp.robotlog.units` converts.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ocgp.errors import InvalidInputError, LogFormatError
from ocgp.io.limits import BAG_BYTES, check_regular
from ocgp.robotlog.resample import Stream, resample, uniform_clock
from ocgp.robotlog.schema import RobotLog, valid_name

__all__ = ["ANGLE_TYPES", "POSE_TYPES", "BagImport", "object_names_of", "read_bag"]

POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/Pose",
              "geometry_msgs/msg/TransformStamped", "nav_msgs/msg/Odometry",
              "tf2_msgs/msg/TFMessage")
_TF = "tf2_msgs/msg/TFMessage"
ANGLE_TYPES = ("std_msgs/msg/Float64MultiArray", "std_msgs/msg/Float32MultiArray",
               "sensor_msgs/msg/JointState", "std_msgs/msg/Float64", "std_msgs/msg/Float32")
_INSTALL = "reading ROS bags needs the rosbags package: pip install 'ocgp[ros]'"
_GENERIC = {"pose", "poses", "pose_stamped", "odom", "odometry", "transform", "tf", "state",
            "angle", "angles", "tip_angle", "data", "vrpn_client_node", "vicon", "mocap"}


@dataclass(frozen=True)
class BagImport:
    """A bag's log and what happened on the way: ``summary`` lines (one per stream, the
    clock, the span, the stamps dropped) and ``warnings`` (one line each)."""

    log: RobotLog
    summary: list[str]
    warnings: list[str]


def object_names_of(topics: Sequence[str]) -> list[str]:
    """Object names from their pose topics: the last segment of each that is not a generic
    word (``/vicon/bottle1/pose`` -> ``bottle1``), made a valid name; ``obj1`` .. ``objN``
    if that does not give distinct names."""
    names = []
    for topic in topics:
        if ":" in topic:  # a TF child frame names its object
            topic = topic.split(":", 1)[1]
        parts = [p for p in topic.split("/") if p and p.lower() not in _GENERIC]
        name = re.sub(r"[^A-Za-z0-9_.-]", "_", parts[-1]) if parts else ""
        names.append(name)
    if len(set(names)) == len(names) and all(valid_name(n) for n in names):
        return names
    return [f"obj{i + 1}" for i in range(len(topics))]


def _stamp(msg: Any, bag_ns: int, stamps: str) -> float:
    """Seconds: the header stamp if asked for and present (and not zero), else the bag's."""
    header = getattr(msg, "header", None)
    if stamps == "header" and header is not None:
        sec, nsec = int(header.stamp.sec), int(header.stamp.nanosec)
        if sec or nsec:
            return sec + 1e-9 * nsec
    return 1e-9 * bag_ns


def _pose(msg: Any, msgtype: str) -> tuple[list[float], str]:
    """``[x, y, z, qx, qy, qz, qw]`` of a pose message and its frame id ('' if none)."""
    frame = str(getattr(getattr(msg, "header", None), "frame_id", ""))
    if msgtype.endswith("/TransformStamped"):
        p, q = msg.transform.translation, msg.transform.rotation
    elif msgtype.endswith("/Odometry"):
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
    elif msgtype.endswith("/PoseStamped"):
        p, q = msg.pose.position, msg.pose.orientation
    else:
        p, q = msg.position, msg.orientation
    return [p.x, p.y, p.z, q.x, q.y, q.z, q.w], frame


def _numbers(msg: Any, msgtype: str, names: Sequence[str] | None) -> np.ndarray:
    """The values of an angle message: ``data`` or a JointState's ``position`` (by joint
    name when ``names`` are all among them)."""
    if msgtype.endswith("/JointState"):
        position = np.asarray(msg.position, dtype=np.float64).reshape(-1)
        joints = list(msg.name)
        if names is not None and joints and all(n in joints for n in names):
            return position[[joints.index(n) for n in names]]
        return position
    return np.asarray(msg.data, dtype=np.float64).reshape(-1)


class _Topic:
    """What one topic gives as the bag is read: its message type checked against ``kind``
    (``pose`` or ``angle``), and per message the stamp and the numbers (a pose, or
    ``width`` angle values), kept as floats rather than messages so that a long bag stays
    small in memory."""

    def __init__(self, topic: str, msgtype: str, kind: str, width: int,
                 names: Sequence[str] | None) -> None:
        allowed = POSE_TYPES if kind == "pose" else ANGLE_TYPES
        self.child = topic.split(":", 1)[1] if ":" in topic else None
        if (msgtype == _TF) != (self.child is not None):
            raise InvalidInputError(
                f"topic {topic}: " + (f"{msgtype} has no child frames; drop ':{self.child}'"
                                      if self.child is not None else
                                      f"a {_TF.replace('/msg/', '/')} topic needs the child "
                                      f"frame to read, e.g. {topic}:bottle1"))
        if msgtype not in allowed:
            raise InvalidInputError(
                f"topic {topic} is {msgtype}; {'a pose' if kind == 'pose' else 'an angle'} "
                f"topic must be one of {', '.join(t.replace('/msg/', '/') for t in allowed)}")
        self.topic, self.msgtype, self.kind, self.width = topic, msgtype, kind, width
        self.names = names
        self.stamps: list[float] = []
        self.rows: list[Any] = []
        self.frame = ""
        self.seen: set[str] = set()  # TF child frames met (for the message if ours is not)

    def add(self, bag_ns: int, msg: Any, stamps: str) -> None:
        """Take the numbers of one message (recorded at ``bag_ns``)."""
        if self.child is not None:  # every transform of that child frame in a TF message
            for tf in msg.transforms:
                if len(self.seen) < 50:
                    self.seen.add(str(tf.child_frame_id))
                if tf.child_frame_id == self.child:
                    self._add(_stamp(tf, bag_ns, stamps), tf)
            return
        self._add(_stamp(msg, bag_ns, stamps), msg)

    def _add(self, stamp: float, msg: Any) -> None:
        msgtype = "geometry_msgs/msg/TransformStamped" if self.child else self.msgtype
        if self.kind == "pose":
            pose, frame = _pose(msg, msgtype)
            self.frame = self.frame or frame
            self.rows.append(pose)
        else:
            values = _numbers(msg, self.msgtype, self.names)
            if values.size != self.width:
                what = "one per object" if self.names is not None else "one"
                raise InvalidInputError(
                    f"topic {self.topic}: message {len(self.rows) + 1} holds {values.size} "
                    f"value(s); expected {what}" + (f" ({self.width})" if self.width > 1 else ""))
            self.rows.append(values)
        self.stamps.append(stamp)

    def stream(self) -> Stream:
        if self.child is not None and not self.rows:
            raise InvalidInputError(
                f"topic {self.topic}: no transform has child_frame_id {self.child!r}; its child "
                f"frames: {', '.join(sorted(self.seen)) or 'none'}")
        kind = "pose" if self.kind == "pose" else "scalar"
        values = np.array(self.rows, dtype=np.float64).reshape(-1, 7 if kind == "pose"
                                                                 else self.width)
        return Stream.of(self.topic, kind, self.stamps, values)


def _read(path: Path, wanted: dict[str, tuple[str, int, Sequence[str] | None]],
          stamps: str) -> dict[str, _Topic]:
    """One pass over the bag: per topic of ``wanted`` (topic -> kind, width, names) its
    :class:`_Topic`; an error naming a missing topic with the topics the bag has, or a
    message type that does not fit, before any message is read."""
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise InvalidInputError(_INSTALL) from None
    if not path.exists():
        raise InvalidInputError(f"bag {path} does not exist")
    # A bag is a file or a ROS 2 bag directory: no FIFO or device (it would hang the reader).
    for file in (sorted(p for p in path.iterdir() if not p.is_dir()) if path.is_dir()
                 else [path]):
        check_regular(file, "bag file", BAG_BYTES, LogFormatError)
    try:
        # Bags without embedded message definitions (ROS 2 SQLite) are read with Humble's.
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        with reader:
            have = {c.topic: c.msgtype for c in reader.connections}
            base = {t: t.split(":", 1)[0] for t in wanted}  # /tf:bottle1 is read from /tf
            missing = [t for t in wanted if base[t] not in have]
            if missing:
                listed = ", ".join(f"{t} ({m})" for t, m in sorted(have.items())) or "none"
                raise InvalidInputError(f"bag {path} has no topic {base[missing[0]]}; its "
                                        f"topics: {listed}")
            out = {t: _Topic(t, have[base[t]], *spec) for t, spec in wanted.items()}
            readers: dict[str, list[_Topic]] = {}
            for t, topic in out.items():
                readers.setdefault(base[t], []).append(topic)
            connections = [c for c in reader.connections if c.topic in readers]
            for conn, bag_ns, raw in reader.messages(connections=connections):
                msg = reader.deserialize(raw, conn.msgtype)
                for topic in readers[conn.topic]:
                    topic.add(bag_ns, msg, stamps)
    except InvalidInputError:
        raise
    except Exception as exc:  # rosbags' reader errors: damaged or unknown files
        raise LogFormatError(f"bag {path} cannot be read ({type(exc).__name__}: "
                             f"{str(exc).splitlines()[0] if str(exc) else 'no detail'})") from None
    return out


def read_bag(path: str | Path, *, ee_topic: str, object_topics: Sequence[str],
             angle_topic: str | None = None, angle_topics: Sequence[str] | None = None,
             names: Sequence[str] | None = None, rate_hz: float | None = None,
             stamps: str = "bag") -> BagImport:
    """The robot log of a bag (module docstring: types, clock, interpolation).

    Args:
        path: a ``.bag`` file, a ROS 2 bag directory or an ``.mcap`` file.
        ee_topic: the end effector's pose topic.
        object_topics: one pose topic per object.
        angle_topic: one topic of all tip angles (or ``angle_topics``).
        angle_topics: one topic per object (or ``angle_topic``).
        names: object names (default from the topics, :func:`object_names_of`).
        rate_hz: resample at this rate instead of at the angle stamps.
        stamps: ``bag`` (record times) or ``header`` (header stamps where present).
    """
    path = Path(path)
    if stamps not in ("bag", "header"):
        raise InvalidInputError(f"stamps must be 'bag' or 'header'; got {stamps!r}")
    objects = list(object_topics)
    if not objects:
        raise InvalidInputError("give at least one object pose topic")
    if (angle_topic is None) == (angle_topics is None):
        raise InvalidInputError("give the tip angles as one topic (--angle-topic) or one topic "
                                "per object (--angle-topics), not both or neither")
    n = len(objects)
    angle_list = [angle_topic] if angle_topic is not None else list(angle_topics or [])
    if angle_topics is not None and len(angle_list) != n:
        raise InvalidInputError(f"--angle-topics has {len(angle_list)} topic(s); "
                                f"--object-topics has {n}")
    names = list(names) if names is not None else object_names_of(objects)
    if len(names) != n:
        raise InvalidInputError(f"--names has {len(names)} name(s); --object-topics has {n}")
    topics = [ee_topic, *objects, *angle_list]
    if len(set(topics)) != len(topics):
        dup = next(t for t in topics if topics.count(t) > 1)
        raise InvalidInputError(f"topic {dup} is given twice")
    wanted: dict[str, tuple[str, int, Sequence[str] | None]] = {
        t: ("pose", 7, None) for t in [ee_topic, *objects]}
    for t in angle_list:
        wanted[t] = ("angle", n, names) if angle_topic is not None else ("angle", 1, None)
    data = _read(path, wanted, stamps)
    warn: list[str] = []
    frames = {t: data[t].frame for t in [ee_topic, *objects]}
    pose_streams = [data[t].stream() for t in [ee_topic, *objects]]
    angle_streams = [data[t].stream() for t in angle_list]
    used = {f for f in frames.values() if f}
    if len(used) > 1:
        warn.append("the pose topics are in different frames ("
                    + ", ".join(f"{t}: {f!r}" for t, f in frames.items() if f)
                    + "); the log takes them all as one world frame")
    streams = [*pose_streams, *angle_streams]
    clock = (uniform_clock(streams, rate_hz) if rate_hz is not None
             else angle_streams[0].t)
    done = resample(clock, streams)
    ee = done.values[0]
    obj = np.stack(done.values[1:1 + n], axis=1)
    values = np.hstack(done.values[1 + n:])
    log = RobotLog(done.t - done.t[0], ee, obj, values, names, source=str(path))
    summary = [f"{s.name}: {s.t.size + s.duplicates} message(s)"
               + (f", {s.duplicates} with a repeated stamp dropped" if s.duplicates else "")
               for s in streams]
    clock_name = f"{rate_hz:g} Hz" if rate_hz is not None else f"the stamps of {angle_list[0]}"
    summary.append(f"clock: {clock_name}; common span {done.span[1] - done.span[0]:.3f} s "
                   f"from t = {done.span[0]:.6f} s; kept {done.t.size} stamp(s), dropped "
                   f"{done.dropped_before} before and {done.dropped_after} after the span")
    return BagImport(log, summary, warn)
