"""Hypothesis strategies and independent oracles for the object shapes (cylinder, box, L, T,
a turned compound), shared by the shape, symmetry and rest-frame tests."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from ocgp.geometry import Box, Compound, Cylinder, Part

size = st.floats(0.01, 0.2, allow_nan=False)


@st.composite
def cylinders(draw):
    return Cylinder(draw(size), draw(st.floats(0.02, 0.4)))


@st.composite
def boxes(draw, square: bool = False):
    hx = draw(size)
    hy = hx if square else draw(size)
    return Box([hx, hy, draw(size)])


@st.composite
def l_shapes(draw):
    w = draw(st.floats(0.01, 0.1))
    lx = w + draw(st.floats(0.01, 0.2))
    ly = w + draw(st.floats(0.01, 0.2))
    return Compound.l_shape(lx, ly, w, draw(st.floats(0.02, 0.3)))


@st.composite
def t_shapes(draw):
    w = draw(st.floats(0.01, 0.1))
    return Compound.t_shape(w + draw(st.floats(0.01, 0.2)), draw(st.floats(0.01, 0.2)), w,
                            draw(st.floats(0.02, 0.3)))


@st.composite
def turned_compounds(draw):
    """Two boxes of one height joined along an edge, turned together by a random yaw and
    shifted: a union whose edges are not axis-aligned."""
    hx1, hy1, hx2, hy2 = (draw(size) for _ in range(4))
    hz = draw(size)
    yaw = draw(st.floats(-math.pi, math.pi))
    shift = np.array([draw(st.floats(-0.05, 0.05)), draw(st.floats(-0.05, 0.05))])
    slide = draw(st.floats(-0.9, 0.9)) * (hy1 + hy2)  # they share an edge of length > 0
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    first, second = np.zeros(2), np.array([hx1 + hx2, slide])
    return Compound([Part(Box([hx1, hy1, hz]), rot @ first + shift, yaw),
                     Part(Box([hx2, hy2, hz]), rot @ second + shift, yaw)])


def shapes():
    """Any of the shape families."""
    return st.one_of(cylinders(), boxes(), boxes(square=True), l_shapes(), t_shapes(),
                     turned_compounds())


def inside_oracle(shape, points: np.ndarray) -> np.ndarray:
    """Whether ``(m, 2)`` points lie strictly inside the footprint, from the definition (a
    disc, a rectangle, inside some part), not from the shape's own distance."""
    if isinstance(shape, Cylinder):
        return np.hypot(points[:, 0], points[:, 1]) < shape.radius
    parts = [Part(shape)] if isinstance(shape, Box) else list(shape.parts)
    inside = np.zeros(len(points), dtype=bool)
    for part in parts:
        local = part.to_part_frame(points)
        hx, hy, _ = part.box.half_extents
        inside |= (np.abs(local[:, 0]) < hx) & (np.abs(local[:, 1]) < hy)
    return inside


def boundary_samples(shape, spacing: float) -> np.ndarray:
    """``(s, 2)`` points on the footprint's outline, at most ``spacing`` apart (an exact circle
    for a cylinder, the polygon's edges otherwise)."""
    if isinstance(shape, Cylinder):
        n = max(16, int(math.ceil(2.0 * math.pi * shape.radius / spacing)))
        t = np.arange(n) * (2.0 * math.pi / n)
        return shape.radius * np.stack([np.cos(t), np.sin(t)], axis=-1)
    poly = shape.footprint()
    out = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        n = max(2, int(math.ceil(np.hypot(*(b - a)) / spacing)))
        t = np.arange(n)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


def solid_oracle(shape, points: np.ndarray) -> np.ndarray:
    """Whether ``(m, 3)`` points lie strictly inside the solid, from the definition."""
    inside = inside_oracle(shape, points[:, :2]) & (points[:, 2] > 0.0)
    if isinstance(shape, Compound):
        tall = np.zeros(len(points), dtype=bool)
        for part in shape.parts:
            local = part.to_part_frame(points)
            hx, hy, hz = part.box.half_extents
            tall |= ((np.abs(local[:, 0]) < hx) & (np.abs(local[:, 1]) < hy)
                     & (points[:, 2] < 2 * hz))
        return inside & tall
    return inside & (points[:, 2] < shape.height)
