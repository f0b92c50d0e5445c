"""What an open-loop run records and scores per output when its models learn more than the tip
angle (``gp.outcome = "displacement" | "tip+displacement"``), and the ``per_output`` block of
its ``metrics.json`` (for every outcome, ``"tip"`` included).

Per step, beside the tip records: ``targets (N, k)``, each object's outcome over the step
(:meth:`~ocgp.geometry.outcomes.Outcome.targets` of its estimated poses before and after, the
displacement in its planar frame before the step); ``oc_out_mean``, ``oc_out_var (N, k)``,
each object model's prediction of them made before the step was learnt; ``fs_out_mean``,
``fs_out_var (k_fs,)``, the full-state GP's (its outputs: the scene's largest tip angle if
learnt, then each object's ``dx, dy, dyaw``).

``per_output[model][subset][output]`` has ``rmse``, ``nmse``, ``nlpd`` and ``n``
(:func:`~ocgp.experiments.metrics.output_scores`) in the output's own unit (rad, m). The tip
angle is scored as the tip metrics are (the composite's answer against the scene's largest
observed angle, one per step); each displacement output over every (step, object) pair of the
subset, each model answering for each object. Subsets: ``prequential`` (the probe),
``reprobe`` (after the relocation) and ``reprobe_contact`` (for the tip: steps with a true
angle above 1 deg; for a displacement: pairs whose object touched the end effector).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ocgp.experiments.metrics import output_scores
from ocgp.geometry.outcomes import Outcome

__all__ = ["outcome_records", "per_output_metrics"]

MODELS = (("object_centric", "oc"), ("full_state", "fs"))


def outcome_records(oc: Any, fs: Any, robot: np.ndarray, pre: np.ndarray, post: np.ndarray,
                    y_obs: np.ndarray, **actions: Any) -> dict[str, np.ndarray]:
    """The step's outcome records (module docstring), predicted before either model learns
    the step: ``oc`` a :class:`~ocgp.models.MultiObjectModel`, ``fs`` a full-state model;
    ``actions``: the step's commanded move, for models with action inputs."""
    outcome: Outcome = oc.outcome
    targets = outcome.targets(pre, post, y_obs if "tip" in outcome.output_names else None)
    oc_mean, oc_var = oc.predict_outcome_each(robot[None], pre, **actions)
    fs_mean, fs_var = fs.predict_outcome(robot[None], pre, **actions)
    return {"targets": targets, "oc_out_mean": oc_mean[:, 0], "oc_out_var": oc_var[:, 0],
            "fs_out_mean": fs_mean[0], "fs_out_var": fs_var[0]}


def per_output_metrics(data: dict[str, np.ndarray], steps: dict[str, np.ndarray],
                       contact_steps: np.ndarray, outcome: Outcome, oc_noise: np.ndarray,
                       fs: Any, fs_tip_noise: np.ndarray) -> dict[str, Any]:
    """``per_output`` of a run's records ``data``: ``steps`` the subsets' step masks ``(T,)``
    (``prequential``, ``reprobe``, ``reprobe_contact``), ``contact_steps (T,)`` the tip's
    contact rule, ``oc_noise (k,)`` each object-model output's noise variance and
    ``fs_tip_noise (T,)`` the full-state tip noise per step (with its angle noise)."""
    names = outcome.output_names
    out: dict[str, Any] = {"units": dict(zip(names, outcome.units, strict=True))}
    moved = [j for j, name in enumerate(names) if name != "tip"]
    touched = np.asarray(data["contacts"], dtype=bool)
    for model, prefix in MODELS:
        block: dict[str, Any] = {}
        for subset, mask in steps.items():
            scores: dict[str, Any] = {}
            if "tip" in names:
                y = data["y_obs"].max(axis=1)
                noise = data["oc_noise"] if prefix == "oc" else fs_tip_noise
                scores["tip"] = output_scores(y[mask], data[f"{prefix}_mean"][mask],
                                              data[f"{prefix}_var"][mask], noise[mask])
            if moved:
                pairs = np.broadcast_to(mask[:, None], touched.shape)
                if subset == "reprobe_contact":
                    pairs = steps["reprobe"][:, None] & touched
                mean, var, noise = _displacements(data, prefix, moved, oc_noise, fs, outcome)
                for c, j in enumerate(moved):
                    scores[names[j]] = output_scores(
                        data["targets"][:, :, j][pairs], mean[:, :, c][pairs],
                        var[:, :, c][pairs], noise[c])
            block[subset] = scores
        out[model] = block
    return out


def _displacements(data: dict[str, np.ndarray], prefix: str, moved: list[int],
                   oc_noise: np.ndarray, fs: Any,
                   outcome: Outcome) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One model's displacement predictions ``(T, N, 3)`` (mean, variance) and the outputs'
    noise variances ``(3,)``."""
    if prefix == "oc":
        return (data["oc_out_mean"][:, :, moved], data["oc_out_var"][:, :, moved],
                oc_noise[moved])
    start = 1 if "tip" in outcome.output_names else 0
    T, n = data["targets"].shape[:2]
    mean = data["fs_out_mean"][:, start:].reshape(T, n, len(moved))
    var = data["fs_out_var"][:, start:].reshape(T, n, len(moved))
    noise = np.asarray(fs.output_noise_variance)[start:start + len(moved)]
    return mean, var, noise
