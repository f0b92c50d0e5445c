"""Figures, animations and the HTML report on small synthetic data."""

from __future__ import annotations

import base64
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from ocgp.errors import InvalidInputError
from ocgp.viz import (
    MapMoment,
    ObjectCircles,
    PathSnapshot,
    format_value,
    grid_xy,
    plot_paths_over_time,
    plot_tip_maps,
    plot_worst_case_maps,
    render_frames,
    topview_frames,
    write_animation,
    write_report,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
GIF_MAGIC = (b"GIF87a", b"GIF89a")
WORKSPACE = (0.0, 1.0, -0.4, 0.4)
GOAL = (0.85, 1.0, -0.4, 0.4)


@pytest.fixture
def grid() -> tuple[np.ndarray, np.ndarray]:
    return np.meshgrid(np.linspace(0.0, 1.0, 12), np.linspace(-0.4, 0.4, 10))


def bump(X: np.ndarray, Y: np.ndarray, cx: float, cy: float, amp_deg: float) -> np.ndarray:
    return np.radians(amp_deg) * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / (2 * 0.08**2))


def moments(grid: tuple[np.ndarray, np.ndarray], k: int = 2) -> list[MapMoment]:
    X, Y = grid
    out = []
    for i in range(k):
        path = np.stack([np.linspace(0.1, 0.3 + 0.1 * i, 5), np.zeros(5)], axis=1)
        mean = bump(X, Y, 0.5 + 0.05 * i, 0.1, 30.0)
        std = np.full_like(X, np.radians(5.0))
        out.append(
            MapMoment(
                X,
                Y,
                {"object-centric": (mean, std), "full state": (mean * 0.5, std * 2)},
                objects=(np.array([[0.5 + 0.05 * i, 0.1]]), 0.04, np.radians([3.0 * i])),
                path=path,
                title=f"t = {60 * i} steps",
            )
        )
    return out


@pytest.fixture(autouse=True)
def _no_pyplot_figures_leak():
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    yield
    assert set(plt.get_fignums()) == before, "figures leaked into pyplot"


def is_png(path: Path) -> bool:
    return path.stat().st_size > 1000 and path.read_bytes()[:8] == PNG_MAGIC


def test_backend_needs_no_display() -> None:
    # figures are drawn on Agg canvases; nothing here opens a window
    fig = plot_tip_maps(moments(np.meshgrid(np.linspace(0, 1, 4), np.linspace(0, 1, 3)), 1))
    assert type(fig.canvas).__name__ == "FigureCanvasAgg"


def test_plot_tip_maps_png(tmp_path: Path, grid) -> None:
    out = tmp_path / "maps.png"
    fig = plot_tip_maps(moments(grid), threshold_deg=20.0, title="demo", out=out)
    assert isinstance(fig, Figure)
    assert is_png(out)
    # 2 models x (mean, std) rows, 2 columns, plus one colour bar per row
    assert len(fig.axes) == 2 * 2 * 2 + 4
    titles = [ax.get_title() for ax in fig.axes]
    assert "t = 0 steps" in titles and "t = 60 steps" in titles
    labels = " ".join(ax.get_ylabel() for ax in fig.axes)
    assert "mean tip angle [deg]" in labels and "std tip angle [deg]" in labels
    assert "object-centric: mean" in labels and "full state: std" in labels


def test_plot_tip_maps_shared_scales_and_model_order(grid) -> None:
    fig = plot_tip_maps(moments(grid), models=["full state"])
    meshes = [
        c
        for ax in fig.axes
        for c in ax.collections
        if hasattr(c, "get_clim")
        and c.get_array() is not None
        and c.get_array().ndim >= 1
        and c.get_array().size == grid[0].size
    ]
    clims = {tuple(np.round(m.get_clim(), 9)) for m in meshes}
    assert len(meshes) == 4 and len(clims) == 2  # one shared scale per quantity


def test_plot_tip_maps_accepts_dicts_and_checks_shapes(grid) -> None:
    X, Y = grid
    moment = {
        "X": X,
        "Y": Y,
        "predictions": {"m": (np.zeros_like(X), np.ones_like(X) * 0.01)},
        "path": [[0.1, 0.0], [0.2, 0.0]],
    }
    assert isinstance(plot_tip_maps([moment]), Figure)
    bad = dict(moment, predictions={"m": (np.zeros((3, 3)), np.zeros_like(X))})
    with pytest.raises(InvalidInputError, match=r"mean has shape \(3, 3\)"):
        plot_tip_maps([bad])
    with pytest.raises(InvalidInputError, match="no model 'other'"):
        plot_tip_maps([moment], models=["other"])
    with pytest.raises(InvalidInputError, match="non-empty"):
        plot_tip_maps([])


def test_plot_worst_case_maps_png(tmp_path: Path, grid) -> None:
    X, Y = grid
    mean = bump(X, Y, 0.5, 0.1, 30.0)
    std = np.radians(4.0) * np.ones_like(X)
    out = tmp_path / "worst.png"
    fig = plot_worst_case_maps(
        (X, Y),
        mean,
        std,
        {"xy": [[0.5, 0.1]], "radius": 0.04},
        [[0.1, 0.0], [0.3, 0.05]],
        threshold_deg=15.0,
        goal=GOAL,
        workspace=WORKSPACE,
        beta=2.0,
        out=out,
    )
    assert is_png(out)
    # the safe-set boundary (mean + beta std = threshold) is crossed, so a contour is drawn
    from matplotlib.contour import ContourSet

    contours = [c for ax in fig.axes for c in ax.collections if isinstance(c, ContourSet)]
    assert contours
    legend_text = " ".join(t.get_text() for leg in fig.legends for t in leg.get_texts())
    assert "mean + 2 std = 15 deg" in legend_text
    with pytest.raises(InvalidInputError, match="goal"):
        plot_worst_case_maps((X, Y), mean, std, None, None, 15.0, goal=(1, 0, 0, 1))


def test_plot_paths_over_time_png(tmp_path: Path) -> None:
    path = np.stack([np.linspace(0.1, 0.8, 10), np.zeros(10)], axis=1)
    snaps = [
        PathSnapshot(
            path=path[: i + 1],
            objects=ObjectCircles(
                np.array([[0.5, 0.1], [0.6, -0.1]]),
                np.array([0.04, 0.05]),
                np.radians([2.0 * i, 25.0 if i > 5 else 0.0]),
            ),
            title=f"t = {i} steps",
        )
        for i in (0, 4, 9)
    ]
    out = tmp_path / "paths.png"
    fig = plot_paths_over_time(snaps, workspace=WORKSPACE, goal=GOAL, threshold_deg=20.0, out=out)
    assert is_png(out)
    assert [ax.get_title() for ax in fig.axes[:3]] == ["t = 0 steps", "t = 4 steps", "t = 9 steps"]
    assert any("tip angle [deg]" in ax.get_ylabel() for ax in fig.axes)


def test_object_circles_coerce_errors() -> None:
    assert len(ObjectCircles.coerce(None)) == 0
    assert ObjectCircles.coerce(([[0, 0], [1, 1]], 0.1)).radius.tolist() == [0.1, 0.1]
    with pytest.raises(InvalidInputError, match="radius"):
        ObjectCircles.coerce(([[0, 0]], -1.0))
    with pytest.raises(InvalidInputError, match=r"tip has shape \(2,\)"):
        ObjectCircles.coerce(([[0, 0]], 0.1, [0.0, 0.1]))


def test_write_animation_from_arrays_and_drawers(tmp_path: Path) -> None:
    frames = [np.full((20, 30, 3), v, dtype=np.uint8) for v in (0, 120, 255)]
    out = write_animation(frames, tmp_path / "a.gif", fps=5)
    assert out is not None and out.read_bytes()[:6] in GIF_MAGIC

    def drawer(i: int):
        def draw(fig: Figure) -> None:
            ax = fig.subplots()
            ax.plot([0, i], [0, i])
            ax.set_title(f"frame {i}")

        return draw

    rendered = render_frames([drawer(i) for i in range(3)], figsize=(2, 2), dpi=40)
    assert rendered[0].shape == (80, 80, 3) and rendered[0].dtype == np.uint8
    out = write_animation([drawer(i) for i in range(3)], tmp_path / "b.gif", figsize=(2, 2), dpi=40)
    assert out is not None and out.stat().st_size > 100
    import imageio.v3 as iio

    assert iio.improps(out).n_images == 3


def test_write_animation_checks_input_and_fails_soft(tmp_path: Path, monkeypatch) -> None:
    with pytest.raises(InvalidInputError, match="expected every frame"):
        write_animation([np.zeros((4, 4, 3)), np.zeros((5, 4, 3))], tmp_path / "x.gif")
    with pytest.raises(InvalidInputError, match=r"\.gif"):
        write_animation([np.zeros((4, 4, 3))], tmp_path / "x.mp4")
    import ocgp.viz.animation as animation

    def broken(*args, **kwargs):
        raise OSError("encoder exploded")

    monkeypatch.setattr(animation, "_encode_gif", broken)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert write_animation([np.zeros((4, 4, 3), np.uint8)], tmp_path / "x.gif") is None
    assert any("encoder exploded" in str(w.message) for w in caught)
    assert not (tmp_path / "x.gif").exists()


def test_topview_frames_to_gif(tmp_path: Path) -> None:
    T = 6
    ee = np.stack([np.linspace(0.1, 0.9, T), np.zeros(T)], axis=1)
    obj = np.tile(np.array([[0.5, 0.1], [0.6, -0.1]]), (T, 1, 1))
    tips = np.radians(np.stack([np.linspace(0, 30, T), np.zeros(T)], axis=1))
    frames = topview_frames(
        ee,
        obj,
        [0.04, 0.05],
        tips,
        workspace=WORKSPACE,
        goal=GOAL,
        threshold_deg=20.0,
        dt=0.1,
        max_frames=4,
        figsize=(3, 3),
        dpi=50,
    )
    assert len(frames) == 4 and all(f.shape == (150, 150, 3) for f in frames)
    assert frames[0].dtype == np.uint8 and not np.array_equal(frames[0], frames[-1])
    out = write_animation(frames, tmp_path / "episode.gif", fps=4)
    assert out is not None and out.read_bytes()[:6] in GIF_MAGIC
    with pytest.raises(InvalidInputError, match="object_xy"):
        topview_frames(ee, obj[:3], 0.04)


# -- report -----------------------------------------------------------------------------------


def make_images(tmp_path: Path) -> None:
    fig = Figure(figsize=(1, 1))
    fig.subplots().plot([0, 1])
    fig.savefig(tmp_path / "fig.png")
    write_animation(
        [np.zeros((8, 8, 3), np.uint8), np.full((8, 8, 3), 200, np.uint8)], tmp_path / "anim.gif"
    )


def test_report_embeds_images_and_shows_metrics(tmp_path: Path) -> None:
    make_images(tmp_path)
    metrics = {
        "success": True,
        "max_tip_deg": 12.3456789,
        "missing": float("nan"),
        "models": {"object-centric": {"rmse_deg": 1.25}, "full state": {"rmse_deg": 7.5}},
        "timing": {"total_s": 3.5, "per_step": {"mean_ms": 0.00042}},
    }
    out = write_report(
        tmp_path,
        "Planning run",
        "seed = 3\n",
        metrics,
        [
            ("Maps", "fig.png", "Brighter means a larger predicted tip angle."),
            ("Episode", ["fig.png", "anim.gif"], "The path grows frame by frame."),
        ],
        seed=3,
        run_time_s=75.0,
    )
    text = out.read_text(encoding="utf-8")
    assert out.name == "report.html" and text.startswith("<!DOCTYPE html>")
    for expected in (
        "12.35",
        "n/a",
        "1.25",
        "7.5",
        "object-centric",
        "rmse_deg",
        "per_step.mean_ms",
        "4.200e-04",
        "seed = 3",
        "1 min 15 s",
        "Brighter means a larger predicted tip angle.",
        "The path grows frame by frame.",
    ):
        assert expected in text, expected
    assert text.count("data:image/png;base64,") == 2
    assert text.count("data:image/gif;base64,") == 1
    # embedded bytes are the files' bytes: the page needs nothing but itself
    png = re.search(r"data:image/png;base64,([A-Za-z0-9+/=]+)", text).group(1)
    assert base64.b64decode(png) == (tmp_path / "fig.png").read_bytes()
    assert 'src="fig.png"' not in text and "http" not in text.split("<body>")[1]


def test_report_escapes_html(tmp_path: Path) -> None:
    evil = "<script>alert('x')</script>"
    out = write_report(
        tmp_path,
        f"title {evil}",
        f'name = "{evil}"',
        {evil: evil},
        [(evil, None, evil)],
        info={"note": evil},
    )
    text = out.read_text(encoding="utf-8")
    assert "<script>" not in text
    assert "&lt;script&gt;" in text


def test_report_missing_image_is_noted_not_fatal(tmp_path: Path) -> None:
    out = write_report(tmp_path, "t", "", {}, [("Gone", "nope.png", "caption")])
    text = out.read_text(encoding="utf-8")
    assert "nope.png is missing" in text and "No metrics were recorded." in text
    with pytest.raises(InvalidInputError, match="sections"):
        write_report(tmp_path, "t", "", {}, [("only heading",)])


def test_format_value() -> None:
    assert format_value(0.123456) == "0.1235"
    assert format_value(1e-7) == "1.000e-07"
    assert format_value(float("nan")) == "n/a" and format_value(None) == "n/a"
    assert format_value(np.float64(2.5)) == "2.5"
    assert format_value(123456) == "123,456"
    assert format_value([1, 2.5]) == "[1, 2.5]"
    assert format_value(list(range(10))) == "[0, 1, 2, ...] (10 values)"
    assert format_value(True) == "yes"


def test_grid_xy() -> None:
    X, Y, points = grid_xy((0.0, 1.0, -0.25, 0.25), 11)
    assert X.shape == Y.shape == (6, 11) and points.shape == (66, 2)
    np.testing.assert_allclose(points[:, 0].reshape(X.shape), X)
    np.testing.assert_allclose(points[:, 1].reshape(X.shape), Y)
    assert (X.min(), X.max(), Y.min(), Y.max()) == (0.0, 1.0, -0.25, 0.25)
    assert grid_xy((0, 1, 0, 1), (3, 4))[0].shape == (4, 3)
    with pytest.raises(InvalidInputError, match="bounds"):
        grid_xy((1, 0, 0, 1))


def test_the_end_effector_marker_is_whole_at_a_maps_edge() -> None:
    """Issue 21, item 12: the end effector parked in a workspace corner was cut in half."""
    from ocgp.viz.common import draw_path, new_figure

    ax = new_figure(3, 3).add_subplot()
    draw_path(ax, np.zeros((0, 2)), np.array([-0.35, -0.25]))
    (marker,) = ax.get_lines()
    assert marker.get_clip_on() is False
