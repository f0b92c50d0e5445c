"""``ocgp view RUN``: a planning run's rerun recording, written if missing, then opened.

The recording is ``RUN/episode.rrd`` (:mod:`ocgp.experiments.plan.rerun_export`): the scene in
3-D, the tip angles against the threshold and the planner's modes on the episode's ``step``
timeline. With a display (``DISPLAY`` or ``WAYLAND_DISPLAY`` set) the rerun viewer is
started on it and left running; without one, the command that opens it elsewhere is
printed: ``rerun RUN/episode.rrd``.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import textwrap
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "has_display", "run", "viewer_command"]


def has_display() -> bool:
    """Whether a window can be opened here (an X11 or Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def viewer_command(recording: Path) -> list[str]:
    """The rerun viewer on ``recording``: the ``rerun`` program beside this Python (the one
    ``pip install 'ocgp[rerun]'`` installed), else ``python -m rerun``."""
    beside = Path(sys.executable).with_name("rerun")
    if beside.is_file() and os.access(beside, os.X_OK):
        return [str(beside), str(recording)]
    return [sys.executable, "-m", "rerun", str(recording)]


def run(args: argparse.Namespace) -> int:
    """Write ``RUN/episode.rrd`` unless it is there as the run's own file (a symbolic link is
    replaced, never opened) or with ``--rewrite``, then open it."""
    from ocgp.errors import InvalidInputError
    from ocgp.experiments.plan.rerun_export import RECORDING, write_episode_rrd

    run_dir: Path = args.run
    if not run_dir.is_dir():
        raise InvalidInputError(f"RUN {str(run_dir)!r} is not a directory; ocgp view takes a "
                                "planning run directory (ocgp experiment plan --out DIR)")
    from ocgp.io.embed import is_own_file

    recording = run_dir / RECORDING
    if args.rewrite or not is_own_file(run_dir, RECORDING):  # a link is replaced, not opened
        write_episode_rrd(run_dir)
        print(f"recording: {recording}")
    else:
        print(f"recording: {recording} (already there; --rewrite writes it again)")
    if not has_display():
        print("no display here (DISPLAY and WAYLAND_DISPLAY are unset); open it where there "
              "is one with:")
        print(f"  rerun {shlex.quote(str(recording))}")
        return 0
    import subprocess

    command = viewer_command(recording)
    subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                     stderr=subprocess.DEVNULL, start_new_session=True)
    print(f"opened in the rerun viewer: {shlex.join(command)}")
    return 0


def add_parser(sub: argparse._SubParsersAction[Any], fmt: type[argparse.HelpFormatter]) -> None:
    """Add ``view`` to the sub-command parsers ``sub``."""
    p = sub.add_parser(
        "view", help="open a planning run's rerun recording (episode.rrd) in the viewer",
        formatter_class=fmt,
        description=textwrap.dedent("""\
            Show a planning episode in the rerun viewer: the table, the bottles (coloured
            by tip angle, labelled with their index), the end effector and its path in 3-D,
            the tip angles against the threshold and the planner's mode, all on the
            episode's step timeline. RUN/episode.rrd is written first if it is missing
            (ocgp experiment plan --rerun writes it with the run). Without a display the
            command that opens it is printed instead (rerun RUN/episode.rrd).

            Needs rerun: pip install 'ocgp[rerun]'. For example, after a demo, run
            this with the run directory it printed: ocgp view runs/demo-paper-s0-..."""))
    p.add_argument("run", type=Path, metavar="RUN", help="a planning run directory")
    p.add_argument("--rewrite", action="store_true",
                   help="write RUN/episode.rrd again even if it exists")
    p.set_defaults(func=run)
