"""``ocgp fit LOG --out MODEL.npz``: learn one object-centric GP per object of a robot log
(:func:`ocgp.robotlog.fit_model`; optionally the full-state baseline too) and save it with the
log's metadata (``.npz``, no pickle), printing a summary per object. ``--gp-kind sparse``
(with ``--gp-budget``) gives every GP the bounded one of ``gp.kind``/``gp.budget``.
``--fit-hyperparameters`` fits with the physical priors (``--priors physical``,
``--sensing-resolution``; ``--priors none`` for the plain maximum-likelihood fit) and prints
each :class:`~ocgp.gp.FitWarning` as one ``ocgp: warning:`` line."""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from ocgp.cli import data_options as opt
from ocgp.errors import InvalidInputError

if TYPE_CHECKING:
    from ocgp.gp import OnlineGP

__all__ = ["add_parser", "run"]

_T = TypeVar("_T")

_SLOW_GP_POINTS = 3000
"""A GP with more points than this gets a note: slow to predict, large on disk."""


def run(args: argparse.Namespace) -> int:
    """Fit, save and summarise (the ``fit`` sub-command)."""
    import numpy as np

    from ocgp.models import DEFAULT_GP, GPDefaults
    from ocgp.robotlog import (
        check_fit_size,
        fit_full_state,
        fit_model,
        peek_rows,
        save_model,
    )
    from ocgp.robotlog.fit import boundary_samples, check_fit_room
    from ocgp.robotlog.scene import display_units

    sparse = args.gp_kind == "sparse"
    if args.gp_budget is not None and not sparse:
        raise InvalidInputError(f"--gp-budget {args.gp_budget} is the bounded GP's; add "
                                "--gp-kind sparse (the exact GP holds every point)")
    budget = DEFAULT_GP.budget if args.gp_budget is None else args.gp_budget
    out = args.out
    opt.check_out(out, args.overwrite, "--out")
    if args.full_state is not None:
        opt.check_out(args.full_state, args.overwrite, "--full-state")
        if args.full_state.resolve() == out.resolve():
            raise InvalidInputError("--full-state must differ from --out")
    if args.boundary_spacing is not None and args.interaction_radius is None:
        args.boundary_spacing = None  # boundary samples need an interaction circle
    size: dict[str, Any] = dict(same_row=args.same_row, stride=args.stride, cli=True,
                                interaction_radius=args.interaction_radius,
                                boundary_spacing=args.boundary_spacing,
                                fit_hyperparameters=args.fit_hyperparameters)
    gp_kind = GPDefaults(kind=args.gp_kind, budget=budget)
    if sparse and args.fit_hyperparameters:  # the bounded GP holds any log; is there room?
        check_fit_room(gp_kind, boundary_samples(args.interaction_radius,
                                                 args.boundary_spacing), cli=True)
    peeked = None if sparse else peek_rows(args.log)  # a log too large for the exact GP
    if peeked is not None:                            # fails here, before parsing
        check_fit_size(str(args.log), peeked[0], estimated=not peeked[1], **size)
    units = opt.log_units(args)
    log = opt.read_log(args.log, args.attribute, units)
    same_row = log.same_row(True if args.same_row else None)  # the log may say same-row
    size["same_row"] = same_row
    if not sparse:
        check_fit_size(str(args.log), log.n_rows, **size)
    if args.object_radius is not None and len(args.object_radius) not in (1, log.n_objects):
        raise InvalidInputError(f"--object-radius has {len(args.object_radius)} values; "
                                f"{args.log} has {log.n_objects} object(s)")
    defaults = GPDefaults(lengthscale=args.lengthscale,
                          signal_std=_std(args.signal_std, args.signal_std_deg, log.is_angle,
                                          DEFAULT_GP.signal_std),
                          noise_std=_std(args.noise_std, args.noise_std_deg, log.is_angle,
                                         DEFAULT_GP.noise_std),
                          kind=gp_kind.kind, budget=gp_kind.budget)
    rng = np.random.default_rng(args.seed)
    prior = _prior(args, defaults)
    model = _fit_warnings_as_lines(lambda: fit_model(
        log, defaults=defaults, features=args.features, frame=args.frame,
        interaction_radius=args.interaction_radius, boundary_spacing=args.boundary_spacing,
        object_radii=args.object_radius, beta=args.beta, same_row=same_row,
        stride=args.stride, fit_hyperparameters=args.fit_hyperparameters,
        n_restarts=args.restarts, rng=rng, prior=prior))
    saved_units: dict[str, Any] = dict(angle_unit=units.angle_unit or "rad",
                                       length_unit=units.length_unit or "m",
                                       object_offset=units.object_offset,
                                       threshold_deg=run_threshold_deg(args.log))
    save_model(model, out, log, same_row, **saved_units)

    scale, unit = display_units(log.attribute)
    pairs = log.pairs(same_row, args.stride)[0].shape[0]
    pairing = ("each row's EE pose with its own object poses" if same_row else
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
    if sparse:
        held = ", ".join(f"{name} {_held(m.gp)}"
                         for name, m in zip(log.object_names, model.models, strict=True))
        print(f"GP: bounded (--gp-kind sparse), budget {budget} points each; held: {held}")
    if args.fit_hyperparameters:
        print("hyperparameters: " + (
            "maximum likelihood (--priors none)" if prior is None else
            f"MAP with the physical priors (sensing resolution {args.sensing_resolution:g} m, "
            "sensor noise the noise std; docs/gp_fitting.md)"))
    print(f"model: {out}")
    if (pairs and args.interaction_radius is not None
            and all(m.n_skipped == pairs for m in model.models)):
        which = "it" if log.n_objects == 1 else "any object"
        print(f"ocgp: warning: none of the {pairs} training pairs is within "
              f"{args.interaction_radius:g} m (the interaction radius) of {which}, so the "
              "model learnt no data; check the log's units (--length-unit) and where the "
              "object poses are taken (--object-offset)", file=sys.stderr)
    if max(_held(m.gp) for m in model.models) > _SLOW_GP_POINTS:
        print(f"note: a GP with more than {_SLOW_GP_POINTS} points is slow to predict and "
              "large on disk; try --stride"
              + (" or a smaller --gp-budget" if sparse else " or --gp-kind sparse"),
              file=sys.stderr)
    if args.full_state is not None:
        fs = _fit_warnings_as_lines(lambda: fit_full_state(
            log, defaults=defaults, object_state=args.full_state_objects, same_row=same_row,
            stride=args.stride, fit_hyperparameters=args.fit_hyperparameters,
            n_restarts=args.restarts, rng=rng, prior=prior))
        save_model(fs, args.full_state, log, same_row, **saved_units)
        ls, sig, noi = _hyper(fs.gp, scale)
        held_fs = f", {_held(fs.gp)} held" if sparse else ""
        print(f"full-state model: {args.full_state} ({fs.gp.n} points{held_fs}, input dim "
              f"{fs.input_dim}, lengthscale {ls} m, signal std {sig:.4g}{unit and ' ' + unit}, "
              f"noise std {noi:.4g}{unit and ' ' + unit})")
    return 0


def _prior(args: argparse.Namespace, defaults: Any) -> Any:
    """The fit's prior: the physical one of ``defaults`` (its signal and noise std, the
    lengthscale floor ``--sensing-resolution``), or None (``--priors none``)."""
    from ocgp.models.priors import physical_prior

    if args.priors == "none":
        return None
    return physical_prior(defaults, resolution=args.sensing_resolution)


def _fit_warnings_as_lines(fit: Callable[[], _T]) -> _T:
    """``fit()``, each :class:`~ocgp.gp.FitWarning` it gives printed as one ``ocgp:
    warning:`` line on stderr (other warnings pass as they came)."""
    with _fit_warnings() as caught:
        result = fit()
    for w in caught:
        print(f"ocgp: warning: {w.message}", file=sys.stderr)
    return result


@contextmanager
def _fit_warnings() -> Iterator[list[warnings.WarningMessage]]:
    from ocgp.gp import FitWarning

    fit_caught: list[warnings.WarningMessage] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FitWarning)
        yield fit_caught
    for w in caught:
        if issubclass(w.category, FitWarning):
            fit_caught.append(w)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def run_threshold_deg(path: Path) -> float | None:
    """The safe-set threshold (deg) of the planning run whose directory (or ``data.npz`` /
    ``steps.jsonl``) ``path`` is, from its ``config.toml``; None for a robot log, an open-loop
    run or a config that cannot be read. The model file records it, so that ``ocgp report``
    draws the run's threshold and no made-up one."""
    from ocgp.errors import ConfigError
    from ocgp.robotlog.export import is_run_data

    if not is_run_data(path):
        return None
    run = path if path.is_dir() else path.parent
    if not (run / "config.toml").is_file():
        return None
    from ocgp.experiments.plan.episode import PlanConfig
    from ocgp.experiments.runfiles import config_class_of
    from ocgp.io.config import load_config

    if config_class_of(run) not in (None, "PlanConfig"):
        return None
    try:
        return float(load_config(PlanConfig, run / "config.toml").safe.threshold_deg)
    except ConfigError:
        return None


def _std(own_units: float | None, degrees: float | None, is_angle: bool, default: float
         ) -> float:
    """A prior or noise std: given in the attribute's own units, else in degrees (angles
    only), else ``default``."""
    if own_units is not None:
        return own_units
    if is_angle and degrees is not None:
        return math.radians(degrees)
    return default


def _held(gp: OnlineGP) -> int:
    """Points the GP holds: all it learnt (exact), or its support beyond the budget."""
    return int(getattr(gp, "n_support", gp.n))


def _hyper(gp: OnlineGP, unit_scale: float) -> tuple[str, float, float]:
    """Lengthscale(s) as text, signal and noise std in shown units."""
    import numpy as np

    lengthscale = getattr(gp.kernel, "lengthscale", None)  # a sum or product has several
    ls = ("-" if lengthscale is None
          else ",".join(f"{v:.4g}" for v in np.atleast_1d(lengthscale)))
    return ls, math.sqrt(gp.kernel.variance) * unit_scale, math.sqrt(gp.noise_variance) * unit_scale


def add_parser(sub: argparse._SubParsersAction[Any], fmt: type[argparse.HelpFormatter]) -> None:
    """Add ``fit`` to the sub-command parsers ``sub``."""
    from ocgp.geometry import FEATURE_DIMS
    from ocgp.gp.fit import MAX_FIT_POINTS
    from ocgp.gp.online import MAX_POINTS
    from ocgp.models import DEFAULT_GP
    from ocgp.models.defaults import GP_KINDS
    from ocgp.models.priors import SENSING_RESOLUTION_M
    from ocgp.robotlog import (
        DEFAULT_BOUNDARY_SPACING,
        DEFAULT_INTERACTION_RADIUS,
        DEFAULT_OBJECT_RADIUS,
        MIN_FIT_POINTS,
    )

    signal_deg, noise_deg = (math.degrees(DEFAULT_GP.signal_std),
                             math.degrees(DEFAULT_GP.noise_std))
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
            are normalised with a warning. Tip angles above pi (degrees?) and positions
            beyond 5 m (millimetres?) are an error: --angle-unit deg and --length-unit mm
            convert them, and --angle-unit rad / --length-unit m accept them as they are
            (a warning then). --object-offset says where the object frame (the centre of the
            object's base) sits in each logged object pose; predict and report apply the
            units and offset given here to the logs and poses they are given.

            A simulated run directory (or its data.npz) is read as ocgp export-log writes it.

            --gp-kind sparse makes every GP the bounded one (gp.kind, gp.budget of the
            experiments): exact up to --gp-budget points, then a posterior on at most that
            many support points, so a log of any length fits in bounded memory, at a bounded
            cost per point.
            With --fit-hyperparameters it is fitted on the first points it learns, up to its
            budget (and the fit's own point limit), before they are summarised; then it
            learns the rest.

            examples:
              ocgp fit episode.csv --out model.npz
              ocgp fit episode.npz --out model.npz --fit-hyperparameters \\
                  --full-state fullstate.npz --interaction-radius none
              ocgp fit episode.csv --out model.npz --gp-kind sparse --gp-budget 500"""))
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
                        "previous row's, unless the log says '# pairing: same-row')")
    opt.add_unit_options(p, from_model=False)
    p.add_argument("--stride", type=opt.int_at_least(1), default=1, metavar="N",
                   help=f"use every N-th training pair; each object's exact GP holds at most "
                        f"{MAX_POINTS} points ({MAX_FIT_POINTS} with --fit-hyperparameters), and "
                        "a longer log is refused before it is read, with the N that fits "
                        "(the bounded GP, --gp-kind sparse, takes any length) "
                        "(default: %(default)s)")
    p.add_argument("--gp-kind", choices=list(GP_KINDS), default="exact",
                   help="exact GP, or the bounded one (sparse: at most --gp-budget points "
                        "held, any log length; the experiments' gp.kind) "
                        "(default: %(default)s)")
    p.add_argument("--gp-budget", type=opt.int_range(2, MAX_POINTS), default=None,
                   metavar="N",
                   help="with --gp-kind sparse: points each GP holds exactly, then support "
                        f"points, 2 to {MAX_POINTS} (the experiments' gp.budget) "
                        f"(default: {DEFAULT_GP.budget})")
    p.add_argument("--features", choices=sorted(FEATURE_DIMS), default="xy",
                   help="object-centric feature map of the EE pose (default: %(default)s)")
    p.add_argument("--frame", choices=["rest", "pose"], default="rest",
                   help="object frame: rest (tilt undone about the base pivot) or pose (the "
                        "object's current pose) (default: %(default)s)")
    p.add_argument("--interaction-radius", default=DEFAULT_INTERACTION_RADIUS, metavar="M",
                   type=opt.positive("m", allow_none=True, bounds=opt.INTERACTION_RADIUS_M),
                   help="beyond this distance from an object's axis it is taken as "
                   "unaffected, in m (0.001 to 10), or 'none' (default: %(default)s m)")
    p.add_argument("--boundary-spacing", default=DEFAULT_BOUNDARY_SPACING, metavar="M",
                   type=opt.positive("m", allow_none=True, bounds=opt.BOUNDARY_SPACING_M),
                   help="spacing of known-zero samples on the interaction circle, in m "
                   "(0.0001 to 1), or 'none' (default: %(default)s m)")
    p.add_argument("--object-radius", type=opt.radii, default=None, metavar="R[,R...]",
                   help="base radius of the objects in m (0.001 to 1), one value or one per "
                        "object (default: the log's <name>_radius columns, else "
                        f"{DEFAULT_OBJECT_RADIUS:g} m)")
    p.add_argument("--lengthscale", type=opt.positive("m", bounds=opt.LENGTHSCALE_M),
                   default=DEFAULT_GP.lengthscale, metavar="M",
                   help="RBF lengthscale in m (0.0001 to 10) (default: %(default)s m)")
    p.add_argument("--signal-std-deg", type=opt.positive("deg", bounds=opt.STD_DEG),
                   default=None, metavar="DEG",
                   help=f"prior std of an unseen angle in deg (0.001 to 180) (default: "
                        f"{round(signal_deg, 9)} deg)")
    p.add_argument("--noise-std-deg", type=opt.positive("deg", bounds=opt.STD_DEG),
                   default=None, metavar="DEG",
                   help="observation noise std in deg (0.001 to 180) (default: "
                        f"{round(noise_deg, 9)} deg)")
    p.add_argument("--signal-std", type=opt.positive("", bounds=opt.STD_OWN_UNITS), default=None,
                   metavar="S",
                   help="prior std in the attribute's own units (rad for angles; 1e-9 to 1e9); "
                        "overrides --signal-std-deg (default: "
                        f"{DEFAULT_GP.signal_std:.3g} for attributes that are not angles)")
    p.add_argument("--noise-std", type=opt.positive("", bounds=opt.STD_OWN_UNITS), default=None,
                   metavar="S",
                   help="noise std in the attribute's own units (1e-9 to 1e9); overrides "
                        f"--noise-std-deg (default: {DEFAULT_GP.noise_std:.3g} for attributes "
                        "that are not angles)")
    p.add_argument("--beta", type=opt.bounded(*opt.BETA), default=2.0,
                   help="upper-bound multiplier of the composition mu + beta*sigma (0 to 10) "
                        "(default: %(default)s)")
    p.add_argument("--fit-hyperparameters", action="store_true",
                   help="fit the hyperparameters per object after learning, MAP with --priors "
                        f"(objects with >= {MIN_FIT_POINTS} logged points within the "
                        "interaction radius; a fit at a bound or over-confident where its data "
                        "contradict it prints a warning; default: keep the given ones)")
    p.add_argument("--priors", choices=["physical", "none"], default="physical",
                   help="priors of that fit: physical (a lengthscale below "
                        "--sensing-resolution or a noise below --noise-std-deg needs evidence, "
                        "a signal std far from --signal-std-deg too; docs/gp_fitting.md) or "
                        "none (plain maximum likelihood) (default: %(default)s)")
    p.add_argument("--sensing-resolution", type=opt.positive("m", bounds=(1e-4, 0.1)),
                   default=SENSING_RESOLUTION_M, metavar="M",
                   help="what the object poses resolve, in m (0.0001 to 0.1): 1%% of the "
                        "lengthscale prior lies below it, and none below half of it "
                        "(default: %(default)s m)")
    p.add_argument("--restarts", type=opt.int_range(0, 100), default=0, metavar="N",
                   help="random restarts of that fit, 0 to 100 (default: %(default)s)")
    p.add_argument("--seed", type=opt.int_at_least(0), default=0,
                   help="seed of the restarts' random starts (default: %(default)s)")
    p.add_argument("--full-state", type=Path, default=None, metavar="FS.npz",
                   help="also fit the full-state baseline GP and write it here (default: no)")
    p.add_argument("--full-state-objects", choices=["xy", "xyz", "pose"], default="xy",
                   help="object state in the full-state GP's input (default: %(default)s)")
    p.set_defaults(func=run)
