"""Objects other than cylinders drawn as their outlines, turned by their yaw (top views, the
episode figure, the animation); cylinders stay circles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.colors import Normalize
from matplotlib.patches import Circle, Polygon

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box, Compound, Cylinder
from ocgp.viz.animation import topview_frames
from ocgp.viz.common import ObjectCircles, draw_objects, new_figure, shape_outlines
from ocgp.viz.episode import EpisodeTrace, plot_episode_paths
from ocgp.viz.map_inputs import PathSnapshot
from ocgp.viz.topview import draw_topview, topview_limits

BOX = Box([0.05, 0.02, 0.1])
LSHAPE = Compound.l_shape(0.12, 0.1, 0.04, 0.1)
XY = np.array([[0.1, -0.05], [-0.1, 0.08], [0.0, 0.0]])
YAW = np.array([0.4, -1.1, 0.7])


def _world(shape, xy, yaw, scale=1.0) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return scale * shape.footprint() @ np.array([[c, -s], [s, c]]).T + xy


def _objects(tip=None) -> ObjectCircles:
    shapes = [BOX, LSHAPE, Cylinder(0.04, 0.2)]
    return ObjectCircles.coerce({"xy": XY, "radius": [s.circumradius for s in shapes],
                                 "tip": tip, "outlines": shape_outlines(shapes), "yaw": YAW})


def _polygons(ax) -> list[np.ndarray]:
    return [p.get_xy()[:-1] for p in ax.patches if isinstance(p, Polygon)]


def test_a_box_and_an_l_are_drawn_as_their_turned_outlines_and_a_cylinder_as_a_circle() -> None:
    fig = new_figure(4, 4)
    ax = fig.subplots()
    draw_objects(ax, _objects())
    polys = _polygons(ax)
    assert len(polys) == 2
    np.testing.assert_allclose(polys[0], _world(BOX, XY[0], YAW[0]), atol=1e-12)
    np.testing.assert_allclose(polys[1], _world(LSHAPE, XY[1], YAW[1]), atol=1e-12)
    [circle] = [p for p in ax.patches if isinstance(p, Circle)]
    assert circle.center == (0.0, 0.0) and circle.radius == pytest.approx(0.04)
    fig.canvas.draw()  # and it renders


def test_the_top_view_draws_start_outlines_and_the_threshold_ring_turned_too() -> None:
    fig = new_figure(4, 4)
    ax = fig.subplots()
    objects = _objects(tip=np.radians([20.0, 1.0, 1.0]))
    draw_topview(ax, PathSnapshot(path=np.array([[-0.2, 0.0], [-0.1, 0.0]]), objects=objects),
                 workspace=(-0.3, 0.3, -0.2, 0.2), goal=None, tip_norm=Normalize(0, 30),
                 threshold_deg=10.0, initial_objects=objects)
    polys = _polygons(ax)
    # start (dotted), the object itself, and the ring of the box past 10 degrees
    box_polys = [p for p in polys if len(p) == 4]
    assert len(box_polys) == 3
    np.testing.assert_allclose(box_polys[-1], _world(BOX, XY[0], YAW[0], 1.15), atol=1e-12)
    limits = topview_limits([PathSnapshot(path=None, objects=objects)], None, None, margin=0.0)
    extent = float(np.max(np.hypot(*LSHAPE.footprint().T)))
    assert limits[0] == pytest.approx(XY[1, 0] - extent, abs=0.05)


def test_the_episode_figure_turns_outlines_by_each_poses_yaw() -> None:
    yaw = 0.6
    pose = [0.05, 0.0, 0.0, 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]
    trace = EpisodeTrace(ee=np.array([[-0.2, 0.0], [-0.1, 0.0]]),
                         poses=np.array([[pose], [pose]]), tips_true=np.zeros((2, 1)),
                         mode=np.array(["start", "explore"]), radii=np.array([BOX.circumradius]),
                         kinds=["box"], workspace=(-0.3, 0.3, -0.2, 0.2),
                         goal=(0.2, 0.3, -0.2, 0.2), threshold_deg=10.0,
                         outlines=shape_outlines([BOX]))
    fig = plot_episode_paths(trace, 1)
    polys = [p for ax in fig.axes for p in _polygons(ax)]
    assert polys
    for poly in polys:
        np.testing.assert_allclose(poly, _world(BOX, [0.05, 0.0], yaw), atol=1e-12)


def test_the_animation_draws_outlines() -> None:
    frames = topview_frames(np.array([[-0.2, 0.0], [-0.1, 0.0]]), XY[None].repeat(2, 0),
                            [s.circumradius for s in (BOX, LSHAPE, BOX)],
                            object_outlines=[BOX, LSHAPE, None],
                            object_yaw=np.stack([YAW, YAW]), max_frames=2,
                            figsize=(4.0, 3.0), dpi=50)
    circles = topview_frames(np.array([[-0.2, 0.0], [-0.1, 0.0]]), XY[None].repeat(2, 0),
                             [s.circumradius for s in (BOX, LSHAPE, BOX)], max_frames=2,
                             figsize=(4.0, 3.0), dpi=50)
    assert len(frames) == 2 and frames[0].shape == circles[0].shape
    assert not np.array_equal(frames[-1], circles[-1])  # polygons, not circles


def test_bad_outlines_are_one_line_errors() -> None:
    with pytest.raises(InvalidInputError, match=r"objects outlines\[1\] is"):
        ObjectCircles.coerce({"xy": XY[:2], "radius": 0.04, "outlines": [None, [[0, 0]]]})
    with pytest.raises(InvalidInputError, match="objects outlines is .*expected 2 entries"):
        ObjectCircles.coerce({"xy": XY[:2], "radius": 0.04, "outlines": [None]})
    with pytest.raises(InvalidInputError, match="objects yaw is"):
        ObjectCircles.coerce({"xy": XY[:2], "radius": 0.04, "outlines": [None, None],
                              "yaw": [0.0]})
