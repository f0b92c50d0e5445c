"""A planning episode's use of the model library (``--library DIR``, ``docs/priors.md``).

:class:`EpisodeLibrary` is made once the episode's models exist: each object gets its kind
(:func:`~ocgp.models.library_prior.library_key`, from its shape and size as the scene gives
them), and, with ``prior.library``, the priors the library holds for that kind (meta-learnt
hyperparameters and/or the pooled mean, :mod:`ocgp.models.library_prior`), learnt once per
kind per episode. During the episode :meth:`EpisodeLibrary.guard` drops the pooled mean of an
object whose observation contradicts it; at its end :meth:`EpisodeLibrary.extend` adds each
object's own observations and final hyperparameters to the library, one entry per object
(:class:`~ocgp.io.library.ModelLibrary`). What was used goes into ``metrics.json`` as
``prior``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ocgp.errors import InvalidInputError
from ocgp.experiments.plan.config import PlanConfig
from ocgp.io.library import LibraryEntry, ModelLibrary
from ocgp.models import MultiObjectModel
from ocgp.models.library_prior import (
    InstalledPrior,
    LibraryObject,
    PseudoPoints,
    applied_theta,
    install_prior,
    library_key,
    meta_hyperparameters,
    pooled_prior,
)
from ocgp.models.object_centric import ObjectCentricModel
from ocgp.models.priors import physical_prior

__all__ = ["EpisodeLibrary", "entry_object"]


def entry_object(entry: LibraryEntry, features: str, frame: str,
                 dim: int) -> LibraryObject | None:
    """The observations of a library entry, or None if they were made in another input
    space (other features or frame)."""
    a = entry.arrays
    if str(a.get("features")) != features or str(a.get("frame")) != frame:
        return None
    X = np.asarray(a["X"], dtype=np.float64)
    if X.ndim != 2 or X.shape[1] != dim:
        return None
    return LibraryObject(X, np.asarray(a["y"], dtype=np.float64).reshape(-1),
                         np.asarray(a["extra"], dtype=np.float64).reshape(-1))


class EpisodeLibrary:
    """The library of one episode: the objects' kinds, the priors installed, the guard and the
    entries written at the end.

    Args:
        cfg: the episode's config (its ``prior`` section).
        path: the library directory (created when missing).
        specs: the scene's objects (:class:`ocgp.sim.ObjectSpec`: shape, radius, height are
            read, nothing else).
        model: the episode's object-centric model, its known samples already added.
    """

    def __init__(self, cfg: PlanConfig, path: str | Path, specs: Sequence[Any],
                 model: Any) -> None:
        if not isinstance(model, MultiObjectModel):
            raise InvalidInputError("--library needs an object-centric model (model = \"oc\" or "
                                    "\"oc_plain\") and a planner that uses it")
        self.cfg = cfg
        self.prior = cfg.prior
        self.store = ModelLibrary(path)
        self.model = model
        self.keys = [library_key(s.shape, s.radius, s.height, self.prior.key_bin) for s in specs]
        self.used: dict[str, int] = {}
        self.fits: dict[str, dict[str, Any]] = {}
        self.fit_s = 0.0
        self.installed: list[InstalledPrior] = []
        priors = self._priors() if self.prior.library else {}
        for i, m in enumerate(model.models):
            theta, points = priors.get(self.keys[i], (None, None))
            self.installed.append(install_prior(m, theta, points))
        self.dropped: list[int] = []

    def _priors(self) -> dict[str, tuple[np.ndarray | None, PseudoPoints | None]]:
        """Per kind in the scene with library objects: the hyperparameters (or None) and the
        pseudo-points of the pooled mean (or None), learnt once."""
        first: ObjectCentricModel = self.model.models[0]
        dim = first.gp.input_dim or 0
        out: dict[str, tuple[np.ndarray | None, PseudoPoints | None]] = {}
        for key in dict.fromkeys(self.keys):
            objects = [o for o in (entry_object(e, first.features, first.frame, dim)
                                   for e in self.store.entries(key)) if o is not None]
            objects = objects[: self.prior.max_objects]
            if not objects:
                continue
            self.used[key] = len(objects)
            started = time.perf_counter()
            template = self.model.models[self.keys.index(key)].gp
            theta = None
            kernel, noise = template.kernel, template.noise_variance
            if self.prior.hyperparameters:
                fit = meta_hyperparameters(template, objects, prior=physical_prior(),
                                           max_points=self.prior.max_points)
                theta = applied_theta(fit, template)
                kernel = kernel.clone_with_theta(theta[:-1])
                noise = float(np.exp(theta[-1]))
                self.fits[key] = {
                    "lengthscale_m": round(float(np.exp(theta[1])), 5),
                    "signal_std_deg": round(math.degrees(math.sqrt(np.exp(theta[0]))), 3),
                    "noise_std_deg": round(math.degrees(math.sqrt(noise)), 4),
                    "points": fit.n_points, "converged": fit.converged}
            points = None
            if self.prior.mean:
                points = pooled_prior(objects, kernel, noise, cell=self.prior.cell,
                                      confidence=self.prior.confidence)
                self.fits.setdefault(key, {})["pseudo_points"] = points.size
            self.fit_s += time.perf_counter() - started
            out[key] = (theta, points)
        return out

    def guard(self, robot_pose: np.ndarray, object_poses: np.ndarray,
              tip_angles: np.ndarray, seen: np.ndarray | None = None) -> None:
        """Before the models learn a step: drop the library prior of every object whose
        observed angle contradicts it (:meth:`InstalledPrior.conflicts`); ``seen (N,)``: the
        objects seen this step (None: all), an unseen one's angle being no measurement."""
        for i, inst in enumerate(self.installed):
            if seen is not None and not seen[i]:
                continue
            if inst.count and inst.conflicts(self.model.models[i], robot_pose, object_poses[i],
                                             float(tip_angles[i]), self.prior.guard_z,
                                             self.prior.guard_cusum):
                inst.drop(self.model.models[i])
                self.dropped.append(i)

    def extend(self, scene: str, seed: int) -> int:
        """Add one entry per object (its own observations, its final hyperparameters, its
        settings) to the library; returns how many were written."""
        written = 0
        for i, m in enumerate(self.model.models):
            own = self.installed[i].own_points(m)
            if own.X.shape[0] == 0:
                continue
            self.store.add(self.keys[i], {
                "X": own.X, "y": own.y, "extra": own.extra, "theta": m.gp.theta,
                "features": np.array(m.features), "frame": np.array(m.frame),
            }, {"scene": scene, "seed": seed, "object": i, "points": int(own.X.shape[0]),
                "prior_used": self.keys[i] in self.used and not self.installed[i].dropped})
            written += 1
        return written

    def metrics(self, written: int | None = None) -> dict[str, Any]:
        """``metrics.json``'s ``prior``: what the library gave (objects used per kind, the
        fits), which objects' pooled means were dropped, and the entries written."""
        kinds = sorted(set(self.keys))
        out: dict[str, Any] = {
            "library": self.prior.library,
            "hyperparameters": self.prior.hyperparameters,
            "mean": self.prior.mean,
            "objects": sum(self.used.values()),
            "kinds": {k: self.used.get(k, 0) for k in kinds},
            "scene_kinds": {k: self.keys.count(k) for k in kinds},
            "fits": self.fits,
            "fit_s": round(self.fit_s, 3),
            "dropped": list(self.dropped),
        }
        if written is not None:
            out["written"] = written
        return out
