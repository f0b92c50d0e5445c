"""The part of a workspace the Panda's tool tip can reach at push height, found by IK checks.

:func:`reach_grid` solves :class:`~ocgp.sim.arm_ik.ArmIK` at the nodes of a grid over the
workspace (spacing :data:`GRID_SPACING`), row by row in a snake order so each solve starts from
its neighbour's solution (as the arm moves in small steps); a node is reachable when the IK puts
the tip within tolerance with the rod pointing down and no joint against its limit.
:func:`reach_rectangle` is the largest axis-aligned rectangle of reachable nodes that contains
the start, as a :class:`~ocgp.geometry.Workspace`; given a goal line ``x = goal_x``, the largest
one that also reaches it (some y width is given up for the far reach), so that the planner's
workspace meets the goal whenever any reachable rectangle does.

Results are cached in the process per geometry (workspace, start, push height, rod radius, goal), so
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
        rectangle: the largest rectangle of reachable nodes containing the start and, when a
            goal is given, reaching it (else the largest containing the start; ``None`` if the
            start itself is out of reach).
        goal_x: the goal line the rectangle was asked to reach (``None``: none asked).
    """

    xs: NDArray[np.float64]
    ys: NDArray[np.float64]
    reachable: NDArray[np.bool_]
    error_m: NDArray[np.float64]
    rectangle: Workspace | None
    goal_x: float | None = None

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
        if self.goal_x is not None and r.x_max < self.goal_x:
            return (
                f"Panda arm reaches {share:.0f}% of the workspace grid, but no reachable "
                f"rectangle around the start reaches the goal at x = {self.goal_x:.3f} m "
                f"(largest: x in [{r.x_min:.3f}, {r.x_max:.3f}] m, y in [{r.y_min:.3f}, "
                f"{r.y_max:.3f}] m)."
            )
        return (
            f"Panda arm reaches {share:.0f}% of the workspace grid ({GRID_SPACING * 100:.1f} cm "
            f"IK checks at push height); largest reachable rectangle x in [{r.x_min:.3f}, "
            f"{r.x_max:.3f}] m, y in [{r.y_min:.3f}, {r.y_max:.3f}] m."
        )


def _even(low: float, high: float) -> NDArray[np.float64]:
    n = max(2, math.ceil((high - low) / GRID_SPACING) + 1)
    return np.linspace(low, high, n)


def _axis(low: float, high: float, start: float) -> NDArray[np.float64]:
    """Nodes from ``low`` to ``high`` at most :data:`GRID_SPACING` apart, one of them at
    ``start``: the workspace divided evenly if that puts a node there, else each side of the
    start divided evenly. (Otherwise the rectangle's near edge is the node behind the start,
    up to a spacing closer to the arm's base, where the reach's near limit may exclude it.)"""
    even = _even(low, high)
    if np.abs(even - start).min() <= 1e-9 or not low < start < high:
        return even
    return np.concatenate([_even(low, start)[:-1], _even(start, high)])


def _largest_rectangle(
    ok: NDArray[np.bool_], row: int, col: int, min_c1: int | None = None
) -> tuple[int, int, int, int]:
    """``(r0, r1, c0, c1)`` (inclusive) of the largest all-True block of ``ok`` holding
    ``(row, col)`` (and, given ``min_c1``, reaching column ``min_c1``: ``c1 >= min_c1``); by
    area, then by the index order (deterministic). ``(row, row, col, col)`` if none reaches
    ``min_c1``."""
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
            if min_c1 is not None and c1 < min_c1:
                continue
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
    goal_x: float | None,
) -> Reach:
    ik = ArmIK(mount_pose(start), tool_radius)
    xs = _axis(workspace[0], workspace[1], start[0])
    ys = _even(workspace[2], workspace[3])  # across the arm's heading: no near limit there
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
        block = _largest_rectangle(ok, row, col)
        if goal_x is not None and xs[block[3]] < goal_x - 1e-9:
            # The goal's first node at or beyond goal_x (the last node if none is).
            beyond = np.flatnonzero(xs >= goal_x - 1e-9)
            goal_col = int(beyond[0]) if beyond.size else xs.size - 1
            reaching = _largest_rectangle(ok, row, col, goal_col)
            if reaching[3] >= goal_col:
                block = reaching
        r0, r1, c0, c1 = block
        rectangle = Workspace(float(xs[c0]), float(xs[c1]), float(ys[r0]), float(ys[r1]))
    return Reach(xs, ys, ok, err, rectangle, goal_x)


def reach_grid(
    workspace: Workspace,
    start: NDArray[np.float64],
    height: float,
    tool_radius: float,
    goal_x: float | None = None,
) -> Reach:
    """IK checks over ``workspace`` for an arm mounted behind ``start`` (cached per geometry);
    the rectangle reaches ``x = goal_x`` if any reachable one does (see the module)."""
    return _reach(
        workspace.as_tuple(), (float(start[0]), float(start[1])), float(height),
        float(tool_radius), None if goal_x is None else float(goal_x),
    )


def reach_rectangle(
    workspace: Workspace,
    start: NDArray[np.float64],
    height: float,
    tool_radius: float,
    goal_x: float | None = None,
) -> Workspace | None:
    """The largest reachable rectangle of ``workspace`` containing ``start`` (and reaching
    ``goal_x`` if given and possible; see the module)."""
    return reach_grid(workspace, start, height, tool_radius, goal_x).rectangle
