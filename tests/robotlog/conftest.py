"""Synthetic robot logs shared by the tests of :mod:`ocgp.robotlog`."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from ocgp.geometry import pose_from_xy_yaw
from ocgp.robotlog import RobotLog


def _make_log(T=12, names=("bottle1", "bottle2"), radii=None, attribute="tip_angle", seed=0):
    """``T`` rows: the EE moves along x past up to three objects (random headings) that
    creep along x by 1 mm a row; values are small random angles."""
    rng = np.random.default_rng(seed)
    n = len(names)
    x = np.linspace(-0.1, 0.02, T)
    ee = pose_from_xy_yaw(x, 0.01 * np.sin(x * 30), 0.12)
    centres = np.array([[0.0, 0.0], [0.15, 0.05], [0.3, -0.1]])[:n]
    yaw = rng.uniform(-np.pi, np.pi, n)
    objects = np.stack([pose_from_xy_yaw(centres[:, 0] + 0.001 * k, centres[:, 1], 0.0, yaw)
                        for k in range(T)])
    values = np.abs(rng.normal(0.0, 0.1, (T, n)))
    return RobotLog(np.arange(T) * 0.1 + 3.0, ee, objects, values, list(names),
                    attribute=attribute, object_radii=radii)


def _write_csv(path, header, rows):
    path.write_text("\n".join([",".join(header)] + [",".join(map(str, r)) for r in rows]) + "\n")


def _csv_table(log):
    return log.columns(), log.table().tolist()


@pytest.fixture
def make_log() -> Callable[..., RobotLog]:
    """The synthetic log factory: ``make_log(T=12, names=(...), radii=None, ...)``."""
    return _make_log


@pytest.fixture
def write_csv() -> Callable[..., None]:
    """Write ``header`` and ``rows`` (cells as ``str``) as a CSV file at ``path``."""
    return _write_csv


@pytest.fixture
def csv_table() -> Callable[[RobotLog], tuple[list[str], list[list[float]]]]:
    """A log's CSV header and rows (lists of floats, no radii)."""
    return _csv_table
