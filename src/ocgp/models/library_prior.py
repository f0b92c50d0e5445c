"""Priors for a new object from the model library: shared hyperparameters and a pooled mean
whose uncertainty stays where the library is unsure (``docs/priors.md``).

Objects are grouped by a key the robot knows before it touches one (:func:`library_key`: the
shape and its size, binned; never mass, friction or centre of mass). For a new object of a
key with library objects, two parts, each optional:

* **hyperparameters** (:func:`meta_hyperparameters`): the kernel's and the noise's, learnt by
  maximising the library objects' summed marginal likelihoods plus the physical hyper-prior
  (:func:`ocgp.gp.meta.fit_shared_hyperparameters`, PACOH's objective with a point
  estimate), the lengthscales at most the from-scratch ones, the signal variance free. The
  model then takes the learnt lengthscale(s) and noise with the signal variance raised to
  the from-scratch one where the fit found less (:func:`applied_theta`). A learnt prior may
  so be more cautious than a fresh one, never less: a safe explorer's library is censored
  (it kept the angles below its threshold, so the data's amplitude is a few degrees, not
  the tens a bottle can reach), and the likelihood of such data prefers a small amplitude
  with a lengthscale far beyond the true one (measured: 10 cm with the variance held at the
  fresh value, and 1 m, the kernel's bound, free on five crowded-scene bottles), which with
  the fresh amplitude makes a model sure between its data and let a lifelong chain step
  past the threshold (``docs/priors.md``). The posterior variance grows with the prior's
  scale for fixed data and noise, so raising the scale after the fit only widens every
  band, and far from data sigma is the from-scratch one.
* **a pooled mean in the object's frame** (:func:`pooled_prior`): the library's observations
  are binned in the GP's input space (cells one lengthscale wide); in each cell with at least
  two library objects, the objects' cell means give the pooled mean ``m_c`` and their spread
  ``v_c``. The spread the new object may have there is taken at its upper confidence bound,
  ``a_c = (n_c - 1) v_c / chi2_{1 - confidence}(n_c - 1)`` (the chi-square bound on a
  variance from ``n_c`` samples: two objects that happen to agree prove little), inflated by
  ``1 + 1 / n_c`` for the error of the mean itself. The cells become pseudo-observations
  ``(x_c, m_c)`` of the new object's GP with noise variance ``a_c (1 + 1/n_c)`` times the
  cell's kernel-weighted count of pseudo-points nearby (so that neighbouring cells, whose
  deviations are correlated, not independent, do not add up to more certainty than one
  cell's). Cells where the spread reaches the kernel's variance carry no information and are
  left out.

  This is F-PACOH's idea (Rothfuss et al., NeurIPS 2021: a prior that stays uncertain away
  from the meta-training data) in closed form: far from the library's data the prior is the
  from-scratch GP exactly (the pseudo-points' kernel terms vanish), near data where the
  library objects agree its variance shrinks towards that agreement, and where they disagree
  (a tipping and a sliding bottle of the same size) it stays near the from-scratch value. So
  an unusual object is not trusted because its kind was.

* **the guard** (:meth:`InstalledPrior.conflicts`): an observation that lies more than
  ``guard_z`` predictive standard deviations from what the prior-informed model expected
  drops the pseudo-observations and the learnt hyperparameters (the object is not like its
  library), and the model goes on from its own data as a fresh model would. Optionally also
  the object's accumulated evidence (``cusum``): Page's two-sided CUSUM of its standardised
  prequential residuals ``z`` (each observation predicted before it is learnt; independent
  standard normals while the object is like its prior), ``S = max(0, S + z - 1/2)`` and its
  mirror, the prior dropped once either passes ``cusum``. It catches an object that is a
  little unlike its kind at every step (three 2.5-sigma surprises in a row pass 4), which a
  single-observation test at 4 sigma never sees.

Everything here is numpy/scipy on the models' arrays; no simulator.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry.shape_io import shape_to_dict
from ocgp.geometry.shapes import Shape
from ocgp.gp import HyperPrior, OnlineGP, SparseOnlineGP
from ocgp.gp.kernels import Kernel, Stationary
from ocgp.gp.meta import SharedFit, fit_shared_hyperparameters
from ocgp.models.object_centric import ObjectCentricModel

__all__ = ["InstalledPrior", "LibraryObject", "PseudoPoints", "applied_theta", "install_prior",
           "library_key", "meta_hyperparameters", "pooled_prior"]

Float = NDArray[np.float64]


def library_key(shape: Shape | None, radius: float, height: float, bin_m: float = 0.01) -> str:
    """The library key of an object: its shape type and size, each length rounded to
    ``bin_m`` (m) and written in mm, e.g. ``"cylinder-r40-h200"`` (a bottle: ``shape`` None,
    the cylinder of ``radius`` and ``height``), ``"box-40x60x200"`` (full sizes), or
    ``"compound-<digest>"`` (its parts, rounded). Only what a robot sees before touching."""
    if not bin_m > 0:
        raise InvalidInputError(f"prior.key_bin={bin_m!r} must be > 0 (m)")

    def mm(v: float) -> int:
        return int(round(round(float(v) / bin_m) * bin_m * 1000))

    if shape is None:
        return f"cylinder-r{mm(radius)}-h{mm(height)}"
    data = shape_to_dict(shape)
    if data["kind"] == "cylinder":
        return f"cylinder-r{mm(data['radius'])}-h{mm(data['height'])}"
    if data["kind"] == "box":
        return "box-" + "x".join(str(mm(2 * h)) for h in data["half_extents"])
    rounded = [[mm(v) for v in [*p["half_extents"], *p["offset"]]] + [round(p["yaw"], 2)]
               for p in data["parts"]]
    return "compound-" + hashlib.sha256(json.dumps(rounded).encode()).hexdigest()[:12]


@dataclass(frozen=True)
class LibraryObject:
    """One library object's observations in its own frame: inputs ``X (n, d)``, targets
    ``y (n,)`` and each point's extra noise variance ``extra (n,)``."""

    X: Float
    y: Float
    extra: Float

    def thinned(self, max_points: int) -> LibraryObject:
        """At most ``max_points`` of the points, evenly spaced in order (deterministic)."""
        n = self.X.shape[0]
        if n <= max_points:
            return self
        idx = np.unique(np.linspace(0, n - 1, max_points).round().astype(int))
        return LibraryObject(self.X[idx], self.y[idx], self.extra[idx])


def meta_hyperparameters(gp: OnlineGP, objects: Sequence[LibraryObject], *,
                         prior: HyperPrior | None, max_points: int = 200,
                         n_restarts: int = 0) -> SharedFit:
    """The hyperparameters ``[kernel.theta..., log noise]`` of ``gp``'s kernel learnt over
    the library ``objects`` (each thinned to ``max_points``), starting from ``gp``'s own
    (module docstring; :func:`applied_theta` is what a model then uses). ``gp`` is not
    changed."""
    tasks = [(o.X, o.y, o.extra if np.any(o.extra) else None)
             for o in (obj.thinned(max_points) for obj in objects)]
    kernel = copy.deepcopy(gp.kernel)
    if isinstance(kernel, Stationary):  # never longer than the fresh model's (docstring)
        low, high = kernel.lengthscale_bounds
        kernel.lengthscale_bounds = (low, min(high, float(np.min(kernel.lengthscale))))
    return fit_shared_hyperparameters(
        kernel, tasks, gp.noise_variance, gp.noise_variance_bounds, prior=prior,
        n_restarts=n_restarts, rng=0)


def applied_theta(fit: SharedFit, gp: OnlineGP) -> Float:
    """The hyperparameters a new object's model takes from ``fit``: the learnt noise and
    lengthscales (at most ``gp``'s), the signal variance at least ``gp``'s (the from-scratch
    prior's; a stationary kernel's ``theta[0]``)."""
    theta = fit.theta.copy()
    own = gp.kernel.theta
    theta[0] = max(float(theta[0]), float(own[0]))
    theta[1:-1] = np.minimum(theta[1:-1], own[1:])  # the fit's bound, to the bit
    return theta


@dataclass(frozen=True)
class PseudoPoints:
    """The pooled prior as pseudo-observations: inputs ``X (p, d)``, means ``y (p,)``, noise
    variances ``noise (p,)``; ``n_objects`` library objects were pooled."""

    X: Float
    y: Float
    noise: Float
    n_objects: int

    @property
    def size(self) -> int:
        return int(self.X.shape[0])


def _cell_width(kernel: Kernel, cell: float) -> float:
    if not isinstance(kernel, Stationary):
        raise InvalidInputError(f"the pooled prior mean needs a stationary kernel (RBF, Matern); "
                                f"got {kernel!r}")
    return float(cell * np.min(kernel.lengthscale))


def pooled_prior(objects: Sequence[LibraryObject], kernel: Kernel, noise_variance: float, *,
                 cell: float = 1.0, confidence: float = 0.95,
                 min_objects: int = 2) -> PseudoPoints:
    """The pseudo-observations of the pooled mean (module docstring) for a GP of ``kernel``
    and ``noise_variance``: cells ``cell`` lengthscales wide, spreads at their upper
    ``confidence`` bound, cells of at least ``min_objects`` objects."""
    from scipy.stats import chi2  # here: scipy.stats takes a while to import

    if not 0.5 <= confidence < 1:
        raise InvalidInputError(f"prior.confidence={confidence!r} must be in [0.5, 1)")
    if min_objects < 2:
        raise InvalidInputError(f"prior.min_objects={min_objects!r} must be >= 2 (a spread "
                                "needs two objects)")
    width = _cell_width(kernel, cell)
    d = next((o.X.shape[1] for o in objects if o.X.size), 0)
    if d == 0:
        return PseudoPoints(np.zeros((0, 1)), np.zeros(0), np.zeros(0), len(objects))
    # per object and cell: the mean target, and the sum of inputs for the cell's centre
    per: dict[tuple[int, ...], list[tuple[float, int, Float]]] = {}
    for obj in objects:
        if obj.X.shape[0] == 0:
            continue
        cells = np.floor(obj.X / width).astype(np.int64)
        uniq, inverse = np.unique(cells, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        counts = np.bincount(inverse)
        sums = np.bincount(inverse, weights=obj.y)
        xsum = np.stack([np.bincount(inverse, weights=obj.X[:, j]) for j in range(d)], axis=1)
        for c in range(uniq.shape[0]):
            per.setdefault(tuple(int(v) for v in uniq[c]), []).append(
                (float(sums[c] / counts[c]), int(counts[c]), xsum[c]))
    var0 = kernel.variance
    xs, ms, spreads = [], [], []
    for key in sorted(per):
        rows = per[key]
        n_c = len(rows)
        if n_c < min_objects:
            continue
        means = np.array([r[0] for r in rows])
        v = float(np.var(means, ddof=1)) + noise_variance  # the sensor's noise at least
        a = (n_c - 1) * v / float(chi2.ppf(1.0 - confidence, n_c - 1))
        spread = a * (1.0 + 1.0 / n_c)
        if spread >= var0:
            continue  # the library disagrees here as much as a fresh prior allows
        xs.append(sum(r[2] for r in rows) / sum(r[1] for r in rows))
        ms.append(float(means.mean()))
        spreads.append(spread)
    if not xs:
        return PseudoPoints(np.zeros((0, d)), np.zeros(0), np.zeros(0), len(objects))
    X = np.array(xs)
    # each cell's deviation is shared with its neighbours: scale by the kernel-weighted count
    n_eff = kernel(X).sum(axis=1) / var0
    return PseudoPoints(X, np.array(ms), np.array(spreads) * n_eff, len(objects))


_CUSUM_DRIFT = 0.5
"""Page's reference value ``k`` of the guard's CUSUM (standard deviations): half the shift of
one standard deviation it is built to detect, the textbook choice."""


@dataclass
class InstalledPrior:
    """What :func:`install_prior` put into one object model's GP: the index ``start`` of the
    first prior point (the points before it are the model's known samples), ``count``
    pseudo-points (0 once dropped or when there is none), and whether the hyperparameters
    came from the library."""

    start: int
    count: int
    theta_before: Float | None
    """The model's own hyperparameters, when the library's replaced them (None: kept)."""
    dropped: bool = False
    cusum_high: float = 0.0
    """The CUSUM of the residuals above the prediction (:meth:`conflicts`)."""
    cusum_low: float = 0.0
    """The CUSUM of the residuals below it."""

    @property
    def hyperparameters(self) -> bool:
        """Whether the hyperparameters came from the library."""
        return self.theta_before is not None

    def conflicts(self, model: ObjectCentricModel, robot_pose: ArrayLike, object_pose: ArrayLike,
                  angle: float, guard_z: float, cusum: float = 0.0) -> bool:
        """Whether the observed ``angle`` (rad) lies more than ``guard_z`` predictive stds
        from the model's prediction at ``robot_pose`` for ``object_pose`` (only inside the
        interaction radius, where the model predicts; False without pseudo-points); with
        ``cusum > 0`` also whether the object's CUSUM of standardised residuals, updated with
        this one, passes ``cusum`` (module docstring). Call it once per observation, before
        the model learns it."""
        if self.count == 0:
            return False
        mean, var = model.predict(np.asarray(robot_pose, dtype=np.float64)[None, :],
                                  object_pose)[:2]
        if not var[0] > 0:
            return False  # beyond the radius: the gate answers, not the prior
        sd = math.sqrt(float(var[0]) + model.noise_variance)
        residual = float(angle) - float(mean[0])
        if abs(residual) > guard_z * sd:
            return True
        if cusum <= 0:
            return False
        z = residual / sd
        self.cusum_high = max(0.0, self.cusum_high + z - _CUSUM_DRIFT)
        self.cusum_low = max(0.0, self.cusum_low - z - _CUSUM_DRIFT)
        return max(self.cusum_high, self.cusum_low) > cusum

    def drop(self, model: ObjectCentricModel) -> None:
        """Remove the pseudo-points from the model's GP and give it back its own
        hyperparameters (its own data stay): the from-scratch model on what it observed."""
        if self.count:
            model.gp.remove(np.arange(self.start, self.start + self.count))
        if self.theta_before is not None:
            model.gp.set_theta(self.theta_before)
        model.touch()
        self.count, self.dropped = 0, True

    def own_points(self, model: ObjectCentricModel) -> LibraryObject:
        """The model's own observations (after its known samples and the prior's points)."""
        gp = model.gp
        first = self.start + self.count
        return LibraryObject(gp.X[first:], gp.y[first:], gp.extra_noise[first:])


def install_prior(model: ObjectCentricModel, theta: Float | None = None,
                  points: PseudoPoints | None = None) -> InstalledPrior:
    """Give one object model its library prior: the hyperparameters ``theta`` (None: keep
    its own) and the pseudo-points (None or empty: none), after the samples it already holds.
    With neither, it only marks where the model's own observations begin (a fresh model
    whose data go to the library)."""
    gp = model.gp
    if isinstance(gp, SparseOnlineGP):
        raise InvalidInputError("the model library needs gp.kind = \"exact\" (a bounded GP "
                                "summarises its data, which the library keeps)")
    if gp.n_outputs != 1:
        raise InvalidInputError("the model library learns the tip angle only (gp.outcome = "
                                f"\"tip\"); this model has {gp.n_outputs} outputs")
    before = None
    if theta is not None:
        before = gp.theta
        gp.set_theta(theta)
        model.touch()
    start = gp.n
    count = 0
    if points is not None and points.size:
        gp.add(points.X, points.y, noise_variance=np.maximum(points.noise - gp.noise_variance,
                                                             0.0))
        model.touch()
        count = points.size
    return InstalledPrior(start, count, before)
