"""The planner's moves: straight segments from the end effector, each checked before it is taken.

A move's candidates are spread along a polyline (``advance``), around a ring (``escape``) or
back along the recent path (``retreat``); all their segments are sampled at
``segment_spacing`` and checked in one model query. The candidate geometry and the choice
among checked candidates are plain functions of arrays.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ocgp.geometry import Workspace
from ocgp.planning.base import FloatArray
from ocgp.planning.config import SafePlannerConfig
from ocgp.planning.constraint import Constraint, tip_constraint
from ocgp.planning.grid import sample_segments, segment_max

__all__ = [
    "MOVE_EPS",
    "MeanStd",
    "advance",
    "choose_retreat",
    "choose_step",
    "escape",
    "polyline_candidates",
    "retreat",
    "retreat_candidates",
    "ring",
    "walk_back",
]

MOVE_EPS = 1e-4
"""Metres; a target closer than this to the current position is "no move"."""

MeanStd = Callable[[FloatArray], tuple[FloatArray, FloatArray]]
"""``xy (m, 2) -> (mean (m,), std (m,))`` of the model at the objects' current poses, in the
constraint's unit (radians for the tip angle)."""


def _limit(cfg: SafePlannerConfig, limit: Constraint | None) -> Constraint:
    """The constraint checked: ``limit``, or the tip angle of ``cfg``."""
    return tip_constraint(cfg) if limit is None else limit


def ring(center: FloatArray, radius: float, count: int = 16) -> FloatArray:
    """``(count, 2)`` points at ``radius`` around ``center``, evenly spaced from angle 0."""
    angles = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    points: FloatArray = center + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return points


def polyline_candidates(
    poly: FloatArray, reach: float, cfg: SafePlannerConfig
) -> FloatArray | None:
    """``(k, 2)`` candidate targets along the polyline ``poly (p, 2)`` up to ``reach`` (m) from
    its start: evenly spread (at least ``max(segment_spacing, step_size / 10)`` apart), at its
    vertices, and at ``probe_step``. ``None`` if the polyline has no length."""
    seg = np.diff(poly, axis=0)
    lengths = np.linalg.norm(seg, axis=-1)
    keep = lengths > 1e-12
    if not keep.any():
        return None
    starts, seg, lengths = poly[:-1][keep], seg[keep], lengths[keep]
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    s_max = min(reach, float(cum[-1]))
    count = max(1, math.ceil(s_max / max(cfg.segment_spacing, cfg.step_size / 10)))
    s = np.concatenate([s_max * np.arange(1, count + 1) / count, cum[1:][cum[1:] < s_max]])
    s = np.unique(np.append(s, min(cfg.probe_step, s_max)))
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(lengths) - 1)
    frac = np.clip((s - cum[i]) / lengths[i], 0.0, 1.0)
    cand: FloatArray = starts[i] + frac[:, None] * seg[i]
    return cand


def choose_step(
    ee: FloatArray,
    cand: FloatArray,
    seg_upper: FloatArray,
    seg_std: FloatArray,
    cfg: SafePlannerConfig,
    limit: Constraint | None = None,
) -> int | None:
    """Index of the last candidate (the farthest along) whose segment from ``ee`` is safe
    (``seg_upper < bound``) and, beyond ``probe_step``, known
    (``beta * seg_std < known_sigma_fraction * bound``); ``None`` if none qualifies.

    ``seg_upper`` and ``seg_std`` ``(k,)`` are the largest values sampled on each segment;
    ``limit`` the constraint (None: the tip angle of ``cfg``).
    """
    lim = _limit(cfg, limit)
    known = lim.beta * seg_std < cfg.known_sigma_fraction * lim.bound
    length = np.linalg.norm(cand - ee, axis=-1)
    ok = np.flatnonzero((seg_upper < lim.bound) & (known | (length <= cfg.probe_step + 1e-12)))
    return None if ok.size == 0 else int(ok[-1])


def advance(
    field: MeanStd,
    ee: FloatArray,
    poly: FloatArray,
    cfg: SafePlannerConfig,
    workspace: Workspace,
    cautious: bool,
    limit: Constraint | None = None,
) -> tuple[FloatArray | None, float]:
    """The farthest point along ``poly`` within ``step_size`` whose segment from ``ee`` is safe.

    ``cautious`` (something is being pushed) limits the move to ``probe_step``. Returns
    ``(target, its segment's max upper bound)``, or ``(None, least max-upper)`` if no
    candidate qualifies (``(None, nan)`` if ``poly`` has no length).
    """
    lim = _limit(cfg, limit)
    cand = polyline_candidates(poly, cfg.probe_step if cautious else cfg.step_size, cfg)
    if cand is None:
        return None, float("nan")
    cand = workspace.clip(cand)
    pts, off = sample_segments(ee, cand, cfg.segment_spacing)
    mean, std = field(pts)
    seg_u = segment_max(mean + lim.beta * std, off)
    j = choose_step(ee, cand, seg_u, segment_max(std, off), cfg, lim)
    if j is None:
        return None, float(seg_u.min())
    return cand[j], float(seg_u[j])


def escape(
    upper: Callable[[FloatArray], FloatArray],
    ee: FloatArray,
    cfg: SafePlannerConfig,
    workspace: Workspace,
    limit: Constraint | None = None,
) -> tuple[FloatArray | None, float]:
    """The ``probe_step`` move (16 directions) of least max upper bound, if it is safe
    (below ``limit``'s bound; None: ``cfg``'s tip threshold); else ``(None, that bound)``."""
    cands = workspace.clip(ring(ee, cfg.probe_step))
    cands = cands[np.linalg.norm(cands - ee, axis=-1) > MOVE_EPS]
    pts, off = sample_segments(ee, cands, cfg.segment_spacing)
    seg_u = segment_max(upper(pts), off)
    j = int(np.argmin(seg_u))
    if seg_u[j] >= _limit(cfg, limit).bound:
        return None, float(seg_u[j])
    return cands[j], float(seg_u[j])


def walk_back(hist: Sequence[FloatArray], distance: float) -> tuple[FloatArray | None, int]:
    """The point ``distance`` back along the history polyline and how many points to keep.

    ``hist[-1]`` is the current position. Returns ``(None, len)`` without history.
    """
    if len(hist) < 2:
        return None, len(hist)
    remaining = distance
    i = len(hist) - 1
    while i > 0:
        a, b = hist[i], hist[i - 1]
        d = float(np.linalg.norm(b - a))
        if d >= remaining:
            return a + (b - a) * (remaining / d), i
        remaining -= d
        i -= 1
    return hist[0].copy(), 1


def retreat_candidates(
    ee: FloatArray, back: FloatArray | None, distance: float, workspace: Workspace
) -> tuple[FloatArray, bool]:
    """``(k, 2)`` retreat targets that move the end effector: the point ``back`` along the path
    first (if given and not ``ee`` itself), then 16 directions at ``distance``; and whether the
    first is ``back``."""
    around = workspace.clip(ring(ee, distance))
    cands = around if back is None else np.vstack([back[None], around])
    moved = np.linalg.norm(cands - ee, axis=-1) > MOVE_EPS
    return cands[moved], back is not None and bool(moved[0])


def choose_retreat(seg_upper: FloatArray, back_first: bool, threshold: float) -> int | None:
    """The way back if its segment is safe, else the candidate of least max upper bound if
    that one is safe; ``None`` if no candidate's segment passes the check."""
    if back_first and seg_upper[0] < threshold:
        return 0
    j = int(np.argmin(seg_upper))
    return j if seg_upper[j] < threshold else None


def retreat(
    upper: Callable[[FloatArray], FloatArray],
    ee: FloatArray,
    hist: Sequence[FloatArray],
    cfg: SafePlannerConfig,
    workspace: Workspace,
    limit: Constraint | None = None,
) -> tuple[FloatArray, float, int | None]:
    """Back along the recent path ``hist`` by ``retreat_distance`` if that segment passes the
    check, else the checked-safe direction of least upper bound; if no segment passes, still
    the way back; without one, the least unsafe direction, but only ``probe_step`` far.

    Why the way back when nothing passes: the model then certifies no move at all (typically
    a bottle it pushed has moved and the full-state inputs changed), so the choice is between
    the path the end effector has just travelled, where the observed tilts stayed below the
    retreat level and which leads away from whatever it was pushing, and a full step into
    space that nothing vouches for. Taking the latter let the end effector walk into the
    pushed bottle and tip it past the threshold (crowded seed 6, random seed 12). Without a
    path, an unchecked move is as long as any other move into unknown space (``probe_step``).

    Returns ``(target, its segment's max upper bound, history points to keep)``; the last is
    ``None`` unless the target is the way back. ``(ee, nan, None)`` if nothing moves.
    ``limit``: the constraint checked (None: the tip angle of ``cfg``).
    """
    distance = cfg.retreat_distance if cfg.retreat_distance is not None else cfg.step_size
    back, keep = walk_back(hist, distance)
    cands, back_first = retreat_candidates(ee, back, distance, workspace)
    if len(cands) == 0:
        return ee, float("nan"), None
    pts, off = sample_segments(ee, cands, cfg.segment_spacing)
    seg_u = segment_max(upper(pts), off)
    j = choose_retreat(seg_u, back_first, _limit(cfg, limit).bound)
    if j is None and back_first:
        j = 0  # nothing passes the check: the travelled path, not a step into the unknown
    if j is not None:
        return cands[j], float(seg_u[j]), keep if back_first and j == 0 else None
    short = min(distance, cfg.probe_step)
    cands, _ = retreat_candidates(ee, None, short, workspace)
    if len(cands) == 0:
        return ee, float("nan"), None
    pts, off = sample_segments(ee, cands, cfg.segment_spacing)
    seg_u = segment_max(upper(pts), off)
    j = int(np.argmin(seg_u))
    return cands[j], float(seg_u[j]), None
