"""``ocgp report MODEL | RUN``: a fitted model's worst-case maps and report
(:func:`ocgp.experiments.model_report.write_model_report`), or a run directory's report
rewritten from what it recorded (:func:`ocgp.experiments.plan.report.report_run`)."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path
from typing import Any

from ocgp.cli import data_options as opt
from ocgp.errors import InvalidInputError, printable

__all__ = ["add_parser", "run"]


def run(args: argparse.Namespace) -> int:
    """The ``report`` sub-command: a run directory's report, or a model file's."""
    if args.model.is_dir():
        return _report_of_run(args)
    if not args.model.exists():
        raise InvalidInputError(f"{str(args.model)!r} does not exist; ocgp report takes a model "
                                "file (written by ocgp fit --out FILE) or a run directory (an "
                                "experiment's --out DIR)")
    from ocgp.experiments.model_report import write_model_report
    from ocgp.robotlog import DEFAULT_ATTRIBUTE
    from ocgp.robotlog.scene import model_object_names

    model, meta = opt.load_model(args.model)
    if args.log is None and args.row != -1:
        raise InvalidInputError("--row needs --log LOG")
    scene = opt.scene_for(args, model, meta)
    height = args.ee_height if args.ee_height is not None else meta.get("ee_height")
    # the run's own threshold, recorded by ocgp fit RUN; never a made-up one
    threshold = args.threshold_deg if args.threshold_deg is not None else meta.get(
        "threshold_deg")
    if height is None:
        raise InvalidInputError("the model file holds no end-effector height; pass --ee-height")
    done = write_model_report(
        model, scene.object_poses, args.out or args.model.with_name(f"{args.model.stem}-report"),
        model_path=args.model, object_names=model_object_names(model, meta),
        ee_height=float(height), attribute=str(meta.get("attribute", DEFAULT_ATTRIBUTE)),
        values=scene.values, ee_path=scene.ee_path, scene=scene.description,
        object_radii=meta.get("object_radii"), threshold_deg=threshold,
        grid_step=args.grid_step, margin=args.margin, bounds=args.bounds,
        overwrite=args.overwrite)
    if threshold is None:
        print("note: the model file records no safe-set threshold (ocgp fit records a run "
              "directory's), so no safe set is drawn; pass --threshold-deg DEG to draw one")
    print(f"maps: {done.worst_case}")
    print(f"report: {done.report}")
    return 0


def _report_of_run(args: argparse.Namespace) -> int:
    """``ocgp report RUN``: rewrite a run directory's report and say its state."""
    from ocgp.experiments.plan.report import report_run

    given = [flag for flag, value in (("--log", args.log), ("--objects", args.objects),
                                      ("--out", args.out), ("--bounds", args.bounds),
                                      ("--angle-unit", args.angle_unit),
                                      ("--length-unit", args.length_unit),
                                      ("--object-offset", args.object_offset))
             if value is not None]
    if given:
        raise InvalidInputError(f"{given[0]} applies to a model file; {args.model} is a run "
                                "directory (ocgp report RUN takes no other options)")
    done = report_run(args.model)
    print(f"run {args.model}: {done['state']}"
          + (f", {done['steps']} step(s) recorded" if done["steps"] is not None else ""))
    for notice in done["notices"]:  # may quote the run's recorded error: escaped
        print(f"  {printable(notice)}")
    print(f"report: {done['report']}")
    return 0


def add_parser(sub: argparse._SubParsersAction[Any], fmt: type[argparse.HelpFormatter]) -> None:
    """Add ``report`` to the sub-command parsers ``sub``."""
    p = sub.add_parser(
        "report", help="a model's worst-case maps and report, or a run directory's report",
        formatter_class=fmt,
        description=textwrap.dedent("""\
            Given a run directory (RUN, any experiment), rewrite its report.html from what
            it recorded and say whether the run is complete, failed or interrupted; for an
            interrupted planning episode, draw the episode's figures from its steps.jsonl.

            Given a model file (MODEL), draw the composite worst-case mean and std maps of
            the fitted model over an x-y grid of end-effector positions around the objects
            (worst_case.png; with several objects also each object's maps, objects.png),
            with the safe-set boundary mean + beta*std = --threshold-deg (default the
            threshold the model file records; none is drawn when it records none), and write
            report.html and metrics.json into a directory. The maps reach over the objects
            and the whole end-effector path.

            Object poses: --objects, or a row of --log (default its last), or else the last
            row of the log the model was fitted on.

            examples:
              ocgp report runs/plan-paper-safe-oc-s0
              ocgp report model.npz
              ocgp report model.npz --log episode.csv --row 20 --out report-row20 \\
                  --threshold-deg 15"""))
    p.add_argument("model", type=Path, metavar="MODEL|RUN",
                   help="a model file written by ocgp fit, or a run directory")
    p.add_argument("--log", type=Path, default=None, metavar="LOG",
                   help="take the object poses (row --row) and EE path from this log")
    p.add_argument("--row", type=opt.row, default=-1, metavar="K",
                   help="1-based data row of --log; negative counts from the end "
                        "(default: %(default)s, the last)")
    p.add_argument("--objects", type=opt.objects, default=None,
                   metavar="'X,Y,Z[,QX,QY,QZ,QW];...'",
                   help="one pose per object in m, ';'-separated (overrides --log's poses)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="report directory (default: <MODEL stem>-report next to MODEL)")
    p.add_argument("--overwrite", action="store_true",
                   help="allow writing into a non-empty report directory (default: refuse)")
    p.add_argument("--threshold-deg", type=opt.positive("deg", bounds=(1e-6, 1e6)), default=None,
                   metavar="DEG",
                   help="safe-set threshold in deg (own units for attributes that are not "
                        "angles) (default: the one the model file records, the run's when it "
                        "was fitted on a run directory; else none is drawn)")
    p.add_argument("--grid-step", type=opt.positive("m", bounds=(1e-5, 10.0)), default=0.005,
                   metavar="M",
                   help="map resolution in m (at most 400 points a side) (default: %(default)s m)")
    p.add_argument("--margin", type=opt.positive("m", bounds=(1e-5, 10.0)), default=None,
                   metavar="M",
                   help="map extent beyond the objects in m (default: interaction radius + "
                        "0.03 m, else 0.15 m)")
    p.add_argument("--bounds", type=opt.bounds, default=None, metavar="XMIN,XMAX,YMIN,YMAX",
                   help="map extent in m (overrides --margin)")
    p.add_argument("--ee-height", type=opt.bounded(-10.0, 10.0, "m"), default=None, metavar="Z",
                   help="end-effector height of the map in m (default: the log's median)")
    opt.add_unit_options(p, from_model=True)
    p.set_defaults(func=run)
