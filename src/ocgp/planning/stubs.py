"""Stub tipping models with known mean and sigma fields, for planner tests and benchmarks.

They speak the model protocol of architecture.md section 7 (``predict`` and
``noise_variance``) without any GP or simulator, so a planner's behaviour can be checked
against fields whose safe set is known exactly.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import solve_triangular

from ocgp.errors import InvalidInputError
from ocgp.planning.base import FloatArray

__all__ = ["Field", "FieldModel", "KernelCostModel", "bottle_row_field"]

Field = Callable[[FloatArray, FloatArray], ArrayLike]
"""``f(xy (m, 2), object_poses (N, 7)) -> (m,)`` (or a scalar, broadcast)."""


class FieldModel:
    """A model whose mean and std are given functions of end-effector xy and object poses.

    ``predict`` returns ``(mean, std**2)``; ``n_calls`` and ``n_points`` count the queries.
    ``observe`` records its arguments and changes nothing (the fields are fixed).
    """

    def __init__(self, mean: Field, std: Field, noise_variance: float = 1e-4) -> None:
        self.mean_fn = mean
        self.std_fn = std
        self.noise_variance = float(noise_variance)
        self.n_calls = 0
        self.n_points = 0
        self.observations: list[tuple[ArrayLike, ArrayLike, ArrayLike]] = []

    def predict(
        self, robot_poses: ArrayLike, object_poses: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """``(mean (m,), var (m,))`` of the fields at the ``(m, 7)`` poses' xy."""
        poses = np.asarray(robot_poses, dtype=np.float64)
        if poses.ndim != 2 or poses.shape[1] != 7:
            raise InvalidInputError(f"robot_poses has shape {poses.shape}; expected (m, 7)")
        objs = np.asarray(object_poses, dtype=np.float64)
        self.n_calls += 1
        self.n_points += len(poses)
        xy = poses[:, :2]
        mean = np.broadcast_to(np.asarray(self.mean_fn(xy, objs), float), (len(xy),))
        std = np.broadcast_to(np.asarray(self.std_fn(xy, objs), float), (len(xy),))
        return mean.copy(), np.square(std)

    def observe(
        self, robot_pose: ArrayLike, object_poses: ArrayLike, tip_angles: ArrayLike
    ) -> None:
        """Record the arguments; the fields stay as they are."""
        self.observations.append((robot_pose, object_poses, tip_angles))


def bottle_row_field(
    peak: Sequence[float] | float,
    width: float = 0.03,
    sigma_far: float = 0.1,
    sigma_near: float = 0.005,
    known_radius: float = 0.1,
    known_center: Sequence[float] = (0.0, 0.0),
) -> FieldModel:
    """Bumps of mean ``peak[i]`` (rad) and std ``width`` around each object's xy, and a sigma that
    is ``sigma_near`` within ``known_radius`` of ``known_center`` and rises to ``sigma_far``.

    The composite is the worst case over objects, as the paper's max-upper-bound composition.
    """
    peaks = np.atleast_1d(np.asarray(peak, dtype=np.float64))
    center = np.asarray(known_center, dtype=np.float64)

    def mean(xy: FloatArray, objs: FloatArray) -> FloatArray:
        if len(objs) == 0:
            return np.zeros(len(xy))
        p = np.broadcast_to(peaks, (len(objs),))
        d2 = np.sum((xy[:, None, :] - objs[None, :, :2]) ** 2, axis=-1)
        out: FloatArray = np.max(p * np.exp(-0.5 * d2 / width**2), axis=1)
        return out

    def std(xy: FloatArray, objs: FloatArray) -> FloatArray:
        r = np.linalg.norm(xy - center, axis=-1)
        ramp = np.clip((r - known_radius) / known_radius, 0.0, 1.0)
        out: FloatArray = sigma_near + (sigma_far - sigma_near) * ramp
        return out

    return FieldModel(mean, std)


class KernelCostModel:
    """A stand-in with the *cost* of N object-centric GP predictions (not their meaning).

    For each object it moves the queries into the object's frame (xy offset), evaluates an RBF
    cross-covariance against ``n_support`` support points, and forms mean and variance with a
    precomputed Cholesky factor, as an exact GP predict does (Rasmussen & Williams, Alg. 2.1,
    lines 4-6); the composite takes the max upper bound over objects. With
    ``interaction_radius``, only queries within that distance of an object go through its GP
    (the others get angle 0 and variance 0), as the object-centric model does. Used by the
    benchmark.
    """

    def __init__(
        self,
        n_objects: int,
        n_support: int,
        lengthscale: float = 0.03,
        variance: float = 0.04,
        noise_variance: float = 1e-4,
        beta: float = 2.0,
        seed: int = 0,
        interaction_radius: float | None = None,
    ) -> None:
        rng = np.random.default_rng(seed)
        self.interaction_radius = interaction_radius
        self.noise_variance = noise_variance
        self.lengthscale = lengthscale
        self.variance = variance
        self.beta = beta
        # Support points behind each object (offsets y < 0 in its frame), where the start is.
        reach = 0.3 if interaction_radius is None else interaction_radius
        lo, hi = np.array([-reach, -reach]), np.array([reach, -0.05])
        self.support = [rng.uniform(lo, hi, size=(n_support, 2)) for _ in range(n_objects)]
        self.alpha: list[NDArray[np.floating[Any]]] = []
        self.chol: list[NDArray[np.floating[Any]]] = []
        for x in self.support:
            k = self._k(x, x) + noise_variance * np.eye(n_support)
            chol = np.linalg.cholesky(k)
            self.chol.append(chol)
            self.alpha.append(np.linalg.solve(k, rng.normal(0.0, 0.002, n_support)))

    def _k(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """RBF covariance ``(len(a), len(b))`` between two sets of xy offsets."""
        d2 = np.sum(a * a, 1)[:, None] + np.sum(b * b, 1)[None, :] - 2.0 * a @ b.T
        k: FloatArray = self.variance * np.exp(-0.5 * np.maximum(d2, 0.0) / self.lengthscale**2)
        return k

    def predict(
        self, robot_poses: ArrayLike, object_poses: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """``(mean (m,), var (m,))`` of the object of highest upper bound at each pose."""
        xy = np.asarray(robot_poses)[:, :2]
        best_u = np.full(len(xy), -np.inf)
        best_m = np.zeros(len(xy))
        best_v = np.zeros(len(xy))
        for i, obj in enumerate(np.asarray(object_poses)):
            offset = xy - obj[:2]
            m = np.zeros(len(xy))
            v = np.full(len(xy), self.variance)
            near = np.ones(len(xy), dtype=bool)
            if self.interaction_radius is not None:
                # Beyond the radius the object is unaffected: angle 0, variance 0.
                near = np.linalg.norm(offset, axis=1) <= self.interaction_radius
                v[~near] = 0.0
            if near.any():
                ks = self._k(offset[near], self.support[i])
                m[near] = ks @ self.alpha[i]
                w = solve_triangular(self.chol[i], ks.T, lower=True)
                v[near] = np.maximum(self.variance - np.sum(w * w, axis=0), 0.0)
            u = m + self.beta * np.sqrt(v)
            take = u > best_u
            best_u = np.where(take, u, best_u)
            best_m = np.where(take, m, best_m)
            best_v = np.where(take, v, best_v)
        return best_m, best_v
