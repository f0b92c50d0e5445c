"""``ocgp export-log RUN --out episode.csv``: a simulated run directory as a robot log (CSV, or
NPZ when ``--out`` ends in ``.npz``), the format ``ocgp fit`` reads
(:func:`ocgp.robotlog.export.log_from_run`)."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path
from typing import Any

from ocgp.cli import data_options as opt
from ocgp.errors import InvalidInputError

__all__ = ["add_parser", "run"]


def run(args: argparse.Namespace) -> int:
    """Convert and write (the ``export-log`` sub-command)."""
    from ocgp.robotlog import write_log
    from ocgp.robotlog.export import log_from_run

    out: Path = args.out
    if out.suffix.lower() not in (".csv", ".npz"):
        raise InvalidInputError(f"--out {out}: unknown format {out.suffix or '(no suffix)'!r}; "
                                "expected .csv or .npz")
    opt.check_out(out, args.overwrite, "--out")
    log = log_from_run(args.run, ee_height=args.ee_height, values=args.values)
    write_log(log, out)
    print(f"log {out}: {log.n_rows} rows, {log.n_objects} object(s) "
          f"({', '.join(log.object_names)}), attribute {log.attribute} [rad], "
          f"{log.pairing} pairing, from {log.source}")
    if log.object_radii is None:
        print("note: the run records no object radii; ocgp fit uses 0.04 m unless you pass "
              "--object-radius")
    print(f"next: ocgp fit {out} --out model.npz")
    return 0


def add_parser(sub: argparse._SubParsersAction[Any], fmt: type[argparse.HelpFormatter]) -> None:
    """Add ``export-log`` to the sub-command parsers ``sub``."""
    from ocgp.robotlog.export import SIM_EE_HEIGHT

    p = sub.add_parser(
        "export-log", help="turn a simulated run directory into a robot log (CSV or NPZ)",
        formatter_class=fmt,
        description=textwrap.dedent("""\
            Write the steps a simulated run recorded (data.npz, or steps.jsonl of a run that
            was cut short) as a robot log in the format of docs/robot_logs.md, so that the
            commands fit, predict and report work on it as on your own robot's log.

            A planning episode (ocgp experiment plan) gives one snapshot row per decision,
            paired as its model learnt: row k's end effector and tip angles with row k-1's
            object poses. An open-loop run (ocgp experiment single | multi) holds the poses
            from before each step in the same row; its log says so (# pairing: same-row)
            and ocgp fit follows it. t is the step index (the runs keep no clock).

            examples:
              ocgp export-log runs/plan-paper-safe-oc-s0 --out episode.csv
              ocgp export-log runs/plan-paper-safe-oc-s0/data.npz --out true.npz --values true"""))
    p.add_argument("run", type=Path, metavar="RUN",
                   help="a run directory, or its data.npz or steps.jsonl")
    p.add_argument("--out", type=Path, required=True, metavar="LOG",
                   help="log file to write, .csv or .npz (required)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --out file (default: refuse)")
    p.add_argument("--values", choices=["observed", "true"], default="observed",
                   help="tip angles to write: observed (noisy, what the run's model learnt) or "
                        "true (the simulator's) (default: %(default)s)")
    p.add_argument("--ee-height", type=opt.positive("m", bounds=(1e-3, 10.0)),
                   default=SIM_EE_HEIGHT, metavar="M",
                   help="end-effector height in m of a planning run, which records only x-y "
                        "(default: the simulator's %(default)s m)")
    p.set_defaults(func=run)
