"""Figures of a push-to-pose episode, from the plain arrays of its ``data.npz``.

* :func:`plot_push_path`: the object's path on the table against the goal, its footprint at the
  start, every few pushes and at the end, the goal's footprint; beside it the position and yaw
  errors after each push with the tolerances.
* :func:`plot_push_predictions`: each push's displacement (``dx``, ``dy``, ``dyaw`` in the
  object's frame before it) as observed and as the model predicted it before learning it, with
  two predicted standard deviations.
* :func:`plot_displacement_field`: the final model's displacement field in the object's frame:
  at each push's contact point an arrow of the predicted planar motion (scaled), coloured by the
  predicted turn, its transparency by the predicted std.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ocgp.geometry.outcomes import wrap_angle

__all__ = ["FIGURES", "plot_displacement_field", "plot_push_path", "plot_push_predictions"]


def _outline_at(outline: np.ndarray, state: np.ndarray) -> np.ndarray:
    c, s = math.cos(state[2]), math.sin(state[2])
    return np.column_stack([state[0] + c * outline[:, 0] - s * outline[:, 1],
                            state[1] + s * outline[:, 0] + c * outline[:, 1]])


def plot_push_path(data: Mapping[str, np.ndarray], tol_m: float, tol_deg: float) -> Any:
    """The object's path against the goal, and its errors after each push (module
    docstring)."""
    import matplotlib.pyplot as plt

    fig, (ax, ex) = plt.subplots(1, 2, figsize=(11, 4.6), gridspec_kw={"width_ratios": [1.2, 1]})
    outline, goal, start = data["outline"], data["goal"], data["start"]
    poses = data["step_poses_true"][:, 0]
    ee = data["step_ee"]
    ax.plot(ee[:, 0], ee[:, 1], color="0.75", lw=0.7, label="end effector")
    ax.plot(poses[:, 0], poses[:, 1], color="tab:blue", lw=1.6, label="object")
    states = [start] + (list(data["state_after"]) if "state_after" in data else [])
    cmap = plt.get_cmap("viridis")
    show = sorted(set([0, len(states) - 1, *range(0, len(states), max(1, len(states) // 5))]))
    for k in show:
        line = _outline_at(outline, states[k])
        ax.plot(line[:, 0], line[:, 1], color=cmap(k / max(1, len(states) - 1)), lw=1.0)
    g = _outline_at(outline, goal)
    ax.plot(g[:, 0], g[:, 1], color="tab:red", lw=2.0, ls="--", label="goal")
    ax.add_patch(plt.Circle((goal[0], goal[1]), tol_m, color="tab:red", alpha=0.15))
    for b in range(1, data["step_poses_true"].shape[1]):
        p = data["step_poses_true"][-1, b]
        ax.add_patch(plt.Circle((p[0], p[1]), 0.04, color="tab:orange", alpha=0.5))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("object path (outlines: start, every few pushes, end)")
    ax.legend(loc="best", fontsize=8)
    if "state_after" in data:
        after = data["state_after"]
        k = np.arange(1, after.shape[0] + 1)
        pos = np.hypot(after[:, 0] - goal[0], after[:, 1] - goal[1])
        yaw = np.degrees(np.abs(wrap_angle(after[:, 2] - goal[2])))
        ex.plot(k, 100 * pos, "o-", color="tab:blue", label="position error (cm)")
        ex.axhline(100 * tol_m, color="tab:blue", ls=":", lw=1)
        ey = ex.twinx()
        ey.plot(k, yaw, "s-", color="tab:green", label="yaw error (deg)")
        ey.axhline(tol_deg, color="tab:green", ls=":", lw=1)
        ey.set_ylabel("yaw error (deg)", color="tab:green")
        if "exploratory" in data:
            for i in np.flatnonzero(data["exploratory"]):
                ex.axvspan(i + 0.5, i + 1.5, color="0.9", zorder=0)
    ex.set_xlabel("push")
    ex.set_ylabel("position error (cm)", color="tab:blue")
    ex.set_title("errors after each push (grey: exploratory)")
    fig.tight_layout()
    return fig


def plot_push_predictions(data: Mapping[str, np.ndarray], tol_m: float,
                          tol_deg: float) -> Any:
    """Each push's observed displacement against its prediction (module docstring); None
    when the episode had no model's predictions."""
    import matplotlib.pyplot as plt

    if "moved" not in data or not (np.any(data["pred_var"] > 0)
                                   or np.any(data["pred_mean"] != 0)):
        return None
    moved, mean = data["moved"], data["pred_mean"]
    std = np.sqrt(np.maximum(data["pred_var"], 0.0))
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    k = np.arange(1, moved.shape[0] + 1)
    scale = (100.0, 100.0, 180.0 / math.pi)
    for j, (ax, name, unit) in enumerate(zip(axes, ("dx", "dy", "dyaw"), ("cm", "cm", "deg"),
                                             strict=True)):
        ax.errorbar(k, scale[j] * mean[:, j], yerr=2 * scale[j] * std[:, j], fmt="o",
                    color="tab:orange", ms=4, capsize=2, label="predicted +/- 2 sigma")
        ax.plot(k, scale[j] * moved[:, j], "kx", label="observed")
        ax.set_ylabel(f"{name} ({unit})")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("push")
    axes[0].set_title("each push's displacement in the object's frame, predicted before "
                      "learning it")
    fig.tight_layout()
    return fig


def plot_displacement_field(data: Mapping[str, np.ndarray], tol_m: float,
                            tol_deg: float) -> Any:
    """The final model's displacement field in the object's frame (module docstring); None
    without a model."""
    import matplotlib.pyplot as plt

    if "field_mean" not in data:
        return None
    touch, mean, std = data["field_touch"], data["field_mean"], data["field_std"]
    fig, ax = plt.subplots(figsize=(6.2, 5.6))
    outline = data["outline"]
    ax.fill(outline[:, 0], outline[:, 1], color="0.85", zorder=0)
    spread = np.hypot(std[:, 0], std[:, 1])
    alpha = np.clip(1.0 - spread / max(float(spread.max()), 1e-9), 0.2, 1.0)
    turn = np.degrees(mean[:, 2])
    lim = max(float(np.max(np.abs(turn))), 1.0)
    q = ax.quiver(touch[:, 0], touch[:, 1], mean[:, 0], mean[:, 1], turn, cmap="coolwarm",
                  clim=(-lim, lim), angles="xy", scale_units="xy", scale=0.5, width=0.006)
    ax.scatter(touch[:, 0], touch[:, 1], c="k", s=6 * alpha, zorder=3)
    fig.colorbar(q, ax=ax, label="predicted dyaw (deg)")
    pad = 0.09
    ax.set_xlim(outline[:, 0].min() - pad, outline[:, 0].max() + pad)
    ax.set_ylim(outline[:, 1].min() - pad, outline[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x in the object's frame (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("learnt displacement at mid depth\n(arrows x2; smaller dots: less sure)")
    fig.tight_layout()
    return fig


Drawer = Callable[..., Any]
FIGURES: dict[str, tuple[Drawer, str, str]] = {
    "push_path.png": (plot_push_path, "Object path and errors",
                      "Left: the object's true path (blue) from its start to the dashed goal "
                      "outline, outlines coloured by time; right: position and yaw errors "
                      "after each push, the dotted lines the tolerances."),
    "push_predictions.png": (plot_push_predictions, "Predicted and observed displacements",
                             "Each push's displacement in the object's frame before it: the "
                             "model's prediction made before learning it (orange, 2 sigma) "
                             "and what happened (black)."),
    "displacement_field.png": (plot_displacement_field, "Displacement field",
                               "The final model's predicted planar motion for pushes at mid "
                               "depth, drawn at their contact points on the object (grey), "
                               "coloured by the predicted turn."),
}
"""The episode's figures by file name: ``(draw, heading, caption)``."""
