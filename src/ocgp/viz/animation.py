"""Episode animations as GIFs, drawn with matplotlib (no OpenGL needed).

:func:`topview_frames` turns an episode's arrays (end-effector track, object tracks and tip
angles) into top-view frames; :func:`write_animation` writes frames (pixel arrays, or
callables that draw onto a figure) as a GIF. Writing an animation is a nice-to-have for a
run: if it fails, a warning says why and the run goes on.
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure

from ocgp.errors import InvalidInputError, describe
from ocgp.viz.common import TIP_CMAP, Bounds, check_bounds, figure_to_rgb, new_figure, style_xy_axes
from ocgp.viz.map_inputs import PathSnapshot
from ocgp.viz.topview import draw_topview, tip_norm_for, topview_limits

__all__ = ["render_frames", "topview_frames", "write_animation"]

FrameDrawer = Callable[[Figure], Any]


def render_frames(
    drawers: Sequence[FrameDrawer], figsize: tuple[float, float] = (4.0, 4.0), dpi: int = 80
) -> list[np.ndarray]:
    """Render each ``draw(fig)`` callable onto a fresh figure of ``figsize`` inches and
    return the frames as ``(H, W, 3)`` uint8 arrays, all of one size."""
    frames = []
    for draw in drawers:
        fig = Figure(figsize=figsize, dpi=dpi)
        draw(fig)
        frames.append(figure_to_rgb(fig))
    return frames


def _check_frames(frames: Sequence[Any]) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for i, frame in enumerate(frames):
        arr = np.asarray(frame)
        if arr.ndim != 3 or arr.shape[2] not in (3, 4):
            raise InvalidInputError(
                f"frames[{i}] has shape {arr.shape}; expected (H, W, 3) RGB or (H, W, 4) RGBA"
            )
        if arr.dtype != np.uint8:
            if np.issubdtype(arr.dtype, np.floating) and arr.size and arr.max() <= 1.0:
                arr = np.round(arr * 255.0)
            arr = np.clip(arr, 0, 255).astype(np.uint8)
        arr = arr[..., :3]
        if out and arr.shape != out[0].shape:
            raise InvalidInputError(
                f"frames[{i}] has shape {arr.shape}; expected every frame like frames[0] "
                f"{out[0].shape}"
            )
        out.append(np.ascontiguousarray(arr))
    return out


def write_animation(
    frames: Sequence[np.ndarray] | Sequence[FrameDrawer],
    path: str | Path,
    fps: float = 10.0,
    *,
    figsize: tuple[float, float] = (4.0, 4.0),
    dpi: int = 80,
) -> Path | None:
    """Write ``frames`` as a looping GIF at ``fps`` frames per second.

    ``frames`` are ``(H, W, 3)`` uint8 RGB arrays (RGBA and floats in [0, 1] are accepted)
    or callables ``draw(fig)`` rendered with :func:`render_frames`. The file is written
    atomically. Returns the path, or ``None`` with a :class:`RuntimeWarning` naming the
    reason if the GIF could not be written (bad input is still an error).
    """
    if not isinstance(frames, Sequence) or len(frames) == 0:
        raise InvalidInputError(f"frames is {describe(frames)}; expected a non-empty list")
    if not (np.isfinite(fps) and fps > 0):
        raise InvalidInputError(f"fps is {fps!r}; expected a positive number")
    if all(callable(f) for f in frames):
        frames = render_frames(frames, figsize=figsize, dpi=dpi)  # type: ignore[arg-type]
    pixels = _check_frames(frames)
    target = Path(path)
    if target.suffix.lower() != ".gif":
        raise InvalidInputError(f"animation path {str(path)!r} must end in .gif")
    duration_ms = 1000.0 / fps
    try:
        data = _encode_gif(pixels, duration_ms)
        from ocgp.io.atomic import atomic_write_bytes

        return atomic_write_bytes(target, data)
    except Exception as exc:  # encoder missing or failing: the run must go on
        warnings.warn(
            f"could not write animation {target}: {type(exc).__name__}: {exc}; "
            "the run's other files are unaffected",
            RuntimeWarning,
            stacklevel=2,
        )
        return None


def _encode_gif(pixels: list[np.ndarray], duration_ms: float) -> bytes:
    """GIF bytes with one palette for every frame (Pillow, which matplotlib depends on).

    The palette is the median cut of the first, middle and last frames side by side, and
    every frame is mapped onto it without dithering: a figure's flat colours stay flat, and
    it is several times faster than quantising each frame on its own (80 frames of 900 x 600
    on the project's 2-core machine: 1.9 s and 0.3 MB, against 6.1 s and 1.5 MB)."""
    from PIL import Image

    picks = sorted({0, len(pixels) // 2, len(pixels) - 1})
    sample = Image.fromarray(np.concatenate([pixels[i] for i in picks], axis=0))
    palette = sample.quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(p).quantize(palette=palette, dither=Image.Dither.NONE)
              for p in pixels]
    buffer = io.BytesIO()
    images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:],
                   duration=duration_ms, loop=0)
    return buffer.getvalue()


GIF_SIZE = (9.0, 6.0)
"""Default size of the animation's frames in inches; at :data:`GIF_DPI` that is 900 x 600
pixels, so the GIF is readable at its own size (text at :data:`GIF_FONT` points or more)."""
GIF_DPI = 100
GIF_FONT = 11.0
"""Font size (pt) of the animation's titles, axis labels, indices and legend (ticks: 10)."""


def frame_steps(n_rows: int, max_frames: int, peak: int | None = None) -> list[int]:
    """The rows of an ``n_rows`` episode shown as frames: at most ``max_frames`` evenly
    spaced ones with the first and the last (only the last for one frame), and always
    ``peak`` (the step of the largest tip angle), which replaces the nearest inner step (or
    is added when there is none)."""
    if max_frames < 1:
        raise InvalidInputError(f"max_frames is {max_frames}; expected >= 1")
    count = min(n_rows, max_frames)
    steps = ([n_rows - 1] if count == 1 else
             [int(t) for t in np.unique(np.round(np.linspace(0, n_rows - 1, count)))])
    if peak is None or peak in steps:
        return steps
    if not 0 <= peak < n_rows:
        raise InvalidInputError(f"peak step {peak} is outside the episode's 0..{n_rows - 1}")
    inner = steps[1:-1]
    if inner:
        steps.remove(min(inner, key=lambda t: abs(t - peak)))
    return sorted([*steps, peak])


ARM_COLOUR = "0.35"
"""Grey of the arm's chain in the frames."""


def topview_frames(
    ee_xy: Any,
    object_xy: Any,
    object_radius: Any,
    object_tip: Any = None,
    *,
    workspace: Bounds | None = None,
    goal: Bounds | None = None,
    threshold_deg: float | None = None,
    dt: float | None = None,
    max_frames: int = 100,
    figsize: tuple[float, float] = GIF_SIZE,
    dpi: int = GIF_DPI,
    arm_xy: Any = None,
    object_outlines: Any = None,
    object_yaw: Any = None,
) -> list[np.ndarray]:
    """Top-view frames of an episode: the path up to step t, the objects at step t, each
    object coloured by its tip angle and labelled with its index, and a legend.

    Args:
        ee_xy: ``(T, 2)`` end-effector x-y per step in m.
        object_xy: ``(T, N, 2)`` object x-y per step in m.
        object_radius: ``(N,)`` or one number, object radii in m.
        object_tip: ``(T, N)`` tip angles in rad (colours the objects), optional.
        workspace, goal: ``(xmin, xmax, ymin, ymax)`` in m.
        threshold_deg: tip limit; objects beyond it get a red ring.
        dt: seconds per step, for the frame titles (else titles count steps).
        max_frames: at most this many frames, evenly spaced, always including the last step
            and the step of the largest tip angle (see :func:`frame_steps`).
        figsize, dpi: frame size (default 900 x 600 pixels).
        arm_xy: ``(T, L, 2)`` x-y of an arm's link frames per step (base to tool tip), drawn
            as the arm's chain seen from above; None for the floating robot.
        object_outlines: ``N`` object-frame base polygons (``(k, 2)`` m, a shape, or None for
            a cylinder; :func:`ocgp.viz.common.shape_outlines`), drawn turned by
            ``object_yaw``; None (default): every object is a circle of its radius.
        object_yaw: ``(T, N)`` object headings (rad) per step for the outlines (0 if None).
    Returns:
        ``(H, W, 3)`` uint8 frames for :func:`write_animation`.
    """
    ee = np.asarray(ee_xy, dtype=np.float64)
    if ee.ndim != 2 or ee.shape[1] != 2 or ee.shape[0] == 0:
        raise InvalidInputError(f"ee_xy has shape {ee.shape}; expected (T, 2) with T >= 1")
    T = ee.shape[0]
    oxy = np.asarray(object_xy, dtype=np.float64)
    if oxy.ndim == 2 and oxy.shape[1] == 2:
        oxy = np.broadcast_to(oxy, (T, *oxy.shape))  # objects that never move
    if oxy.ndim != 3 or oxy.shape[0] != T or oxy.shape[2] != 2:
        raise InvalidInputError(
            f"object_xy has shape {oxy.shape}; expected ({T}, N, 2) to match ee_xy's {T} steps"
        )
    tips = None
    peak = None
    if object_tip is not None:
        tips = np.asarray(object_tip, dtype=np.float64)
        if tips.shape != oxy.shape[:2]:
            raise InvalidInputError(
                f"object_tip has shape {tips.shape}; expected {oxy.shape[:2]} angles in rad"
            )
        if tips.size and np.isfinite(tips).any():
            peak = int(np.nanargmax(np.nanmax(tips, axis=1, initial=-np.inf)))
    arm = None
    if arm_xy is not None:
        arm = np.asarray(arm_xy, dtype=np.float64)
        if arm.ndim != 3 or arm.shape[0] != T or arm.shape[2] != 2:
            raise InvalidInputError(f"arm_xy has shape {arm.shape}; expected ({T}, L, 2) to "
                                    f"match ee_xy's {T} steps")
    yaw = None
    if object_yaw is not None:
        yaw = np.asarray(object_yaw, dtype=np.float64)
        if yaw.shape != oxy.shape[:2]:
            raise InvalidInputError(
                f"object_yaw has shape {yaw.shape}; expected {oxy.shape[:2]} angles in rad")
    steps = frame_steps(T, max_frames, peak)
    work_b, goal_b = check_bounds(workspace, "workspace"), check_bounds(goal, "goal")

    def objects(t: int) -> Any:
        tip = None if tips is None else tips[t]
        if object_outlines is None:
            return (oxy[t], object_radius, tip)
        return {"xy": oxy[t], "radius": object_radius, "tip": tip,
                "outlines": object_outlines, "yaw": None if yaw is None else yaw[t]}

    snaps = [
        PathSnapshot(
            path=ee[: t + 1],
            objects=objects(t),
            title=_frame_title(t, T, dt, None if tips is None else tips[t], t == peak),
        )
        for t in steps
    ]
    fig, ax = _frame_figure(snaps, oxy[0], object_radius, work_b, goal_b, threshold_deg,
                            tips is not None, figsize, dpi, arm is not None,
                            outlines=object_outlines, start_yaw=None if yaw is None else yaw[0])
    norm = tip_norm_for(snaps, threshold_deg)
    # One figure for all frames, blitted: the static parts (axes, ticks, workspace, goal,
    # starting positions, colour bar, legend) are rendered once; each frame restores that
    # background, draws only the moving parts and the title, and grabs the pixels. Every
    # frame thus has the same size, and a frame costs a fraction of a full draw.
    canvas: Any = fig.canvas  # Agg: copy_from_bbox, restore_region, buffer_rgba
    canvas.draw()  # lays the figure out with a title in place
    fig.set_layout_engine("none")
    ax.set_title("")
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    frames = []
    for t, snap in zip(steps, snaps, strict=True):
        before = set(ax.get_children())
        draw_topview(ax, snap, workspace=None, goal=None, tip_norm=norm,
                     threshold_deg=threshold_deg, font_size=GIF_FONT)
        if arm is not None:
            ax.plot(arm[t, :, 0], arm[t, :, 1], "-o", color=ARM_COLOUR, lw=5, ms=5,
                    alpha=0.55, zorder=7)
        moving = sorted(set(ax.get_children()) - before, key=lambda a: a.get_zorder())
        canvas.restore_region(background)
        for artist in moving:
            ax.draw_artist(artist)
        ax.draw_artist(ax.title)
        frames.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
        for artist in moving:
            artist.remove()
    return frames


def _frame_title(t: int, rows: int, dt: float | None, tips: np.ndarray | None,
                 peak: bool) -> str:
    when = f"t = {t * dt:.2f} s" if dt else f"step {t} of {rows - 1}"
    if tips is None or not tips.size or not np.isfinite(tips).any():
        return when
    worst = int(np.nanargmax(tips))
    text = f"{when}: largest tip {np.degrees(tips[worst]):.1f} deg (bottle {worst})"
    return text + (", the episode's peak" if peak else "")


def _frame_figure(snaps: Sequence[PathSnapshot], start_xy: np.ndarray, radius: Any,
                  workspace: Bounds | None, goal: Bounds | None, threshold_deg: float | None,
                  colour_bar: bool, figsize: tuple[float, float],
                  dpi: int, arm: bool = False, *, outlines: Any = None,
                  start_yaw: Any = None) -> tuple[Figure, Any]:
    """The animation's static figure: axes, workspace, goal, starting positions, the colour
    bar of the tip angle and the legend, all text at :data:`GIF_FONT` points or more."""
    from ocgp.viz.common import ObjectCircles
    from ocgp.viz.topview import topview_legend_handles

    limits = topview_limits(snaps, workspace, goal)
    norm = tip_norm_for(snaps, threshold_deg)
    fig = new_figure(*figsize, dpi=dpi)
    ax = fig.subplots()
    draw_topview(ax, PathSnapshot(path=None, title=snaps[-1].title), workspace=workspace,
                 goal=goal, tip_norm=norm, threshold_deg=None,
                 initial_objects=ObjectCircles.coerce(
                     {"xy": start_xy, "radius": radius, "outlines": outlines, "yaw": start_yaw}),
                 limits=limits,
                 font_size=GIF_FONT)
    style_xy_axes(ax, xlabel=True, ylabel=True)
    ax.tick_params(labelsize=GIF_FONT - 1)
    ax.xaxis.label.set_fontsize(GIF_FONT)
    ax.yaxis.label.set_fontsize(GIF_FONT)
    if colour_bar:
        bar = fig.colorbar(
            ScalarMappable(norm=norm, cmap=colormaps[TIP_CMAP]), ax=ax, shrink=0.8, pad=0.02
        )
        bar.set_label("tip angle [deg] (number: bottle index)", fontsize=GIF_FONT)
        bar.ax.tick_params(labelsize=GIF_FONT - 1)
    handles = topview_legend_handles(goal=goal is not None, threshold_deg=threshold_deg)
    if arm:
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], color=ARM_COLOUR, lw=5, marker="o", alpha=0.55,
                              label="arm (links from above)"))
    fig.legend(handles=handles, loc="outside lower center", ncol=3 if arm else 5,
               fontsize=GIF_FONT, frameon=False)
    return fig, ax
