"""The figures and report of an open-loop run (paper Figs. 2 and 3), written after its data
and metrics: each failure becomes a warning line and an entry of the returned list (the
caller records it as ``figures_error``), never an exception."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ocgp.experiments.runfiles import write_report

OpenLoopRunner = Any
"""The runner (:class:`ocgp.experiments.open_loop.run.OpenLoopRunner`) whose records are drawn;
not imported, so that the runner and its figures form no import cycle."""

__all__ = ["write_open_loop_figures"]

PROBE, REPROBE = 0, 1
"""Phase codes of the run's records (``OpenLoopRunner``'s ``PHASES``)."""


def write_open_loop_figures(runner: OpenLoopRunner, metrics: dict[str, Any],
                            started: float) -> list[str]:
    """Figures and report after the data and metrics are on disk; a failure becomes a
    warning line and an entry of the returned list, never an exception."""
    import sys

    errors: list[str] = []
    sections: list[tuple[str, Any, str]] = []
    try:
        sections = _figures(runner) if getattr(runner, "has_tip", True) else []
    except Exception as exc:  # noqa: BLE001 - figures never lose the run
        errors.append(f"maps/frames/errors figures: {type(exc).__name__}: {exc}")
    if getattr(runner, "local_moments", None):
        try:
            sections.append(_outcome_maps(runner))
        except Exception as exc:  # noqa: BLE001
            errors.append(f"outcome_maps.png: {type(exc).__name__}: {exc}")
    try:
        runner.rundir.save_figure(_topview(runner), "path.png")
        sections.insert(0, ("The probe path", "path.png",
                            "Top view: the end-effector path of the probe (grey) and of "
                            "the re-probe (blue), the objects where they started (dashed) "
                            "and where they are at the end (filled)."))
    except Exception as exc:  # noqa: BLE001
        errors.append(f"path.png: {type(exc).__name__}: {exc}")
    if "calibration" in metrics:
        from ocgp.experiments.calibration_figure import calibration_section

        try:
            sections.append(calibration_section(runner.rundir,
                                                metrics["calibration"]["models"]))
        except Exception as exc:  # noqa: BLE001
            errors.append(f"calibration.png: {type(exc).__name__}: {exc}")
    info = {"objects": ", ".join(s.name for s in runner.scene.specs)}
    if runner.render_note:
        info["note"] = runner.render_note
    try:
        write_report(runner.rundir, runner.title, metrics=_report_metrics(metrics),
                                 sections=sections, seed=runner.cfg.seed,
                                 run_time_s=time.perf_counter() - started, info=info,
                                 summary=runner.scene.description,
                                 notices=[f"figure failed: {e}" for e in errors])
    except Exception as exc:  # noqa: BLE001
        errors.append(f"report.html: {type(exc).__name__}: {exc}")
    for error in errors:
        print(f"ocgp: warning: {runner.rundir.path}: {error}", file=sys.stderr)
    return errors


def _figures(runner: OpenLoopRunner) -> list[tuple[str, Any, str]]:
    from ocgp.viz.maps import plot_tip_maps
    from ocgp.viz.open_loop import plot_frame_strip

    sections: list[tuple[str, Any, str]] = []
    fig = plot_tip_maps(runner.moments, models=["object-centric", "full-state"],
                        title=runner.scene.description or runner.title)
    runner.rundir.save_figure(fig, "maps.png")
    sections.append((
        "Predicted tip angle over end-effector positions",
        "maps.png",
        "Each column is a moment of the run; rows show each model's predicted mean and "
        "standard deviation of the tip angle (deg) if the end effector stood at that "
        "world x-y, given the objects' poses then; the white line is the path so far. "
        "After the relocation (last column) the object-centric map moves with the objects, "
        "the full-state map stays where the data were taken.",
    ))
    if runner.frames:
        fall_deg = float(np.degrees(runner.fall_angle))
        runner.rundir.save_figure(plot_frame_strip(runner.frames, red_at_deg=fall_deg),
                                  "frames.png")
        sections.append(("Rendered scene at the same moments", "frames.png",
                         "MuJoCo's oblique camera at each moment of the map figure; each "
                         f"bottle is coloured by its true tip angle, red at {fall_deg:g} deg "
                         "(the fall angle; the colour bar)."))
    sections.append(("Predict-then-observe error along the run", _error_figure(runner),
                     "Bottom: absolute error of each model's prediction of every "
                     "observation before learning it (deg), probe then re-probe; top: the "
                     "observed tip angle itself (deg, signed: noise makes it dip below 0). "
                     "The shaded band is the re-probe, where the object-centric model "
                     "keeps its accuracy."))
    return sections

def _outcome_maps(runner: OpenLoopRunner) -> tuple[str, Any, str]:
    """The object-frame slide maps of the run's displacement outcome."""
    from ocgp.viz.maps import plot_outcome_maps

    i = runner.map_object
    name = runner.scene.specs[i].name
    data = runner.record.arrays()
    observed = np.hypot(data["targets"][:, i, 0], data["targets"][:, i, 1]) if (
        "targets" in data) else np.zeros(1)
    top = max(1.0, 1000.0 * float(observed.max()))  # mm: colours saturate beyond the data
    fig = plot_outcome_maps(runner.local_moments, models=["object-centric", "full-state"],
                            mean_range=(0.0, top),
                            title=f"{name}: predicted slide in its own frame "
                                  f"({runner.scene.name}, seed {runner.cfg.seed})")
    runner.rundir.save_figure(fig, "outcome_maps.png")
    act = (" pushing towards its centre" if getattr(runner, "action_inputs", False) else "")
    return ("Predicted slide in the object's frame", "outcome_maps.png",
            f"Object {i} ({name}) seen in its own frame, its true outline at the origin: each "
            "model's predicted slide over one step, the length of the predicted mean "
            f"(dx, dy) (mm), and its standard deviation, were the end effector to stand at "
            f"that object-frame x-y{act} (mean colours saturate at the largest slide "
            f"observed, {top:.1f} mm). The white line is where the end effector was, in "
            "the object's frame of each step: the object-centric data. After the relocation "
            "(last column) the object-centric map is unchanged, in its own frame; the "
            "full-state map, made for the new world pose, has lost what it learnt.")


def _error_figure(runner: OpenLoopRunner) -> str:
    from ocgp.viz.open_loop import plot_prediction_errors

    data = runner.record.arrays()
    y = np.rad2deg(data["y_obs"].max(axis=1))
    errors = {label: np.abs(np.rad2deg(data[f"{prefix}_mean"]) - y)
              for prefix, label in (("oc", "object-centric"), ("fs", "full-state"))}
    fig = plot_prediction_errors(y, errors, data["phase"] == REPROBE)
    runner.rundir.save_figure(fig, "errors.png")
    return "errors.png"

def _topview(runner: OpenLoopRunner) -> Any:
    from ocgp.geometry import Workspace
    from ocgp.viz.open_loop import plot_probe_topview

    data = runner.record.arrays()
    ws = runner.workspace
    return plot_probe_topview(data["ee"][:, :2], data["phase"] == REPROBE,
                              data["pre_poses"][0][:, :2], data["post_poses"][-1][:, :2],
                              runner.radii, Workspace(ws.x_min, ws.x_max, ws.y_min, ws.y_max))


def _report_metrics(metrics: dict[str, Any]) -> dict[str, Any]:
    """Metrics arranged for the report: one table per subset, models side by side (and, for
    a model of several outputs, one per subset and output)."""
    table: dict[str, Any] = {}
    for subset in ("reprobe", "reprobe_contact", "prequential"):
        if "object_centric" in metrics:
            table[subset] = {model: metrics[model][subset]
                             for model in ("object_centric", "full_state")}
    per_output = metrics.get("per_output", {})
    names = list(per_output.get("units", {}))
    if names != ["tip"]:
        for subset in ("reprobe", "reprobe_contact", "prequential"):
            for name in names:
                if name == "tip":
                    continue
                unit = per_output["units"][name]
                table[f"{subset}: {name} ({unit})"] = {
                    model: per_output[model][subset][name]
                    for model in ("object_centric", "full_state")}
    table["scene"] = metrics["scene"]
    if "calibration" in metrics:
        table["calibration"] = {model: {k: v for k, v in summary.items() if k != "reliability"}
                                for model, summary in metrics["calibration"]["models"].items()}
    return table
