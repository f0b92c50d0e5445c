"""The one Workspace type: validation, coercion, containment and clipping."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError
from ocgp.geometry import Workspace

coords = st.floats(-2.0, 2.0, allow_nan=False)


@st.composite
def workspaces(draw: st.DrawFn) -> Workspace:
    x0, y0 = draw(coords), draw(coords)
    w, h = draw(st.floats(0.01, 1.0)), draw(st.floats(0.01, 1.0))
    return Workspace(x0, x0 + w, y0, y0 + h)


@given(ws=workspaces(), pts=st.lists(st.tuples(coords, coords), min_size=1, max_size=20))
def test_clip_lands_inside_and_keeps_inside_points(ws, pts):
    xy = np.array(pts)
    clipped = ws.clip(xy)
    assert ws.contains(clipped, tol=1e-12).all()
    inside = ws.contains(xy)
    np.testing.assert_array_equal(clipped[inside], xy[inside])


@given(ws=workspaces())
def test_corners_centre_size_and_round_trip(ws):
    assert ws.contains(ws.low) and ws.contains(ws.high) and ws.contains(ws.centre)
    assert ws.size == pytest.approx((ws.x_max - ws.x_min, ws.y_max - ws.y_min))
    assert Workspace.coerce(ws.as_tuple()) == ws and Workspace.coerce(ws) is ws


def test_tolerance_grows_the_rectangle():
    ws = Workspace(0.0, 1.0, 0.0, 1.0)
    assert not ws.contains([1.05, 0.5]) and ws.contains([1.05, 0.5], tol=0.1)


@pytest.mark.parametrize(("args", "fragment"), [
    ((1.0, 0.0, 0.0, 1.0), "x_min < x_max"),
    ((0.0, 1.0, 2.0, 1.0), "y_min < y_max"),
    ((0.0, float("inf"), 0.0, 1.0), "Workspace.x_max must be finite"),
    ((0.0, 1.0, True, 1.0), "Workspace.y_min must be a number"),
])
def test_bad_rectangles_are_one_line_errors(args, fragment):
    with pytest.raises(InvalidInputError, match=fragment) as info:
        Workspace(*args)
    assert len(str(info.value).splitlines()) == 1


def test_coerce_names_the_argument_and_the_shape():
    with pytest.raises(InvalidInputError, match=r"table must be .* got shape \(3,\)"):
        Workspace.coerce([0.0, 1.0, 0.0], name="table")
    with pytest.raises(InvalidInputError, match="table must be a Workspace"):
        Workspace.coerce("wide", name="table")
