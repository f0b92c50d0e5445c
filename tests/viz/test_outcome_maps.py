"""Object-frame outcome maps: a displacement drawn in mm over an object-frame grid with the
shape's true outline, mean and std rows per model, colours saturating at a given range."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box
from ocgp.viz.maps import plot_outcome_maps

BOX = Box((0.04, 0.03, 0.08))


def moment(title: str, peak: float = 0.008) -> dict:
    axis = np.linspace(-0.14, 0.14, 15)
    X, Y = np.meshgrid(axis, axis)
    slide = peak * np.exp(-((X + 0.05) ** 2 + Y**2) / 0.001)
    return {"X": X, "Y": Y, "title": title, "path": np.array([[-0.12, 0.0], [-0.05, 0.0]]),
            "objects": {"xy": np.zeros((1, 2)), "radius": [BOX.circumradius],
                        "outlines": [BOX], "yaw": np.zeros(1)},
            "predictions": {"object-centric": (slide, np.full(X.shape, 0.002)),
                            "full-state": (0.5 * slide, np.full(X.shape, 0.01))}}


def test_maps_in_mm_with_the_outline_and_object_frame_axes():
    first = moment("probe")
    fig = plot_outcome_maps([first, moment("after relocation")],
                            models=["object-centric", "full-state"], mean_range=(0.0, 5.0))
    maps = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(maps) == 8  # 2 models x (mean, std) x 2 moments
    labels = " ".join(ax.get_ylabel() for ax in fig.axes)
    assert "mean slide [mm]" in labels and "std slide [mm]" in labels
    assert "object y [m]" in labels
    mesh = maps[0].collections[0]
    assert mesh.norm.vmax == pytest.approx(5.0)  # saturates at the range given
    peak = first["predictions"]["object-centric"][0].max()
    assert np.nanmax(mesh.get_array()) == pytest.approx(1000 * peak)  # m drawn in mm
    polygons = [p for p in maps[0].patches if p.__class__.__name__ == "Polygon"]
    assert polygons  # the box outline, not a circle
    corners = max((p.get_xy() for p in polygons), key=lambda c: float(np.ptp(c[:, 0])))
    assert corners[:, 0].max() == pytest.approx(0.04) and corners[:, 1].max() == pytest.approx(0.03)


def test_a_bad_moment_is_one_line():
    bad = moment("x")
    bad["predictions"]["object-centric"] = (np.zeros(3), np.zeros(3))
    with pytest.raises(InvalidInputError) as info:
        plot_outcome_maps([bad], models=["object-centric"])
    assert "\n" not in str(info.value)
