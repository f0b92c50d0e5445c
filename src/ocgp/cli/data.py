"""``ocgp fit | predict | report``: the method on your own robot's logs.

* ``ocgp fit LOG --out MODEL.npz`` learns one object-centric GP per object of a log
  (:mod:`ocgp.robotlog`; optionally the full-state baseline too) and saves it (``.npz``, no
  pickle).
* ``ocgp predict MODEL --robot x,y,z --objects "x,y,z,qx,qy,qz,qw;..."`` prints the
  composite mean and sigma (degrees for angles) and which object it comes from.
* ``ocgp report MODEL`` draws the worst-case mean and std maps around the objects and writes
  a small HTML report.

Bad input (an unknown option or choice, a value of the wrong type or out of range, a missing
or malformed file) prints one line naming it and exits with status 2; output files are
written atomically and never overwritten without ``--overwrite``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import textwrap
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ocgp.cli.parser import OneLineParser
from ocgp.errors import InvalidInputError

__all__ = ["register"]


# ---------------------------------------------------------------------------- value types
def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _positive(unit: str, allow_none: bool = False, bounds: tuple[float, float] | None = None
              ) -> Callable[[str], float | None]:
    """A type for a number > 0 in ``unit``, within ``bounds`` if given (a physically
    sensible range, so that squares of it stay finite), or 'none' if ``allow_none``."""
    def convert(text: str) -> float | None:
        if allow_none and text.strip().lower() == "none":
            return None
        value = _number(text)
        if value <= 0:
            raise argparse.ArgumentTypeError(f"must be > 0 {unit}; got {text!r}".rstrip())
        if bounds is not None:
            _check_range(text, value, bounds, unit)
        return value

    convert.__name__ = "positive number"
    return convert


def _bounded(low: float, high: float, unit: str = "") -> Callable[[str], float]:
    """A type for a number in ``[low, high]`` (in ``unit``)."""
    def convert(text: str) -> float:
        value = _number(text)
        _check_range(text, value, (low, high), unit)
        return value

    convert.__name__ = "number"
    return convert


def _check_range(text: str, value: float, bounds: tuple[float, float], unit: str) -> None:
    low, high = bounds
    if not low <= value <= high:
        raise argparse.ArgumentTypeError(
            f"{text} is out of range; expected {low:g} to {high:g} {unit}".rstrip())


# Physically sensible ranges of the fit options (units in the names). Squares of any of them
# stay finite, and the GP layer refuses anything beyond POSITIVE_RANGE by itself.
_LENGTHSCALE_M = (1e-4, 10.0)
_STD_DEG = (1e-3, 180.0)
_STD_OWN_UNITS = (1e-9, 1e9)
_BETA = (0.0, 10.0)
_INTERACTION_RADIUS_M = (1e-3, 10.0)
_BOUNDARY_SPACING_M = (1e-4, 1.0)
_OBJECT_RADIUS_M = (1e-3, 1.0)


def _int_at_least(low: int) -> Callable[[str], int]:
    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}; got {text!r}")
        return value

    return convert


def _int_range(low: int, high: int) -> Callable[[str], int]:
    """A type for an integer in ``[low, high]``."""
    at_least = _int_at_least(low)

    def convert(text: str) -> int:
        value = at_least(text)
        if value > high:
            raise argparse.ArgumentTypeError(f"must be <= {high}; got {text!r}")
        return value

    return convert


def _row(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer row number") from None
    if value == 0:
        raise argparse.ArgumentTypeError("rows count from 1 (or -1 for the last); got '0'")
    return value


def _numbers(text: str, counts: Sequence[int], what: str) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in counts:
        raise argparse.ArgumentTypeError(
            f"{text!r} has {len(parts)} number(s); expected {what}")
    try:
        return [_number(p) for p in parts]
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None


def _radii(text: str) -> list[float]:
    values = [_number(p) for p in text.split(",")]
    if any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError(f"radii must be > 0 m; got {text!r}")
    for part, value in zip(text.split(","), values, strict=True):
        _check_range(part.strip(), value, _OBJECT_RADIUS_M, "m")
    return values


def _robot(text: str) -> list[float]:
    return _numbers(text, (2, 3, 7), "x,y or x,y,z or x,y,z,qx,qy,qz,qw (m)")


def _objects(text: str) -> list[list[float]]:
    poses = [p for p in text.split(";") if p.strip()]
    if not poses:
        raise argparse.ArgumentTypeError("expected one pose per object, ';'-separated")
    return [_numbers(p, (3, 7), "x,y,z or x,y,z,qx,qy,qz,qw per object (m)") for p in poses]


def _bounds(text: str) -> list[float]:
    b = _numbers(text, (4,), "xmin,xmax,ymin,ymax (m)")
    if not (b[0] < b[1] and b[2] < b[3]):
        raise argparse.ArgumentTypeError(f"{text!r} needs xmin < xmax and ymin < ymax")
    return b


# ---------------------------------------------------------------------------- shared helpers
def _read_log(path: Path, attribute: str | None = None) -> Any:
    """:func:`ocgp.robotlog.read_log`, printing repair warnings as ``ocgp: warning:`` lines."""
    from ocgp.robotlog import LogRepairWarning, read_log

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LogRepairWarning)
        log = read_log(path, attribute)
    for w in caught:
        if issubclass(w.category, LogRepairWarning):
            print(f"ocgp: warning: {w.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return log


def _load(path: Path) -> tuple[Any, dict[str, Any]]:
    """The model at ``path`` and its metadata, from one read in which every array is checked:
    a missing, damaged or altered file is one InvalidInputError naming it and what is wrong
    (:func:`ocgp.robotlog.load_model_file`)."""
    from ocgp.robotlog import load_model_file

    return load_model_file(path)


def _check_out(path: Path, overwrite: bool, flag: str) -> None:
    if path.is_dir():
        raise InvalidInputError(f"{flag} {path} is a directory; expected a file name (.npz)")
    if path.exists() and not overwrite:
        raise InvalidInputError(f"{flag} {path} already exists; choose another name or pass "
                                "--overwrite to replace it")


def _names(model: Any, meta: dict[str, Any]) -> list[str]:
    n = _n_objects(model)
    names = meta.get("object_names")
    return list(names) if names and len(names) == n else [f"obj{i}" for i in range(n)]


def _n_objects(model: Any) -> int:
    return int(getattr(model, "n_objects", 1))


def _scale(meta: dict[str, Any]) -> tuple[float, str, str]:
    """Factor from model units to shown units, the unit label, and the attribute's name."""
    attribute = str(meta.get("attribute", "tip_angle"))
    if attribute.endswith("angle"):
        return 180.0 / math.pi, "deg", attribute
    return 1.0, "", attribute


def _scene(args: argparse.Namespace, model: Any, meta: dict[str, Any]
           ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, str]:
    """Object poses ``(N, 7)``, their observed values (or None), the EE path so far and a
    description, from ``--objects``, ``--objects-from LOG --row K`` or the model file."""
    from ocgp.geometry import check_pose

    n = _n_objects(model)
    names = _names(model, meta)
    log_path = getattr(args, "objects_from", None) or getattr(args, "log", None)
    if args.objects is not None:
        if log_path is not None and getattr(args, "objects_from", None) is not None:
            raise InvalidInputError("give --objects or --objects-from, not both")
        poses = np.array([p if len(p) == 7 else [*p, 0.0, 0.0, 0.0, 1.0] for p in args.objects])
        values, path, what = None, np.zeros((0, 2)), "from --objects"
        if getattr(args, "log", None) is not None:
            path = _read_log(args.log).ee_poses[:, :2]
    elif log_path is not None:
        log = _read_log(Path(log_path))
        k = log.row(args.row)
        if log.n_objects != n:
            raise InvalidInputError(f"{log_path} has {log.n_objects} object(s); the model has {n}")
        poses, values = log.object_poses[k], log.values[k]
        path = log.ee_poses[: k + 1, :2]
        what = f"as at row {k + 1} of {log_path}"
    elif "object_poses" in meta:
        poses = np.asarray(meta["object_poses"], dtype=np.float64).reshape(-1, 7)
        values = np.asarray(meta.get("values"), dtype=np.float64).reshape(-1) \
            if "values" in meta else None
        path = np.asarray(meta.get("ee_path", np.zeros((0, 2))), dtype=np.float64)
        what = f"as at the last row of {meta.get('log', 'the fitted log')}"
    else:
        raise InvalidInputError("the model file holds no object poses (it was not written by "
                                "`ocgp fit`); pass --objects or --objects-from LOG")
    if poses.shape[0] != n:
        raise InvalidInputError(f"--objects has {poses.shape[0]} pose(s); the model has {n} "
                                f"object(s) ({', '.join(names)})")
    poses = check_pose(poses, "--objects")
    return poses, values, path, what


def _hyper(gp: Any, unit_scale: float) -> tuple[str, float, float]:
    ls = ",".join(f"{v:.4g}" for v in np.atleast_1d(gp.kernel.lengthscale))
    return ls, math.sqrt(gp.kernel.variance) * unit_scale, math.sqrt(gp.noise_variance) * unit_scale


# ---------------------------------------------------------------------------- fit
def _run_fit(args: argparse.Namespace) -> int:
    from ocgp.models import GPDefaults
    from ocgp.robotlog import (
        DEFAULT_GP,
        check_fit_size,
        fit_full_state,
        fit_model,
        peek_rows,
        save_model,
    )

    out: Path = args.out
    _check_out(out, args.overwrite, "--out")
    if args.full_state is not None:
        _check_out(args.full_state, args.overwrite, "--full-state")
        if args.full_state.resolve() == out.resolve():
            raise InvalidInputError("--full-state must differ from --out")
    if args.boundary_spacing is not None and args.interaction_radius is None:
        args.boundary_spacing = None  # boundary samples need an interaction circle
    size = dict(same_row=args.same_row, stride=args.stride, cli=True,
                interaction_radius=args.interaction_radius,
                boundary_spacing=args.boundary_spacing,
                fit_hyperparameters=args.fit_hyperparameters)
    peeked = peek_rows(args.log)  # a log too large for the GP fails here, before parsing
    if peeked is not None:
        check_fit_size(str(args.log), peeked[0], estimated=not peeked[1], **size)
    log = _read_log(args.log, args.attribute)
    check_fit_size(str(args.log), log.n_rows, **size)
    if args.object_radius is not None and len(args.object_radius) not in (1, log.n_objects):
        raise InvalidInputError(f"--object-radius has {len(args.object_radius)} values; "
                                f"{args.log} has {log.n_objects} object(s)")
    angle = log.is_angle
    signal = args.signal_std if args.signal_std is not None else (
        math.radians(args.signal_std_deg) if angle else DEFAULT_GP.signal_std)
    noise = args.noise_std if args.noise_std is not None else (
        math.radians(args.noise_std_deg) if angle else DEFAULT_GP.noise_std)
    defaults = GPDefaults(lengthscale=args.lengthscale, signal_std=signal, noise_std=noise)
    rng = np.random.default_rng(args.seed)
    model = fit_model(log, defaults=defaults, features=args.features, frame=args.frame,
                      interaction_radius=args.interaction_radius,
                      boundary_spacing=args.boundary_spacing, object_radii=args.object_radius,
                      beta=args.beta, same_row=args.same_row, stride=args.stride,
                      fit_hyperparameters=args.fit_hyperparameters, n_restarts=args.restarts,
                      rng=rng)
    save_model(model, out, log, args.same_row)

    scale, unit, _ = _scale({"attribute": log.attribute})
    pairs = log.pairs(args.same_row, args.stride)[0].shape[0]
    pairing = ("each row's EE pose with its own object poses" if args.same_row else
               "row k's EE pose with row k-1's object poses")
    print(f"log {args.log}: {log.n_rows} rows, {log.n_objects} object(s), attribute "
          f"{log.attribute}{f' [{log.units}]' if log.units else ''}")
    print(f"training pairs: {pairs} ({pairing}"
          f"{f', every {args.stride}th' if args.stride > 1 else ''})")
    u = f"_{unit}" if unit else ""
    print(f"{'object':<16} {'points':>7} {'data':>6} {'beyond_r':>8} {'boundary':>8} "
          f"{'lengthscale_m':>13} {'signal_std' + u:>14} {'noise_std' + u:>13}")
    for name, m in zip(log.object_names, model.models, strict=True):
        n_data = pairs - m.n_skipped
        ls, sig, noi = _hyper(m.gp, scale)
        print(f"{name:<16} {m.gp.n:>7} {n_data:>6} {m.n_skipped:>8} {m.gp.n - n_data:>8} "
              f"{ls:>13} {sig:>14.4g} {noi:>13.4g}")
    print(f"model: {out}")
    if max(m.gp.n for m in model.models) > 3000:
        print("note: a GP with more than 3000 points is slow to predict and large on disk; "
              "try --stride", file=sys.stderr)
    if args.full_state is not None:
        fs = fit_full_state(log, defaults=defaults, object_state=args.full_state_objects,
                            same_row=args.same_row, stride=args.stride,
                            fit_hyperparameters=args.fit_hyperparameters,
                            n_restarts=args.restarts, rng=rng)
        save_model(fs, args.full_state, log, args.same_row)
        ls, sig, noi = _hyper(fs.gp, scale)
        print(f"full-state model: {args.full_state} ({fs.gp.n} points, input dim "
              f"{fs.input_dim}, lengthscale {ls} m, signal std {sig:.4g}{unit and ' ' + unit}, "
              f"noise std {noi:.4g}{unit and ' ' + unit})")
    return 0


def _fit_parser(sub: Any, fmt: type) -> None:
    from ocgp.geometry import FEATURE_DIMS
    from ocgp.gp.fit import MAX_FIT_POINTS
    from ocgp.gp.online import MAX_POINTS

    p = sub.add_parser(
        "fit", help="learn per-object models from your robot's log (CSV or NPZ)",
        formatter_class=fmt,
        description=textwrap.dedent("""\
            Learn one object-centric GP per object of a robot log and save it as one .npz
            (no pickle). The log format (time, end-effector pose, per object its pose and
            measured attribute, e.g. tip_angle in rad) is in docs/robot_logs.md.

            Training pairs: each row is a snapshot (EE pose, object poses, values at time
            t). The move that ended at row k's EE pose was made from the scene of row k-1,
            so row k's EE pose and value are paired with row k-1's object poses (k >= 2).
            --same-row pairs each row with its own object poses, for logs whose rows already
            hold the poses from before the move.
            Malformed logs are rejected with the row and column named; non-unit quaternions
            are normalised with a warning.

            examples:
              ocgp fit episode.csv --out model.npz
              ocgp fit episode.npz --out model.npz --fit-hyperparameters \\
                  --full-state fullstate.npz --interaction-radius none"""))
    p.add_argument("log", type=Path, metavar="LOG", help="the robot log, .csv or .npz")
    p.add_argument("--out", type=Path, required=True, metavar="MODEL.npz",
                   help="model file to write (required)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace existing output files (default: refuse)")
    p.add_argument("--attribute", default=None, metavar="NAME",
                   help="which <object>_<NAME> column holds the values, if the log has several "
                        "(default: the one every object has; tip_angle if several)")
    p.add_argument("--same-row", action="store_true",
                   help="pair each row's EE pose with its own object poses (default: with the "
                        "previous row's)")
    p.add_argument("--stride", type=_int_at_least(1), default=1, metavar="N",
                   help=f"use every N-th training pair; each object's GP holds at most "
                        f"{MAX_POINTS} points ({MAX_FIT_POINTS} with --fit-hyperparameters), and "
                        "a longer log is refused before it is read, with the N that fits "
                        "(default: %(default)s)")
    p.add_argument("--features", choices=sorted(FEATURE_DIMS), default="xy",
                   help="object-centric feature map of the EE pose (default: %(default)s)")
    p.add_argument("--frame", choices=["rest", "pose"], default="rest",
                   help="object frame: rest (tilt undone about the base pivot) or pose (the "
                        "object's current pose) (default: %(default)s)")
    p.add_argument("--interaction-radius", default=0.10, metavar="M",
                   type=_positive("m", allow_none=True, bounds=_INTERACTION_RADIUS_M),
                   help="beyond this distance from an object's axis it is taken as "
                   "unaffected, in m (0.001 to 10), or 'none' (default: %(default)s m)")
    p.add_argument("--boundary-spacing", default=0.01, metavar="M",
                   type=_positive("m", allow_none=True, bounds=_BOUNDARY_SPACING_M),
                   help="spacing of known-zero samples on the interaction circle, in m "
                   "(0.0001 to 1), or 'none' (default: %(default)s m)")
    p.add_argument("--object-radius", type=_radii, default=None, metavar="R[,R...]",
                   help="base radius of the objects in m (0.001 to 1), one value or one per "
                        "object (default: the log's <name>_radius columns, else 0.04 m)")
    p.add_argument("--lengthscale", type=_positive("m", bounds=_LENGTHSCALE_M), default=0.02,
                   metavar="M", help="RBF lengthscale in m (0.0001 to 10) (default: "
                   "%(default)s m)")
    p.add_argument("--signal-std-deg", type=_positive("deg", bounds=_STD_DEG), default=17.0,
                   metavar="DEG", help="prior std of an unseen angle in deg (0.001 to 180) "
                   "(default: %(default)s deg)")
    p.add_argument("--noise-std-deg", type=_positive("deg", bounds=_STD_DEG), default=0.6,
                   metavar="DEG", help="observation noise std in deg (0.001 to 180) (default: "
                   "%(default)s deg)")
    p.add_argument("--signal-std", type=_positive("", bounds=_STD_OWN_UNITS), default=None,
                   metavar="S",
                   help="prior std in the attribute's own units (rad for angles; 1e-9 to 1e9); "
                        "overrides --signal-std-deg (default: 0.297 for attributes that are "
                        "not angles)")
    p.add_argument("--noise-std", type=_positive("", bounds=_STD_OWN_UNITS), default=None,
                   metavar="S",
                   help="noise std in the attribute's own units (1e-9 to 1e9); overrides "
                        "--noise-std-deg (default: 0.0105 for attributes that are not angles)")
    p.add_argument("--beta", type=_bounded(*_BETA), default=2.0,
                   help="upper-bound multiplier of the composition mu + beta*sigma (0 to 10) "
                        "(default: %(default)s)")
    p.add_argument("--fit-hyperparameters", action="store_true",
                   help="maximum-likelihood hyperparameters per object after learning "
                        "(objects with >= 10 logged points within the interaction radius; "
                        "default: keep the given ones)")
    p.add_argument("--restarts", type=_int_range(0, 100), default=0, metavar="N",
                   help="random restarts of that fit, 0 to 100 (default: %(default)s)")
    p.add_argument("--seed", type=_int_at_least(0), default=0,
                   help="seed of the restarts' random starts (default: %(default)s)")
    p.add_argument("--full-state", type=Path, default=None, metavar="FS.npz",
                   help="also fit the full-state baseline GP and write it here (default: no)")
    p.add_argument("--full-state-objects", choices=["xy", "xyz", "pose"], default="xy",
                   help="object state in the full-state GP's input (default: %(default)s)")
    p.set_defaults(func=_run_fit)


# ---------------------------------------------------------------------------- predict
def _robot_poses(args: argparse.Namespace, meta: dict[str, Any]) -> np.ndarray:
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


def _predict(model: Any, robots: np.ndarray, objects: np.ndarray) -> dict[str, Any]:
    """Composite mean/var/source and (multi-object models) per-object means/vars."""
    from ocgp.models import MultiObjectModel, ObjectCentricModel

    if isinstance(model, MultiObjectModel):
        each_mean, each_var = model.predict_each(robots, objects)
        pred = model.predict(robots, objects)
        return {"mean": pred.mean, "var": pred.var, "source": pred.source,
                "each_mean": each_mean, "each_var": each_var}
    if isinstance(model, ObjectCentricModel):
        objects = objects[0]  # one object: predict takes its pose (7,)
    mean, var = model.predict(robots, objects)[:2]
    return {"mean": mean, "var": var, "source": None, "each_mean": None, "each_var": None}


def _run_predict(args: argparse.Namespace) -> int:
    model, meta = _load(args.model)
    if args.objects_from is None and args.row != -1:
        raise InvalidInputError("--row needs --objects-from LOG")
    robots = _robot_poses(args, meta)
    objects, _, _, what = _scene(args, model, meta)
    names = _names(model, meta)
    scale, unit, attribute = _scale(meta)
    pred = _predict(model, robots, objects)
    sigma = np.sqrt(np.maximum(pred["var"], 0.0))
    if args.json:
        rows = []
        for j, robot in enumerate(robots):
            row: dict[str, Any] = {"robot": robot.tolist(), "mean": float(pred["mean"][j]),
                                   "sigma": float(sigma[j])}
            if unit:
                row.update(mean_deg=float(pred["mean"][j] * scale),
                           sigma_deg=float(sigma[j] * scale))
            row["object"] = None if pred["source"] is None else names[int(pred["source"][j])]
            if args.each and pred["each_mean"] is not None:
                row["each"] = {}
                for i, name in enumerate(names):
                    m, s = float(pred["each_mean"][i, j]), math.sqrt(max(pred["each_var"][i, j],
                                                                         0.0))
                    entry = {"mean": m, "sigma": s}
                    if unit:
                        entry.update(mean_deg=m * scale, sigma_deg=s * scale)
                    row["each"][name] = entry
            rows.append(row)
        doc = {"model": str(args.model), "attribute": attribute, "units": "rad" if unit else "",
               "objects": {n: p.tolist() for n, p in zip(names, objects, strict=True)},
               "predictions": rows}
        print(json.dumps(doc, indent=2))
        return 0
    u = f" [{unit}]" if unit else ""
    print(f"{attribute} predicted by {args.model}; objects {what}")
    header = f"{'x [m]':>8} {'y [m]':>8} {'z [m]':>7} {'mean' + u:>11} {'sigma' + u:>12}  object"
    if args.each and pred["each_mean"] is not None:
        header += "".join(f"  {n + ' mean':>14} {n + ' sigma':>14}" for n in names)
    print(header)
    for j, robot in enumerate(robots):
        source = "-" if pred["source"] is None else names[int(pred["source"][j])]
        line = (f"{robot[0]:>8.4f} {robot[1]:>8.4f} {robot[2]:>7.4f} "
                f"{pred['mean'][j] * scale:>11.3f} {sigma[j] * scale:>12.3f}  {source}")
        if args.each and pred["each_mean"] is not None:
            width = max(len(source), 6)
            line = line.ljust(len(line) + width - len(source))
            for i in range(len(names)):
                s = math.sqrt(max(pred["each_var"][i, j], 0.0))
                line += f"  {pred['each_mean'][i, j] * scale:>14.3f} {s * scale:>14.3f}"
        print(line)
    return 0


def _predict_parser(sub: Any, fmt: type) -> None:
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
            is the identity, an omitted robot z the log's end-effector height.

            examples:
              ocgp predict model.npz --robot -0.05,0,0.12
              ocgp predict model.npz --robot 0.02,0.01,0.12 --robot 0.1,0,0.12 \\
                  --objects "0,0,0,0,0,0,1;0.2,0.05,0" --each
              ocgp predict model.npz --robot=-0.03,0 --objects-from episode.csv --row 10 --json"""))
    p.add_argument("model", type=Path, metavar="MODEL", help="a model file written by ocgp fit")
    p.add_argument("--robot", type=_robot, action="append", required=True,
                   metavar="X,Y[,Z[,QX,QY,QZ,QW]]",
                   help="end-effector pose in m (world frame); repeat for several")
    p.add_argument("--objects", type=_objects, default=None, metavar="'X,Y,Z[,QX,QY,QZ,QW];...'",
                   help="one pose per object in m, ';'-separated, in the model's object order "
                        "(default: the fitted log's last row)")
    p.add_argument("--objects-from", type=Path, default=None, metavar="LOG",
                   help="take the object poses from a row of this log")
    p.add_argument("--row", type=_row, default=-1, metavar="K",
                   help="1-based data row of --objects-from; negative counts from the end "
                        "(default: %(default)s, the last)")
    p.add_argument("--each", action="store_true", help="also print every object's mean/sigma")
    p.add_argument("--json", action="store_true",
                   help="print JSON (mean and sigma in the model's units, rad for angles, "
                        "plus *_deg)")
    p.set_defaults(func=_run_predict)


# ---------------------------------------------------------------------------- report
def _run_report(args: argparse.Namespace) -> int:
    from ocgp.experiments.runfiles import write_report as write_run_report
    from ocgp.geometry import pose_from_xy_yaw
    from ocgp.io.rundir import RunDir
    from ocgp.models import MultiObjectModel, ObjectCentricModel
    from ocgp.viz.maps import grid_xy, plot_tip_maps, plot_worst_case_maps

    if args.model.is_dir():
        return _run_report_of_run(args)
    model, meta = _load(args.model)
    if args.log is None and args.row != -1:
        raise InvalidInputError("--row needs --log LOG")
    names = _names(model, meta)
    _, unit, attribute = _scale(meta)
    objects, values, path, what = _scene(args, model, meta)
    n = objects.shape[0]
    if isinstance(model, MultiObjectModel):
        radii = np.array([m.object_radius for m in model.models])
        reach = model.models[0].interaction_radius
    elif isinstance(model, ObjectCentricModel):
        radii, reach = np.array([model.object_radius]), model.interaction_radius
    else:
        radii = np.asarray(meta.get("object_radii", np.full(n, 0.04)), dtype=np.float64)
        reach = None
    height = args.ee_height if args.ee_height is not None else meta.get("ee_height")
    if height is None:
        raise InvalidInputError("the model file holds no end-effector height; pass --ee-height")
    margin = args.margin if args.margin is not None else ((reach + 0.03) if reach else 0.15)
    if args.bounds is not None:
        bounds = tuple(args.bounds)
    else:
        xy = objects[:, :2]
        bounds = (float(xy[:, 0].min() - margin), float(xy[:, 0].max() + margin),
                  float(xy[:, 1].min() - margin), float(xy[:, 1].max() + margin))
    side = max(bounds[1] - bounds[0], bounds[3] - bounds[2])
    points = int(min(400, max(2, round(side / args.grid_step) + 1)))
    X, Y, grid = grid_xy(bounds, points)
    robots = pose_from_xy_yaw(grid[:, 0], grid[:, 1], float(height))
    pred = _predict(model, robots, objects)
    # The maps convert with np.degrees: attributes that are not angles are passed scaled by
    # pi/180 so that the numbers shown are in the attribute's own units (and labelled so).
    to_map = 1.0 if unit else math.pi / 180.0
    mean = pred["mean"].reshape(X.shape) * to_map
    std = np.sqrt(np.maximum(pred["var"], 0.0)).reshape(X.shape) * to_map
    beta = float(getattr(model, "beta", 2.0))
    circles = {"xy": objects[:, :2], "radius": radii,
               **({"tip": np.asarray(values) * to_map} if values is not None else {})}

    out = args.out or args.model.with_name(f"{args.model.stem}-report")
    with RunDir(out, overwrite=args.overwrite) as run:
        label = f"{attribute} [{unit}]" if unit else f"{attribute} (own units)"
        fig = plot_worst_case_maps(
            (X, Y), mean, std, circles, path, args.threshold_deg, beta=beta,
            title=f"{args.model.name}: worst-case {label}, objects {what}",
            quantity=attribute, unit=unit or "own units")
        worst = run.save_figure(fig, "worst_case.png")
        sections = [("Worst-case maps", worst.name,
                     f"Composite mean (left) and latent std (right) of the {attribute} over "
                     f"end-effector positions at z = {float(height):.3f} m, for the objects "
                     f"{what}. Red line: mean + {beta:g} std = {args.threshold_deg:g}"
                     f"{' deg' if unit else ''}; inside it the move is predicted safe. White "
                     "line: the end-effector path so far.")]
        if isinstance(model, MultiObjectModel) and n > 1:
            each = {names[i]: (pred["each_mean"][i].reshape(X.shape) * to_map,
                               np.sqrt(np.maximum(pred["each_var"][i], 0.0)).reshape(X.shape)
                               * to_map) for i in range(n)}
            fig = plot_tip_maps([{"X": X, "Y": Y, "predictions": each, "objects": circles,
                                  "path": path, "title": what}],
                                threshold_deg=args.threshold_deg,
                                title=f"{args.model.name}: each object's {label}",
                                quantity=attribute, unit=unit or "own units")
            per = run.save_figure(fig, "objects.png")
            sections.append(("Each object", per.name,
                             "Mean and std rows per object: each object's own GP, before the "
                             "composition takes the one with the largest upper bound."))
        upper = mean + beta * std
        metrics: dict[str, Any] = {
            "model": str(args.model), "attribute": attribute, "units": unit or "own",
            "objects": names, "scene": what, "ee_height_m": float(height),
            "grid": {"bounds_m": list(bounds), "points": int(grid.shape[0])},
            # Map values are in rad (angles) or own units * pi/180: degrees() shows both.
            f"max_mean{'_' + unit if unit else ''}": float(np.degrees(np.max(mean))),
            f"max_sigma{'_' + unit if unit else ''}": float(np.degrees(np.max(std))),
            "safe_fraction": float(np.mean(np.degrees(upper) < args.threshold_deg)),
        }
        if isinstance(model, MultiObjectModel):
            metrics["points"] = {nm: int(m.gp.n) for nm, m in zip(names, model.models,
                                                                  strict=True)}
        else:
            metrics["points"] = int(model.gp.n)
        run.write_metrics(metrics)
        settings = "\n".join([
            "# ocgp report settings", f'model = "{args.model}"', f'objects = "{what}"',
            f"threshold_deg = {args.threshold_deg!r}", f"grid_step = {args.grid_step!r}",
            f"bounds = {list(bounds)!r}", f"ee_height = {float(height)!r}", ""])
        report = write_run_report(run, f"ocgp report: {args.model.name}", sections=sections,
                                  config_text=settings)
    print(f"maps: {worst}")
    print(f"report: {report}")
    return 0


def _run_report_of_run(args: argparse.Namespace) -> int:
    """``ocgp report RUN``: rewrite a run directory's report and say its state."""
    from ocgp.experiments.run_report import report_run

    given = [flag for flag, value in (("--log", args.log), ("--objects", args.objects),
                                      ("--out", args.out), ("--bounds", args.bounds))
             if value is not None]
    if given:
        raise InvalidInputError(f"{given[0]} applies to a model file; {args.model} is a run "
                                "directory (ocgp report RUN takes no other options)")
    done = report_run(args.model)
    print(f"run {args.model}: {done['state']}"
          + (f", {done['steps']} step(s) recorded" if done["steps"] is not None else ""))
    for notice in done["notices"]:
        print(f"  {notice}")
    print(f"report: {done['report']}")
    return 0


def _report_parser(sub: Any, fmt: type) -> None:
    p = sub.add_parser(
        "report", help="a model's worst-case maps and report, or a run directory's report",
        formatter_class=fmt,
        description=textwrap.dedent("""\
            ocgp report RUN rewrites the report.html of a run directory (any experiment)
            from what it recorded and says whether the run is complete, failed or
            interrupted; for an interrupted planning episode it draws the episode's figures
            from its steps.jsonl.

            ocgp report MODEL draws the composite worst-case mean and std maps of a fitted
            model over an x-y grid of end-effector positions around the objects
            (worst_case.png; with several objects also each object's maps, objects.png),
            with the safe-set boundary mean + beta*std = --threshold-deg, and writes
            report.html and metrics.json into a directory.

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
    p.add_argument("--row", type=_row, default=-1, metavar="K",
                   help="1-based data row of --log; negative counts from the end "
                        "(default: %(default)s, the last)")
    p.add_argument("--objects", type=_objects, default=None, metavar="'X,Y,Z[,QX,QY,QZ,QW];...'",
                   help="one pose per object in m, ';'-separated (overrides --log's poses)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="report directory (default: <MODEL stem>-report next to MODEL)")
    p.add_argument("--overwrite", action="store_true",
                   help="allow writing into a non-empty report directory (default: refuse)")
    p.add_argument("--threshold-deg", type=_positive("deg", bounds=(1e-6, 1e6)), default=20.0,
                   metavar="DEG",
                   help="safe-set threshold in deg (own units for attributes that are not "
                        "angles) (default: %(default)s)")
    p.add_argument("--grid-step", type=_positive("m", bounds=(1e-5, 10.0)), default=0.005,
                   metavar="M",
                   help="map resolution in m (at most 400 points a side) (default: %(default)s m)")
    p.add_argument("--margin", type=_positive("m", bounds=(1e-5, 10.0)), default=None,
                   metavar="M",
                   help="map extent beyond the objects in m (default: interaction radius + "
                        "0.03 m, else 0.15 m)")
    p.add_argument("--bounds", type=_bounds, default=None, metavar="XMIN,XMAX,YMIN,YMAX",
                   help="map extent in m (overrides --margin)")
    p.add_argument("--ee-height", type=_bounded(-10.0, 10.0, "m"), default=None, metavar="Z",
                   help="end-effector height of the map in m (default: the log's median)")
    p.set_defaults(func=_run_report)


# ---------------------------------------------------------------------------- registration
def register(sub: Any, formatter_class: type) -> None:
    """Add ``fit``, ``predict`` and ``report`` to the ``ocgp`` sub-command parsers ``sub``."""
    for add in (_fit_parser, _predict_parser, _report_parser):
        before = set(sub.choices)
        add(sub, formatter_class)
        for name in set(sub.choices) - before:
            parser = sub.choices[name]
            if not isinstance(parser, OneLineParser):  # ``sub`` of a plain ArgumentParser
                parser.__class__ = OneLineParser
