"""An episode as a rerun recording (``episode.rrd``), from plain arrays.

The recording holds, on the timeline ``step`` (row ``t`` of the episode is step ``t``):

* ``world``: the scene in 3-D, z up, the table top at z = 0: ``world/table`` (a box),
  ``world/workspace`` (its outline), ``world/goal`` (a flat green box), ``world/bottles``
  (one cylinder per bottle at its pose, coloured by its true tip angle with the top views'
  colour scale, labelled with its index), ``world/shapes`` when some objects are not
  cylinders (:attr:`SceneSolids.shapes`: one box per box object or compound part, as
  ``Boxes3D`` with half sizes, centres and quaternions, coloured and labelled as the bottles;
  ``world/bottles`` then holds the cylinders among the objects), ``world/ee`` (the end effector),
  ``world/ee_path`` (its path so far) and, when the run recorded an arm,
  ``world/arm/links`` and ``world/arm/chain`` (link origins and the chain through them);
* ``tips``: ``tips/true/<i>`` per bottle and ``tips/threshold``, in degrees, and
  ``tips/observed/<i>`` when the noisy observations are given;
* ``planner/mode``: a text entry at each change of the planner's mode;
* ``maps/mean`` and ``maps/std``: the final worst-case maps as images, when given.

A default layout (3-D view, tip-angle plot, maps, mode log) is saved with the recording, so
``rerun episode.rrd`` opens on it. rerun is an optional dependency (``pip install
'ocgp[rerun]'``), imported only when a recording is written.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import Normalize

from ocgp.errors import InvalidInputError, OcgpError, describe
from ocgp.geometry import Box, Compound, Cylinder, Shape
from ocgp.geometry.quaternions import quat_multiply, rotate
from ocgp.viz.common import GOAL_COLOR, MEAN_CMAP, STD_CMAP, TIP_CMAP, Bounds
from ocgp.viz.episode import EpisodeTrace

__all__ = [
    "RERUN_MISSING",
    "SceneSolids",
    "import_rerun",
    "log_episode",
    "plot_recording_3d",
    "read_recording",
    "tip_colors",
]

RERUN_MISSING = "rerun is not installed; install it with: pip install 'ocgp[rerun]'"
TABLE_RGB = (204, 178, 140)
EE_RGB = (230, 40, 40)
ARM_RGB = (90, 90, 110)


@dataclass(frozen=True)
class SceneSolids:
    """What the 3-D scene needs beyond an :class:`EpisodeTrace`.

    Attributes:
        heights: ``(N,)`` bottle heights (m); a bottle's pose is its base frame, so its
            cylinder's centre is ``height / 2`` up its own axis.
        ee_height: the end effector's fixed height above the table top (m).
        ee_radius: the end effector's radius (m).
        table: the table top ``(x_min, x_max, y_min, y_max)`` (m); default: the workspace
            with a 0.1 m margin.
        shapes: ``N`` object shapes in their object frames (:mod:`ocgp.geometry.shapes`),
            None (or a :class:`~ocgp.geometry.Cylinder`) for a cylinder of the trace's radius
            and ``heights``; None (default): every object is such a cylinder.
    """

    heights: np.ndarray
    ee_height: float = 0.12
    ee_radius: float = 0.012
    table: Bounds | None = None
    shapes: Sequence[Shape | None] | None = None


def _boxes(shape: Box | Compound) -> list[tuple[tuple[float, float, float], np.ndarray, float]]:
    """The boxes of a shape in its object frame: ``(half sizes, centre (3,), yaw about z)``."""
    if isinstance(shape, Box):
        return [(shape.half_extents, np.array([0.0, 0.0, shape.half_extents[2]]), 0.0)]
    return [(p.box.half_extents, np.array([*p.offset, p.box.half_extents[2]]), p.yaw)
            for p in shape.parts]


def _box_shapes(shapes: Sequence[Shape | None] | None, n: int) -> list[Box | Compound | None]:
    """Per object: its box or compound, or None for a cylinder; checked against ``n``."""
    if shapes is None:
        return [None] * n
    if isinstance(shapes, str | bytes) or not isinstance(shapes, Sequence) or len(shapes) != n:
        raise InvalidInputError(f"shapes is {describe(shapes)}; expected {n} entries, each a "
                                "shape or None (a cylinder)")
    out: list[Box | Compound | None] = []
    for k, shape in enumerate(shapes):
        if shape is not None and not isinstance(shape, Cylinder | Box | Compound):
            raise InvalidInputError(f"shapes[{k}] is {describe(shape)}; expected a Cylinder, "
                                    "Box, Compound or None")
        out.append(shape if isinstance(shape, Box | Compound) else None)
    return out


def import_rerun() -> Any:
    """The ``rerun`` module, or an :class:`OcgpError` saying how to install it."""
    try:
        import rerun
    except ImportError:
        raise OcgpError(RERUN_MISSING) from None
    return rerun


def tip_colors(tips: np.ndarray, threshold_deg: float) -> np.ndarray:
    """``(..., 3)`` uint8 colours of tip angles ``tips`` (rad) on the top views' scale: green
    upright to red at ``threshold_deg`` (:data:`ocgp.viz.common.TIP_CMAP`)."""
    norm = Normalize(0.0, max(float(threshold_deg), 1e-9))
    rgba = colormaps[TIP_CMAP](norm(np.degrees(np.asarray(tips, dtype=np.float64))))
    return np.asarray(np.round(255 * rgba[..., :3]), dtype=np.uint8)


def _rotate_z(quat_xyzw: np.ndarray, length: np.ndarray) -> np.ndarray:
    """``(N, 3)``: each body's own z axis (quaternions ``(N, 4)`` scalar-last) times
    ``length (N,)``."""
    x, y, z, w = (quat_xyzw[:, k] for k in range(4))
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    axis = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)
    return axis * length[:, None]


def _check(trace: EpisodeTrace, solids: SceneSolids, tips_obs: Any,
           arm_links: Any) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    n = len(trace.radii)
    _box_shapes(solids.shapes, n)
    heights = np.asarray(solids.heights, dtype=np.float64).ravel()
    if heights.shape != (n,) or not np.all(np.isfinite(heights)) or np.any(heights <= 0):
        raise InvalidInputError(f"heights has shape {heights.shape}; expected ({n},) "
                                "positive bottle heights in m")
    obs = None
    if tips_obs is not None:
        obs = np.asarray(tips_obs, dtype=np.float64)
        if obs.shape != trace.tips_true.shape:
            raise InvalidInputError(f"tips_obs has shape {obs.shape}; expected "
                                    f"{trace.tips_true.shape} like tips_true")
    arm = None
    if arm_links is not None:
        arm = np.asarray(arm_links, dtype=np.float64)
        if arm.ndim != 3 or arm.shape[0] != len(trace.ee) or arm.shape[2] not in (3, 7):
            raise InvalidInputError(f"arm_link_poses has shape {arm.shape}; expected "
                                    f"({len(trace.ee)}, L, 7) link poses or (.., L, 3) "
                                    "link positions")
    return heights, obs, arm


def _log_static_scene(rec: Any, rr: Any, trace: EpisodeTrace, solids: SceneSolids) -> None:
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    x0, x1, y0, y1 = solids.table or (trace.workspace[0] - 0.1, trace.workspace[1] + 0.1,
                                      trace.workspace[2] - 0.1, trace.workspace[3] + 0.1)
    rec.log("world/table", rr.Boxes3D(centers=[[(x0 + x1) / 2, (y0 + y1) / 2, -0.02]],
                                      half_sizes=[[(x1 - x0) / 2, (y1 - y0) / 2, 0.02]],
                                      colors=[TABLE_RGB], fill_mode="solid"), static=True)
    w0, w1, v0, v1 = trace.workspace
    rec.log("world/workspace", rr.LineStrips3D(
        [[[w0, v0, 1e-3], [w1, v0, 1e-3], [w1, v1, 1e-3], [w0, v1, 1e-3], [w0, v0, 1e-3]]],
        colors=[(80, 80, 80)], radii=[0.002]), static=True)
    g0, g1, h0, h1 = trace.goal
    from matplotlib.colors import to_rgb

    green = tuple(int(255 * c) for c in to_rgb(GOAL_COLOR))
    rec.log("world/goal", rr.Boxes3D(centers=[[(g0 + g1) / 2, (h0 + h1) / 2, 1e-3]],
                                     half_sizes=[[(g1 - g0) / 2, (h1 - h0) / 2, 1e-3]],
                                     colors=[(*green, 110)], fill_mode="solid",
                                     labels=["goal"]), static=True)


def _log_tips(rec: Any, rr: Any, trace: EpisodeTrace, obs: np.ndarray | None) -> None:
    """Tip angles (deg) per bottle and the threshold, column-wise on ``step``."""
    steps = rr.TimeColumn("step", sequence=np.arange(len(trace.ee)))
    palette = colormaps["tab10"]
    for i, name in enumerate(trace.kinds):
        rgb = [int(255 * c) for c in palette(i % 10)[:3]]
        for kind, values in (("true", trace.tips_true), ("observed", obs)):
            if values is None:
                continue
            path = f"tips/{kind}/{i}"
            rec.log(path, rr.SeriesLines(colors=[rgb], names=[f"{i}: {name} ({kind})"],
                                         widths=[2.0 if kind == "true" else 1.0]),
                    static=True)
            rec.send_columns(path, indexes=[steps],
                             columns=rr.Scalars.columns(scalars=np.degrees(values[:, i])))
    rec.log("tips/threshold", rr.SeriesLines(colors=[(220, 30, 30)], names=["threshold"],
                                             widths=[1.5]), static=True)
    rec.send_columns("tips/threshold", indexes=[steps], columns=rr.Scalars.columns(
        scalars=np.full(len(trace.ee), float(trace.threshold_deg))))


def _map_image(values: np.ndarray, cmap: str) -> np.ndarray:
    """A map (rad, ``(H, W)`` with row 0 at the lowest y) as an RGB image, y up."""
    deg = np.degrees(np.asarray(values, dtype=np.float64))
    finite = deg[np.isfinite(deg)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    rgba = colormaps[cmap](Normalize(lo, max(hi, lo + 1e-9))(deg))
    rgba[~np.isfinite(deg)] = (1.0, 1.0, 1.0, 1.0)
    return np.asarray(np.round(255 * rgba[::-1, :, :3]), dtype=np.uint8)


def _blueprint(rr: Any, has_maps: bool) -> Any:
    import rerun.blueprint as rrb

    side: list[Any] = [rrb.TimeSeriesView(origin="tips", name="tip angles [deg]")]
    if has_maps:
        side.append(rrb.Horizontal(rrb.Spatial2DView(origin="maps/mean", name="mean [deg]"),
                                   rrb.Spatial2DView(origin="maps/std", name="std [deg]")))
    side.append(rrb.TextLogView(origin="planner", name="planner mode"))
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial3DView(origin="world", name="scene"),
                                        rrb.Vertical(*side), column_shares=[3, 2]),
                         collapse_panels=True)


def _log_all(rec: Any, rr: Any, trace: EpisodeTrace, solids: SceneSolids,
             heights: np.ndarray, obs: np.ndarray | None, arm: np.ndarray | None,
             maps: Sequence[np.ndarray] | None, name: str) -> None:
    """Everything of the recording but its file: scene, series, maps, then step by step."""
    rec.send_recording_name(name)
    _log_static_scene(rec, rr, trace, solids)
    _log_tips(rec, rr, trace, obs)
    if maps is not None:
        X, Y, mean, std = (np.asarray(m, dtype=np.float64) for m in maps)
        if not (X.shape == Y.shape == mean.shape == std.shape) or X.ndim != 2:
            raise InvalidInputError(f"maps have shapes {[a.shape for a in (X, Y, mean, std)]};"
                                    " expected four equal (H, W) arrays")
        rec.log("maps/mean", rr.Image(_map_image(mean, MEAN_CMAP)), static=True)
        rec.log("maps/std", rr.Image(_map_image(std, STD_CMAP)), static=True)
    colors = tip_colors(trace.tips_true, trace.threshold_deg)
    labels = [str(i) for i in range(len(trace.radii))]
    shaped = _box_shapes(solids.shapes, len(trace.radii))
    cyl = np.array([i for i, s in enumerate(shaped) if s is None], dtype=np.intp)
    parts = [(i, *box) for i, s in enumerate(shaped) if s is not None for box in _boxes(s)]
    z = solids.ee_height
    last_mode = None
    for t in range(len(trace.ee)):
        rec.set_time("step", sequence=t)
        pose = np.asarray(trace.poses[t], dtype=np.float64)
        if not parts:  # every object a cylinder: the recording as it always was
            centres = pose[:, :3] + _rotate_z(pose[:, 3:7], heights / 2)
            rec.log("world/bottles", rr.Cylinders3D(
                lengths=heights, radii=trace.radii, centers=centres, quaternions=pose[:, 3:7],
                colors=colors[t], labels=labels, show_labels=True, fill_mode="solid"))
        else:
            _log_shaped(rec, rr, pose, colors[t], trace.radii, heights, cyl, parts)
        ee = [float(trace.ee[t, 0]), float(trace.ee[t, 1]), z]
        rec.log("world/ee", rr.Points3D([ee], radii=[solids.ee_radius], colors=[EE_RGB]))
        rec.log("world/ee_path", rr.LineStrips3D(
            [np.column_stack([trace.ee[: t + 1], np.full(t + 1, z)])],
            colors=[(31, 119, 180)], radii=[0.003]))
        if arm is not None:
            links = arm[t, :, :3]
            rec.log("world/arm/links", rr.Points3D(links, radii=[0.015], colors=[ARM_RGB]))
            rec.log("world/arm/chain", rr.LineStrips3D([links], radii=[0.01],
                                                       colors=[ARM_RGB]))
        mode = str(trace.mode[t])
        if mode != last_mode:
            rec.log("planner/mode", rr.TextLog(f"step {t}: {mode}"))
            last_mode = mode


def _log_shaped(rec: Any, rr: Any, pose: np.ndarray, colors: np.ndarray, radii: np.ndarray,
                heights: np.ndarray, cyl: np.ndarray,
                parts: list[tuple[int, tuple[float, float, float], np.ndarray, float]]) -> None:
    """One step of a scene with shapes: its cylinders as ``world/bottles`` and every box of
    the other objects as ``world/shapes`` (each labelled with its object's index)."""
    if len(cyl):
        centres = pose[cyl, :3] + _rotate_z(pose[cyl, 3:7], heights[cyl] / 2)
        rec.log("world/bottles", rr.Cylinders3D(
            lengths=heights[cyl], radii=np.asarray(radii)[cyl], centers=centres,
            quaternions=pose[cyl, 3:7], colors=colors[cyl], labels=[str(i) for i in cyl],
            show_labels=True, fill_mode="solid"))
    owner = np.array([i for i, *_ in parts], dtype=np.intp)
    local = np.array([c for _, _, c, _ in parts])
    half_yaw = 0.5 * np.array([a for *_, a in parts])
    turn = np.stack([np.zeros_like(half_yaw), np.zeros_like(half_yaw), np.sin(half_yaw),
                     np.cos(half_yaw)], axis=1)
    q = pose[owner, 3:7] / np.linalg.norm(pose[owner, 3:7], axis=1, keepdims=True)
    rec.log("world/shapes", rr.Boxes3D(
        half_sizes=[h for _, h, _, _ in parts], centers=pose[owner, :3] + rotate(q, local),
        quaternions=quat_multiply(q, turn), colors=colors[owner],
        labels=[str(i) for i in owner], show_labels=True, fill_mode="solid"))


def log_episode(trace: EpisodeTrace, path: str | Path, solids: SceneSolids, *,
                tips_obs: Any = None, maps: Sequence[np.ndarray] | None = None,
                arm_links: Any = None, name: str = "ocgp episode") -> Path:
    """Write the episode ``trace`` as the rerun recording ``path`` (``.rrd``) and return it.

    Args:
        trace: the episode's records.
        solids: bottle heights, end-effector size and the objects' shapes
            (:class:`SceneSolids`).
        tips_obs: ``(T+1, N)`` observed (noisy) tip angles (rad), optional.
        maps: ``(X, Y, mean, std)`` final worst-case maps (rad, ``(H, W)`` each), optional.
        arm_links: ``(T+1, L, 7)`` poses (or ``(T+1, L, 3)`` positions) of the arm's links,
            optional.
        name: the recording's name in the viewer.
    """
    target = Path(path)
    if target.suffix != ".rrd":
        raise InvalidInputError(f"recording path {str(path)!r} must end in .rrd")
    heights, obs, arm = _check(trace, solids, tips_obs, arm_links)
    rr = import_rerun()
    rec = rr.RecordingStream("ocgp", recording_id=f"{name}:{target.resolve()}")
    # written beside the target and renamed when complete; the name is that of an atomic
    # write's temporary file, which --overwrite knows as the run's own
    partial = target.with_name(f".{target.name}.rerun.tmp")
    try:
        rec.save(partial, default_blueprint=_blueprint(rr, maps is not None))
        _log_all(rec, rr, trace, solids, heights, obs, arm, maps, name)
        rec.flush()
        rec.disconnect()
        partial.replace(target)
    finally:
        partial.unlink(missing_ok=True)
    return target


def read_recording(path: str | Path) -> dict[str, list[tuple[int | None, dict[str, Any]]]]:
    """The rows of a recording by entity path: ``(step or None for static, {component
    column: value})``, sorted by step, as rerun reads the file back (``rerun.chunk``)."""
    import_rerun()
    from rerun.chunk import RrdReader

    rows: dict[str, list[tuple[int | None, dict[str, Any]]]] = {}
    for chunk in RrdReader(str(path)).store().stream():
        batch = chunk.to_record_batch()
        names = [n for n in batch.schema.names if ":" in n]
        steps = (batch.column("step").to_pylist() if "step" in batch.schema.names
                 else [None] * batch.num_rows)
        values = {n: batch.column(n).to_pylist() for n in names}
        for r, step in enumerate(steps):
            row = {n: values[n][r] for n in names if values[n][r] is not None}
            rows.setdefault(chunk.entity_path, []).append(
                (None if step is None else int(step), row))
    for entity in rows.values():
        entity.sort(key=lambda item: -1 if item[0] is None else item[0])
    return rows


def _at(rows: list[tuple[int | None, dict[str, Any]]], step: int) -> dict[str, Any]:
    """The latest values of an entity at ``step`` (static rows count from the start)."""
    out: dict[str, Any] = {}
    for s, row in rows:
        if s is None or s <= step:
            out.update(row)
    return out


def _unpack(colors: Sequence[int]) -> np.ndarray:
    packed = np.asarray(colors, dtype=np.uint64)
    return np.stack([(packed >> k) & 255 for k in (24, 16, 8, 0)], axis=1) / 255.0


def plot_recording_3d(path: str | Path, step: int | None = None,
                      size: tuple[float, float] = (11.0, 6.5)) -> Any:
    """A matplotlib 3-D view of a recording's ``world`` entities at ``step`` (default: the
    last), drawn only from what the file holds: table, workspace, goal, bottles (recorded
    colours and index labels), end effector and path, with a colour bar of the bottles'
    colours (red at the recorded threshold). For screenshots where the rerun viewer cannot
    run (it needs a GPU window; headless machines have none)."""
    from scipy.spatial.transform import Rotation

    from ocgp.viz.common import new_figure

    rows = read_recording(path)
    last = max((s for r in rows.values() for s, _ in r if s is not None), default=0)
    t = last if step is None else int(step)
    fig = new_figure(*size, dpi=100)
    # drawn in order (far bottles first, the path and end effector last, on top): matplotlib
    # sorts 3-D artists by their centres, which hides a path that runs between bottles
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    azim, elev = -150.0, 32.0
    table = _at(rows.get("/world/table", []), t)
    if table:
        (cx, cy, _), (hx, hy, _) = table["Boxes3D:centers"][0], table["Boxes3D:half_sizes"][0]
        xx, yy = np.meshgrid([cx - hx, cx + hx], [cy - hy, cy + hy])
        ax.plot_surface(xx, yy, np.zeros_like(xx), color=np.array(TABLE_RGB) / 255, alpha=0.5,
                        shade=False)
    goal = _at(rows.get("/world/goal", []), t)
    if goal:
        (cx, cy, _), (hx, hy, _) = goal["Boxes3D:centers"][0], goal["Boxes3D:half_sizes"][0]
        xx, yy = np.meshgrid([cx - hx, cx + hx], [cy - hy, cy + hy])
        ax.plot_surface(xx, yy, np.full_like(xx, 1e-3), color=GOAL_COLOR, alpha=0.35,
                        shade=False)
    work = _at(rows.get("/world/workspace", []), t)
    for strip in work.get("LineStrips3D:strips", []):
        p = np.asarray(strip)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color="0.3", ls="--", lw=1.0)
    bottles = _at(rows.get("/world/bottles", []), t)
    if bottles:
        theta, height = np.meshgrid(np.linspace(0, 2 * np.pi, 32), np.linspace(-0.5, 0.5, 2))
        colours = _unpack(bottles["Cylinders3D:colors"])
        solids = list(enumerate(zip(bottles["Cylinders3D:centers"],
                                    bottles["Cylinders3D:quaternions"],
                                    bottles["Cylinders3D:radii"],
                                    bottles["Cylinders3D:lengths"], strict=True)))
        toward = np.array([np.cos(np.radians(azim)), np.sin(np.radians(azim))])
        solids.sort(key=lambda item: float(np.dot(np.asarray(item[1][0])[:2], toward)))
        for i, (c, q, r, h) in solids:
            local = np.stack([r * np.cos(theta), r * np.sin(theta), h * height], axis=-1)
            world = Rotation.from_quat(q).apply(local.reshape(-1, 3)).reshape(local.shape) + c
            ax.plot_surface(world[..., 0], world[..., 1], world[..., 2],
                            color=colours[i % len(colours)], shade=True, alpha=0.95)
            top = np.asarray(c) + Rotation.from_quat(q).apply([0, 0, h / 2 + 0.02])
            label = bottles.get("Cylinders3D:labels", [str(i)] * (i + 1))[i]
            ax.text(*top, label, fontsize=12, fontweight="bold", ha="center", zorder=10)
    boxes = _at(rows.get("/world/shapes", []), t)
    if boxes:
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        colours = _unpack(boxes["Boxes3D:colors"])
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4],
                 [1, 3, 7, 5]]
        for k, (c, q, h) in enumerate(zip(boxes["Boxes3D:centers"],
                                          boxes["Boxes3D:quaternions"],
                                          boxes["Boxes3D:half_sizes"], strict=True)):
            world = Rotation.from_quat(q).apply(corners * np.asarray(h)) + np.asarray(c)
            ax.add_collection3d(Poly3DCollection([world[f] for f in faces],
                                                 facecolor=colours[k % len(colours)],
                                                 edgecolor="0.2", linewidth=0.4, alpha=0.95))
    path_rows = _at(rows.get("/world/ee_path", []), t)
    for strip in path_rows.get("LineStrips3D:strips", []):
        p = np.asarray(strip)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color="#1f77b4", lw=2.0, label="EE path")
    ee = _at(rows.get("/world/ee", []), t)
    if ee:
        p = np.asarray(ee["Points3D:positions"])
        ax.scatter(p[:, 0], p[:, 1], p[:, 2], color=np.array(EE_RGB) / 255, s=80,
                   depthshade=False, label="end effector")
    ax.set_xlabel("x [m]", fontsize=10)
    ax.set_ylabel("y [m]", fontsize=10)
    ax.set_zlabel("z [m]", fontsize=10)
    ax.set_aspect("equal")
    ax.view_init(elev=elev, azim=azim)
    ax.legend(loc="upper left", fontsize=10)
    ax.set_title(f"{Path(path).name} at step {t}: the recording's 3-D entities (bottles "
                 "coloured by tip angle, numbered)", fontsize=11)
    threshold = _at(rows.get("/tips/threshold", []), t).get("Scalars:scalars")
    if threshold:  # the bottles' colours run from green to red at the recorded threshold
        from ocgp.viz.common import add_tip_colorbar

        add_tip_colorbar(fig, ax, float(threshold[0]), cax=ax.inset_axes((1.08, 0.25, 0.018, 0.5)))
    return fig
