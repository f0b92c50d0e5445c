"""``ocgp fit | predict | report | export-log | import-bag``: the method on your own robot's
logs.

* ``ocgp fit LOG --out MODEL.npz`` learns one object-centric GP per object of a log
  (:mod:`ocgp.robotlog`; optionally the full-state baseline too) and saves it (``.npz``, no
  pickle): :mod:`ocgp.cli.fit`.
* ``ocgp predict MODEL --robot x,y,z --objects "x,y,z,qx,qy,qz,qw;..."`` prints the
  composite mean and sigma (degrees for angles) and which object it comes from:
  :mod:`ocgp.cli.predict`.
* ``ocgp report MODEL`` draws the worst-case mean and std maps around the objects and writes
  a small HTML report (:mod:`ocgp.experiments.model_report`); ``ocgp report RUN`` rewrites a
  run directory's report: :mod:`ocgp.cli.report`.

* ``ocgp export-log RUN --out episode.csv`` writes a simulated run directory as a robot log:
  :mod:`ocgp.cli.export_log`.
* ``ocgp import-bag BAG --ee-topic T --object-topics T1,T2 --angle-topic T3 --out
  episode.csv`` writes a ROS 1 / ROS 2 / MCAP bag as a robot log: :mod:`ocgp.cli.import_bag`.

Their shared option types and helpers are in :mod:`ocgp.cli.data_options`. Bad input (an
unknown option or choice, a value of the wrong type or out of range, a missing or malformed
file) prints one line naming it and exits with status 2; output files are written atomically
and never overwritten without ``--overwrite``.
"""

from __future__ import annotations

import argparse
from typing import Any

from ocgp.cli import export_log, fit, import_bag, predict, report
from ocgp.cli.parser import OneLineParser

__all__ = ["register"]


def register(sub: argparse._SubParsersAction[Any],
             formatter_class: type[argparse.HelpFormatter]) -> None:
    """Add ``fit``, ``predict``, ``report``, ``export-log`` and ``import-bag`` to the ``ocgp``
    sub-command parsers ``sub``."""
    for add in (fit.add_parser, predict.add_parser, report.add_parser, export_log.add_parser,
                import_bag.add_parser):
        before = set(sub.choices)
        add(sub, formatter_class)
        for name in set(sub.choices) - before:
            parser = sub.choices[name]
            if not isinstance(parser, OneLineParser):  # ``sub`` of a plain ArgumentParser
                parser.__class__ = OneLineParser
