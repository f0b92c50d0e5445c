"""``ocgp predict MODEL --robot x,y,z ...``: print the mean and sigma a fitted model predicts
at end-effector poses (degrees for angles), and which object it comes from; as a table or as
JSON."""

from __future__ import annotations

import argparse
import json
import math
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ocgp.cli import data_options as opt
from ocgp.errors import InvalidInputError, printable

if TYPE_CHECKING:
    import numpy as np

    from ocgp.robotlog import ScenePrediction

__all__ = ["add_parser", "run"]


def _robot_poses(args: argparse.Namespace, meta: dict[str, Any]) -> np.ndarray:
    """``(m, 7)`` poses of the ``--robot`` values: a missing z is the log's end-effector
    height, a missing orientation the identity."""
    import numpy as np

    from ocgp.geometry import check_pose

    rows = []
    for r in args.robot:
        if len(r) == 2:
            if "ee_height" not in meta:
                raise InvalidInputError(
                    f"--robot {','.join(f'{v:g}' for v in r)} has no z and the model file "
                    "holds no end-effector height; give x,y,z")
            r = [*r, float(meta["ee_height"])]
        rows.append(r if len(r) == 7 else [*r, 0.0, 0.0, 0.0, 1.0])
    return check_pose(np.array(rows), "--robot")


def run(args: argparse.Namespace) -> int:
    """Predict and print (the ``predict`` sub-command)."""
    import numpy as np

    from ocgp.robotlog import DEFAULT_ATTRIBUTE, predict_scene
    from ocgp.robotlog.scene import display_units, model_object_names

    model, meta = opt.load_model(args.model)
    if args.objects_from is None and args.row != -1:
        raise InvalidInputError("--row needs --objects-from LOG")
    robots = _robot_poses(args, meta)
    scene = opt.scene_for(args, model, meta)
    names = model_object_names(model, meta)
    attribute = str(meta.get("attribute", DEFAULT_ATTRIBUTE))
    scale, unit = display_units(attribute)
    pred = predict_scene(model, robots, scene.object_poses)
    sigma = np.sqrt(np.maximum(pred.var, 0.0))
    if args.json:
        doc = {"model": str(args.model), "attribute": attribute, "units": "rad" if unit else "",
               "objects": {n: p.tolist() for n, p in zip(names, scene.object_poses,
                                                         strict=True)},
               "predictions": _json_rows(robots, pred, sigma, names, scale, unit, args.each)}
        print(json.dumps(doc, indent=2))
        return 0
    u = f" [{unit}]" if unit else ""
    print(printable(f"{attribute} predicted by {args.model}; objects {scene.description}"))
    header = f"{'x [m]':>8} {'y [m]':>8} {'z [m]':>7} {'mean' + u:>11} {'sigma' + u:>12}  object"
    each = args.each and pred.each_mean is not None and pred.each_var is not None
    if each:
        header += "".join(f"  {n + ' mean':>14} {n + ' sigma':>14}" for n in names)
    print(printable(header))
    for j, robot in enumerate(robots):
        source = "-" if pred.source is None else names[int(pred.source[j])]
        line = (f"{robot[0]:>8.4f} {robot[1]:>8.4f} {robot[2]:>7.4f} "
                f"{pred.mean[j] * scale:>11.3f} {sigma[j] * scale:>12.3f}  {source}")
        if each and pred.each_mean is not None and pred.each_var is not None:
            width = max(len(source), 6)
            line = line.ljust(len(line) + width - len(source))
            for i in range(len(names)):
                s = math.sqrt(max(pred.each_var[i, j], 0.0))
                line += f"  {pred.each_mean[i, j] * scale:>14.3f} {s * scale:>14.3f}"
        print(printable(line))
    return 0


def _json_rows(robots: np.ndarray, pred: ScenePrediction, sigma: np.ndarray,
               names: list[str], scale: float, unit: str, each: bool) -> list[dict[str, Any]]:
    """One JSON entry per robot pose: mean and sigma in the model's units (and ``*_deg`` for
    angles), the object of the largest upper bound and, with ``each``, every object's."""
    rows = []
    for j, robot in enumerate(robots):
        row: dict[str, Any] = {"robot": robot.tolist(), "mean": float(pred.mean[j]),
                               "sigma": float(sigma[j])}
        if unit:
            row.update(mean_deg=float(pred.mean[j] * scale), sigma_deg=float(sigma[j] * scale))
        row["object"] = None if pred.source is None else names[int(pred.source[j])]
        if each and pred.each_mean is not None and pred.each_var is not None:
            row["each"] = {}
            for i, name in enumerate(names):
                m = float(pred.each_mean[i, j])
                s = math.sqrt(max(pred.each_var[i, j], 0.0))
                entry = {"mean": m, "sigma": s}
                if unit:
                    entry.update(mean_deg=m * scale, sigma_deg=s * scale)
                row["each"][name] = entry
        rows.append(row)
    return rows


def add_parser(sub: argparse._SubParsersAction[Any], fmt: type[argparse.HelpFormatter]) -> None:
    """Add ``predict`` to the sub-command parsers ``sub``."""
    p = sub.add_parser(
        "predict", help="print the mean and sigma a model predicts at end-effector poses",
        formatter_class=fmt,
        description=textwrap.dedent("""\
            Predict the attribute (e.g. the tipping angle, shown in degrees) that moving the
            end effector to each --robot pose would cause, given the objects' current poses.
            Prints the composite mean and latent sigma (no observation noise) of the object
            with the largest upper bound mean + beta*sigma, and which object that is.

            Object poses come from --objects, or from a log row (--objects-from LOG --row K,
            1-based; default the last row), or else from the last row of the log the model
            was fitted on. Positions in m; quaternions scalar-last; an omitted orientation
            is the identity, an omitted robot z the log's end-effector height. The examples
            ask the README's model (fitted on a paper-scene episode: five bottles in a row,
            9.2 cm apart), so --objects gives five poses in its object order, the last one
            turned 45 deg about z.

            examples:
              ocgp predict model.npz --robot -0.05,0,0.12
              ocgp predict model.npz --robot -0.03,0.032,0.12 --robot 0.1,0,0.12 \\
                  --objects "0,-0.184,0;0,-0.092,0;0,0,0;0,0.092,0;0,0.184,0,0,0,0.383,0.924" \\
                  --each
              ocgp predict model.npz --robot=-0.03,0 --objects-from episode.csv --row 10 --json"""))
    p.add_argument("model", type=Path, metavar="MODEL", help="a model file written by ocgp fit")
    p.add_argument("--robot", type=opt.robot, action="append", required=True,
                   metavar="X,Y[,Z[,QX,QY,QZ,QW]]",
                   help="end-effector pose in m (world frame); repeat for several")
    p.add_argument("--objects", type=opt.objects, default=None,
                   metavar="'X,Y,Z[,QX,QY,QZ,QW];...'",
                   help="one pose per object in m, ';'-separated, in the model's object order "
                        "(default: the fitted log's last row)")
    p.add_argument("--objects-from", type=Path, default=None, metavar="LOG",
                   help="take the object poses from a row of this log")
    p.add_argument("--row", type=opt.row, default=-1, metavar="K",
                   help="1-based data row of --objects-from; negative counts from the end "
                        "(default: %(default)s, the last)")
    p.add_argument("--each", action="store_true", help="also print every object's mean/sigma")
    p.add_argument("--json", action="store_true",
                   help="print JSON (mean and sigma in the model's units, rad for angles, "
                        "plus *_deg)")
    opt.add_unit_options(p, from_model=True)
    p.set_defaults(func=run)
