"""The part of a workspace the Panda's tool tip can reach at push height, found by IK checks.

:func:`reach_grid` solves :class:`~ocgp.sim.arm_ik.ArmIK` at the nodes of a grid over the
workspace (spacing :data:`GRID_SPACING`), row by row in a snake order so each solve starts from
its neighbour's solution (as the arm moves in small steps); a node is reachable when the IK puts
the tip within tolerance with the rod pointing down and no joint against its limit.
:func:`reach_rectangle` is the largest axis-aligned rectangle of reachable nodes that contains
the start, as a :class:`~ocgp.geometry.Workspace`.

Results are cached in the process per geometry (workspace, start, push height, rod radius), so
building many environments on one scene costs one grid (about a second for a 0.6 m x 0.4 m
workspace); an environment computes it only when ``robot_workspace`` is first read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from ocgp.geometry import Workspace
from ocgp.sim.arm_ik import ArmIK
from ocgp.sim.panda import HOME_Q, mount_pose

__all__ = ["GRID_SPACING", "Reach", "reach_grid", "reach_rectangle"]

GRID_SPACING = 0.025
"""Spacing (m) of the IK check grid (at most; the workspace is divided evenly)."""


@dataclass(frozen=True)
class Reach:
    """IK checks over a workspace grid.

    Attributes:
        xs: ``(nx,)`` grid x coordinates (m); ``ys``: ``(ny,)`` grid y coordinates (m).
        reachable: ``(ny, nx)`` bool, node reachable.
        error_m: ``(ny, nx)`` IK tip error (m) at each node.
        rectangle: the largest rectangle of reachable nodes containing the start (``None`` if
            the start itself is out of reach).
    """

    xs: NDArray[np.float64]
    ys: NDArray[np.float64]
    reachable: NDArray[np.bool_]
    error_m: NDArray[np.float64]
    rectangle: Workspace | None

    @property
    def note(self) -> str:
        """One sentence for reports: what the arm reaches of the workspace."""
        share = 100.0 * float(self.reachable.mean())
        if self.rectangle is None:
            return (
                f"Panda arm: the start is out of reach; {share:.0f}% of the workspace grid is "
                "reachable at push height."
            )
        r = self.rectangle
        return (
            f"Panda arm reaches {share:.0f}% of the workspace grid ({GRID_SPACING * 100:.1f} cm "
            f"IK checks at push height); largest reachable rectangle x in [{r.x_min:.3f}, "
            f"{r.x_max:.3f}] m, y in [{r.y_min:.3f}, {r.y_max:.3f}] m."
        )


def _axis(low: float, high: float) -> NDArray[np.float64]:
    n = max(2, math.ceil((high - low) / GRID_SPACING) + 1)
    return np.linspace(low, high, n)


def _largest_rectangle(ok: NDArray[np.bool_], row: int, col: int) -> tuple[int, int, int, int]:
    """``(r0, r1, c0, c1)`` (inclusive) of the largest all-True block of ``ok`` holding
    ``(row, col)``; by area, then by the index order (deterministic)."""
    ny, nx = ok.shape
    csum = np.zeros((ny + 1, nx + 1), dtype=np.int64)
    csum[1:, 1:] = np.cumsum(np.cumsum(ok, axis=0), axis=1)
    best = (0, (row, row, col, col))
    for r0 in range(row + 1):
        for r1 in range(row, ny):
            h = r1 - r0 + 1
            # Column sums of the block rows r0..r1: full columns are those with sum == h.
            full = (csum[r1 + 1, 1:] - csum[r0, 1:] - csum[r1 + 1, :-1] + csum[r0, :-1]) == h
            if not full[col]:
                continue
            c0 = col
            while c0 > 0 and full[c0 - 1]:
                c0 -= 1
            c1 = col
            while c1 < nx - 1 and full[c1 + 1]:
                c1 += 1
            area = h * (c1 - c0 + 1)
            if area > best[0]:
                best = (area, (r0, r1, c0, c1))
    return best[1]


@lru_cache(maxsize=16)
def _reach(
    workspace: tuple[float, float, float, float],
    start: tuple[float, float],
    height: float,
    tool_radius: float,
) -> Reach:
    ik = ArmIK(mount_pose(start), tool_radius)
    xs, ys = _axis(workspace[0], workspace[1]), _axis(workspace[2], workspace[3])
    ok = np.zeros((ys.size, xs.size), dtype=bool)
    err = np.zeros((ys.size, xs.size))
    q_row = ik.solve(HOME_Q, np.array([xs[0], ys[0], height])).q
    for r, y in enumerate(ys):
        q = q_row
        cols = range(xs.size) if r % 2 == 0 else range(xs.size - 1, -1, -1)
        for c in cols:
            result = ik.solve(q, np.array([xs[c], y, height]))
            ok[r, c], err[r, c] = result.reachable, result.error_m
            if result.reachable:
                q = result.q
        q_row = q
    row = int(np.argmin(np.abs(ys - start[1])))
    col = int(np.argmin(np.abs(xs - start[0])))
    rectangle = None
    if ok[row, col]:
        r0, r1, c0, c1 = _largest_rectangle(ok, row, col)
        rectangle = Workspace(float(xs[c0]), float(xs[c1]), float(ys[r0]), float(ys[r1]))
    return Reach(xs, ys, ok, err, rectangle)


def reach_grid(
    workspace: Workspace, start: NDArray[np.float64], height: float, tool_radius: float
) -> Reach:
    """IK checks over ``workspace`` for an arm mounted behind ``start`` (cached per geometry)."""
    return _reach(
        workspace.as_tuple(), (float(start[0]), float(start[1])), float(height), float(tool_radius)
    )


def reach_rectangle(
    workspace: Workspace, start: NDArray[np.float64], height: float, tool_radius: float
) -> Workspace | None:
    """The largest reachable rectangle of ``workspace`` containing ``start`` (see module)."""
    return reach_grid(workspace, start, height, tool_radius).rectangle
