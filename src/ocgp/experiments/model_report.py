"""A fitted model's report (``ocgp report MODEL``): its worst-case maps over an x-y grid of
end-effector positions around the objects, their metrics and a ``report.html``, written as a
run directory.

The maps are the composite mean and latent std of the attribute with the safe-set boundary
``mean + beta * std = threshold``; with several objects also each object's own maps. The
functions take plain arguments (a model, object poses, bounds), so any caller can draw the
same report: :func:`map_bounds` and :func:`model_maps` compute, :func:`write_model_report`
draws and writes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.experiments.runfiles import write_report
from ocgp.geometry import pose_from_xy_yaw
from ocgp.io.rundir import RunDir
from ocgp.models import Model, MultiObjectModel, ObjectCentricModel
from ocgp.robotlog import DEFAULT_OBJECT_RADIUS, ScenePrediction, predict_scene
from ocgp.robotlog.scene import display_units
from ocgp.viz import grid_xy, plot_tip_maps, plot_worst_case_maps

__all__ = ["ModelMaps", "ModelReport", "map_bounds", "model_maps", "write_model_report"]

Floats = NDArray[np.float64]
Bounds = tuple[float, float, float, float]

MAX_SIDE_POINTS = 400
"""The map grid has at most this many points along its longer side."""

DEFAULT_MARGIN = 0.15
"""Map extent (m) beyond the objects for a model without an interaction radius."""

REACH_MARGIN = 0.03
"""With an interaction radius, the maps reach this far (m) beyond it."""


@dataclass(frozen=True)
class ModelMaps:
    """A model's predictions on an x-y grid at one end-effector height.

    ``X``, ``Y`` ``(gy, gx)`` world metres; ``grid (gy * gx, 2)`` the same points in that
    order; ``prediction`` at them (:class:`ocgp.robotlog.ScenePrediction`, ``(gy * gx,)``
    per entry).
    """

    X: Floats
    Y: Floats
    grid: Floats
    prediction: ScenePrediction


@dataclass(frozen=True)
class ModelReport:
    """What :func:`write_model_report` wrote: the report directory, ``worst_case.png``,
    ``objects.png`` (None with one object), ``report.html``, and the metrics."""

    out: Path
    worst_case: Path
    objects: Path | None
    report: Path
    metrics: dict[str, Any]


def model_reach(model: Model) -> float | None:
    """The interaction radius (m) of an object-centric model, None for others or none."""
    if isinstance(model, MultiObjectModel):
        return model.models[0].interaction_radius
    if isinstance(model, ObjectCentricModel):
        return model.interaction_radius
    return None


def _outlines(model: Model, objects: np.ndarray) -> dict[str, Any]:
    """``outlines`` and ``yaw`` of the objects of a model that knows their shapes (an
    object-centric model of boxes or compounds), for the maps; nothing for bottles."""
    shapes = ([m.shape for m in model.models] if isinstance(model, MultiObjectModel)
              else [getattr(model, "shape", None)])
    if len(shapes) != len(objects) or all(s is None for s in shapes):
        return {}
    from ocgp.geometry import yaw_of

    return {"outlines": shapes, "yaw": yaw_of(objects)}


def model_radii(model: Model, n_objects: int, object_radii: ArrayLike | None = None) -> Floats:
    """The objects' base radii (m) ``(N,)``: the model's own if it has them, else
    ``object_radii`` (e.g. a model file's metadata), else :data:`DEFAULT_OBJECT_RADIUS`."""
    if isinstance(model, MultiObjectModel):
        return np.array([m.object_radius for m in model.models])
    if isinstance(model, ObjectCentricModel):
        return np.array([model.object_radius])
    if object_radii is None:
        return np.full(n_objects, DEFAULT_OBJECT_RADIUS)
    return np.asarray(object_radii, dtype=np.float64)


PATH_MARGIN = 0.02
"""The maps reach this far (m) beyond the end-effector path, so that none of it is cut off."""


def map_bounds(object_poses: ArrayLike, margin: float,
               ee_path: ArrayLike | None = None) -> Bounds:
    """``(xmin, xmax, ymin, ymax)`` (m) around the objects' positions ``(N, 7)`` with
    ``margin`` (m) on every side, widened to hold the end-effector path ``(k, 2)`` (m) with
    :data:`PATH_MARGIN` around it when given (a path cut off at the map's edge hides where
    the robot came from)."""
    xy = np.asarray(object_poses, dtype=np.float64)[:, :2]
    box = [float(xy[:, 0].min() - margin), float(xy[:, 0].max() + margin),
           float(xy[:, 1].min() - margin), float(xy[:, 1].max() + margin)]
    path = np.zeros((0, 2)) if ee_path is None else np.asarray(ee_path, dtype=np.float64)
    path = path[np.all(np.isfinite(path), axis=1)] if path.ndim == 2 else np.zeros((0, 2))
    if path.shape[0]:
        box = [min(box[0], float(path[:, 0].min()) - PATH_MARGIN),
               max(box[1], float(path[:, 0].max()) + PATH_MARGIN),
               min(box[2], float(path[:, 1].min()) - PATH_MARGIN),
               max(box[3], float(path[:, 1].max()) + PATH_MARGIN)]
    return box[0], box[1], box[2], box[3]


def _as_bounds(bounds: Sequence[float]) -> Bounds:
    xmin, xmax, ymin, ymax = (float(v) for v in bounds)
    return xmin, xmax, ymin, ymax


def model_maps(model: Model, object_poses: ArrayLike, bounds: Sequence[float],
               grid_step: float, ee_height: float) -> ModelMaps:
    """``model``'s predictions over ``bounds`` (m) every ``grid_step`` m (at most
    :data:`MAX_SIDE_POINTS` a side), the end effector at ``ee_height`` (m), identity
    orientation, the objects at ``object_poses (N, 7)``."""
    b = _as_bounds(bounds)
    side = max(b[1] - b[0], b[3] - b[2])
    points = int(min(MAX_SIDE_POINTS, max(2, round(side / grid_step) + 1)))
    X, Y, grid = grid_xy(b, points)
    robots = pose_from_xy_yaw(grid[:, 0], grid[:, 1], float(ee_height))
    return ModelMaps(X, Y, grid, predict_scene(model, robots, object_poses))


def write_model_report(
    model: Model,
    object_poses: ArrayLike,
    out: str | Path,
    *,
    model_path: str | Path,
    object_names: Sequence[str],
    ee_height: float,
    attribute: str = "tip_angle",
    values: ArrayLike | None = None,
    ee_path: ArrayLike | None = None,
    scene: str = "as given",
    object_radii: ArrayLike | None = None,
    threshold_deg: float | None = None,
    grid_step: float = 0.005,
    margin: float | None = None,
    bounds: Sequence[float] | None = None,
    overwrite: bool = False,
) -> ModelReport:
    """Draw ``model``'s maps around the objects and write them, ``metrics.json`` and
    ``report.html`` into the run directory ``out``.

    Args:
        model: a fitted model (:func:`ocgp.models.load_model`).
        object_poses: ``(N, 7)`` the scene the maps are for (m, world frame).
        out: the report directory (refused if it holds anything, unless ``overwrite``).
        model_path: the model file, named in titles, metrics and settings.
        object_names: ``N`` names, for the per-object maps and metrics.
        ee_height: end-effector height (m) of the maps.
        attribute: what the model predicts; a name ending in ``angle`` is in rad (shown in
            deg), any other is shown in its own units.
        values: ``(N,)`` the values observed in this scene (fill the object circles), or None.
        ee_path: ``(k, 2)`` end-effector path so far (m), or None.
        scene: where the scene comes from, for titles (``as at row 9 of ep.csv``).
        object_radii: ``(N,)`` radii (m) for a model that has none of its own (full state).
        threshold_deg: safe-set threshold (deg; own units for other attributes), or None
            when none is known: the maps then draw no safe set and the report says so.
        grid_step: map resolution (m).
        margin: map extent beyond the objects (m); default the interaction radius + 3 cm,
            else 15 cm; widened to hold ``ee_path`` too.
        bounds: ``(xmin, xmax, ymin, ymax)`` (m), overriding ``margin``.
        overwrite: replace a previous report in ``out``.
    """
    model_path = Path(model_path)
    objects = np.asarray(object_poses, dtype=np.float64)
    n = objects.shape[0]
    names = list(object_names)
    _, unit = display_units(attribute)
    reach = model_reach(model)
    radii = model_radii(model, n, object_radii)
    if margin is None:
        margin = (reach + REACH_MARGIN) if reach else DEFAULT_MARGIN
    path = np.zeros((0, 2)) if ee_path is None else np.asarray(ee_path, dtype=np.float64)
    box = _as_bounds(bounds) if bounds is not None else map_bounds(objects, margin, path)
    maps = model_maps(model, objects, box, grid_step, ee_height)
    X, Y, pred = maps.X, maps.Y, maps.prediction
    # The maps convert with np.degrees: attributes that are not angles are passed scaled by
    # pi/180 so that the numbers shown are in the attribute's own units (and labelled so).
    to_map = 1.0 if unit else math.pi / 180.0
    mean = pred.mean.reshape(X.shape) * to_map
    std = np.sqrt(np.maximum(pred.var, 0.0)).reshape(X.shape) * to_map
    beta = float(getattr(model, "beta", 2.0))
    circles = {"xy": objects[:, :2], "radius": radii,
               **({"tip": np.asarray(values) * to_map} if values is not None else {}),
               **_outlines(model, objects)}
    label = f"{attribute} [{unit}]" if unit else f"{attribute} (own units)"

    with RunDir(out, overwrite=overwrite) as run:
        fig = plot_worst_case_maps(
            (X, Y), mean, std, circles, path, threshold_deg, beta=beta,
            title=f"{model_path.name}: worst-case {label}, objects {scene}",
            quantity=attribute, unit=unit or "own units")
        worst = run.save_figure(fig, "worst_case.png")
        safe_set = (f"Red line: mean + {beta:g} std = {threshold_deg:g}"
                    f"{' deg' if unit else ''}; inside it the move is predicted safe."
                    if threshold_deg is not None else
                    "No safe set is drawn: the model file records no threshold (a model "
                    "fitted on a run directory records its run's; pass --threshold-deg).")
        sections = [("Worst-case maps", worst.name,
                     f"Composite mean (left) and latent std (right) of the {attribute} over "
                     f"end-effector positions at z = {float(ee_height):.3f} m, for the objects "
                     f"{scene}. {safe_set} White line: the end-effector path so far.")]
        per: Path | None = None
        if (isinstance(model, MultiObjectModel) and n > 1 and pred.each_mean is not None
                and pred.each_var is not None):
            # one column per object (the maps' moments), rows mean and std: a grid, not a
            # column 2N maps tall
            columns = [{"X": X, "Y": Y, "objects": circles, "path": path,
                        "title": f"{names[i]} (object {i})",
                        "predictions": {"own GP": (
                            pred.each_mean[i].reshape(X.shape) * to_map,
                            np.sqrt(np.maximum(pred.each_var[i], 0.0)).reshape(X.shape)
                            * to_map)}} for i in range(n)]
            fig = plot_tip_maps(columns, threshold_deg=threshold_deg,
                                title=f"{model_path.name}: each object's {label}, objects "
                                      f"{scene}",
                                quantity=attribute, unit=unit or "own units")
            per = run.save_figure(fig, "objects.png")
            sections.append(("Each object", per.name,
                             "One column per object: the mean (top) and std (bottom) of its "
                             "own GP, before the composition takes the one with the largest "
                             "upper bound"
                             + (f"; dashed: mean = {threshold_deg:g}"
                                f"{' deg' if unit else ''}." if threshold_deg is not None
                                else ".")))
        metrics = _metrics(model, model_path, names, attribute, unit, scene, ee_height, box,
                           int(maps.grid.shape[0]), mean, std, beta, threshold_deg)
        run.write_metrics(metrics)
        settings = "\n".join([
            "# ocgp report settings", f'model = "{model_path}"', f'objects = "{scene}"',
            (f"threshold_deg = {threshold_deg!r}" if threshold_deg is not None else
             "# threshold_deg: none known (the model file records none)"),
            f"grid_step = {grid_step!r}",
            f"bounds = {list(box)!r}", f"ee_height = {float(ee_height)!r}", ""])
        report = write_report(run, f"ocgp report: {model_path.name}", sections=sections,
                              config_text=settings)
    return ModelReport(Path(out), worst, per, report, metrics)


def _metrics(model: Model, model_path: Path, names: list[str], attribute: str, unit: str,
             scene: str, ee_height: float, bounds: Sequence[float], points: int,
             mean: Floats, std: Floats, beta: float,
             threshold_deg: float | None) -> dict[str, Any]:
    """The report's ``metrics.json``: the largest mean and sigma on the maps, the share of
    the map predicted safe, and how many points each GP holds."""
    upper = mean + beta * std
    suffix = f"_{unit}" if unit else ""
    metrics: dict[str, Any] = {
        "model": str(model_path), "attribute": attribute, "units": unit or "own",
        "objects": names, "scene": scene, "ee_height_m": float(ee_height),
        "grid": {"bounds_m": list(bounds), "points": points},
        # Map values are in rad (angles) or own units * pi/180: degrees() shows both.
        f"max_mean{suffix}": float(np.degrees(np.max(mean))),
        f"max_sigma{suffix}": float(np.degrees(np.max(std))),
        "threshold_deg": threshold_deg,
        "safe_fraction": (None if threshold_deg is None
                          else float(np.mean(np.degrees(upper) < threshold_deg))),
    }
    if isinstance(model, MultiObjectModel):
        metrics["points"] = {nm: int(m.gp.n) for nm, m in zip(names, model.models, strict=True)}
    else:
        metrics["points"] = int(model.gp.n)
    return metrics
