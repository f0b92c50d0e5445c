"""``ocgp import-bag BAG --ee-topic T --object-topics T1,T2 --angle-topic T3 --out
episode.csv``: a ROS 1 / ROS 2 / MCAP bag resampled onto one clock and written as a robot log
(:func:`ocgp.robotlog.rosbag.read_bag`), checked for units and moved to the object frame like
``ocgp fit`` reads a log."""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path
from typing import Any

from ocgp.cli import data_options as opt
from ocgp.errors import InvalidInputError

__all__ = ["add_parser", "run"]


def _topics(text: str) -> list[str]:
    """A type for a comma-separated list of topics."""
    topics = [t.strip() for t in text.split(",") if t.strip()]
    if not topics:
        raise argparse.ArgumentTypeError("expected one or more topics, comma-separated")
    return topics


def _names(text: str) -> list[str]:
    return [t.strip() for t in text.split(",")]


def run(args: argparse.Namespace) -> int:
    """Read, resample, check and write (the ``import-bag`` sub-command)."""
    from ocgp.robotlog import write_log
    from ocgp.robotlog.rosbag import read_bag

    out: Path = args.out
    if out.suffix.lower() not in (".csv", ".npz"):
        raise InvalidInputError(f"--out {out}: unknown format {out.suffix or '(no suffix)'!r}; "
                                "expected .csv or .npz")
    opt.check_out(out, args.overwrite, "--out")
    if args.object_radius is not None and len(args.object_radius) not in (
            1, len(args.object_topics)):
        raise InvalidInputError(f"--object-radius has {len(args.object_radius)} values; "
                                f"--object-topics has {len(args.object_topics)}")
    done = read_bag(args.bag, ee_topic=args.ee_topic, object_topics=args.object_topics,
                    angle_topic=args.angle_topic, angle_topics=args.angle_topics,
                    names=args.names, rate_hz=args.rate, stamps=args.stamps)
    for line in done.warnings:
        print(f"ocgp: warning: {args.bag}: {line}", file=sys.stderr)
    # A format conversion: the unit problems are warnings here; ocgp fit refuses them.
    log = opt.prepare_log(done.log, opt.log_units(args), strict=False)
    if args.object_radius is not None:  # in m: after the unit conversion of the log
        from ocgp.robotlog import RobotLog

        radii = (args.object_radius if len(args.object_radius) > 1
                 else args.object_radius * log.n_objects)
        log = RobotLog(log.t, log.ee_poses, log.object_poses, log.values, log.object_names,
                       log.attribute, radii, log.source, log.pairing)
    write_log(log, out)
    print(f"bag {args.bag}:")
    for line in done.summary:
        print(f"  {line}")
    print(f"log {out}: {log.n_rows} rows, {log.n_objects} object(s) "
          f"({', '.join(log.object_names)}), attribute {log.attribute} [rad]")
    print(f"next: ocgp fit {out} --out model.npz")
    return 0


def add_parser(sub: argparse._SubParsersAction[Any], fmt: type[argparse.HelpFormatter]) -> None:
    """Add ``import-bag`` to the sub-command parsers ``sub``."""
    p = sub.add_parser(
        "import-bag", help="turn a ROS 1 / ROS 2 / MCAP bag into a robot log (CSV or NPZ)",
        formatter_class=fmt,
        description=textwrap.dedent("""\
            Read the end-effector pose, one pose per object and the tip angles from a bag
            (ROS 1 .bag file, ROS 2 bag directory with SQLite or MCAP storage, .mcap; needs
            pip install 'ocgp[ros]'), bring them onto one clock and write a robot log
            (docs/robot_logs.md) that ocgp fit reads.

            Poses: geometry_msgs/PoseStamped, Pose, TransformStamped or nav_msgs/Odometry;
            from a tf2_msgs/TFMessage topic as TOPIC:CHILD (/tf:bottle1: the transforms of
            child frame bottle1, as given in their parent frame; chains are not composed).
            Tip angles: one topic for all objects (--angle-topic; Float64MultiArray or
            Float32MultiArray with one value per object, JointState positions matched to the
            object names or in order, Float64 for one object), or one Float64 / Float32 topic
            per object (--angle-topics).

            Clock: the angle topic's stamps, or --rate HZ. Positions are interpolated
            linearly, orientations by slerp; clock stamps outside the span every topic
            covers are dropped and counted. Stamps are the bag's record times, or with
            --stamps header the messages' header stamps where they have one.

            examples:
              ocgp import-bag run.bag --ee-topic /ee_pose --object-topics /bottle1/pose \\
                  --angle-topic /tip_angles --out episode.csv
              ocgp import-bag rosbag2_run --ee-topic /tf_ee --object-topics /b1,/b2 \\
                  --angle-topics /b1_tip,/b2_tip --rate 20 --length-unit mm --out ep.npz"""))
    p.add_argument("bag", type=Path, metavar="BAG",
                   help="a ROS 1 .bag file, a ROS 2 bag directory (SQLite or MCAP) or an .mcap "
                        "file")
    p.add_argument("--ee-topic", required=True, metavar="TOPIC",
                   help="the end effector's pose topic (required)")
    p.add_argument("--object-topics", type=_topics, required=True, metavar="T1[,T2...]",
                   help="one pose topic per object, comma-separated (required)")
    angles = p.add_mutually_exclusive_group(required=True)
    angles.add_argument("--angle-topic", default=None, metavar="TOPIC",
                        help="one topic of every object's tip angle (one value per object per "
                             "message)")
    angles.add_argument("--angle-topics", type=_topics, default=None, metavar="T1[,T2...]",
                        help="one tip-angle topic per object, in the order of --object-topics")
    p.add_argument("--names", type=_names, default=None, metavar="N1[,N2...]",
                   help="object names (default: from the topics, e.g. /vicon/bottle1/pose -> "
                        "bottle1; else obj1, obj2, ...)")
    p.add_argument("--rate", type=opt.positive("Hz", bounds=(1e-3, 1e4)), default=None,
                   metavar="HZ",
                   help="resample at this rate over the common span (default: at the stamps "
                        "of the (first) angle topic)")
    p.add_argument("--stamps", choices=["bag", "header"], default="bag",
                   help="message times: the bag's record times, or header stamps where "
                        "present (default: %(default)s)")
    p.add_argument("--object-radius", type=opt.radii, default=None, metavar="R[,R...]",
                   help="base radius of the objects in m, written to the log (one value or one "
                        "per object; default: none, ocgp fit then uses 0.04 m)")
    p.add_argument("--out", type=Path, required=True, metavar="LOG",
                   help="log file to write, .csv or .npz (required)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --out file (default: refuse)")
    opt.add_unit_options(p, from_model=False)
    p.set_defaults(func=run)
